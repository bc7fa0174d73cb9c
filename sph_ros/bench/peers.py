"""`sph_bench peers`: sph_ros's DFSPH against SPlisHSPlasH's on the same dam break, in one run.

For each spacing dx the peer (pysplishsplash, in its own Python: splishsplash_runner.py) runs at
particle radius dx / 2, then sph_ros (`solver="dfsph"`, defaults) at dx, both to the same
simulated time, one after the other so that both see the same machine load, in `rounds`
alternating rounds (peers, sph_ros, peers, sph_ros, ...): a machine whose speed drifts over
minutes then reads in the median ratio of the rounds, not in one pair.

The headline peer runs as it ships: its own viscosity (Standard, 0.01 m^2/s) and OpenMP's own
waiting. Two secondary rows change one setting each towards sph_ros's defaults: viscosity 0
(sph_ros's default has no laminar viscosity), and viscosity 0 with OMP_WAIT_POLICY=PASSIVE
(on a machine shared with other runs a spinning OpenMP team slows its own code). The peer is
timed twice: between its first and last time-step callbacks, and by its own "SimStep" timer;
sph_ros by Simulation.advance after a JIT warm-up, its first step included. Every ratio is
sph_ros's wall time over the peer's, each against the peer run of its own round.

pysplishsplash installs from PyPI into a virtual environment of its own:

    python3 -m venv ~/peers-venv && ~/peers-venv/bin/pip install pysplishsplash numpy
    sph_bench peers --peer-python ~/peers-venv/bin/python

(or set SPH_PEER_PYTHON). Its import needs the system's libGLdispatch.so.0 preloaded, which the
runner does (LD_PRELOAD).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

from . import machine, report
from .progress import Progress

RUNNER = Path(__file__).with_name("splishsplash_runner.py")
PRELOAD = "libGLdispatch.so.0"
T_END = 0.62          # s simulated: the collapse and the front's run to the far wall
INSTALL = ("pysplishsplash is not importable by {python}. Install it into a virtual "
           "environment of its own and point sph_bench at it:\n"
           "  python3 -m venv ~/peers-venv && ~/peers-venv/bin/pip install pysplishsplash numpy\n"
           "  sph_bench peers --peer-python ~/peers-venv/bin/python   (or SPH_PEER_PYTHON=...)")

# (label, viscosity [m^2/s] or None for its own, passive OpenMP waiting); the first is the
# headline: the peer as it ships
SETTINGS = (("as shipped", None, False), ("viscosity 0", 0.0, False),
            ("viscosity 0, OMP_WAIT_POLICY=PASSIVE", 0.0, True))

COLUMNS = [("code", "code", ""), ("setting", "setting", ""), ("round", "round", ""),
           ("dx [m]", "dx", "g"), ("particles", "particles", "d"),
           ("viscosity [m^2/s]", "viscosity", "g"), ("steps", "steps", "d"),
           ("iterations / step", "iterations", ".2f"),
           ("wall s per simulated s (callbacks)", "wall_s_per_sim_s", ".2f"),
           ("wall s per simulated s (SimStep)", "simstep_s_per_sim_s", ".2f"),
           ("sph_ros / peer (callbacks)", "ratio", ".2f"),
           ("sph_ros / peer (SimStep)", "ratio_simstep", ".2f"), ("note", "note", "")]


def peer_env(passive: bool = False) -> dict:
    """The peer's environment: the preload its import needs, and OpenMP's waiting left to
    OpenMP (as it ships) unless `passive`."""
    env = dict(os.environ)
    env["LD_PRELOAD"] = " ".join(v for v in (env.get("LD_PRELOAD", ""), PRELOAD) if v)
    env.pop("OMP_WAIT_POLICY", None)
    if passive:
        env["OMP_WAIT_POLICY"] = "PASSIVE"
    return env


def peer_available(python: str) -> str | None:
    """None when `python` imports pysplishsplash, else why not."""
    try:
        r = subprocess.run([python, "-c", "import pysplishsplash"], env=peer_env(),
                           capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{python}: {exc}"
    return None if r.returncode == 0 else f"{python}: exit status {r.returncode}"


def run_peer(python: str, dx: float, t_end: float, setting=SETTINGS[0]) -> dict:
    label, viscosity, passive = setting
    cmd = [python, str(RUNNER), repr(0.5 * dx), repr(t_end)]
    if viscosity is not None:
        cmd.append(repr(viscosity))
    r = subprocess.run(cmd, env=peer_env(passive), capture_output=True, text=True, timeout=3600)
    # the result line counts even if the peer crashed on its way out after printing it
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"code": "SPlisHSPlasH", "setting": label, "dx": dx, "radius": 0.5 * dx,
                "note": f"failed (exit {r.returncode}): {r.stderr.strip()[-200:]}"}
    row = json.loads(lines[-1])
    row.update(code=f"SPlisHSPlasH {row.pop('version', '')}".strip(), setting=label, dx=dx,
               note="")
    return row


def run_sph_ros(dx: float, t_end: float, coarse_block: int | None = None) -> dict:
    from ..core.simulation import Simulation
    from ..core.solvers.dfsph import DFSPHConvergenceWarning
    # JIT warm-up: the whole run at a coarse spacing, so that no path the timed run takes later
    # (an impact, a release) compiles inside it when the cache is cold
    Simulation.from_scene("dam_break", dx=max(dx, 0.05), solver="dfsph").advance(t_end)
    sim = Simulation.from_scene("dam_break", dx=dx, solver="dfsph")
    if coarse_block is not None:
        sim.solver.coarse_block = coarse_block     # the solves' coarse level in every step
        sim.solver.coarse_in_flow = True
    its = steps = 0
    prog = Progress(f"sph_ros dx = {dx:g} m")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DFSPHConvergenceWarning)
        t0 = time.perf_counter()
        while sim.time < t_end - 1e-9:
            steps += sim.advance(min(0.02, t_end - sim.time))
            d = sim.diagnostics()
            its += (d["density_iterations_mean"] + d["divergence_iterations_mean"]) * d["substeps"]
            prog.update(sim.time / t_end)
        wall = time.perf_counter() - t0
    failed = [w for w in caught if issubclass(w.category, DFSPHConvergenceWarning)]
    setting = "defaults" if coarse_block is None else f"coarse level {coarse_block}"
    return {"code": "sph_ros dfsph", "setting": setting, "dx": dx, "radius": 0.5 * dx,
            "particles": sim.n, "viscosity": sim.config.viscosity,
            "steps": steps, "sim_s": sim.time, "wall_s": wall, "iterations": its / max(steps, 1),
            "wall_s_per_sim_s": wall / sim.time,
            "note": f"{len(failed)} DFSPHConvergenceWarning" if failed else ""}


def _median(values):
    v = sorted(values)
    k = len(v) // 2
    return v[k] if len(v) % 2 else 0.5 * (v[k - 1] + v[k])


def _median_rows(runs: list[dict]) -> list[dict]:
    """One row per code and setting: the median of each timer over its rounds, and the median of
    the rounds' ratios (each against the run of its own round)."""
    out = []
    for key in dict.fromkeys((r["code"], r.get("setting", "")) for r in runs):
        mine = [r for r in runs if (r["code"], r.get("setting", "")) == key
                and r.get("wall_s_per_sim_s")]
        if not mine:
            continue
        row = {k: mine[0][k] for k in ("code", "setting", "dx", "radius", "particles",
                                       "viscosity") if k in mine[0]}
        row["round"] = f"median of {len(mine)}"
        for k in ("wall_s_per_sim_s", "simstep_s_per_sim_s", "ratio", "ratio_simstep"):
            values = [r[k] for r in mine if k in r]
            if values:
                row[k] = _median(values)
        row["note"] = ""
        out.append(row)
    return out


def _ratios(peers: list[dict], ours: dict) -> None:
    """sph_ros's wall time over each peer run's, by each of the peer's timers."""
    for peer in peers:
        for key, timer in (("ratio", "wall_s_per_sim_s"),
                           ("ratio_simstep", "simstep_s_per_sim_s")):
            if peer.get(timer):
                peer[key] = ours["wall_s_per_sim_s"] / peer[timer]


def main(quick: bool, out: Path, dxs=None, peer_python: str | None = None,
         t_end: float = T_END, coarse_block: int = 0, rounds: int = 1) -> int:
    python = peer_python or os.environ.get("SPH_PEER_PYTHON") or sys.executable
    why = peer_available(python)
    if why:
        print(INSTALL.format(python=python) + f"\n({why})", file=sys.stderr)
        return 2
    dxs = dxs or ((0.02,) if quick else (0.02, 0.01))
    settings = SETTINGS[:1] if quick else SETTINGS
    info = machine.describe()
    rows = []
    for dx in dxs:
        runs = []
        for k in range(1, rounds + 1):
            peers = []
            for setting in settings:
                Progress("peers").done(f"round {k}/{rounds}: SPlisHSPlasH {setting[0]}, radius "
                                       f"{0.5 * dx:g} m ...")
                peers.append(run_peer(python, dx, t_end, setting))
            Progress("peers").done(f"round {k}/{rounds}: sph_ros, dx {dx:g} m ...")
            ours = [run_sph_ros(dx, t_end)]
            if coarse_block > 0:
                ours.append(run_sph_ros(dx, t_end, coarse_block))
            _ratios(peers, ours[0])
            for row in (*peers, *ours):
                row["round"] = str(k)
            runs += [*peers, *ours]
        rows += runs
        if rounds > 1:
            rows += _median_rows(runs)
    info["load_average_end"] = machine.load_average()
    md = [f"## Peers: dam break against SPlisHSPlasH ({t_end:g} s simulated)", "",
          f"Machine: {machine.summary(info)}", "",
          "1 m x 2 m column, DFSPH both, density and divergence tolerances 0.1 %, matched "
          "spacing (SPlisHSPlasH particle radius = dx / 2), run one after the other in "
          f"{rounds} alternating round(s); wall time without initialisation. The headline is "
          "SPlisHSPlasH as it ships (its own viscosity and OpenMP waiting); the other "
          "settings are secondary rows. A peer row's ratios are sph_ros's wall time over that "
          "run's, in the same round; a median row's ratio is the median of the rounds' "
          "ratios.", "",
          report.table(rows, COLUMNS), ""]
    text = "\n".join(md)
    print(text)
    report.write(out, "peers", text, {"machine": info, "rows": rows})
    return 0
