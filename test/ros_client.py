"""A test's own ROS node in its own context (its own domain id), spun by hand: the client side
of the process tests, which add their publishers and subscriptions to it."""
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


class RosClient:
    SPIN_PERIOD = 0.05      # [s] spin_until's wait for work between its checks of `done`

    def __init__(self, domain_id, name, **node_options):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context, **node_options)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds, every=None, rate=20.0):
        """Spin for `seconds`, calling `every` at `rate` Hz (a robot's command stream)."""
        end = time.monotonic() + seconds
        due = time.monotonic()
        while time.monotonic() < end:
            if every and time.monotonic() >= due:
                every()
                due += 1.0 / rate
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=self.SPIN_PERIOD)
        return done()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
