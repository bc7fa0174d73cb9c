"""The bodies' ROS input paths and messages in this process (the node in its own process:
test_bodies_process.py): twists to a body checked against a naive rule and refused without a
trace, the command stream's acceleration and timeout, the body parameters accepted exactly
where the core's BodySpec accepts them (also through rclpy's parameter callbacks), poses from
the parameters round-tripping through the built simulation, and the pose, wrench, transform
and markers."""
import math

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from hypothesis import HealthCheck, given, settings, strategies as st
from rclpy.parameter import Parameter
from std_msgs.msg import Header
from visualization_msgs.msg import Marker

from sph_ros.bridge import body_parameters as bp
from sph_ros.bridge.bodies import (BodyCommands, body_twist, markers, pose_message, transform,
                                   wrench_message)
from sph_ros.core import Simulation
from sph_ros.core.body_spec import KINDS
from sph_ros.node.preparation import build_simulation, scene_arguments

pytestmark = pytest.mark.ros

NUMBERS = st.one_of(st.floats(-10.0, 10.0), st.sampled_from([math.nan, math.inf, -math.inf]))
FRAMES = st.sampled_from(["", "container", "world", "tank1/container"])


def _twist(values, frame, stamp=0.0):
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), int(round(stamp % 1 * 1e9))
    lin, ang = msg.twist.linear, msg.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = values
    return msg


@settings(max_examples=300, deadline=None)
@given(st.tuples(*[NUMBERS] * 6), FRAMES, st.sampled_from(KINDS))
def test_a_twist_to_a_body_is_taken_exactly_when_finite_in_its_frame_and_driven(values, frame,
                                                                                kind):
    msg = _twist(values, frame)
    ok = all(math.isfinite(v) for v in values) and frame in ("", "container") \
        and kind == "driven"
    if ok:   # x and z in the plane; the angle about -y (counter-clockwise seen from -y)
        assert body_twist(msg, "b", kind, "container") == ((values[0], values[2]), -values[4])
    else:
        with pytest.raises(ValueError, match="frame|finite|only a driven body"):
            body_twist(msg, "b", kind, "container")


@pytest.fixture(scope="module")
def sim():
    return Simulation.from_scene("tank", dx=0.1, bodies=[
        dict(name="paddle", kind="driven", size=(0.2, 0.6), position=(0.5, 0.7),
             max_speed=2.0, max_acceleration=4.0),
        dict(name="post", shape="circle", size=(0.15,), position=(1.6, 0.3))])


def _command_state(sim, name):
    b = sim.body_set.body(name)
    m = b.motion
    return (m.commanded_velocity, m.commanded_angular_velocity, m.linear_limit,
            m.angular_limit, tuple(b.velocity), b.angular_velocity, dict(sim.body_set.programs))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(*[NUMBERS] * 6), FRAMES, st.sampled_from(["paddle", "post"]))
def test_a_refused_body_command_changes_nothing(sim, values, frame, name):
    stream = BodyCommands(name)
    before = _command_state(sim, "paddle")
    try:
        stream.on_twist(sim, _twist(values, frame), 0.0, "container")
    except ValueError:
        assert _command_state(sim, "paddle") == before
        assert (stream.accepted, stream.rejected) == (0, 1)
        return
    # taken: within the body's bounds, commanded as sent
    assert name == "paddle" and math.hypot(values[0], values[2]) <= 2.0
    assert sim.body_set.body("paddle").motion.commanded_velocity == (values[0], values[2])
    assert (stream.accepted, stream.rejected) == (1, 0)


def test_a_command_stream_is_reached_at_its_rate_and_ramps_to_rest_after_the_timeout():
    sim = Simulation.from_scene("tank", dx=0.1, bodies=[
        dict(name="paddle", kind="driven", size=(0.2, 0.6), position=(0.5, 0.7))])
    stream = BodyCommands("paddle")
    motion = sim.body_set.body("paddle").motion
    stream.on_twist(sim, _twist((0.4, 0, 0, 0, 0, 0), "container", stamp=10.0), 0.0,
                    "container")
    assert motion.linear_limit == 20.0                # no previous twist: max_acceleration
    # the same command again 0.1 s later, the body still at rest: what it still has to gain
    # over the gap, not the (zero) change between the commands
    stream.on_twist(sim, _twist((0.4, 0, 0, 0, 0, 0), "container", stamp=10.1), 0.1,
                    "container")
    assert motion.linear_limit == pytest.approx(4.0)
    sim.advance(0.2)
    assert sim.body_state("paddle").velocity == pytest.approx((0.4, 0.0))
    stream.on_twist(sim, _twist((0.5, 0, 0, 0, 0, 0), "container", stamp=10.2), 0.3,
                    "container")
    assert motion.linear_limit == pytest.approx(1.0)   # 0.1 m/s over the stamps' 0.1 s
    assert not stream.check_stale(sim, 0.5, 0.6, 3.0)
    assert stream.check_stale(sim, 1.0, 0.6, 3.0)      # 0.7 s since the last twist
    assert motion.commanded_velocity == (0.0, 0.0) and motion.linear_limit == 3.0
    assert not stream.check_stale(sim, 2.0, 0.6, 3.0)  # said once


# ---- parameters --------------------------------------------------------------------------
SIZES = st.lists(st.one_of(st.floats(-1.0, 2e4), st.just(math.nan)), min_size=0, max_size=3)
POSES = st.lists(st.one_of(st.floats(-200.0, 200.0), st.just(math.inf)), min_size=2,
                 max_size=4)
VALUES = st.fixed_dictionaries({
    "shape": st.sampled_from(["box", "circle", "polygon", "sphere"]),
    "kind": st.sampled_from(list(KINDS) + ["floating"]),
    "size": SIZES, "density": st.floats(-10.0, 2e5), "pose": POSES})


def _naive_allowed(v) -> bool:
    size = v["size"]
    return (v["shape"] in ("box", "circle") and v["kind"] in KINDS
            and len(size) == (2 if v["shape"] == "box" else 1)
            and all(math.isfinite(s) and 0.0 < s <= 1e4 for s in size)
            and 1.0 <= v["density"] <= 1e5
            and len(v["pose"]) == 3 and all(math.isfinite(p) for p in v["pose"])
            and -100.0 <= v["pose"][2] <= 100.0)


def _node_would_take(name, v) -> tuple[bool, str | None]:
    """The node's checks of a body: each parameter's, then the whole BodySpec's."""
    values = {f"body.{name}.{k}": x for k, x in v.items()}
    for spec in bp.field_specs(name):
        reason = spec.check(values[spec.name])
        if reason:
            return False, reason
    try:
        bp.body_spec(name, values, 2.0)
    except ValueError as e:
        return False, str(e)
    return True, None


@settings(max_examples=400, deadline=None)
@given(VALUES)
def test_body_parameters_are_taken_exactly_where_the_core_takes_the_body(v):
    ok, reason = _node_would_take("b", v)
    assert ok == _naive_allowed(v), reason
    if not ok:     # the reason names the parameter or the body's field, and what is allowed
        assert any(w in reason for w in ("body.b.", "body 'b'")), reason
        assert "must be" in reason or "one of" in reason, reason


def test_a_pose_from_the_parameters_comes_back_on_the_pose_topic():
    values = {"scene": "tank", "container_width": 2.5, "container_height": 0.0,
              "bodies": ["paddle"], "body.paddle.shape": "box", "body.paddle.kind": "driven",
              "body.paddle.size": [0.2, 0.6], "body.paddle.density": 1000.0,
              "body.paddle.pose": [-0.6, 0.8, 0.3]}
    from sph_ros.bridge.parameters import SPECS
    values.update({k: s.default for k, s in SPECS.items() if s.sim_field})
    values["dx"] = 0.1
    _, kwargs = scene_arguments(values)
    assert kwargs["bodies"][0]["position"] == pytest.approx((-0.6 + 1.25, 0.8))
    assert kwargs["bodies"][0]["angle"] == pytest.approx(-0.3)
    sim = build_simulation(values)
    msg = pose_message(Header(frame_id="container"), sim, "paddle")
    p, q = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z) == pytest.approx((-0.6, 0.0, 0.8))
    assert 2.0 * math.atan2(q.y, q.w) == pytest.approx(0.3)   # about +y, as the parameter
    with pytest.raises(ValueError, match="taken by the bodies of scene 'paddle'"):
        build_simulation({**values, "scene": "paddle"})


@pytest.fixture
def param_node(ros_domain_id):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    node = rclpy.create_node("params_test", context=context, parameter_overrides=[
        Parameter("bodies", value=["paddle"]), Parameter("body.paddle.kind", value="driven")])
    node.inputs = None
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


def test_the_node_declares_checks_and_adds_bodies_through_rclpy(param_node):
    from sph_ros.node.parameters import NodeParameters
    settings_ = NodeParameters(param_node)
    settings_.watch()
    assert settings_.value("bodies") == ["paddle"]
    assert settings_.value("body.paddle.kind") == "driven"
    assert settings_.value("body.paddle.size") == [0.2, 0.2]
    node = param_node
    # a box with one number is no box: refused with the core's reason, nothing changed
    r = node.set_parameters([Parameter("body.paddle.size", value=[0.3])])[0]
    assert not r.successful and "box size (width, height)" in r.reason
    assert settings_.value("body.paddle.size") == [0.2, 0.2]
    # shape and size changed together are one body: taken
    r = node.set_parameters_atomically([Parameter("body.paddle.shape", value="circle"),
                                         Parameter("body.paddle.size", value=[0.3])])
    assert r.successful, r.reason
    r = node.set_parameters([Parameter("body.paddle.density", value=0.5)])[0]
    assert not r.successful and "body.paddle.density out of range" in r.reason   # rclpy's
    # a body added while running gets its parameters, with their defaults
    r = node.set_parameters([Parameter("bodies", value=["paddle", "box2"])])[0]
    assert r.successful, r.reason
    assert settings_.value("body.box2.shape") == "box"
    assert "body.box2.pose" in settings_.values()
    r = node.set_parameters([Parameter("bodies", value=["paddle", "paddle"])])[0]
    assert not r.successful and "more than once" in r.reason


# ---- messages ----------------------------------------------------------------------------
def test_pose_transform_wrench_and_markers_of_a_turned_body():
    sim = Simulation.from_scene("tank", dx=0.1, bodies=[
        dict(name="b", kind="driven", size=(0.3, 0.2), position=(1.3, 0.5), angle=0.4)])
    sim.set_body_motion("b", (0.2, 0.0), 0.0)
    sim.advance(0.1)
    st_ = sim.body_state("b")
    header = Header(frame_id="c")
    pose = pose_message(header, sim, "b")
    tf = transform(header, "body/b", sim, "b")
    assert (tf.transform.translation.x, tf.transform.translation.z) == pytest.approx(
        (pose.pose.position.x, pose.pose.position.z))
    assert pose.pose.position.x == pytest.approx(st_.position[0] - 1.0)   # pivot at x = 1
    # the wrench in the body's frame: the container-frame force turned by -angle, x depth
    w = wrench_message(header, sim, "b", 2.0).wrench
    c, s = math.cos(st_.angle), math.sin(st_.angle)
    fx, fy = c * w.force.x - s * w.force.z, s * w.force.x + c * w.force.z
    assert (fx, fy) == pytest.approx((2.0 * st_.force[0], 2.0 * st_.force[1]), rel=1e-12)
    assert w.torque.y == pytest.approx(-2.0 * st_.torque)
    assert math.hypot(*st_.force) > 0.0
    arr = markers(header, sim, 0.05).markers
    assert [m.action for m in arr] == [Marker.DELETEALL, Marker.ADD]
    pts = np.array([(p.x, p.y, p.z) for p in arr[1].points])
    world = sim.to_world(sim.body_outline("b"))
    assert np.allclose(pts[:, [0, 2]], world) and not pts[:, 1].any()
    assert arr[1].type == Marker.LINE_STRIP and arr[1].scale.x == 0.05


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), max_size=5),
       st.lists(st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,8}", fullmatch=True), max_size=4))
def test_sph_ctl_writes_and_reads_the_array_parameters(numbers, names):
    from rcl_interfaces.msg import ParameterType
    from sph_ros.cli.ctl import typed_value, value_text
    text = "[" + ", ".join(repr(x) for x in numbers) + "]"
    v = typed_value(text, ParameterType.PARAMETER_DOUBLE_ARRAY)
    assert list(v.double_array_value) == numbers
    assert [float(x) for x in value_text(v).strip("[]").split(",") if x] == pytest.approx(
        numbers, rel=1e-5)
    v = typed_value(", ".join(names), ParameterType.PARAMETER_STRING_ARRAY)
    assert list(v.string_array_value) == names
    assert value_text(v) == "[" + ", ".join(names) + "]"
    with pytest.raises(ValueError, match="not a list of numbers"):
        typed_value("[0.1, a]", ParameterType.PARAMETER_DOUBLE_ARRAY)


def test_bodies_changed_while_running_apply_on_reset_and_their_topics_follow(ros_domain_id):
    from std_srvs.srv import Trigger
    from test_node import Harness
    h = Harness(ros_domain_id)
    try:
        node = h.sim_node(bodies=["post"], **{"body.post.pose": [0.5, 0.4, 0.0],
                                              "body.post.size": [0.25, 0.25]})
        h.spin_frames(node, 2)
        assert node.sim.bodies == ("post",) and set(node.body_topics.cmd_subs) == {"post"}
        before = node.sim.n
        # a second body, declared while running: nothing changes until ~/reset
        assert node.set_parameters([Parameter("bodies", value=["post", "paddle"])])[0].successful
        results = node.set_parameters([
            Parameter("body.paddle.kind", value="driven"),
            Parameter("body.paddle.size", value=[0.2, 0.6]),
            Parameter("body.paddle.pose", value=[-0.5, 0.7, 0.0])])
        assert all(r.successful for r in results), [r.reason for r in results]
        h.spin_frames(node, 2)
        assert node.sim.bodies == ("post",)
        reset = h.helper().create_client(Trigger, "/sph_sim/reset")
        assert h.call(reset, Trigger.Request()).success
        assert h.spin_until(lambda: node.sim.bodies == ("post", "paddle"))
        assert set(node.body_topics.cmd_subs) == {"post", "paddle"} and node.sim.n < before
        topics = dict(node.get_publisher_names_and_types_by_node("sph_sim", "/"))
        assert "/body/paddle/pose" in topics and "/body/paddle/wrench" in topics
        # and removed again: its topics go with it
        assert node.set_parameters([Parameter("bodies", value=["paddle"])])[0].successful
        assert h.call(reset, Trigger.Request()).success
        assert h.spin_until(lambda: node.sim.bodies == ("paddle",))
        assert set(node.body_topics.cmd_subs) == {"paddle"}
        topics = dict(node.get_publisher_names_and_types_by_node("sph_sim", "/"))
        assert "/body/post/pose" not in topics and "/body/paddle/pose" in topics
    finally:
        h.close()

