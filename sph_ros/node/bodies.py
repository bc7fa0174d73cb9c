"""Each rigid body's topics: body/NAME/cmd in, body/NAME/pose and body/NAME/wrench out, and
body_markers for RViz (the messages are sph_ros.bridge.bodies').

Every body has a cmd subscription, so that a twist sent to a fixed or free body is refused with
a warning rather than unheard. A command is checked and applied in its callback (on the
executor's thread, like the frames); a refused one is a throttled warning and changes nothing.
When a rebuild changes the bodies, their topics follow it (`sync`): those of a body gone are
destroyed, a new body's created, and every command stream starts afresh.
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from sph_ros.bridge.bodies import BodyCommands, markers, pose_message, wrench_message
from sph_ros.bridge.clock import time_message

WARN_THROTTLE = 2.0        # s between repeats of the same warning
MARKER_WIDTH = 0.5         # x dx: the outline's line width in RViz


class BodyTopics:
    def __init__(self, node):
        self.node = node
        self.streams: dict[str, BodyCommands] = {}
        self.cmd_subs, self.pose_pubs, self.wrench_pubs = {}, {}, {}
        self.markers_pub = node.create_publisher(MarkerArray, "body_markers", 10)
        self._marked = False         # the last markers sent drew bodies
        self.sync(node.sim)

    def sync(self, sim) -> None:
        """Topics for the bodies of `sim` (a new simulation): its commands start afresh."""
        node, names = self.node, set(sim.bodies)
        for name in sorted(set(self.cmd_subs) - names):
            node.destroy_subscription(self.cmd_subs.pop(name))
            node.destroy_publisher(self.pose_pubs.pop(name))
            node.destroy_publisher(self.wrench_pubs.pop(name))
        for name in sim.bodies:
            if name not in self.cmd_subs:
                self.cmd_subs[name] = node.create_subscription(
                    TwistStamped, f"body/{name}/cmd",
                    lambda msg, name=name: self._on_cmd(name, msg), 10)
                self.pose_pubs[name] = node.create_publisher(PoseStamped,
                                                             f"body/{name}/pose", 10)
                self.wrench_pubs[name] = node.create_publisher(WrenchStamped,
                                                               f"body/{name}/wrench", 10)
        self.streams = {name: BodyCommands(name) for name in sim.bodies}

    @property
    def rejected(self) -> int:
        """Commands refused since the last rebuild."""
        return sum(s.rejected for s in self.streams.values())

    def _on_cmd(self, name: str, msg: TwistStamped) -> None:
        node, stream = self.node, self.streams.get(name)
        if stream is None:     # a body of a simulation already replaced
            return
        try:
            stream.on_twist(node.sim, msg, node.now(), node.frames.container)
        except ValueError as e:
            node.counts["rejected_body_cmds"] += 1
            node.get_logger().warning(
                f"body/{name}/cmd rejected ({stream.rejected} so far): {e}; the body's motion "
                "unchanged", throttle_duration_sec=WARN_THROTTLE)

    def apply(self, sim, now: float) -> None:
        """Once per frame: a driven body without a command for motion_timeout ramps to rest."""
        settings = self.node.settings
        for name, stream in self.streams.items():
            if stream.check_stale(sim, now, settings.value("motion_timeout"),
                                  settings.value("motion_stop_acceleration")):
                self.node.get_logger().info(f"no body/{name}/cmd for motion_timeout: {name} "
                                            "ramping to rest")

    def publish(self, sim, t: float, frames) -> None:
        """Each body's pose and wrench at simulated time `t`, and the markers if anyone
        listens."""
        node = self.node
        stamp = time_message(t)
        depth = node.settings.value("container_depth")
        in_container = Header(stamp=stamp, frame_id=frames.container)
        for name in sim.bodies:
            self.pose_pubs[name].publish(pose_message(in_container, sim, name))
            try:
                self.wrench_pubs[name].publish(wrench_message(
                    Header(stamp=stamp, frame_id=frames.body(name)), sim, name, depth))
            except ValueError as e:
                node.get_logger().error(str(e), throttle_duration_sec=WARN_THROTTLE)
        # once more after the last body went (a rebuild): its DELETEALL clears the view
        if (sim.bodies or self._marked) and self.markers_pub.get_subscription_count() > 0:
            self.markers_pub.publish(markers(Header(stamp=stamp, frame_id=frames.world), sim,
                                             MARKER_WIDTH * sim.dx))
            self._marked = bool(sim.bodies)
