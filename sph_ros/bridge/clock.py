"""Simulated time on the wire: the node's timeline, message stamps and /clock.

A simulation's own clock (`Simulation.time`) starts at 0 in every scene it builds. The node's
timeline does not restart: a rebuild (~/reset, or after a divergence) continues it one frame
after the last state of the simulation it replaces, so the stamps and /clock only move forward
and no two states share a stamp (TF refuses a second transform at the same time). Every message
the node publishes is stamped with the simulated time of the state it carries, in whole
nanoseconds; /clock carries the same time, so nodes with use_sim_time run on the liquid's clock.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

NS_PER_S = 1_000_000_000


def time_message(seconds: float) -> Time:
    """builtin_interfaces/Time of `seconds` >= 0, rounded to the nearest nanosecond."""
    sec, nanosec = divmod(int(round(seconds * 1e9)), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def stamp_seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def clock_message(seconds: float) -> Clock:
    return Clock(clock=time_message(seconds))


class Timeline:
    """Simulated seconds since the node started, across rebuilds."""

    def __init__(self):
        self.scene_start = 0.0   # where the current simulation's t = 0 lies on the timeline

    def now(self, sim) -> float:
        """The timeline's time of the simulation's current state."""
        return self.scene_start + sim.time

    def rebuilt(self, replaced, frame_step: float) -> float:
        """A new simulation replaces `replaced`: it starts one frame after the replaced one's
        last state. Returns how far the timeline moved on (what rerun's timeline adds too)."""
        moved = replaced.time + frame_step
        self.scene_start += moved
        return moved
