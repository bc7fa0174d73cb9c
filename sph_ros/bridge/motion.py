"""The moving container on the wire: motion commands and pokes in, pose and wrench out.

ROS axes (REP 103, z up): the simulation plane is the x-z plane, the simulation's y is ROS z,
and its counter-clockwise angle (x toward y) is a rotation about -y in ROS. So a twist's
linear.x, linear.z drive the pivot's velocity (vx, vy) and angular.y = -omega; a pose's
orientation is the rotation by -theta about y; a wrench's force (x, z) is the simulation's
(F_x, F_y) and its torque.y = -tau.

Frames: `frame_id` (the world) for twists, pokes, the container's pose and outline, and by
default the cloud; the container's frame (`container_frame_id` after `frame_prefix`,
bridge/transforms.py) for the wrench (and for the cloud if asked): origin at the pivot, x along
the floor, z up the left wall.

Commands stream: each valid twist becomes the commanded velocity, reached over the time between
its stamp and the previous message's (the acceleration is the velocity change over that time,
at most max_container_acceleration / max_container_angular_acceleration); without a previous
message, or with a stamp that does not advance, at the largest allowed acceleration. The
velocity is held until the next message; after motion_timeout without one the container ramps
to rest at motion_stop_acceleration. The timeout is counted on the node's simulated timeline
(bridge/clock.py), as a controller running on /clock counts its own command period: a pause
stops it, and at a real-time factor below one a stream sent at its rate in simulated time is
not taken for a stale one.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import (Point32, PolygonStamped, PoseStamped, Quaternion,
                               TwistStamped, WrenchStamped)

from sph_ros.bridge.clock import stamp_seconds


def check_frame(header, frame_id: str | None, what: str) -> None:
    """ValueError if the message names a frame other than `frame_id` (an empty name is taken to
    mean frame_id; None accepts any)."""
    if frame_id is not None and header.frame_id and header.frame_id != frame_id:
        raise ValueError(f"{what} in frame {header.frame_id!r}, expected frame_id {frame_id!r} "
                         "(no transforms are applied)")


def twist_from_message(msg: TwistStamped, config,
                       frame_id: str | None = None) -> tuple[tuple[float, float], float]:
    """((vx, vy), omega) in simulation axes, or ValueError why not (a value that is not finite,
    a speed beyond the SimConfig bounds, another frame than frame_id). Out-of-plane components
    are ignored."""
    check_frame(msg.header, frame_id, "twist")
    t = msg.twist
    values = {"linear.x": t.linear.x, "linear.y": t.linear.y, "linear.z": t.linear.z,
              "angular.x": t.angular.x, "angular.y": t.angular.y, "angular.z": t.angular.z}
    for name, v in values.items():
        if not math.isfinite(v):
            raise ValueError(f"twist {name} = {v!r} is not a finite number")
    v = (float(t.linear.x), float(t.linear.z))
    w = -float(t.angular.y)
    if math.hypot(*v) > config.max_container_speed:
        raise ValueError(f"speed {math.hypot(*v):.4g} m/s exceeds max_container_speed "
                         f"{config.max_container_speed:g} m/s")
    if abs(w) > config.max_container_angular_speed:
        raise ValueError(f"angular.y {t.angular.y:g} rad/s exceeds max_container_angular_speed "
                         f"{config.max_container_angular_speed:g} rad/s")
    return v, w


class TwistStream:
    """A stream of twist commands to one target (the container, a driven body), as the module's
    docstring describes it: each accepted twist is reached over the time since the last one's
    stamp, and after a timeout without one the target ramps to rest. No ROS calls here."""

    def __init__(self):
        self.last_stamp = None        # stamp [s] of the last accepted twist
        self.last_twist = None        # ((vx, vy), w) of the last accepted twist
        self.last_arrival = None      # simulated time [s] when it arrived
        self.stopping = False
        self.accepted = 0
        self.rejected = 0

    def accept(self, v, w, stamp: float, now: float, a: float, al: float, command,
               current=None) -> None:
        """Command ((vx, vy), w) with `command(v, w, acceleration, angular_acceleration)`, at
        most `a` and `al`: the change from the last twist (or from `current`, the target's
        twist now) over the time between the stamps where that is less."""
        if self.last_stamp is not None and stamp > self.last_stamp:
            gap = stamp - self.last_stamp
            (pvx, pvy), pw = self.last_twist if current is None else current
            a = min(a, math.hypot(v[0] - pvx, v[1] - pvy) / gap) or a
            al = min(al, abs(w - pw) / gap) or al
        command(v, w, a, al)
        self.last_stamp, self.last_twist, self.last_arrival = stamp, (v, w), now
        self.stopping = False
        self.accepted += 1

    def stale(self, now: float, timeout: float) -> bool:
        """Whether no twist came for `timeout` seconds and the ramp to rest has not begun; if
        so it begins now (the caller commands it)."""
        if self.stopping or self.last_arrival is None or now - self.last_arrival <= timeout:
            return False
        self.stopping = True
        self.last_twist = ((0.0, 0.0), 0.0)
        return True


class MotionCommands(TwistStream):
    """Turns a stream of twists into the simulation's container motion commands."""

    def on_twist(self, sim, msg: TwistStamped, now: float, frame_id: str | None = None) -> None:
        """Command the simulation with a twist; ValueError (nothing changed) if it is malformed."""
        try:
            v, w = twist_from_message(msg, sim.config, frame_id)
        except ValueError:
            self.rejected += 1
            raise
        cfg = sim.config

        def command(v, w, a, al):
            sim.set_container_motion(v, w, acceleration=a, angular_acceleration=al)
        self.accept(v, w, stamp_seconds(msg.header.stamp), now, cfg.max_container_acceleration,
                    cfg.max_container_angular_acceleration, command)

    def check_stale(self, sim, now: float, timeout: float, stop_acceleration: float) -> bool:
        """Ramp to rest once no twist came for `timeout` seconds; True when it starts to."""
        if not self.stale(now, timeout):
            return False
        cfg = sim.config
        sim.set_container_motion((0.0, 0.0), 0.0,
                                 acceleration=min(stop_acceleration,
                                                  cfg.max_container_acceleration),
                                 angular_acceleration=min(stop_acceleration,
                                                          cfg.max_container_angular_acceleration))
        return True


def orientation(theta: float) -> Quaternion:
    """The simulation's counter-clockwise angle theta as a rotation by -theta about ROS y."""
    return Quaternion(x=0.0, y=math.sin(-0.5 * theta), z=0.0, w=math.cos(-0.5 * theta))


def pose_message(header, sim) -> PoseStamped:
    """The container frame (origin at the pivot) in the world."""
    s = sim.container_state
    msg = PoseStamped(header=header)
    msg.pose.position.x = float(s.position[0])
    msg.pose.position.z = float(s.position[1])
    msg.pose.orientation = orientation(s.angle)
    return msg


def world_polygon(header, sim) -> PolygonStamped:
    """The walls' corners in the world, in the x-z plane."""
    W, H = sim.container
    corners = sim.to_world(np.array([[0.0, 0.0], [W, 0.0], [W, H], [0.0, H]]))
    msg = PolygonStamped(header=header)
    msg.polygon.points = [Point32(x=float(x), y=0.0, z=float(z)) for x, z in corners]
    return msg


def wrench_message(header, values: dict, depth: float) -> WrenchStamped:
    """The liquid's load on the container (diagnostics' wall_force_x/_y, wall_torque) in the
    container frame, per `depth` metres of container. Raises ValueError if not finite."""
    fx, fy, tau = (depth * values[k] for k in ("wall_force_x", "wall_force_y", "wall_torque"))
    if not all(math.isfinite(v) for v in (fx, fy, tau)):
        raise ValueError("wall wrench is not finite; not published")
    msg = WrenchStamped(header=header)
    msg.wrench.force.x = float(fx)
    msg.wrench.force.z = float(fy)
    msg.wrench.torque.y = float(-tau)
    return msg


def cloud_arrays(sim, frame: str):
    """(positions, velocities) of the particles in the world or the container frame."""
    pos, vel = sim.positions, sim.velocities
    if frame == "container":
        return pos - np.asarray(sim.container_state.pivot), vel
    return sim.to_world(pos), sim.frame.velocities_to_world(pos, vel)


def poke_point(sim, msg, frame_id: str | None = None) -> tuple[float, float]:
    """The poke's world point (x, z of a PointStamped) in container coordinates, or ValueError
    (not finite, or another frame than frame_id)."""
    check_frame(msg.header, frame_id, "poke")
    p = msg.point
    if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
        raise ValueError(f"poke point ({p.x!r}, {p.y!r}, {p.z!r}) is not finite")
    s = sim.container_state
    c, sn = math.cos(s.angle), math.sin(s.angle)
    dx, dy = p.x - s.position[0], p.z - s.position[1]
    return (s.pivot[0] + c * dx + sn * dy, s.pivot[1] - sn * dx + c * dy)
