"""The rclpy API this package uses, the same on every ROS 2 release it runs on.

Written for Jazzy's rclpy (7.1), the current LTS, and Kilted's (9.1); where Humble's names cost
nothing they are used too. Kilted's `with rclpy.init()`, `with node` and `with executor` are
missing from Jazzy, so set-up and tear-down go through the context managers here; the event
callbacks live in `rclpy.event_handler` from Iron on and in `rclpy.qos_event` before.
"""
from __future__ import annotations

import contextlib

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor

try:
    from rclpy.event_handler import SubscriptionEventCallbacks
except ImportError:   # Humble
    from rclpy.qos_event import SubscriptionEventCallbacks

__all__ = ["SubscriptionEventCallbacks", "initialised", "destroyed", "executor", "steady_clock"]


@contextlib.contextmanager
def initialised(args=None, **init_kwargs):
    """rclpy.init(args), shut down again on leaving (unless a signal already did)."""
    rclpy.init(args=args, **init_kwargs)
    try:
        yield
    finally:
        rclpy.try_shutdown(context=init_kwargs.get("context"))


@contextlib.contextmanager
def destroyed(node):
    """The node, destroyed on leaving."""
    try:
        yield node
    finally:
        node.destroy_node()


@contextlib.contextmanager
def executor(*nodes, **executor_kwargs):
    """A single-threaded executor with `nodes` added, shut down on leaving."""
    ex = SingleThreadedExecutor(**executor_kwargs)
    try:
        for node in nodes:
            ex.add_node(node)
        yield ex
    finally:
        ex.shutdown()


def steady_clock() -> Clock:
    """A clock that never follows /clock: for the node's own timers, which must run whether or
    not use_sim_time is set (the node is the one that publishes /clock)."""
    return Clock(clock_type=ClockType.STEADY_TIME)
