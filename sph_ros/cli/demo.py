"""sph_demo: the whole product in one command.

Runs the sph_sim node (default scene) for about ten simulated seconds while a scripted
sequence of container sizes is published on `container_size` (or, with --motion tray, the
container is carried left and right and tilted through `container_motion`; with --bodies, a
fixed obstacle and a paddle join the floating box of a wide tank, and the paddle is driven back
and forth through `body/paddle/cmd`), records everything to sph_demo.rrd, then prints a summary
and how to open the recording.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

from geometry_msgs.msg import TwistStamped, Vector3
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

from sph_ros.bridge import compat, qos
from sph_ros.bridge.parameters import SPECS
from sph_ros.cli.motion import twist_at
from sph_ros.options import ToolParser, positive, writable_file
from sph_ros.cli.rostools import parse_options
from sph_ros.core import SCENES, SimConfig
from sph_ros.core.body_checks import min_thickness
from sph_ros.core.config import SOLVERS
from sph_ros.node import SphSim, StartupError
from sph_ros.node.command import interrupted

# (fraction of the run, width and height as fractions of the initial container)
SCRIPT = (
    (0.15, 0.60, 1.00),   # squeeze the breaking wave against the left wall
    (0.35, 0.60, 0.75),   # lower the lid as well
    (0.55, 1.00, 0.60),   # wide and low: the liquid spreads out
    (0.75, 0.45, 1.00),   # narrow and tall: the column rises
    (0.90, 1.00, 1.00),   # back to the start
)
MIN_FILL = 1.3   # keep each scripted size this many times the liquid's area (the node refuses less)
# --motion tray: carried by this fraction of the container width either way and tilted by this
# angle [rad] either way, both with this period [s]
TRAY_CARRY, TRAY_TILT, TRAY_PERIOD = 0.1, 0.1, 2.0
# --bodies: the floating box's tank made this wide [m], an obstacle on its floor to the left and
# a paddle to the right, carried PADDLE_STROKE either way about its start with this period [s].
# Bodies do not collide with each other, so the obstacle and the paddle stay below the box's
# draft (its bottom at 0.5 m; tilted by 0.2 rad, its lowest corner at 0.46 m) wherever it drifts.
BODIES_WIDTH, PADDLE_STROKE, PADDLE_PERIOD = 3.0, 0.3, 3.0


def build_parser() -> argparse.ArgumentParser:
    p = ToolParser(prog="sph_demo", description=__doc__,
                   formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=positive, default=10.0, metavar="SECONDS",
                   help="simulated seconds to run, > 0 (default: 10)")
    p.add_argument("--output", type=writable_file, default="sph_demo.rrd", metavar="FILE",
                   help="rerun recording to write (default: sph_demo.rrd)")
    p.add_argument("--scene", default=None, choices=sorted(SCENES),
                   help="initial scene (default: dam_break; floating_box with --bodies)")
    p.add_argument("--dx", type=_spec_value("dx"), default=None, metavar="METRES",
                   help=f"particle spacing, {SPECS['dx'].describe_range()} (default: "
                        f"{SPECS['dx'].default:g}, the node's)")
    p.add_argument("--solver", default=None, choices=SOLVERS,
                   help=f"pressure solver (default: {SPECS['solver'].default}, the node's)")
    p.add_argument("--motion", default="resize", choices=("resize", "tray"),
                   help="resize: scripted container sizes; tray: the container carried left "
                        "and right and tilted, the wall wrench plotted (try --scene tank) "
                        "(default: resize)")
    p.add_argument("--bodies", action="store_true",
                   help="rigid bodies of all three kinds: a fixed obstacle, a paddle driven "
                        "over ROS by the demo and the scene's floating box (the container "
                        "stays as it is)")
    return p


def _spec_value(name: str):
    """An option typed and checked like the node's parameter `name`."""
    spec = SPECS[name]

    def parse(text: str):
        try:
            value = type(spec.default)(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        reason = spec.check(value)
        if reason:
            raise argparse.ArgumentTypeError(reason)
        return value
    return parse


def scripted_sizes(initial, liquid_area: float, duration: float):
    """[(simulated time, width, height)] from SCRIPT, each tall enough to hold the liquid."""
    W0, H0 = initial
    out = []
    for frac, fw, fh in SCRIPT:
        w, h = fw * W0, fh * H0
        h = max(h, MIN_FILL * liquid_area / w)
        out.append((frac * duration, w, h))
    return out


class DemoScript(Node):
    """Publishes each scripted size once the simulation's clock passes its time. The clock is
    passed in (a callable returning simulated seconds), so this works against any source."""

    def __init__(self, sizes, sim_time, **node_kwargs):
        super().__init__("sph_demo_script", **node_kwargs)
        self.sizes = list(sizes)
        self.sim_time = sim_time
        self.size_pub = self.create_publisher(Vector3, "container_size", qos.SIZE_LATCHED)
        self.script_timer = self.create_timer(0.02, self._on_script_timer)
        self.sent = []

    def _on_script_timer(self) -> None:
        while self.sizes and self.sim_time() >= self.sizes[0][0]:
            t, w, h = self.sizes.pop(0)
            self.size_pub.publish(Vector3(x=w, y=h))
            self.sent.append((t, w, h))
            print(f"  t = {t:5.2f} s: container -> {w:.2f} x {h:.2f} m", flush=True)


def body_parameters(dx: float) -> list[Parameter]:
    """The obstacle and the paddle of --bodies (ROS parameters, poses in the container frame:
    x from the floor's centre), the paddle, under the surface, as thin as dx allows and at
    least 0.1 m."""
    paddle = max(0.1, 1.05 * min_thickness(SimConfig(dx=dx)))
    return [Parameter("container_width", value=BODIES_WIDTH),
            Parameter("bodies", value=["obstacle", "paddle"]),
            Parameter("body.obstacle.size", value=[0.25, 0.3]),
            Parameter("body.obstacle.pose", value=[-0.9, 0.15, 0.0]),
            Parameter("body.paddle.kind", value="driven"),
            Parameter("body.paddle.size", value=[paddle, 0.28]),
            Parameter("body.paddle.pose", value=[0.9, 0.26, 0.0])]


class PaddleScript(Node):
    """Streams the paddle's twist on `body/paddle/cmd` at 20 Hz, timed by the simulation's
    clock: x(t) = x0 + PADDLE_STROKE sin(w t), in the container's frame."""

    def __init__(self, frame_id: str, sim_time, **node_kwargs):
        super().__init__("sph_demo_paddle", **node_kwargs)
        self.frame_id = frame_id
        self.sim_time = sim_time
        self.twist_pub = self.create_publisher(TwistStamped, "body/paddle/cmd", 10)
        self.script_timer = self.create_timer(0.05, self._on_script_timer)
        self.sent = []

    def _on_script_timer(self) -> None:
        w = 2.0 * math.pi / PADDLE_PERIOD
        msg = TwistStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.frame_id
        msg.twist.linear.x = PADDLE_STROKE * w * math.cos(w * self.sim_time())
        self.twist_pub.publish(msg)
        self.sent.append((self.sim_time(), msg.twist.linear.x))


class TrayScript(Node):
    """Streams the tray's twist on `container_motion` at 20 Hz, timed by the simulation's clock:
    x(t) = A sin(w t), theta(t) = ANGLE sin(w t) (sph_motion's twist_at)."""

    def __init__(self, width: float, sim_time, **node_kwargs):
        super().__init__("sph_demo_tray", **node_kwargs)
        self.shape = argparse.Namespace(vx=0.0, vz=0.0, wy=0.0, carry=TRAY_CARRY * width,
                                        tilt=TRAY_TILT, period=TRAY_PERIOD)
        self.sim_time = sim_time
        self.twist_pub = self.create_publisher(TwistStamped, "container_motion", 10)
        self.script_timer = self.create_timer(0.05, self._on_script_timer)
        self.sent = []

    def _on_script_timer(self) -> None:
        msg = TwistStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        vx, vz, wy = twist_at(self.shape, self.sim_time())
        msg.twist.linear.x, msg.twist.linear.z, msg.twist.angular.y = vx, vz, wy
        self.twist_pub.publish(msg)
        self.sent.append((self.sim_time(), vx, wy))


def run(sim_node: SphSim, executor, duration: float) -> float:
    """Spin until `duration` simulated seconds, or until a signal (SIGTERM) shuts ROS down;
    returns the wall seconds taken."""
    began = last_report = time.monotonic()
    while sim_node.sim.time < duration:
        try:
            executor.spin_once(timeout_sec=0.05)
        except (_rclpy.RCLError, RuntimeError, ExternalShutdownException):
            # the executor fails to wait (RCLError) or to take once the context is shut
            # down, as in sph_node's main(); that ends the run, it is no error
            if sim_node.context.ok():
                raise
            print(f"  stopped by a signal at {sim_node.sim.time:.2f} / {duration:g} simulated s",
                  flush=True)
            break
        now = time.monotonic()
        if now - last_report >= 2.0:
            last_report = now
            t = sim_node.sim.time
            rate = t / (now - began)
            eta = (duration - t) / rate if rate > 0 else float("nan")
            W, H = sim_node.sim.container
            print(f"  simulated {t:5.2f} / {duration:g} s  ({rate:.2f}x real time, about "
                  f"{eta:.0f} s to go), walls {W:.2f} x {H:.2f} m", flush=True)
    return time.monotonic() - began


def summary(sim_node: SphSim, script, wall: float, output: str) -> str:
    sim, d = sim_node.sim, sim_node.sim.diagnostics()
    counts, stats = sim_node.counts, sim_node.pacer.stats()
    size = os.path.getsize(output) / 1e6 if os.path.exists(output) else 0.0
    if isinstance(script, DemoScript):
        what = (f"  container sizes sent {len(script.sent)}, applied {counts['resizes']}, "
                f"refused {counts['rejected_sizes']}; divergences {counts['divergences']}")
    elif isinstance(script, TrayScript):
        what = (f"  twists sent {len(script.sent)}, accepted {sim_node.motion.accepted}; "
                f"container at x = {d['container_x']:.2f} m, angle "
                f"{d['container_angle']:.3f} rad; wall force ({d['wall_force_x']:.0f}, "
                f"{d['wall_force_y']:.0f}) N/m; divergences {counts['divergences']}")
    else:
        what = (f"  paddle twists sent {len(script.sent)}, accepted "
                f"{sim_node.body_topics.streams['paddle'].accepted}, refused "
                f"{counts['rejected_body_cmds']}; divergences {counts['divergences']}\n"
                + "\n".join(_body_line(sim, name) for name in sim.bodies))
    return "\n".join([
        "",
        f"sph_demo: {sim.scene}, {sim.n} particles, dx = {sim.dx:g} m, {sim.config.solver}",
        f"  simulated {sim.time:.2f} s in {wall:.1f} s of wall time "
        f"({sim.time / wall:.2f}x real time), {stats['frames']} frames, "
        f"{d['steps']} sub-steps",
        what,
        f"  final walls {d['container_width']:.2f} x {d['container_height']:.2f} m, max "
        f"compression {100 * d['density_error_max']:.2f} %, kinetic energy "
        f"{d['kinetic_energy']:.1f} J/m",
        f"  recording: {output} ({size:.1f} MB)",
        "",
        f"open it with:  rerun {output}",
    ])


def _body_line(sim, name: str) -> str:
    """A body's kind, pose in the container frame (x from the pivot, z up, turned about y as
    in body/NAME/pose) and the liquid's mean force on it over the last frame."""
    st = sim.body_state(name)
    px, pz = sim.container_state.pivot
    return (f"  {name} ({st.kind}): at x = {st.position[0] - px:.3f} m, z = "
            f"{st.position[1] - pz:.3f} m, turned {0.0 - st.angle:.3f} rad about y; the "
            f"liquid's force ({st.force[0]:.0f}, {st.force[1]:.0f}) N/m")


def main(args=None) -> int:
    opts = parse_options(build_parser(), args)
    overrides = [Parameter("rerun", value=f"save:{opts.output}")]
    if opts.bodies:
        overrides += body_parameters(opts.dx or SPECS["dx"].default)
    opts.scene = opts.scene or ("floating_box" if opts.bodies else "dam_break")
    overrides.append(Parameter("scene", value=opts.scene))
    if opts.dx is not None:
        overrides.append(Parameter("dx", value=opts.dx))
    if opts.solver is not None:
        overrides.append(Parameter("solver", value=opts.solver))
    try:
        with compat.initialised(args):
            print(f"sph_demo: starting the node ({opts.scene}); the first run compiles the "
                  "solver, which takes a while ...", flush=True)
            try:
                sim_node = SphSim(parameter_overrides=overrides)
            except StartupError as e:
                print(f"sph_demo: error: {e}", file=sys.stderr)
                return 2
            with compat.destroyed(sim_node):
                sim = sim_node.sim
                if opts.bodies:
                    script_node = PaddleScript(sim_node.frames.container,
                                               lambda: sim_node.sim.time)
                elif opts.motion == "tray":
                    script_node = TrayScript(sim.container[0], lambda: sim_node.sim.time)
                else:
                    script_node = DemoScript(scripted_sizes(sim.container, sim.n * sim.dx ** 2,
                                                            opts.duration),
                                             lambda: sim_node.sim.time)
                with compat.destroyed(script_node) as script, \
                        compat.executor(sim_node, script) as executor:
                    print(f"running {opts.duration:g} simulated seconds, recording to "
                          f"{opts.output} (a slow machine runs behind real time and the node "
                          "says so; the recording's timeline is simulated time either way)",
                          flush=True)
                    wall = run(sim_node, executor, opts.duration)
            # leaving the `with` destroyed the node, which finalised the recording
            print(summary(sim_node, script, wall, opts.output))
    except (KeyboardInterrupt, ExternalShutdownException, SystemError) as e:
        if isinstance(e, SystemError) and not interrupted(e):   # a Ctrl-C inside numba
            raise
        print(f"\ninterrupted; the recording so far is in {opts.output}")
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
