"""The moving container over ROS, from another process: twists in, pose, wrench and a world-frame
cloud out; a malformed twist is refused and a stale command ramps the container to rest."""
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from sensor_msgs.msg import PointCloud2

from sph_ros.bridge import qos
from sph_ros.bridge.pointcloud import read_cloud
from ros_client import RosClient
from test_node_process import ros_env, run_tool, stop

pytestmark = [pytest.mark.timeout(120), pytest.mark.ros]

NODE_ARGS = ["-p", "scene:=tank", "-p", "dx:=0.1", "-p", "frame_rate:=30.0",
             "-p", "motion_timeout:=0.4", "-p", "motion_stop_acceleration:=4.0"]


class MotionClient(RosClient):
    def __init__(self, domain_id):
        super().__init__(domain_id, "motion_test")
        self.twists = self.node.create_publisher(TwistStamped, "container_motion", 10)
        self.poses, self.wrenches, self.clouds = [], [], []
        self.node.create_subscription(PoseStamped, "container_pose", self.poses.append, 10)
        self.node.create_subscription(WrenchStamped, "wall_wrench", self.wrenches.append, 10)
        self.node.create_subscription(PointCloud2, "particles", self.clouds.append,
                                      qos.CLOUD_READER)
    def send(self, vx=0.0, vz=0.0, wy=0.0):
        msg = TwistStamped()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.header.frame_id = "world"
        msg.twist.linear.x, msg.twist.linear.z, msg.twist.angular.y = vx, vz, wy
        self.twists.publish(msg)



def test_twist_in_pose_and_wrench_out(tmp_path, ros_domain_id):
    log = tmp_path / "node.log"
    proc = subprocess.Popen([sys.executable, "-m", "sph_ros.node", "--ros-args", *NODE_ARGS],
                            env=ros_env(ros_domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=tmp_path)
    c = MotionClient(ros_domain_id)
    try:
        assert c.spin_until(lambda: len(c.wrenches) > 10 and c.clouds, 60), log.read_text()
        # at rest the walls carry the liquid's weight: 200 particles of 1000 x 0.1^2 kg/m
        weight = 200 * 1000.0 * 0.1 ** 2 * 9.81
        fz = np.mean([w.wrench.force.z for w in c.wrenches[-10:]])
        assert fz == pytest.approx(-weight, rel=0.1)
        assert c.wrenches[-1].header.frame_id == "container"
        x0 = c.poses[-1].pose.position.x
        assert x0 == pytest.approx(1.0)            # the pivot: the floor centre of the 2 m tank

        # carried to the right at 0.4 m/s and turned at 0.5 rad/s counter-clockwise (ROS: -y)
        c.send()
        c.spin_for(0.1)
        c.spin_for(1.0, every=lambda: c.send(vx=0.4, wy=-0.5))
        # a node that is still compiling a kernel for the moving frame falls behind real time:
        # keep commanding until it has simulated the second (at most 10 s more)
        end = time.monotonic() + 10.0
        while c.poses[-1].pose.position.x - x0 <= 0.2 and time.monotonic() < end:
            c.spin_for(0.1, every=lambda: c.send(vx=0.4, wy=-0.5))
        moving = c.poses[-1]
        assert moving.pose.position.x - x0 > 0.2
        assert moving.pose.orientation.y < -0.05       # rotation by -theta about y, theta > 0
        assert any(w.wrench.force.x < -0.01 * weight for w in c.wrenches[-40:])

        # a malformed twist changes nothing and is reported
        bad = TwistStamped()
        bad.twist.linear.x = float("nan")
        c.twists.publish(bad)
        assert c.spin_until(lambda: "container_motion rejected" in log.read_text(), 10)

        # no more twists: after motion_timeout the container ramps to rest (0.4 m/s at 4 m/s^2)
        c.spin_for(1.2)
        a, b = c.poses[-1].pose.position.x, None
        c.spin_for(0.5)
        b = c.poses[-1].pose.position.x
        assert b == pytest.approx(a, abs=1e-9)
        assert "ramping to rest" in log.read_text()
        theta = -2.0 * math.asin(c.poses[-1].pose.orientation.y)
        assert theta > 0.1
        # the cloud is in the world: taken back through the (resting) pose it lies inside the
        # 2 x 1.5 m tank, whose pivot is the floor centre; read as it is, it does not
        pts = read_cloud(c.clouds[-1])
        assert np.isfinite(pts.view(np.float32)).all()
        px, pz = c.poses[-1].pose.position.x, c.poses[-1].pose.position.z
        dx, dz = pts["x"] - px, pts["z"] - pz
        u = math.cos(theta) * dx + math.sin(theta) * dz + 1.0
        v = -math.sin(theta) * dx + math.cos(theta) * dz
        assert u.min() > -1e-3 and u.max() < 2.0 + 1e-3 and v.min() > -1e-3
        assert np.abs(u - pts["x"]).max() > 0.1

        # the tray tool: carried left and right and tilted, the wrench printed as it comes
        out = run_tool(ros_domain_id, "sph_ros.cli.motion", "--carry", "0.1", "--tilt", "0.05",
                       "--period", "1", "--duration", "1.5")
        assert out.returncode == 0, out.stdout + out.stderr
        assert "wall wrench: force x" in out.stdout and "done: zero twist sent" in out.stdout
        assert c.spin_until(lambda: len(c.poses) > 0, 5)
    finally:
        c.close()
        text = stop(proc, signal.SIGINT, log)
    assert proc.returncode == 0, text
    assert "Traceback" not in text, text


def test_demo_carries_a_tray_and_records_the_wrench(tmp_path, ros_domain_id):
    out_rrd = tmp_path / "tray.rrd"
    out = subprocess.run([sys.executable, "-m", "sph_ros.cli.demo", "--motion", "tray",
                          "--scene", "tank", "--dx", "0.1", "--duration", "1.5",
                          "--output", str(out_rrd)], capture_output=True, text=True,
                         timeout=110, env=ros_env(ros_domain_id), cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "twists sent" in out.stdout and "divergences 0" in out.stdout
    rerun = Path(sys.executable).with_name("rerun")
    stats = subprocess.run([str(rerun), "rrd", "stats", str(out_rrd)], capture_output=True,
                           text=True, timeout=60)
    assert stats.returncode == 0 and "/plots/wall_wrench/force_x" in stats.stdout


def test_motion_tool_explains_itself():
    out = subprocess.run([sys.executable, "-m", "sph_ros.cli.motion", "--help"],
                         capture_output=True, text=True, timeout=60, env=ros_env(0))
    assert out.returncode == 0 and "usage: sph_motion" in out.stdout and "--carry" in out.stdout
