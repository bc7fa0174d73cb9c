"""~/reset during a cold rebuild, in its own sph_node process: with an empty numba cache
(NUMBA_CACHE_DIR), the node compiles its WCSPH passes at start, and a reset into DFSPH with the
other kernel compiles theirs for seconds; the reply still comes within a second, and frames and
diagnostics keep coming until the new scene is swapped in."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import Trigger

from sph_ros.bridge import qos
from test_node_process import ros_env, stop, wait_for

pytestmark = [pytest.mark.timeout(300), pytest.mark.ros]

RATE = 30.0
NODE_ARGS = ["-p", "scene:=tank", "-p", "dx:=0.1", "-p", f"frame_rate:={RATE}",
             "-p", "solver:=wcsph", "-p", "kernel:=wendland_c2"]
SWAPPED = "reset: tank runs from"


def string_parameter(name, value) -> Parameter:
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                     string_value=value))


def test_reset_answers_within_a_second_and_frames_go_on_during_a_cold_rebuild(tmp_path,
                                                                             ros_domain_id):
    log = tmp_path / "node.log"
    env = dict(ros_env(ros_domain_id), NUMBA_CACHE_DIR=str(tmp_path / "numba_cache"))
    proc = subprocess.Popen([sys.executable, "-m", "sph_ros.node", "--ros-args", *NODE_ARGS],
                            env=env, stdout=log.open("w"), stderr=subprocess.STDOUT,
                            cwd=tmp_path)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("reset_test", context=context)
    clouds, diagnostics = [], []
    node.create_subscription(PointCloud2, "particles",
                             lambda m: clouds.append(time.monotonic()), qos.CLOUD_READER)
    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: diagnostics.append((time.monotonic(), m)), 10)
    setter = node.create_client(SetParameters, "/sph_sim/set_parameters")
    reset = node.create_client(Trigger, "/sph_sim/reset")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        return done()

    try:
        # a cold start: this process compiles the wcsph passes first (tens of seconds)
        assert spin_until(lambda: len(clouds) > 10, 240), log.read_text()
        assert "compiling the numba kernels" in log.read_text()
        assert setter.wait_for_service(timeout_sec=30)
        future = setter.call_async(SetParameters.Request(parameters=[
            string_parameter("solver", "dfsph"), string_parameter("kernel", "poly6_spiky")]))
        assert spin_until(future.done, 30) and all(r.successful for r in future.result().results)
        assert reset.wait_for_service(timeout_sec=30)
        future = reset.call_async(Trigger.Request())
        t0 = time.monotonic()
        assert spin_until(future.done, 30)
        replied = time.monotonic() - t0
        answer = future.result()
        cloud_from, diag_from = len(clouds), len(diagnostics)
        # until the new scene is in: dfsph's passes for the other kernel compile meanwhile
        assert spin_until(lambda: SWAPPED in log.read_text(), 240), log.read_text()
        swapped = time.monotonic()
        during = [t for t in clouds[cloud_from:] if t < swapped]
        statuses = [(t, m.status[0]) for t, m in diagnostics[diag_from:] if t < swapped]
        assert spin_until(lambda: len(clouds) > len(during) + cloud_from + 10, 30)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        text = stop(proc, signal.SIGINT, log)
    assert proc.returncode == 0 and "Traceback" not in text, text

    rebuild = swapped - t0
    gaps = np.diff([t0] + during + [swapped])
    print(f"reset answered in {replied:.3f} s; the rebuild took {rebuild:.1f} s, in which "
          f"{len(during)} clouds came ({len(during) / rebuild:.1f} Hz, longest gap "
          f"{gaps.max():.3f} s) and {len(statuses)} diagnostics")
    assert answer.success and "being prepared" in answer.message, answer.message
    assert replied < 1.0
    assert rebuild > 2.0, "the rebuild compiled nothing: not the case this test is about"
    # frames: at the frame rate, less what the compile on the other core may take from them;
    # a compile on a thread of the node's own process left gaps of 0.3-1.8 s here
    assert len(during) >= 0.7 * RATE * rebuild
    assert gaps.max() < 0.5
    # diagnostics: once a second, each saying that a new scene is being prepared
    assert len(statuses) >= int(rebuild) - 1
    assert all("being prepared" in s.message for _, s in statuses[1:]), \
        [s.message for _, s in statuses]
    (line,) = [x for x in text.splitlines() if SWAPPED in x]
    assert "dfsph, poly6_spiky" in line, line
