"""sph_node with `use_sim_time:=true`, as a robot stack runs a simulator, in its own process:
it steps and publishes at its frame rate, a subscriber on simulated time sees /clock advance at
real_time_factor x wall time, and every stamp is the simulated time of the state it carries,
through pause, step and reset.

The state tells its own time: the drop scene's block falls freely until it nears the pool,
and momentum is conserved inside it, so its mean vertical velocity is exactly -g t (checked to
1e-8 s against the core in the test below). A cloud's stamp, less the time its scene began on
the node's timeline, must be that t to 1 microsecond."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import SetBool, Trigger

from sph_ros.bridge.clock import stamp_seconds
from sph_ros.bridge.parameters import SPECS
from sph_ros.bridge.pointcloud import read_cloud
from sph_ros.core import Simulation
from ros_client import RosClient
from test_node_process import ros_env, stop

pytestmark = [pytest.mark.timeout(180), pytest.mark.ros]

RATE, FACTOR = 30.0, 0.1
STEP = FACTOR / RATE                     # simulated seconds per frame
G = SPECS["gravity"].default
FREE_FALL = 0.3                          # s: the block meets the pool after about 0.37 s
NODE_ARGS = ["-p", "scene:=drop", "-p", "dx:=0.1", "-p", f"frame_rate:={RATE}",
             "-p", f"real_time_factor:={FACTOR}", "-p", "use_sim_time:=true"]
US = 1e-6


def block_mask() -> np.ndarray:
    """The falling block's particles in the cloud's (stable) order: those above the pool."""
    return Simulation.from_scene("drop", dx=0.1).positions[:, 1] > 1.0


def test_the_block_falls_freely_in_the_core():
    """What the process test relies on: mean vz of the block = -g t while it falls."""
    sim, block = Simulation.from_scene("drop", dx=0.1, solver=SPECS["solver"].default), \
        block_mask()
    while sim.time < FREE_FALL:
        sim.advance(STEP)
        vz = sim.velocities[block, 1].astype(np.float32).astype(np.float64)
        # to the float32 of the cloud: a block that falls as one body rounds alike everywhere
        assert -vz.mean() / G == pytest.approx(sim.time, rel=2.0 ** -23, abs=1e-8)


class SimTimeClient(RosClient):
    """A node on simulated time (use_sim_time) that records what the simulator sends."""
    SPIN_PERIOD = 0.01

    def __init__(self, domain_id):
        super().__init__(domain_id, "sim_time_test",
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.block = block_mask()
        self.clouds = []    # (wall time received, stamp, time the state shows)
        self.stamps = {"container_pose": [], "wall_wrench": [], "clock": []}
        # reliable and deep: no cloud is lost, so consecutive stamps can be compared
        reader = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
        self.node.create_subscription(PointCloud2, "particles", self._on_cloud, reader)
        for topic, msg_type in (("container_pose", PoseStamped), ("wall_wrench", WrenchStamped)):
            self.node.create_subscription(
                msg_type, topic,
                lambda m, topic=topic: self.stamps[topic].append(stamp_seconds(m.header.stamp)),
                100)
        self.node.create_subscription(
            Clock, "/clock", lambda m: self.stamps["clock"].append(stamp_seconds(m.clock)), 100)
        self.pause = self.node.create_client(SetBool, "/sph_sim/pause")
        self.step = self.node.create_client(Trigger, "/sph_sim/step")
        self.reset = self.node.create_client(Trigger, "/sph_sim/reset")

    def _on_cloud(self, msg):
        vz = read_cloud(msg)["vz"][self.block].astype(np.float64)
        self.clouds.append((time.monotonic(), stamp_seconds(msg.header.stamp), -vz.mean() / G))

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=30)
        future = client.call_async(request)
        assert self.spin_until(future.done, 30)
        result = future.result()
        assert result.success, result.message
        return result

    def ros_now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9



def test_use_sim_time_clock_and_stamps_through_pause_step_and_reset(tmp_path, ros_domain_id):
    log = tmp_path / "node.log"
    proc = subprocess.Popen([sys.executable, "-m", "sph_ros.node", "--ros-args", *NODE_ARGS],
                            env=ros_env(ros_domain_id), stdout=log.open("w"),
                            stderr=subprocess.STDOUT, cwd=tmp_path)
    c = SimTimeClient(ros_domain_id)
    try:
        assert c.spin_until(lambda: len(c.clouds) > 5, 90), log.read_text()
        # scene 2: a reset while running; the first frame shows it as it starts (at rest)
        c.call(c.reset, Trigger.Request())
        assert c.spin_until(lambda: c.clouds[-1][2] == 0.0, 30), log.read_text()
        c.spin_for(0.6)
        c.call(c.pause, SetBool.Request(data=True))
        c.spin_for(0.3)
        paused_from = len(c.clouds)
        c.spin_for(0.6)
        paused = c.clouds[paused_from:]
        for k in (1, 2, 3):
            c.call(c.step, Trigger.Request())
            c.spin_for(0.15)
        stepped = c.clouds[-1]
        c.call(c.pause, SetBool.Request(data=False))
        c.spin_for(0.6)
        # scene 3: reset again; then the clock and the cloud rate over a few seconds
        c.call(c.reset, Trigger.Request())
        assert c.spin_until(lambda: c.clouds[-1][2] == 0.0, 30), log.read_text()
        c.spin_for(0.3)
        wall0, sim0, clouds0 = time.monotonic(), c.ros_now(), len(c.clouds)
        c.spin_for(2.5)
        wall1, sim1, clouds1 = time.monotonic(), c.ros_now(), len(c.clouds)
    finally:
        c.close()
        text = stop(proc, signal.SIGINT, log)
    assert proc.returncode == 0 and "Traceback" not in text, text

    # /clock advances at real_time_factor x wall time: read on the subscriber's own clock,
    # to within one frame at either end of the window (2 STEP / (FACTOR x 2.5 s) = 2.7 %)
    factor, rate = (sim1 - sim0) / (wall1 - wall0), (clouds1 - clouds0) / (wall1 - wall0)
    print(f"/clock at {factor:.4f} x wall time (asked {FACTOR}), clouds at {rate:.2f} Hz "
          f"(frame rate {RATE:g})")
    assert factor == pytest.approx(FACTOR, rel=0.05)
    # and the clouds come at the frame rate meanwhile
    assert rate == pytest.approx(RATE, rel=0.15)

    stamps = np.array([s for _, s, _ in c.clouds])
    shown = np.array([t for _, _, t in c.clouds])
    # each frame moves the timeline on by one frame or (paused) not at all; a rebuild starts
    # one frame after the last state of the scene it replaces: never back, never twice
    steps = np.diff(stamps)
    assert np.all((np.abs(steps) < US) | (np.abs(steps - STEP) < US)), steps
    starts = [k for k, t in enumerate(shown) if t == 0.0]
    assert len(starts) == 2 and all(k > 0 and stamps[k] - stamps[k - 1] == pytest.approx(
        STEP, abs=US) for k in starts)
    # every stamp is the simulated time of the state it carries: the scene's start on the
    # timeline plus the time the falling block shows (scene 1 starts at 0)
    checked = 0
    for first, end in zip([0] + starts, starts + [len(stamps)]):
        begin = 0.0 if first == 0 else stamps[first]
        for s, t in zip(stamps[first:end], shown[first:end]):
            if t < FREE_FALL:
                assert s - begin == pytest.approx(t, abs=US), (s, begin, t)
                checked += 1
    print(f"{checked} stamps of {len(stamps)} checked against the falling block")
    assert checked > 60
    # paused: the same state under the same stamp; each ~/step one frame on
    assert paused and {s for _, s, _ in paused} == {paused[0][1]}
    assert stepped[1] == pytest.approx(paused[0][1] + 3 * STEP, abs=US)
    assert stepped[2] == pytest.approx(paused[0][2] + 3 * STEP, abs=US)
    # the pose and the wrench of a frame carry its stamp; /clock carries the frames' times
    on_clock = np.array(c.stamps["clock"])
    assert np.all(np.diff(on_clock) > 0)            # sent when the time moves: forward only
    for topic in ("container_pose", "wall_wrench", "clock"):
        theirs = np.array(c.stamps[topic])
        theirs = theirs[(theirs >= stamps[0]) & (theirs <= stamps[-1])]   # while clouds came
        assert len(theirs) > 60, topic
        nearest = np.abs(theirs[:, None] - stamps[None, :]).min(axis=1)
        assert np.all(nearest < US), (topic, nearest.max())
