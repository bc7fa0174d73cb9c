"""One sph_node process, driven the way a user without the ros2 CLI drives it: sph_ctl for
services and parameters, sph_resize for sizes, its log for what it says. Started from a parameter
file, with rerun:=spawn on a machine without a display. A cold start (no numba cache) is
interrupted while it compiles."""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.timeout(180), pytest.mark.ros]

REPO = Path(__file__).resolve().parents[1]
DOMAIN = 1 + (os.getpid() * 7 + 50) % 100
PARAMS = """sph_sim:
  ros__parameters:
    scene: tank
    dx: 0.1
    frame_rate: 30.0
    gravity: 9.5
    rerun: spawn
"""


def env(domain=DOMAIN, **extra):
    e = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
             PYTHONUNBUFFERED="1", **extra)
    for name in ("DISPLAY", "WAYLAND_DISPLAY"):   # a headless machine
        e.pop(name, None)
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), e.get("PYTHONPATH")]))
    return e


def ctl(*args, timeout=60, domain=DOMAIN):
    # a node that is there answers at once; the long default wait only covers a busy machine,
    # where a fresh process needs seconds to import rclpy and discover the node
    if "--timeout" not in args:
        args = ("--timeout", "20", *args)
    return subprocess.run([sys.executable, "-m", "sph_ros.cli.ctl", *args], env=env(domain),
                          capture_output=True, text=True, timeout=timeout)


def wait_for(predicate, timeout, poll=0.1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(poll)
    return predicate()


class NodeProcess:
    def __init__(self, tmp: Path):
        params = tmp / "params.yaml"
        params.write_text(PARAMS)
        self.log = tmp / "node.log"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sph_ros.node", "--params-file", str(params)], env=env(),
            stdout=self.log.open("w"), stderr=subprocess.STDOUT, cwd=tmp)

    def text(self) -> str:
        return self.log.read_text()

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise
        return time.monotonic() - t0


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    n = NodeProcess(tmp_path_factory.mktemp("ctl"))
    try:
        assert wait_for(lambda: "real time, rerun" in n.text(), 90), n.text()
        yield n
    finally:
        if n.proc.poll() is None:
            n.proc.kill()


def status(domain=DOMAIN) -> dict:
    out = ctl("status", domain=domain)
    assert out.returncode == 0, out.stderr
    head, *rows = out.stdout.splitlines()
    values = dict(re.match(r"\s+(\S+)\s+(.*)", r).groups() for r in rows)
    return {"head": head, **values}


def test_spawn_without_a_display_is_one_line_and_the_node_runs_unrecorded(node):
    text = node.text()
    assert text.count("needs a display") == 1, text
    assert "running without recording" in text and "rerun off" in text
    assert "Traceback" not in text
    assert int(status()["frames"]) > 0


def test_the_parameter_file_is_read(node):
    out = ctl("get", "gravity")
    assert out.returncode == 0 and out.stdout.strip() == "gravity = 9.5", out.stdout + out.stderr
    assert status()["n"] == "200"        # tank at dx = 0.1 m, from the file


def test_services_pause_step_resume_reset(node):
    out = ctl("pause")
    assert out.returncode == 0 and "paused at t =" in out.stdout, out.stderr
    s = status()
    assert "paused" in s["head"] and s["paused"] == "True"
    t = float(ctl("step").stdout.split("t = ")[1].split()[0])
    t2 = float(ctl("step").stdout.split("t = ")[1].split()[0])
    assert t2 == pytest.approx(t + 1 / 30, abs=1e-3)    # one frame each
    out = ctl("resume")
    assert out.returncode == 0 and "running" in out.stdout
    out = ctl("reset")
    assert out.returncode == 0 and "tank rebuilt: 200 particles" in out.stdout, out.stderr
    out = ctl("step")
    assert out.returncode == 1 and "only while paused" in out.stderr


def test_parameters_get_set_refuse_and_list(node):
    out = ctl("set", "viscosity", "0.002")
    assert out.returncode == 0 and "next frame" in out.stdout, out.stderr
    assert ctl("get", "viscosity").stdout.strip() == "viscosity = 0.002"
    out = ctl("set", "dx", "1")                      # a whole number is fine for a double ...
    assert out.returncode == 1 and "[0.001, 0.5]" in out.stderr and "stays 0.1" in out.stderr
    out = ctl("set", "frame_rate", "fast")           # ... text is not
    assert out.returncode == 2 and "not a number" in out.stderr
    out = ctl("get", "nothere")
    assert out.returncode == 1 and "no parameter 'nothere'" in out.stderr and "dx" in out.stderr
    out = ctl("params")
    assert out.returncode == 0
    rows = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert "[0.001, 0.5]" in rows["dx"] and "reset" in rows["dx"]
    assert "'wcsph', 'dfsph'" in rows["solver"]
    from sph_ros.bridge.parameters import SPECS
    assert set(SPECS) <= set(rows)


def test_each_size_request_is_counted_once(node):
    before = int(status()["rejected_sizes"])
    for k in (1, 2):   # latched, so the node's two subscriptions both match it
        out = subprocess.run([sys.executable, "-m", "sph_ros.cli.resize", "200", "3"],
                             env=env(), capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stdout + out.stderr
        assert wait_for(lambda: int(status()["rejected_sizes"]) >= before + k, 10)
        time.sleep(1.0)   # a second delivery would be counted by now
        assert int(status()["rejected_sizes"]) == before + k
    assert f"({before + 2} so far)" in node.text() or "rejected" in node.text()


def test_falling_behind_is_said_once_and_so_is_catching_up(node):
    # start from keeping up, with ample margin even on a busy machine
    assert ctl("set", "real_time_factor", "0.2").returncode == 0
    assert wait_for(lambda: "running at" in status()["head"], 30)
    start = len(node.text())

    def said():   # what the node logged since this test began
        return node.text()[start:]

    # 20 simulated seconds per second in 1 ms frames: far beyond any machine, for good
    assert ctl("set", "real_time_factor", "20.0").returncode == 0
    assert ctl("set", "frame_rate", "1000.0").returncode == 0
    assert wait_for(lambda: "behind real time" in said(), 15), said()
    assert "behind real time" in status()["head"]
    time.sleep(3.0)     # several more windows behind: nothing more said
    assert said().count("behind real time") == 1, said()
    assert ctl("set", "frame_rate", "30.0").returncode == 0
    assert ctl("set", "real_time_factor", "0.2").returncode == 0   # easy even on a busy machine
    assert wait_for(lambda: "back to real time" in said(), 15), said()
    assert said().count("behind real time") == 1
    assert float(status()["behind_s"]) > 0


def test_watch_follows_the_real_time_factor(node):
    out = ctl("watch", "2.5")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) >= 2 and "x real time" in lines[0]
    assert re.match(r"\d+ windows: factor min [\d.]+, mean [\d.]+; \d+ below 0.995", lines[-1])


def test_no_node_answering_is_a_clear_error():
    t0 = time.monotonic()
    out = ctl("--timeout", "1", "--node", "/nobody", "pause")
    assert out.returncode == 1 and "no node answers on /nobody/pause within 1 s" in out.stderr
    out = ctl("--timeout", "1", "--node", "/nobody", "status")
    assert out.returncode == 1 and "no diagnostics from /nobody" in out.stderr
    assert time.monotonic() - t0 < 30


def test_ctrl_c_while_running_exits_at_once(node):
    took = node.stop()
    assert node.proc.returncode == 0 and took < 2.0, (took, node.text())
    assert "Traceback" not in node.text()


def test_ctrl_c_during_a_cold_compile_exits_at_once_and_says_nothing_was_recorded(tmp_path):
    log = tmp_path / "cold.log"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sph_ros.node", "--ros-args", "-p",
         f"rerun:=save:{tmp_path / 'cold.rrd'}"],
        env=env(domain=(DOMAIN + 1) % 100 + 1, NUMBA_CACHE_DIR=str(tmp_path / "cache")),
        stdout=log.open("w"), stderr=subprocess.STDOUT, cwd=tmp_path)
    try:
        assert wait_for(lambda: "compiling the numba kernels" in log.read_text(), 60), \
            log.read_text()
        proc.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        proc.wait(timeout=20)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    text = log.read_text()
    assert proc.returncode == 0 and took < 2.0, (took, text)
    assert "nothing was recorded" in text and "Traceback" not in text
    assert not (tmp_path / "cold.rrd").exists()
