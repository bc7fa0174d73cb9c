"""The rigid bodies on the wire: twist commands in, pose, wrench, transforms and markers out.

Axes as for the container (bridge/motion.py, REP 103): the simulation plane is ROS x-z, its
counter-clockwise angle is a rotation about -y. Frames:

- body/NAME/cmd (TwistStamped): the velocity of a driven body's centroid relative to the
  container and its angular velocity, in the container's frame (container_frame_id after
  frame_prefix; an empty frame_id is taken to mean it): linear.x, linear.z and angular.y. As
  container_motion takes its twist in the one frame its target moves in (the world) and
  applies no transform, a body takes its twist in the frame it moves in. Out-of-plane
  components are ignored. It streams as container_motion does (TwistStream): each twist is
  reached over the time since the previous one's stamp, at most at the body's
  max_acceleration, and after motion_timeout without one the body ramps to rest. The change
  to reach is the one from the body's twist now, not from the previous command, so that a body
  still short of the last command (a stream that starts at speed) catches up within one gap
  instead of crawling at the small change between two commands.
- body/NAME/pose (PoseStamped): the body's frame in the container's frame: origin at the
  centroid, axes turning with the body.
- body/NAME/wrench (WrenchStamped): the liquid's force on the body in the body's frame and its
  torque about the centroid (a force-torque sensor at the body's origin), per `depth` metres.
- TF: container frame -> the body's frame, named through bridge/transforms.body_frame.
- body_markers (visualization_msgs/MarkerArray): each body's outline as a line strip in the
  world frame, coloured by kind as in the recording, for RViz.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point, PoseStamped, TransformStamped, TwistStamped, WrenchStamped
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from sph_ros.bridge.clock import stamp_seconds
from sph_ros.bridge.motion import TwistStream, orientation
from sph_ros.bridge.rerun_log import BODY_COLOURS   # the recording's colours by kind

MARKER_NAMESPACE = "bodies"


def body_twist(msg: TwistStamped, name: str, kind: str,
               frame_id: str) -> tuple[tuple[float, float], float]:
    """((vx, vy), omega) in simulation axes from a twist to body `name`, or ValueError why
    not: another frame than `frame_id` (the container's), a value that is not finite, a body
    that is not driven. The body's own bounds are the core's to check (set_body_motion)."""
    frame = msg.header.frame_id
    if frame and frame != frame_id:
        raise ValueError(f"twist in frame {frame!r}, expected the container's frame "
                         f"{frame_id!r} (a body moves in it; no transforms are applied)")
    t = msg.twist
    for part, vec in (("linear", t.linear), ("angular", t.angular)):
        for axis in "xyz":
            v = getattr(vec, axis)
            if not math.isfinite(v):
                raise ValueError(f"twist {part}.{axis} = {v!r} is not a finite number")
    if kind != "driven":
        raise ValueError(f"body {name!r} is {kind}: only a driven body takes a twist")
    return (float(t.linear.x), float(t.linear.z)), -float(t.angular.y)


class BodyCommands(TwistStream):
    """The twist stream of one driven body, turned into the simulation's commands."""

    def __init__(self, name: str):
        super().__init__()
        self.name = name

    def on_twist(self, sim, msg: TwistStamped, now: float, frame_id: str) -> None:
        """Command the body with a twist; ValueError (nothing changed) if it is refused, by
        body_twist or by the body's bounds."""
        name = self.name
        try:
            spec = sim.body_spec(name)
            v, w = body_twist(msg, name, spec.kind, frame_id)
            st = sim.body_state(name)
            self.accept(v, w, stamp_seconds(msg.header.stamp), now, spec.max_acceleration,
                        spec.max_angular_acceleration, self._command(sim),
                        current=(st.velocity, st.angular_velocity))
        except ValueError:
            self.rejected += 1
            raise

    def _command(self, sim):
        def command(v, w, a, al):
            sim.set_body_motion(self.name, v, w, acceleration=a, angular_acceleration=al)
        return command

    def check_stale(self, sim, now: float, timeout: float, stop_acceleration: float) -> bool:
        """Ramp to rest once no twist came for `timeout` seconds; True when it starts to."""
        if not self.stale(now, timeout):
            return False
        spec = sim.body_spec(self.name)
        self._command(sim)((0.0, 0.0), 0.0, min(stop_acceleration, spec.max_acceleration),
                           min(stop_acceleration, spec.max_angular_acceleration))
        return True


def _in_container_frame(sim, name: str):
    """(x, z, angle) of the body in the container's frame (origin at the pivot)."""
    st = sim.body_state(name)
    px, py = sim.container_state.pivot
    return st.position[0] - px, st.position[1] - py, st.angle


def pose_message(header, sim, name: str) -> PoseStamped:
    """The body's frame in the container's (header.frame_id)."""
    x, z, angle = _in_container_frame(sim, name)
    msg = PoseStamped(header=header)
    msg.pose.position.x, msg.pose.position.z = float(x), float(z)
    msg.pose.orientation = orientation(angle)
    return msg


def transform(header, child_frame_id: str, sim, name: str) -> TransformStamped:
    """The container's frame (header.frame_id) -> the body's frame."""
    x, z, angle = _in_container_frame(sim, name)
    t = TransformStamped(header=header, child_frame_id=child_frame_id)
    t.transform.translation.x, t.transform.translation.z = float(x), float(z)
    t.transform.rotation = orientation(angle)
    return t


def wrench_message(header, sim, name: str, depth: float) -> WrenchStamped:
    """The liquid's mean force and torque on the body over the last frame, in the body's frame
    (header.frame_id), per `depth` metres; ValueError if not finite."""
    st = sim.body_state(name)
    c, s = math.cos(st.angle), math.sin(st.angle)
    fx, fy = st.force
    f_body = (c * fx + s * fy, -s * fx + c * fy)
    values = (depth * f_body[0], depth * f_body[1], depth * st.torque)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"body {name!r}: wrench is not finite; not published")
    msg = WrenchStamped(header=header)
    msg.wrench.force.x, msg.wrench.force.z = float(values[0]), float(values[1])
    msg.wrench.torque.y = float(-values[2])
    return msg


def markers(header, sim, width: float) -> MarkerArray:
    """Each body's outline in the world (header.frame_id) as a LINE_STRIP `width` m wide, id
    its index among sim.bodies, coloured by kind; a DELETEALL first, so that a body gone
    with a rebuild leaves no marker behind."""
    out = [Marker(header=header, ns=MARKER_NAMESPACE, action=Marker.DELETEALL)]
    for k, name in enumerate(sim.bodies):
        outline = sim.to_world(np.asarray(sim.body_outline(name)))
        m = Marker(header=header, ns=MARKER_NAMESPACE, id=k, type=Marker.LINE_STRIP,
                   action=Marker.ADD, frame_locked=False)
        m.scale.x = float(width)
        m.pose.orientation.w = 1.0
        r, g, b = (c / 255.0 for c in BODY_COLOURS[sim.body_spec(name).kind])
        m.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        m.points = [Point(x=float(x), y=0.0, z=float(z)) for x, z in outline]
        out.append(m)
    return MarkerArray(markers=out)
