"""The tools as a user runs them, each as its own process: --help explains and exits, a wrong
option or parameter is one line naming what is wrong and what is allowed (exit 2), the
parameter file ships inside the package, benchmarks leave committed results alone, and the
precision plot labels every series once."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sph_ros.bridge.parameters import SPECS

pytestmark = [pytest.mark.timeout(120), pytest.mark.ros]

REPO = Path(__file__).resolve().parents[1]


def _env():
    env = dict(os.environ, ROS_DOMAIN_ID="101", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return env


def tool(module, *args, timeout=30):
    """Run `python -m module args` (as the console script does), no ROS traffic leaving it."""
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          timeout=timeout, env=_env(), cwd=REPO)


def spawn(module, *args):
    return subprocess.Popen([sys.executable, "-m", module, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(), cwd=REPO)


def test_sph_node_help_lists_the_interface_and_exits():
    out = tool("sph_ros.node", "--help", timeout=20)
    assert out.returncode == 0, out.stderr
    for word in ("container_size", "particles", "/diagnostics", "~/reset", "~/pause", "~/step",
                 "--print-params", "--params-file"):
        assert word in out.stdout, word
    for spec in SPECS.values():   # every parameter with its allowed values
        assert f"  {spec.name} (" in out.stdout and spec.describe_range() in out.stdout


USER_ERRORS = [   # (module, arguments, words the one line must hold)
    ("sph_ros.bench", ["throughput", "--max-n", "0"], ["--max-n", "'0'", ">= 1"]),
    ("sph_ros.bench", ["bogus"], ["invalid choice", "precision"]),
    ("sph_ros.node", ["--ros-args", "-p", "dx:=1"], ["dx", "integer", "[0.001, 0.5]", "1.0"]),
    ("sph_ros.node", ["--ros-args", "-p", "scene:=foo"], ["scene", "'foo'", "dam_break"]),
    ("sph_ros.node", ["--ros-args", "-p", "rerun:=bogus"], ["rerun", "bogus", "save:PATH"]),
    ("sph_ros.node", ["--ros-args", "-p", "frame_rate:=0.0"], ["frame_rate", "[1, 1000]"]),
    ("sph_ros.node", ["--ros-args", "-p", "rerun:=save:/nonexistent/x.rrd"],
     ["/nonexistent", "does not exist"]),
    ("sph_ros.node", ["--bogus"], ["--bogus", "--help"]),
    ("sph_ros.node", ["--ros-args", "-p", "frame_rte:=30.0"], ["frame_rte", "frame_rate"]),
    ("sph_ros.node", ["--ros-args", "-p"], ["trailing -p", "-p NAME:=VALUE"]),
    ("sph_ros.node", ["--ros-args", "-p", "rerun:=save:test"], ["save:test", "folder",
                                                                 "test/run.rrd"]),
    ("sph_ros.cli.listen", ["--ros-args", "-p"], ["trailing -p", "-p NAME:=VALUE"]),
    ("sph_ros.node", ["--ros-args", "-p", "scene:=tank", "-p", "dx:=0.1", "-p",
                      "container_height:=0.5"], ["do not build a scene", "[0, 2] x [0, 0.5] m"]),
    ("sph_ros.node", ["--ros-args", "-p", "container_width:=0.5"], ["do not build a scene"]),
    ("sph_ros.cli.demo", ["--solver", "foo"], ["--solver", "'foo'", "dfsph"]),
    ("sph_ros.cli.demo", ["--dx", "1"], ["--dx", "[0.001, 0.5]"]),
    ("sph_ros.cli.demo", ["--output", "/nonexistent/x.rrd"], ["--output", "does not exist"]),
    ("sph_ros.cli.demo", ["--duration", "-1"], ["--duration", "> 0"]),
    ("sph_ros.cli.demo", ["--motion", "fly"], ["--motion", "'fly'", "tray"]),
    ("sph_ros.cli.motion", ["--vx", "nan"], ["--vx", "finite"]),
    ("sph_ros.cli.motion", ["--period", "0"], ["--period", "> 0"]),
    ("sph_ros.cli.motion", ["--wait", "nan"], ["--wait", "finite"]),
    ("sph_ros.cli.motion", ["--wait", "-1"], ["--wait", ">= 0"]),
    ("sph_ros.cli.listen", ["--count", "-3"], ["--count", ">= 0"]),
    ("sph_ros.cli.listen", ["--count", "two"], ["--count", "whole number"]),
    ("sph_ros.cli.resize", ["2.5", "3", "--ramp", "nan"], ["--ramp", "finite"]),
    ("sph_ros.cli.resize", ["2.5", "3", "--ramp", "-1"], ["--ramp", ">= 0"]),
    ("sph_ros.cli.resize", ["2.5", "3", "--steps", "0"], ["--steps", ">= 1"]),
    ("sph_ros.cli.ctl", ["set", "dx"], ["value"]),
    ("sph_ros.cli.render", ["/nonexistent.rrd", "--strip", "x.png"], ["/nonexistent.rrd"]),
    ("sph_ros.cli.run", ["--duration", "-1"], ["--duration", ">= 0"]),
]


def test_every_user_error_is_one_line_and_exit_2():
    # all at once: each is a start-up that waits mostly on imports
    procs = [(m, a, w, spawn(m, *a)) for m, a, w in USER_ERRORS]
    failures = []
    try:
        for module, args, words, proc in procs:
            case = f"{module} {' '.join(args)}"
            try:
                stdout, stderr = proc.communicate(timeout=90)
            except subprocess.TimeoutExpired:   # e.g. a tool that starts instead of refusing
                failures.append(f"{case}: still running after 90 s")
                continue
            lines = [line for line in (stdout + stderr).splitlines() if line.strip()]
            if proc.returncode != 2 or len(lines) != 1 or "Traceback" in stdout + stderr:
                failures.append(f"{case}: exit {proc.returncode}, {len(lines)} lines: "
                                f"{lines[:3]}")
            elif not all(w in lines[0] for w in words):
                failures.append(f"{case}: {lines[0]!r} lacks one of {words}")
    finally:
        for *_, proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert not failures, "\n".join(failures)


def test_a_parameter_file_that_is_not_yaml_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sph_sim:\n  ros__parameters:\n    dx: [0.1\n")   # an unclosed list
    out = tool("sph_ros.node", "--params-file", str(bad))
    lines = (out.stdout + out.stderr).strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert str(bad) in lines[0] and "line 3" in lines[0] and "--params-file FILE" in lines[0]


def test_the_parameter_file_ships_inside_the_package_and_holds_the_defaults():
    import yaml
    from sph_ros.bridge.parameters import PARAMS_FILE
    assert PARAMS_FILE.is_relative_to(REPO / "sph_ros")          # package data, not share/
    out = tool("sph_ros.node", "--print-params", timeout=20)
    assert out.returncode == 0, out.stderr
    # keyed /** so that the node takes it under any namespace or name
    params = yaml.safe_load(out.stdout)["/**"]["ros__parameters"]
    assert params == yaml.safe_load(PARAMS_FILE.read_text())["/**"]["ros__parameters"]
    assert len(params) >= 10
    for name, value in params.items():
        assert value == SPECS[name].default and type(value) is type(SPECS[name].default), name
    setup = (REPO / "setup.py").read_text()
    assert '"config/*.yaml"' in setup and "package_data" in setup


def test_benchmarks_leave_committed_results_alone():
    out = tool("sph_ros.bench", "precision", "--quick", "--out", "docs/results")
    assert out.returncode == 2 and "--refresh-committed" in out.stderr, out.stderr
    assert not subprocess.run(["git", "status", "--porcelain", "docs/results"], cwd=REPO,
                              capture_output=True, text=True).stdout
    out = tool("sph_ros.bench", "precision", "--help")
    assert "default: bench_results" in out.stdout
    assert "bench_results" in (REPO / ".gitignore").read_text()


def test_validation_overrides_are_checked_before_any_run_and_reach_the_simulation():
    # `sph_bench precision --set NAME=VALUE` overrides the wall-impact runs' SimConfig: a value
    # out of range, an unknown field, and the fields each case sets are usage errors (exit 2,
    # the field named) before anything runs; a Case's overrides build its Simulation, so one
    # the config rejects fails there, naming the field
    from sph_ros.bench import validation
    for arg, word in (("divergence_tolerance=5", "divergence_tolerance"),
                      ("no_such_field=1", "no_such_field"), ("dx=0.01", "dx"),
                      ("artificial_viscosity", "NAME=VALUE")):
        out = tool("sph_ros.bench", "precision", "--validation-only", "--set", arg)
        assert out.returncode == 2 and word in out.stderr, (arg, out.stderr)
    bad = validation.Case("wcsph", 10, config=(("artificial_viscosity_max", 11.0),))
    with pytest.raises(ValueError, match="artificial_viscosity_max"):
        validation.run_case(bad, max_wall_s=5.0)


def test_the_precision_plot_has_a_legend_entry_per_series_and_no_overlapping_labels():
    from sph_ros.bench import precision, report
    result = json.loads((REPO / "docs/results/full/precision.json").read_text())
    panels = precision.pareto_panels(result)
    fig = report.pareto_figure(panels, "test")
    fig.canvas.draw()
    drawn = {f"{f}, {v}" for p in panels for (f, v), pts in p["series"].items()
             if any(c and e and c > 0 and e > 0 for c, e, _ in pts)}
    assert {t.get_text() for t in fig.legends[0].get_texts()} == drawn
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        boxes = [t.get_window_extent(renderer) for t in ax.texts]
        assert boxes, "points carry their dx"
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                assert not a.overlaps(b), (a, b)


def test_the_node_documentation_lists_the_parameters_as_declared():
    from sph_ros.bridge import body_parameters
    from sph_ros.bridge.parameters import markdown_table
    page = (REPO / "docs/parameters.md").read_text()
    assert markdown_table() in page
    assert body_parameters.markdown_table() in page


def test_peers_median_row_takes_each_rounds_ratio_against_its_own_run():
    # rounds on a drifting machine: the second round ran 2x slower for both codes, so its own
    # pair's ratio (0.5) is the answer, not sph_ros's median against the peer's median
    from sph_ros.bench.peers import _median_rows, _ratios
    runs = []
    for peer_s, ours_s in ((10.0, 5.0), (20.0, 10.0), (12.0, 9.0)):
        peer = {"code": "peer", "setting": "as shipped", "dx": 0.02, "wall_s_per_sim_s": peer_s,
                "simstep_s_per_sim_s": 0.5 * peer_s}
        ours = {"code": "ours", "setting": "defaults", "dx": 0.02, "wall_s_per_sim_s": ours_s}
        _ratios([peer], ours)
        runs += [peer, ours]
    peer, ours = _median_rows(runs)
    assert (peer["code"], peer["wall_s_per_sim_s"], peer["round"]) == ("peer", 12.0, "median of 3")
    assert (peer["ratio"], peer["ratio_simstep"]) == (0.5, 1.0)
    assert ours["wall_s_per_sim_s"] == 9.0 and "ratio" not in ours


def test_peers_headline_runs_the_peer_as_it_ships(monkeypatch):
    # its own viscosity (no viscosity argument) and OpenMP's own waiting, whatever the caller's
    # environment says; the secondary rows change one setting each
    from sph_ros.bench.peers import SETTINGS, peer_env
    monkeypatch.setenv("OMP_WAIT_POLICY", "PASSIVE")
    label, viscosity, passive = SETTINGS[0]
    assert viscosity is None and not passive
    assert "OMP_WAIT_POLICY" not in peer_env(passive)
    assert peer_env(True)["OMP_WAIT_POLICY"] == "PASSIVE"
    assert "libGLdispatch.so.0" in peer_env(False)["LD_PRELOAD"]
    assert [s[1:] for s in SETTINGS[1:]] == [(0.0, False), (0.0, True)]


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_the_work_precision_sloshing_period_is_the_linear_one(solver):
    # sph_bench precision's sloshing error: the first mode's period, fitted to the wall force
    # after a push, against linear theory (3 %, as sph_bench container); a period from the
    # wrong force series (or the fit's search bounds, 0.7-1.3 T) would miss it
    from sph_ros.bench import precision
    from sph_ros.bench.policy import DEFAULT
    row = precision.sloshing(solver, "wendland_c2", 0.05, DEFAULT, max_wall_s=120.0)
    assert not row["note"], row["note"]
    assert abs(row["period_error"]) < 0.03
    assert row["wall_per_sim_s"] > 0.0
