"""What the node takes in while it runs: container sizes, container motion, pokes, and the live
parameter changes waiting for the next frame.

Callbacks only check and remember; `apply` hands everything to the simulation once per frame,
so a flood of messages costs microseconds each and never a step. A malformed message is refused
with a throttled warning and changes nothing. The motion and poke timeouts count simulated
seconds on the node's timeline (bridge/motion.py says why).
"""
from __future__ import annotations

from collections import deque

from geometry_msgs.msg import PointStamped, TwistStamped, Vector3

from sph_ros.bridge import qos
from sph_ros.bridge.compat import SubscriptionEventCallbacks
from sph_ros.bridge.container import apply_size, check_fits, check_size_message
from sph_ros.bridge.motion import MotionCommands, poke_point

WARN_THROTTLE = 2.0        # s between repeats of the same warning
SEEN_SIZES = 64            # size messages remembered to answer each one once


class Inputs:
    """The node's subscriptions and what they wait to apply."""

    def __init__(self, node):
        self.node = node
        self.pending_size = None        # newest valid request, applied once per frame
        self.pending_config = {}        # live SimConfig changes for the next frame
        self.motion = MotionCommands()
        self.poke_until = None          # simulated time [s] until which the poke acts
        self._seen_sizes = deque(maxlen=SEEN_SIZES)   # (publisher, sequence) answered
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda event: None)
        # A latched publisher matches both subscriptions, so one message can arrive twice:
        # _on_container_size answers each (publisher, sequence number) once.
        self.size_subs = [
            node.create_subscription(Vector3, "container_size", self._on_container_size,
                                     qos.SIZE_LIVE),
            # volatile publishers are the live subscription's business: no warning for them here
            node.create_subscription(Vector3, "container_size", self._on_container_size,
                                     qos.SIZE_LATCHED, event_callbacks=quiet),
        ]
        self.motion_sub = node.create_subscription(TwistStamped, "container_motion",
                                                   self._on_container_motion, 10)
        self.poke_sub = node.create_subscription(PointStamped, "poke", self._on_poke, 10)

    def forget(self) -> None:
        """A new simulation: what was meant for the old one does not carry over."""
        self.pending_size = None
        self.pending_config = {}
        self.motion = MotionCommands()
        self.poke_until = None

    def apply(self, sim, now: float) -> None:
        """What arrived since the last frame (also while paused, so a refusal is immediate);
        `now` is the simulated time of the frame."""
        node, settings = self.node, self.node.settings
        if self.pending_config:
            changes, self.pending_config = self.pending_config, {}
            try:
                sim.update_config(**changes)
            except ValueError as e:
                node.get_logger().error(f"could not apply {changes}: {e}")
        if self.pending_size is not None:
            size, self.pending_size = self.pending_size, None
            if size != tuple(sim.container_target):
                try:
                    apply_size(sim, *size)
                    node.counts["resizes"] += 1
                except ValueError as e:
                    self._reject(str(e))
        if self.motion.check_stale(sim, now, settings.value("motion_timeout"),
                                   settings.value("motion_stop_acceleration")):
            node.get_logger().info("no container_motion for motion_timeout: ramping to rest")
        if self.poke_until is not None and now > self.poke_until:
            sim.clear_interaction()
            self.poke_until = None

    # ---- container size ---------------------------------------------------------------------
    def _on_container_size(self, msg: Vector3, info) -> None:
        # the newest valid size is applied once, on the next frame; a refused one leaves it
        key = _message_key(info)
        if key is not None:
            if key in self._seen_sizes:   # the same sample through the other subscription
                return
            self._seen_sizes.append(key)
        sim = self.node.sim
        try:
            size = check_size_message(msg, sim.config.max_container_size)
            check_fits(sim, *size)
        except ValueError as e:
            self._reject(str(e))
            return
        self.pending_size = size

    def _reject(self, reason: str) -> None:
        counts = self.node.counts
        counts["rejected_sizes"] += 1
        self.node.get_logger().warning(
            f"container_size rejected ({counts['rejected_sizes']} so far): {reason}; "
            f"walls unchanged at {size_text(self.node.sim.container_target)}",
            throttle_duration_sec=WARN_THROTTLE)

    # ---- container motion and poke ---------------------------------------------------------
    def _on_container_motion(self, msg: TwistStamped) -> None:
        node = self.node
        try:
            self.motion.on_twist(node.sim, msg, node.now(), node.frames.world)
        except ValueError as e:
            node.get_logger().warning(
                f"container_motion rejected ({self.motion.rejected} so far): {e}; motion "
                "unchanged", throttle_duration_sec=WARN_THROTTLE)

    def _on_poke(self, msg: PointStamped) -> None:
        node = self.node
        try:
            x, y = poke_point(node.sim, msg, node.frames.world)
            node.sim.set_interaction(x, y, self._poke_radius(),
                                     -node.settings.value("poke_strength"))
        except ValueError as e:
            node.get_logger().warning(f"poke rejected: {e}", throttle_duration_sec=WARN_THROTTLE)
            return
        self.poke_until = node.now() + node.settings.value("poke_timeout")

    def _poke_radius(self) -> float:
        """poke_radius, at most max_container_size (the largest reach the simulation takes)."""
        node = self.node
        radius, largest = node.settings.value("poke_radius"), node.sim.config.max_container_size
        if radius > largest:
            node.get_logger().warning(
                f"poke_radius {radius:g} m exceeds max_container_size {largest:g} m: poking "
                f"with {largest:g} m", throttle_duration_sec=WARN_THROTTLE)
        return min(radius, largest)


def size_text(size) -> str:
    return f"{size[0]:.3g} x {size[1]:.3g} m"


def _message_key(info):
    """What tells one received sample from another: its publisher (Kilted's message info names
    it; Jazzy's does not), its source timestamp and its sequence number. None if the middleware
    gives neither time nor number."""
    if not info:
        return None
    seq = info.get("publication_sequence_number")
    sent = info.get("source_timestamp")
    if seq is None or not sent:
        return None
    gid = info.get("publisher_gid") or {}
    return bytes(gid.get("data", b"")), sent, seq
