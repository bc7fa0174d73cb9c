"""Motion commands, pokes, pose and wrench messages: the REP 103 axis mapping, accelerations
from consecutive stamps, refusal of malformed input with nothing changed."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, TwistStamped
from hypothesis import given, settings, strategies as st

from sph_ros.bridge.motion import (MotionCommands, cloud_arrays, poke_point, pose_message,
                                   world_polygon, wrench_message)
from sph_ros.core import Simulation
from std_msgs.msg import Header


pytestmark = pytest.mark.ros   # message types: run against every ROS distro's set

def twist(t, vx=0.0, vz=0.0, wy=0.0, **other):
    msg = TwistStamped()
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    msg.twist.linear.x, msg.twist.linear.z, msg.twist.angular.y = vx, vz, wy
    for k, v in other.items():
        part, axis = k.split("_")
        setattr(getattr(msg.twist, part), axis, v)
    return msg


@pytest.fixture
def sim():
    return Simulation.from_scene("tank", dx=0.1, depth=0.4, width=1.0, height=1.0)


def test_acceleration_comes_from_consecutive_stamps(sim):
    m = MotionCommands()
    m.on_twist(sim, twist(10.0), now=0.0)
    m.on_twist(sim, twist(10.5, vx=1.0, vz=-0.5, wy=-0.25), now=0.5)
    f = sim.frame
    assert f.commanded_velocity == (1.0, -0.5) and f.commanded_angular_velocity == 0.25   # -angular.y
    assert f.linear_limit == pytest.approx(math.hypot(1.0, 0.5) / 0.5)
    assert f.angular_limit == pytest.approx(0.5)
    # a stamp that does not advance: the largest allowed acceleration
    m.on_twist(sim, twist(10.5, vx=2.0), now=0.6)
    assert f.linear_limit == sim.config.max_container_acceleration


def test_a_stale_command_ramps_to_rest(sim):
    m = MotionCommands()
    m.on_twist(sim, twist(1.0, vx=1.0), now=0.0)
    assert not m.check_stale(sim, 0.3, timeout=0.5, stop_acceleration=2.0)
    assert m.check_stale(sim, 0.6, timeout=0.5, stop_acceleration=2.0)
    assert sim.frame.commanded_velocity == (0.0, 0.0) and sim.frame.linear_limit == 2.0
    assert not m.check_stale(sim, 0.7, timeout=0.5, stop_acceleration=2.0)   # once


bad_float = st.sampled_from([math.nan, math.inf, -math.inf, 1e6, -1e6])


@settings(max_examples=100, deadline=None)
@given(field=st.sampled_from(["linear_x", "linear_y", "linear_z", "angular_x", "angular_y",
                              "angular_z"]), value=bad_float)
def test_malformed_twists_are_refused_and_change_nothing(field, value):
    sim = _SIM
    m = MotionCommands()
    before = sim.frame.snapshot()
    msg = twist(1.0)
    part, axis = field.split("_")
    setattr(getattr(msg.twist, part), axis, value)
    out_of_plane = field in ("linear_y", "angular_x", "angular_z") and math.isfinite(value)
    if out_of_plane:                      # finite out-of-plane parts are ignored
        m.on_twist(sim, msg, now=0.0)
        assert sim.frame.commanded_velocity == (0.0, 0.0)
    else:
        with pytest.raises(ValueError):
            m.on_twist(sim, msg, now=0.0)
        assert sim.frame.snapshot() == before and m.rejected == 1
    sim.frame.restore(before)


_SIM = Simulation.from_scene("tank", dx=0.1, depth=0.4, width=1.0, height=1.0)


def test_pose_polygon_cloud_and_poke_share_one_transform(sim):
    sim.set_container_state(position=(3.0, 1.0), angle=0.3)
    h = Header(frame_id="map")
    pose = pose_message(h, sim)
    assert (pose.pose.position.x, pose.pose.position.z) == (3.0, 1.0)
    assert pose.pose.orientation.y == pytest.approx(math.sin(-0.15))
    corners = np.array([(p.x, p.z) for p in world_polygon(h, sim).polygon.points])
    # the floor runs from the pivot at angle theta: corner (0, 0) is half a width behind it
    assert corners[0] == pytest.approx([3.0 - 0.5 * math.cos(0.3), 1.0 - 0.5 * math.sin(0.3)])
    pos, _ = cloud_arrays(sim, "world")
    local, _ = cloud_arrays(sim, "container")
    assert np.allclose(local, sim.positions - [0.5, 0.0])
    assert np.allclose(np.hypot(*(pos - [3.0, 1.0]).T), np.hypot(*local.T))
    # a poke at a world point lands on the container point that is there
    msg = PointStamped()
    msg.point.x, msg.point.z = pos[7]
    assert poke_point(sim, msg) == pytest.approx(tuple(sim.positions[7]))
    msg.point.x = math.nan
    with pytest.raises(ValueError):
        poke_point(sim, msg)


def test_wrench_message_axes_and_depth():
    w = wrench_message(Header(), {"wall_force_x": 1.0, "wall_force_y": -2.0, "wall_torque": 3.0},
                       depth=0.5)
    assert (w.wrench.force.x, w.wrench.force.z, w.wrench.torque.y) == (0.5, -1.0, -1.5)
    with pytest.raises(ValueError):
        wrench_message(Header(), {"wall_force_x": math.nan, "wall_force_y": 0.0,
                                  "wall_torque": 0.0}, depth=1.0)


def test_recording_plots_the_wall_wrench(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    from sph_ros.bridge.rerun_log import RerunLog
    rerun = Path(sys.executable).with_name("rerun")
    sim = Simulation.from_scene("tank", dx=0.1, depth=0.4, width=1.0, height=1.0)
    sim.set_container_state(angle=0.3)
    path = tmp_path / "motion.rrd"
    log = RerunLog(f"save:{path}", rate=1000.0)
    for _ in range(3):
        sim.advance(0.01)
        assert log.log(sim, sim.diagnostics())
    log.close()
    out = subprocess.run([str(rerun), "rrd", "verify", str(path)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    stats = subprocess.run([str(rerun), "rrd", "stats", str(path)], capture_output=True,
                           text=True, timeout=60).stdout
    for entity in ("/plots/wall_wrench/force_x", "/plots/wall_wrench/force_y",
                   "/plots/wall_torque"):
        assert entity in stats


def test_messages_in_another_frame_are_refused(sim):
    m = MotionCommands()
    msg = twist(1.0, vx=1.0)
    msg.header.frame_id = "base_link"
    with pytest.raises(ValueError, match="frame 'base_link', expected frame_id 'map'"):
        m.on_twist(sim, msg, now=0.0, frame_id="map")
    assert sim.frame.commanded_velocity == (0.0, 0.0)
    msg.header.frame_id = "map"
    m.on_twist(sim, msg, now=0.0, frame_id="map")
    assert sim.frame.commanded_velocity == (1.0, 0.0)
    poke = PointStamped()
    poke.header.frame_id = "odom"
    with pytest.raises(ValueError, match="poke in frame 'odom'"):
        poke_point(sim, poke, "map")
