"""Simulated time and the node's frames below the node, on every install: stamps to the
nanosecond, the timeline across rebuilds, the frame names of an instance with its prefix, and
the world -> container transform that /tf carries (checked against the simulation's own
to_world). Only the TFMessage wrapper needs tf2_msgs, which has no wheel."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from std_msgs.msg import Header

from sph_ros.bridge.clock import Timeline, clock_message, stamp_seconds, time_message
from sph_ros.bridge.motion import pose_message
from sph_ros.bridge.parameters import SPECS
from sph_ros.bridge.transforms import (AUTO_PREFIX, FrameNames, TFMessage, check_frame_name,
                                       container_transform, frame_names, namespace_prefix,
                                       tf_message)
from sph_ros.core import Simulation

pytestmark = pytest.mark.ros

NO_TF2 = ("tf2_msgs is not installed: no wheel of it exists on the package registry (every "
          "apt or colcon ROS 2 install has it); the transform /tf would carry is tested here "
          "without it")


# ---- time ---------------------------------------------------------------------------------
@given(st.floats(min_value=0.0, max_value=1e6, allow_nan=False))
def test_a_stamp_is_the_time_to_the_nearest_nanosecond(t):
    m = time_message(t)
    assert 0 <= m.nanosec < 1_000_000_000
    assert abs(stamp_seconds(m) - t) <= 0.5e-9 + 1e-15 * t
    assert clock_message(t).clock == m


def test_a_stamp_carries_into_the_next_second():
    m = time_message(1.9999999999)
    assert (m.sec, m.nanosec) == (2, 0)


def test_the_timeline_goes_on_one_frame_after_each_rebuild():
    frame = 1.0 / 60.0
    timeline = Timeline()
    first = Simulation.from_scene("tank", dx=0.1)
    first.advance(5 * frame)
    end = timeline.now(first)
    assert end == pytest.approx(5 * frame, abs=1e-12)
    assert timeline.rebuilt(first, frame) == pytest.approx(6 * frame, abs=1e-12)
    second = Simulation.from_scene("tank", dx=0.1)
    assert timeline.now(second) == pytest.approx(end + frame, abs=1e-12)   # after, not at
    second.advance(frame)
    assert timeline.now(second) == pytest.approx(end + 2 * frame, abs=1e-12)


# ---- frame names --------------------------------------------------------------------------
@pytest.mark.parametrize("namespace, prefix", [("/", ""), ("/tank1", "tank1/"),
                                               ("/lab/tank1", "lab/tank1/"), ("", "")])
def test_the_automatic_prefix_is_the_namespace(namespace, prefix):
    assert namespace_prefix(namespace) == prefix
    frames = frame_names("world", "container", AUTO_PREFIX, namespace)
    assert frames == FrameNames(world="world", container=prefix + "container", prefix=prefix)
    assert frames.body("paddle") == prefix + "body/paddle"     # the bodies' frames: the same


def test_a_prefix_given_is_used_as_it_is_and_the_world_never_takes_one():
    assert frame_names("world", "container", "", "/tank1").container == "container"
    assert frame_names("world", "box", "left_", "/tank1") == FrameNames("world", "left_box",
                                                                        "left_")
    assert frame_names("world", "box", "left_", "/tank1").body("b") == "left_body/b"
    assert SPECS["frame_id"].default == "world"     # REP 105: map is localisation's
    assert SPECS["frame_prefix"].default == AUTO_PREFIX


@pytest.mark.parametrize("name, why", [("", "empty"), ("/map", "'/'"), ("my frame", "spaces")])
def test_a_frame_name_tf2_would_refuse_is_refused(name, why):
    with pytest.raises(ValueError, match=why):
        check_frame_name(name)
    for param in ("frame_id", "container_frame_id"):
        assert why in SPECS[param].check(name)
    assert SPECS["frame_prefix"].check("/tank1/") and not SPECS["frame_prefix"].check("")


# ---- the transform ------------------------------------------------------------------------
def _rotate(q, v):
    """v rotated by the unit quaternion q = (x, y, z, w): v + 2w(u x v) + 2u x (u x v)."""
    u, w = np.array([q.x, q.y, q.z]), q.w
    return v + 2.0 * w * np.cross(u, v) + 2.0 * np.cross(u, np.cross(u, v))


@pytest.mark.parametrize("position, angle", [((0.0, 0.0), 0.0), ((5.0, 2.0), 0.5),
                                             ((-1.0, 3.0), -2.5)])
def test_the_container_transform_takes_container_points_to_the_world(position, angle):
    sim = Simulation.from_scene("tank", dx=0.1)
    sim.set_container_state(position=position, angle=angle)
    header = Header(stamp=time_message(1.25), frame_id="world")
    t = container_transform(header, "tank1/container", sim)
    assert (t.header.frame_id, t.child_frame_id) == ("world", "tank1/container")
    assert stamp_seconds(t.header.stamp) == 1.25
    q = t.transform.rotation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
    pose = pose_message(header, sim).pose                # the same frame on container_pose
    assert (t.transform.translation.x, t.transform.translation.z) == \
        (pose.position.x, pose.position.z)
    assert (q.x, q.y, q.z, q.w) == (pose.orientation.x, pose.orientation.y,
                                    pose.orientation.z, pose.orientation.w)
    # container frame: origin at the pivot, x along the floor, z up the left wall
    pos = sim.positions
    pivot = np.asarray(sim.container_state.pivot)
    tr = np.array([t.transform.translation.x, t.transform.translation.y,
                   t.transform.translation.z])
    world = sim.to_world(pos)
    for p, w in zip(pos[::17], world[::17]):
        local = np.array([p[0] - pivot[0], 0.0, p[1] - pivot[1]])
        np.testing.assert_allclose(_rotate(q, local) + tr, [w[0], 0.0, w[1]], atol=1e-12)


@pytest.mark.skipif(TFMessage is None, reason=NO_TF2)
def test_tf_message_wraps_the_transforms():
    sim = Simulation.from_scene("tank", dx=0.1)
    t = container_transform(Header(frame_id="world"), "container", sim)
    msg = tf_message([t])
    assert isinstance(msg, TFMessage) and msg.transforms == [t]
