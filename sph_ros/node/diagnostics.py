"""The node's status on /diagnostics, about once a second, and what it says when it falls
behind real time or catches up again (each once: bridge/pacing.RealTimeWatch).

The status is named after the node's fully qualified name ("/tank1/sph_sim: simulation"), so
several instances on one /diagnostics stay apart; its header carries the simulated time.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Header

from sph_ros.bridge.clock import time_message
from sph_ros.bridge.diagnostics import diagnostic_array, status_name

DIAGNOSTICS_PERIOD = 1.0   # s, on the steady clock
HARDWARE_ID = "sph_ros"


class DiagnosticsReporter:
    def __init__(self, node):
        self.node = node
        self.achieved_factor = 0.0      # the last measured one (a window may measure none)
        self.diverged_recently = False  # reported as ERROR once
        self.diagnostics_pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)

    def values(self) -> dict:
        """The simulation's diagnostics and the node's own counters."""
        node = self.node
        sim, pacer = node.sim, node.pacer
        values = sim.diagnostics()
        values.update(pacer.stats())
        values.update(node.counts)
        values.update(real_time_factor=self.achieved_factor,
                      real_time_factor_requested=pacer.real_time_factor,
                      paused=node.paused, scene=sim.scene,
                      target_width=sim.container_target[0],
                      target_height=sim.container_target[1],
                      clock=node.now(),
                      rebuilding_s=node.rebuild.waited if node.rebuild is not None else 0.0)
        return values

    def on_timer(self) -> None:
        node = self.node
        pacer, watch = node.pacer, node.watch
        achieved = pacer.achieved_factor()   # None: no whole frame since the last
        measured = achieved is not None
        if measured:
            self.achieved_factor = achieved
        values = self.values()
        requested = pacer.real_time_factor
        change = watch.update(self.achieved_factor, requested,
                              running=measured and not node.paused)
        if change == "behind":
            node.get_logger().warning(
                f"behind real time: {self.achieved_factor:.2f}x of the requested "
                f"{requested:g}x (frames take {1e3 * pacer.last_work:.1f} ms, period "
                f"{1e3 * pacer.period:.1f} ms); lower frame_rate or real_time_factor, or "
                "raise dx; a line follows when it catches up")
        elif change == "recovered":
            node.get_logger().info(
                f"back to real time: {self.achieved_factor:.2f}x of {requested:g}x, after "
                f"{watch.last_spell:.0f} s behind")
        values["behind_s"] = watch.behind_s
        if self.diverged_recently:
            level, message = "error", "diverged; scene rebuilt"
        elif node.paused:
            level, message = "ok", "paused"
        elif watch.behind:
            level = "warn"
            message = f"behind real time: {self.achieved_factor:.2f}x of {requested:g}x"
        else:
            level, message = "ok", f"running at {self.achieved_factor:.2f}x real time"
        if node.rebuild is not None:
            message += f"; a new scene is being prepared ({node.rebuild.waited:.0f} s so far)"
        self.diverged_recently = False
        header = Header(stamp=time_message(node.now()), frame_id=node.frames.world)
        self.diagnostics_pub.publish(diagnostic_array(
            header, status_name(node.get_fully_qualified_name()), HARDWARE_ID, level, message,
            values))
