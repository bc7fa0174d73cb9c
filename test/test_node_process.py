"""sph_node as its own process, as users run it: sizes go in over DDS, clouds come out, a signal
ends it with exit code 0 and a recording that `rerun rrd verify` accepts. The user tools are
run against it the same way."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import Vector3
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import PointCloud2

from sph_ros.bridge import qos
from sph_ros.bridge.pointcloud import read_cloud

pytestmark = [pytest.mark.timeout(120), pytest.mark.ros]

REPO = Path(__file__).resolve().parents[1]
RERUN = Path(sys.executable).with_name("rerun")
NODE_ARGS = ["-p", "scene:=tank", "-p", "dx:=0.1", "-p", "frame_rate:=30.0"]


def ros_env(domain_id: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return env


def start_node(domain_id, recording: Path, log: Path):
    cmd = [sys.executable, "-m", "sph_ros.node", "--ros-args", *NODE_ARGS,
           "-p", f"rerun:=save:{recording}"]
    return subprocess.Popen(cmd, env=ros_env(domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=recording.parent)


def run_tool(domain_id, module, *args, timeout=60):
    return subprocess.run([sys.executable, "-m", module, *args], env=ros_env(domain_id),
                          capture_output=True, text=True, timeout=timeout)


class Client:
    """The test's side of the wire: a size publisher and a cloud subscriber."""

    def __init__(self, domain_id):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("process_test", context=self.context)
        self.sizes = self.node.create_publisher(Vector3, "container_size", qos.SIZE_LATCHED)
        self.clouds = []
        self.node.create_subscription(PointCloud2, "particles", self.clouds.append,
                                      qos.CLOUD_READER)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return done()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def client(ros_domain_id):
    c = Client(ros_domain_id)
    yield c
    c.close()


def stop(proc, sig, log: Path) -> str:
    proc.send_signal(sig)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return log.read_text()


def verify(recording: Path):
    out = subprocess.run([str(RERUN), "rrd", "verify", str(recording)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_node_process_resizes_publishes_and_exits_cleanly(tmp_path, ros_domain_id, client, sig):
    recording, log = tmp_path / "run.rrd", tmp_path / "node.log"
    proc = start_node(ros_domain_id, recording, log)
    try:
        # startup includes loading the compiled solver; then clouds flow
        assert client.spin_until(lambda: client.clouds, timeout=60), log.read_text()
        n = client.clouds[-1].width
        assert n == 200
        # clouds at the frame rate (30 Hz)
        start, t0 = len(client.clouds), time.monotonic()
        client.spin_until(lambda: False, timeout=2.0)
        rate = (len(client.clouds) - start) / (time.monotonic() - t0)
        assert rate == pytest.approx(30.0, rel=0.15), rate
        client.sizes.publish(Vector3(x=1.5, y=2.0))

        def walls_moved_in():
            pts = read_cloud(client.clouds[-1])
            return pts["x"].max() <= 1.5 and pts["z"].mean() > 0.58

        assert client.spin_until(walls_moved_in, timeout=40), log.read_text()
        pts = read_cloud(client.clouds[-1])
        assert np.all(pts["y"] == 0.0) and np.isfinite(pts.view(np.float32)).all()
    finally:
        text = stop(proc, sig, log)
    assert proc.returncode == 0, text
    assert "Traceback" not in text, text
    assert "solver ready in" in text
    verify(recording)


def test_user_tools_against_a_running_node(tmp_path, ros_domain_id, client):
    recording, log = tmp_path / "tools.rrd", tmp_path / "node.log"
    proc = start_node(ros_domain_id, recording, log)
    try:
        assert client.spin_until(lambda: client.clouds, timeout=60), log.read_text()
        out = run_tool(ros_domain_id, "sph_ros.cli.resize", "1.6", "1.5", "--ramp", "0.5",
                       "--steps", "5")
        assert out.returncode == 0, out.stdout + out.stderr
        assert "[5/5] 1.600 x 1.500 m" in out.stdout
        assert client.spin_until(lambda: read_cloud(client.clouds[-1])["x"].max() <= 1.6, 40)

        out = run_tool(ros_domain_id, "sph_ros.cli.listen", "--count", "2", "--period", "0.5",
                       "--timeout", "20")
        assert out.returncode == 0, out.stdout + out.stderr
        assert "N = 200" in out.stdout and "density [" in out.stdout

        out = run_tool(ros_domain_id, "sph_ros.cli.resize", "nan", "1.5")
        assert out.returncode == 2 and "not a positive length" in out.stderr
        client.sizes.publish(Vector3(x=float("nan"), y=1.5))   # sent anyway: the node says no
        assert client.spin_until(lambda: "container_size rejected" in log.read_text(), 10)
    finally:
        text = stop(proc, signal.SIGINT, log)
    assert proc.returncode == 0, text
    verify(recording)


def test_tools_explain_themselves():
    for module in ("sph_ros.cli.resize", "sph_ros.cli.listen", "sph_ros.cli.demo"):
        out = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                             text=True, timeout=60, env=ros_env(0))
        assert out.returncode == 0 and "usage:" in out.stdout, out.stderr


NO_VIEWER = "rerun:=connect:rerun+http://127.0.0.1:9/proxy"   # nothing listens on port 9


def wait_for(log: Path, text: str, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in log.read_text():
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("when, expect", [
    ("solver ready in", "nothing was recorded"),   # while the recorder tries to connect
    ("particles, dx =", "")])   # running
def test_a_signal_with_no_viewer_to_connect_to_stops_at_once(tmp_path, ros_domain_id, when,
                                                             expect):
    log = tmp_path / "node.log"
    cmd = [sys.executable, "-m", "sph_ros.node", "--ros-args", *NODE_ARGS, "-p", NO_VIEWER]
    proc = subprocess.Popen(cmd, env=ros_env(ros_domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=tmp_path)
    try:
        assert wait_for(log, when, 60), log.read_text()
        t0 = time.monotonic()
        text = stop(proc, signal.SIGINT, log)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "Traceback" not in text, text
    assert expect in text, text
    assert time.monotonic() - t0 < 4.0, text


def test_sph_demo_stopped_by_sigterm_prints_its_summary_and_exits_0(tmp_path, ros_domain_id):
    recording, log = tmp_path / "demo.rrd", tmp_path / "demo.log"
    cmd = [sys.executable, "-m", "sph_ros.cli.demo", "--scene", "tank", "--dx", "0.1",
           "--duration", "60", "--output", str(recording)]
    proc = subprocess.Popen(cmd, env=ros_env(ros_domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=tmp_path)
    try:
        assert wait_for(log, "  simulated ", 60), log.read_text()
        text = stop(proc, signal.SIGTERM, log)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "Traceback" not in text, text
    assert "stopped by a signal" in text and "sph_demo: tank, 200 particles" in text, text
    verify(recording)
