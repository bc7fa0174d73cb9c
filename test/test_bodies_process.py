"""Rigid bodies over ROS, against sph_node in its own process: bodies declared in a parameters
file, a driven body commanded by twists on body/NAME/cmd, its pose and the liquid's wrench on
it coming back, malformed commands refused with the simulation going on unchanged, a ramp to
rest after motion_timeout, and the bodies in the rerun recording."""
import math
import signal
import subprocess
import sys

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped

from sph_ros.bridge.clock import stamp_seconds
from ros_client import RosClient
from test_node_process import ros_env, stop, verify

pytestmark = [pytest.mark.timeout(150), pytest.mark.ros]

SPEED = 0.3          # m/s, the commanded paddle speed along +x
PARAMS = """\
/**:
  ros__parameters:
    scene: tank
    dx: 0.1
    frame_rate: 30.0
    motion_timeout: 0.6
    motion_stop_acceleration: 3.0
    rerun: save:{rrd}
    bodies: [paddle, post]
    body.paddle.kind: driven
    body.paddle.size: [0.2, 0.6]
    body.paddle.pose: [-0.5, 0.7, 0.0]
    body.post.shape: circle
    body.post.size: [0.15]
    body.post.pose: [-0.8, 0.3, 0.0]
"""


class BodyClient(RosClient):
    def __init__(self, domain_id):
        super().__init__(domain_id, "bodies_test")
        self.cmd = {name: self.node.create_publisher(TwistStamped, f"body/{name}/cmd", 10)
                    for name in ("paddle", "post")}
        self.poses, self.wrenches, self.status = [], [], []
        self.node.create_subscription(PoseStamped, "body/paddle/pose", self.poses.append, 10)
        self.node.create_subscription(WrenchStamped, "body/paddle/wrench", self.wrenches.append,
                                      10)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.status.append, 10)
    def send(self, vx=0.0, body="paddle", frame="container"):
        msg = TwistStamped()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.header.frame_id = frame
        msg.twist.linear.x = vx
        self.cmd[body].publish(msg)

    def diagnostic(self, key):
        values = {kv.key: kv.value for kv in self.status[-1].status[0].values}
        return values[key]




def _speed(poses):
    """The mean x velocity over the poses, by their (simulated) stamps."""
    t = [stamp_seconds(p.header.stamp) for p in poses]
    return (poses[-1].pose.position.x - poses[0].pose.position.x) / (t[-1] - t[0])

def test_a_driven_body_over_ros(tmp_path, ros_domain_id):
    rrd, log = tmp_path / "bodies.rrd", tmp_path / "node.log"
    params = tmp_path / "bodies.yaml"
    params.write_text(PARAMS.format(rrd=rrd))
    proc = subprocess.Popen([sys.executable, "-m", "sph_ros.node", "--params-file", str(params)],
                            env=ros_env(ros_domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=tmp_path)
    c = BodyClient(ros_domain_id)
    try:
        assert c.spin_until(lambda: len(c.poses) > 5 and c.status, 60), log.read_text()
        start = c.poses[-1]
        assert start.header.frame_id == "container"
        assert (start.pose.position.x, start.pose.position.z) == pytest.approx((-0.5, 0.7))
        assert c.wrenches[-1].header.frame_id == "body/paddle"

        # streamed at 20 Hz: the paddle moves at the commanded speed
        c.spin_for(1.5, every=lambda: c.send(SPEED))
        n = len(c.poses)
        c.spin_for(1.0, every=lambda: c.send(SPEED))
        assert _speed(c.poses[n:]) == pytest.approx(SPEED, rel=0.03)
        # the liquid's load is finite and against the motion (-x), in the body's frame
        fx = np.array([w.wrench.force.x for w in c.wrenches[-20:]])
        assert np.isfinite(fx).all() and fx.mean() < 0.0
        assert all(np.isfinite([w.wrench.force.z, w.wrench.torque.y]).all()
                   for w in c.wrenches[-20:])

        # refused, each with a warning, changing nothing: NaN, another frame, a fixed body
        bad = TwistStamped()
        bad.header.frame_id = "container"
        bad.twist.linear.x = float("nan")
        n = len(c.poses)
        c.spin_for(0.5, every=lambda: c.send(SPEED))
        c.cmd["paddle"].publish(bad)
        c.send(SPEED, frame="world")
        c.send(SPEED, body="post")
        c.spin_for(1.0, every=lambda: c.send(SPEED))
        assert _speed(c.poses[n:]) == pytest.approx(SPEED, rel=0.03)
        assert all(math.isfinite(p.pose.position.x) for p in c.poses)
        assert "body/paddle/cmd rejected (1 so far): twist linear.x = nan" in log.read_text()
        # the other two within the warning's throttle: counted in the diagnostics
        assert c.spin_until(lambda: c.diagnostic("rejected_body_cmds") == "3", 5)

        # no more commands: after motion_timeout the paddle ramps to rest (0.3 m/s at 3 m/s^2)
        c.spin_for(1.5)
        assert "no body/paddle/cmd for motion_timeout: paddle ramping to rest" in \
            log.read_text()
        x = c.poses[-1].pose.position.x
        c.spin_for(0.5)
        assert c.poses[-1].pose.position.x == pytest.approx(x, abs=1e-9)
        moved = x - start.pose.position.x
        assert moved > 0.5
    finally:
        c.close()
        text = stop(proc, signal.SIGINT, log)
    assert proc.returncode == 0, text
    assert "Traceback" not in text, text

    # the recording verifies and draws both bodies, the paddle where the pose topic had it
    verify(rrd)
    from sph_ros.cli.render import read_recording
    last = read_recording(str(rrd))[-1]
    assert sorted(last.bodies) == ["paddle", "post"]
    W = 2.0     # the tank's width: the container frame's origin is its floor centre
    centre = 0.5 * (last.bodies["paddle"][:, 0].min() + last.bodies["paddle"][:, 0].max())
    assert centre - 0.5 * W == pytest.approx(x, abs=1e-3)


def test_a_bad_body_is_a_one_line_startup_error(tmp_path, ros_domain_id):
    params = tmp_path / "bad.yaml"
    params.write_text(PARAMS.format(rrd=tmp_path / "x.rrd").replace(
        "body.post.size: [0.15]", "body.post.size: [0.15, -1.0]"))
    out = subprocess.run([sys.executable, "-m", "sph_ros.node", "--params-file", str(params)],
                         env=ros_env(ros_domain_id), capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "body.post.size" in lines[0] and "(0, 10000] m" in lines[0]


def test_demo_runs_all_three_kinds_and_records_them(tmp_path, ros_domain_id):
    rrd = tmp_path / "bodies.rrd"
    out = subprocess.run([sys.executable, "-m", "sph_ros.cli.demo", "--bodies", "--dx", "0.1",
                          "--duration", "2", "--output", str(rrd)], capture_output=True,
                         text=True, timeout=120, env=ros_env(ros_domain_id), cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    text = out.stdout
    for line in ("box (free): at", "obstacle (fixed): at x = -0.900 m", "paddle (driven): at",
                 "divergences 0", "simulated  "):
        assert line in text, text
    sent = int(text.split("paddle twists sent ")[1].split(",")[0])
    accepted = int(text.split("accepted ")[1].split(",")[0])
    assert sent > 10 and sent - 2 <= accepted <= sent   # the last may be in flight at the end
    verify(rrd)
    from sph_ros.cli.render import read_recording
    snaps = read_recording(str(rrd))
    assert sorted(snaps[-1].bodies) == ["box", "obstacle", "paddle"]
    # the paddle went back and forth: it moved by most of its 0.3 m stroke and came back
    xs = [0.5 * (s.bodies["paddle"][:, 0].min() + s.bodies["paddle"][:, 0].max())
          for s in snaps]
    assert max(xs) - xs[0] > 0.2 and max(xs) - xs[-1] > 0.1
