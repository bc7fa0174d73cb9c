"""The node in a robot stack, in this process (a private rclpy Context per test, real topics):
its timers run on the steady clock, its messages carry the simulated time, its frames follow
its namespace, QoS overrides reach its publishers, ~/reset answers while a slow build runs,
and `rerun:=false` means no recording."""
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import SetBool, Trigger

from sph_ros.bridge import qos
from sph_ros.bridge.clock import stamp_seconds
from sph_ros.node import SphSim, StartupError
from sph_ros.node.preparation import build_simulation
from test_node import SMALL, Harness, services

pytestmark = [pytest.mark.timeout(90), pytest.mark.ros]


@pytest.fixture
def ros(ros_domain_id):
    h = Harness(ros_domain_id)
    yield h
    h.close()


def node_in(ros, namespace="/", build=build_simulation, **params) -> SphSim:
    overrides = [Parameter(k, value=v) for k, v in {**SMALL, **params}.items()]
    return ros.add(SphSim(context=ros.context, namespace=namespace, build=build,
                          parameter_overrides=overrides))


def test_timers_run_on_the_steady_clock_under_use_sim_time_with_no_clock_anywhere(ros):
    # with use_sim_time and no /clock, a timer on the node's ROS clock would never fire
    node = ros.sim_node(use_sim_time=True, publish_clock=False)
    assert node.get_clock().now().nanoseconds == 0   # ROS time stands still ...
    ros.spin_frames(node, 10, timeout=10)             # ... the frames do not
    assert node.sim.time > 0


def test_every_message_carries_the_simulated_time_of_its_frame(ros):
    node = ros.sim_node(real_time_factor=0.5)
    got = {"particles": [], "container_pose": [], "wall_wrench": [], "clock": []}
    h = ros.helper()
    h.create_subscription(PointCloud2, "particles", got["particles"].append, qos.CLOUD)
    h.create_subscription(PoseStamped, "container_pose", got["container_pose"].append, 10)
    h.create_subscription(WrenchStamped, "wall_wrench", got["wall_wrench"].append, 10)
    h.create_subscription(Clock, "/clock", got["clock"].append, qos.CLOCK)
    _, pause, step = services(ros, node)
    assert ros.spin_until(lambda: all(len(v) > 3 for v in got.values()))
    assert ros.call(pause, SetBool.Request(data=True)).success
    ros.spin_frames(node, 3)
    for v in got.values():
        v.clear()
    ros.spin_frames(node, 3)   # paused: the same state, the same stamp; /clock stands still
    ros.spin_until(lambda: False, 0.2)
    t = node.now()
    for topic in ("particles", "container_pose", "wall_wrench"):
        stamps = [stamp_seconds(m.header.stamp) for m in got[topic]]
        assert stamps and all(s == pytest.approx(t, abs=1e-9) for s in stamps), topic
    assert got["clock"] == []
    assert ros.call(step, Trigger.Request()).success
    assert ros.spin_until(lambda: got["clock"])
    assert stamp_seconds(got["clock"][-1].clock) == pytest.approx(t + node.pacer.sim_step,
                                                                  abs=1e-9)
    assert node.now() == pytest.approx(t + node.pacer.sim_step, abs=1e-12)


def test_frames_and_diagnostics_follow_the_namespace(ros):
    node = node_in(ros, "/tank1", cloud_frame="container")
    got = {"wrench": [], "cloud": [], "pose": [], "diag": []}
    h = ros.helper()
    h.create_subscription(WrenchStamped, "/tank1/wall_wrench", got["wrench"].append, 10)
    h.create_subscription(PointCloud2, "/tank1/particles", got["cloud"].append, qos.CLOUD)
    h.create_subscription(PoseStamped, "/tank1/container_pose", got["pose"].append, 10)
    h.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
    assert ros.spin_until(lambda: all(got.values()))
    assert got["wrench"][-1].header.frame_id == "tank1/container"
    assert got["cloud"][-1].header.frame_id == "tank1/container"
    assert got["pose"][-1].header.frame_id == "world"          # the world is shared
    assert got["diag"][-1].status[0].name == "/tank1/sph_sim: simulation"
    assert node.set_parameters([Parameter("frame_prefix", value="")])[0].successful
    assert ros.spin_until(lambda: got["wrench"][-1].header.frame_id == "container")
    assert node.set_parameters([Parameter("frame_prefix", value="left_")])[0].successful
    assert ros.spin_until(lambda: got["wrench"][-1].header.frame_id == "left_container")
    (r,) = node.set_parameters([Parameter("frame_id", value="/map")])
    assert not r.successful and "'/'" in r.reason


def test_qos_overrides_reach_the_publishers(ros):
    node = ros.sim_node(**{"qos_overrides./particles.publisher.reliability": "best_effort",
                           "qos_overrides./particles.publisher.depth": 7})
    (info,) = node.get_publishers_info_by_topic("/particles")   # what DDS announces
    assert info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert node.outputs.particles_pub.qos_profile.depth == 7     # discovery carries no depth
    (info,) = node.get_publishers_info_by_topic("/wall_wrench")   # not overridden
    assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE


def test_a_misspelt_qos_override_is_a_start_up_error(ros):
    with pytest.raises(StartupError, match=r"qos_overrides\./particle\.publisher\.depth is not "
                                           r"a QoS override of sph_sim"):
        ros.sim_node(**{"qos_overrides./particle.publisher.depth": 7})


@pytest.mark.parametrize("value, recording", [(False, "off"), ("off", "off")])
def test_rerun_false_means_no_recording(ros, value, recording):
    # -p rerun:=off reaches the node as the bool false (ROS reads off, no and false alike)
    node = ros.sim_node(rerun=value)
    assert node.recorder.kind == recording and not node.recorder.enabled
    assert node.get_parameter("rerun").value == "off"


def test_rerun_true_is_a_start_up_error_that_asks_where_to(ros):
    with pytest.raises(StartupError, match=r"rerun := true does not say where the recording "
                                           r"goes: expected off, save:PATH"):
        ros.sim_node(rerun=True)


def test_reset_answers_at_once_while_a_slow_build_runs(ros):
    """A build that takes 3 s stands for a cold compile: the reply comes within a second, and
    frames and diagnostics go on until the new scene is swapped in."""
    builds = []

    def slow_build(values):
        builds.append(values)
        if len(builds) > 1:
            time.sleep(3.0)
        return build_simulation(values)

    node = node_in(ros, build=slow_build, frame_rate=30.0)
    diagnostics = []
    ros.helper().create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    reset, _, _ = services(ros, node)
    assert reset.wait_for_service(timeout_sec=10)
    assert node.set_parameters([Parameter("dx", value=0.08)])[0].successful
    old = node.sim
    future = reset.call_async(Trigger.Request())
    t0 = time.monotonic()
    assert ros.spin_until(future.done, timeout=5)
    replied = time.monotonic() - t0
    r = future.result()
    assert r.success and "being prepared" in r.message, r.message
    assert replied < 1.0
    frames, seen = node.pacer.frames, len(diagnostics)
    assert ros.spin_until(lambda: node.sim is not old, timeout=20)
    waited = time.monotonic() - t0
    assert waited > 2.5                                 # the build really took its time
    # frames ran all along (30 Hz; half of them is far below what this scene achieves)
    assert node.pacer.frames - frames >= 0.5 * 30 * (waited - replied)
    assert len(diagnostics) - seen >= 2
    assert any("being prepared" in d.status[0].message for d in diagnostics[seen:])
    assert node.sim.dx == 0.08 and node.sim.time == 0.0   # shown as it starts


def test_a_reset_into_kernels_not_run_here_compiles_them_in_a_child_process(ros):
    node = ros.sim_node(frame_rate=30.0)
    reset, _, _ = services(ros, node)
    old = node.sim
    assert node.set_parameters([Parameter("kernel", value="poly6_spiky")])[0].successful
    r = ros.call(reset, Trigger.Request())
    assert r.success and "numba compiles its kernels" in r.message, r.message
    child = node.rebuild.compile_first
    assert child is not None and child.proc.pid > 0
    assert ros.spin_until(lambda: node.sim is not old, timeout=120)
    assert child.proc.returncode == 0                 # it built the scene, then exited
    assert node.sim.config.kernel == "poly6_spiky"
    # the kernels have run here now: the next reset builds at once and says what it built
    r = ros.call(reset, Trigger.Request())
    assert r.success and "rebuilt: 200 particles" in r.message and node.rebuild.compile_first \
        is None, r.message


def test_a_reset_the_child_finds_unbuildable_changes_nothing(ros):
    node = ros.sim_node(frame_rate=30.0)
    reset, _, _ = services(ros, node)
    old = node.sim
    assert all(r.successful for r in node.set_parameters([
        Parameter("kernel", value="poly6_spiky"),          # not run here: a child builds first
        Parameter("container_height", value=0.5)]))        # 1 m of liquid under a 0.5 m lid
    r = ros.call(reset, Trigger.Request())
    assert r.success and "being prepared" in r.message, r.message
    prep = node.rebuild
    assert ros.spin_until(lambda: node.rebuild is None, timeout=120)
    assert prep.compile_first.proc.returncode == 3 and "container" in str(prep.error)
    assert node.sim is old and not node.paused
    ros.spin_frames(node, 3)                               # and it runs on
