"""Two sph_node processes in one ROS graph, /a and /b, started from the shipped parameter file
(its values changed, its /** key kept): each takes the file's values; their topics, clocks,
frames and diagnostics stay apart; sph_ctl addresses either, by --node or by its own
namespace. Where tf2_msgs is installed, /tf carries both containers in the shared world."""
import os
import re
import signal
import subprocess
import sys
import time

import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from conftest import allocate_domain_id
from sph_ros.bridge.parameters import PARAMS_FILE
from sph_ros.bridge.transforms import TFMessage
from test_clock_and_frames import NO_TF2
from test_node_process import ros_env

pytestmark = [pytest.mark.timeout(180), pytest.mark.ros]

INSTANCES = ("/a", "/b")
# the file's values, unlike the defaults, so that a file that is not read shows
CHANGED = {"scene": "tank", "dx": 0.1, "frame_rate": 30.0, "gravity": 9.5}


class Graph:
    """The test's own node in the two instances' domain."""

    def __init__(self, domain_id):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("namespace_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def collect(self, msg_type, topic, seconds, qos=10) -> list:
        got = []
        sub = self.node.create_subscription(msg_type, topic, got.append, qos)
        self.spin_until(lambda: False, seconds)
        self.node.destroy_subscription(sub)
        return got

    def spin_until(self, done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return done()

    def publishers(self, topic) -> list[str]:
        return sorted(i.node_namespace for i in self.node.get_publishers_info_by_topic(topic))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture(scope="module")
def two_tanks(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("namespaces")
    shipped = yaml.safe_load(PARAMS_FILE.read_text())
    (key,) = shipped
    shipped[key]["ros__parameters"].update(CHANGED)
    params = tmp / "params.yaml"
    params.write_text(yaml.safe_dump(shipped))
    domain = allocate_domain_id()
    procs, logs = {}, {}
    for ns in INSTANCES:
        logs[ns] = tmp / f"{ns.strip('/')}.log"
        procs[ns] = subprocess.Popen(
            [sys.executable, "-m", "sph_ros.node", "--params-file", str(params), "--ros-args",
             "-r", f"__ns:={ns}"], env=ros_env(domain), stdout=logs[ns].open("w"),
            stderr=subprocess.STDOUT, cwd=tmp)
    graph = Graph(domain)
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end and not all(
                "real time, rerun" in logs[ns].read_text() for ns in INSTANCES):
            time.sleep(0.2)
        for ns in INSTANCES:
            assert "real time, rerun" in logs[ns].read_text(), logs[ns].read_text()
        yield {"domain": domain, "graph": graph, "procs": procs, "logs": logs, "key": key}
    finally:
        graph.close()
        for ns, proc in procs.items():
            proc.send_signal(signal.SIGINT)
        for ns, proc in procs.items():
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                raise
        for ns, proc in procs.items():
            text = logs[ns].read_text()
            assert proc.returncode == 0 and "Traceback" not in text, text


def ctl(domain, *args):
    return subprocess.run([sys.executable, "-m", "sph_ros.cli.ctl", "--timeout", "20", *args],
                          env=ros_env(domain), capture_output=True, text=True, timeout=90)


def status(domain, *args, ros_args=()) -> dict:
    out = ctl(domain, *args, "status", *ros_args)
    assert out.returncode == 0, out.stdout + out.stderr
    head, *rows = out.stdout.splitlines()
    return {"head": head, **dict(re.match(r"\s+(\S+)\s+(.*)", r).groups() for r in rows)}


def test_the_shipped_file_matches_any_node_name(two_tanks):
    assert two_tanks["key"] == "/**"


@pytest.mark.parametrize("ns", INSTANCES)
def test_each_instance_takes_the_files_values(two_tanks, ns):
    domain = two_tanks["domain"]
    out = ctl(domain, "--node", f"{ns}/sph_sim", "get", "gravity")
    assert out.returncode == 0 and out.stdout.strip() == "gravity = 9.5", out.stdout + out.stderr
    s = status(domain, "--node", f"{ns}/sph_sim")
    assert s["n"] == "200" and s["scene"] == "tank"      # tank at dx = 0.1 m, from the file
    assert s["head"].startswith(f"{ns}/sph_sim: simulation: ")   # its own status


def test_topics_and_clocks_do_not_collide(two_tanks):
    g = two_tanks["graph"]
    topics = ("particles", "container", "container_pose", "wall_wrench", "clock")
    want = {f"{ns}/{t}": [ns] for ns in INSTANCES for t in topics}
    assert g.spin_until(lambda: all(g.publishers(t) == n for t, n in want.items()), 30), \
        {t: g.publishers(t) for t in want}
    for t in topics:                    # nothing in the root namespace
        assert g.publishers(f"/{t}") == [], t
    assert g.publishers("/diagnostics") == sorted(INSTANCES)   # the one shared topic ...


def test_diagnostics_name_each_instance(two_tanks):
    got = two_tanks["graph"].collect(DiagnosticArray, "/diagnostics", 3.5)
    names = {s.name for msg in got for s in msg.status}     # ... which the names keep apart
    assert names == {f"{ns}/sph_sim: simulation" for ns in INSTANCES}, names


@pytest.mark.parametrize("ns", INSTANCES)
def test_each_instance_has_its_own_container_frame_in_the_shared_world(two_tanks, ns):
    g = two_tanks["graph"]
    wrenches = g.collect(WrenchStamped, f"{ns}/wall_wrench", 1.5)
    poses = g.collect(PoseStamped, f"{ns}/container_pose", 1.0)
    assert wrenches and {w.header.frame_id for w in wrenches} == {f"{ns.strip('/')}/container"}
    assert poses and {p.header.frame_id for p in poses} == {"world"}


@pytest.mark.skipif(TFMessage is None, reason=NO_TF2)
def test_tf_carries_both_containers_in_the_world(two_tanks):
    got = two_tanks["graph"].collect(TFMessage, "/tf", 2.0, qos=100)
    pairs = {(t.header.frame_id, t.child_frame_id) for msg in got for t in msg.transforms}
    assert pairs == {("world", "a/container"), ("world", "b/container")}


def test_sph_ctl_addresses_either_instance(two_tanks):
    domain = two_tanks["domain"]
    out = ctl(domain, "--node", "/a/sph_sim", "pause")
    assert out.returncode == 0 and "paused at t =" in out.stdout, out.stdout + out.stderr
    try:
        assert status(domain, "--node", "/a/sph_sim")["paused"] == "True"
        # sph_ctl's default node, sph_sim, is found in the tool's own namespace
        b = status(domain, ros_args=("--ros-args", "-r", "__ns:=/b"))
        assert b["head"].startswith("/b/sph_sim: simulation") and b["paused"] == "False"
    finally:
        out = ctl(domain, "--node", "/a/sph_sim", "resume")
    assert out.returncode == 0 and "running" in out.stdout
    out = ctl(domain, "--node", "sph_sim", "--timeout", "1", "pause")   # nobody at /sph_sim
    assert out.returncode == 1 and "no node answers on /sph_sim/pause" in out.stderr
