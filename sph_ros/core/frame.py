"""The container as a rigid frame moving in the simulation plane.

The liquid is simulated in the container's own frame (x along the floor, y up the left wall,
origin at the bottom-left corner), so the walls, their images and the neighbour search do not
know that the container moves. The motion enters as body accelerations, exact for a rigid
frame (Landau & Lifshitz, Mechanics, sec. 39):

    b(r, v) = R^T (g_world - A) - alpha x (r - r_p) - 2 omega x v - omega x (omega x (r - r_p))

with R = R(theta) the container's orientation in the world, r_p the pivot (the frame's reference
point, fixed in the container), A the pivot's world acceleration, omega and alpha the angular
velocity and acceleration. In the plane (z out of it, counter-clockwise positive):

    -alpha x d = alpha (d_y, -d_x),  -omega x (omega x d) = omega^2 d,  -2 omega x v = 2 omega (v_y, -v_x)

so b = b0 + K r + 2 omega (v_y, -v_x) with K = [[omega^2, alpha], [-alpha, omega^2]]: a uniform
part, a part linear in position and the Coriolis term (body_force.py evaluates it).

Kinematics: the pivot's world position X_p and velocity V_p, the angle theta and the angular
velocity omega. A command is a velocity twist (V*, omega*) with an acceleration bound for each
part; the frame reaches it along a straight line in velocity space at that constant
acceleration and then holds it. Within a step the accelerations are piecewise constant, and
advance() integrates the pose exactly (the ramp may end inside a step). The world pose of a
container point r is X = X_p + R(theta) (r - r_p). At construction the world frame is the
container frame (theta = 0, X_p = r_p).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .validation import is_finite_number


@dataclass(frozen=True)
class ContainerState:
    """The container's motion at one instant: world-frame vectors [m, m/s, m/s^2], angles
    counter-clockwise [rad, rad/s, rad/s^2]; position and velocity are the pivot's."""
    position: tuple
    angle: float
    velocity: tuple
    angular_velocity: float
    acceleration: tuple
    angular_acceleration: float
    pivot: tuple            # the reference point in container coordinates [m]


class ContainerFrame:
    """Pose, twist and the current command of the container (no particle data)."""

    def __init__(self, pivot):
        self.pivot = (float(pivot[0]), float(pivot[1]))
        self.position = self.pivot
        self.angle = 0.0
        self.velocity = (0.0, 0.0)
        self.angular_velocity = 0.0
        self.commanded_velocity = (0.0, 0.0)
        self.commanded_angular_velocity = 0.0
        self.linear_limit = 0.0       # |A| while ramping toward the commanded velocity [m/s^2]
        self.angular_limit = 0.0      # |alpha| while ramping [rad/s^2]

    # ---- state ------------------------------------------------------------------------------
    @property
    def acceleration(self):
        """The pivot's world acceleration now (right-continuous: the ramp's, until it ends)."""
        dvx = self.commanded_velocity[0] - self.velocity[0]
        dvy = self.commanded_velocity[1] - self.velocity[1]
        s = math.hypot(dvx, dvy)
        if s == 0.0 or self.linear_limit == 0.0:
            return (0.0, 0.0)
        return (self.linear_limit * dvx / s, self.linear_limit * dvy / s)

    @property
    def angular_acceleration(self) -> float:
        d = self.commanded_angular_velocity - self.angular_velocity
        if d == 0.0:
            return 0.0
        return math.copysign(self.angular_limit, d)

    @property
    def inertial(self) -> bool:
        """True when the container frame is the world frame up to a constant velocity (no tilt,
        no rotation, no acceleration): the body force is plain gravity along -y."""
        return (self.angle == 0.0 and self.angular_velocity == 0.0
                and self.commanded_angular_velocity == 0.0
                and self.commanded_velocity == self.velocity)

    def state(self) -> ContainerState:
        return ContainerState(self.position, self.angle, self.velocity, self.angular_velocity,
                              self.acceleration, self.angular_acceleration, self.pivot)

    def snapshot(self):
        return (self.position, self.angle, self.velocity, self.angular_velocity,
                self.commanded_velocity, self.commanded_angular_velocity, self.linear_limit,
                self.angular_limit, self.pivot)

    def restore(self, snap) -> None:
        (self.position, self.angle, self.velocity, self.angular_velocity, self.commanded_velocity,
         self.commanded_angular_velocity, self.linear_limit, self.angular_limit, self.pivot) = snap

    # ---- commands (validated by the caller) ----------------------------------------------------
    def command(self, velocity, angular_velocity, linear_limit, angular_limit) -> None:
        self.commanded_velocity = (float(velocity[0]), float(velocity[1]))
        self.commanded_angular_velocity = float(angular_velocity)
        self.linear_limit = float(linear_limit)
        self.angular_limit = float(angular_limit)

    def place(self, position=None, angle=None, velocity=None, angular_velocity=None,
              pivot=None) -> None:
        """Set the state outright (the liquid is carried along: its container-frame state is
        unchanged) and hold the new velocity. A new pivot keeps the rest of the motion: the
        pose and twist are re-expressed for it before the other arguments apply."""
        if pivot is not None:
            px, py = float(pivot[0]), float(pivot[1])
            dx, dy = self._rotate(px - self.pivot[0], py - self.pivot[1])
            w = self.angular_velocity
            self.position = (self.position[0] + dx, self.position[1] + dy)
            self.velocity = (self.velocity[0] - w * dy, self.velocity[1] + w * dx)
            self.pivot = (px, py)
        if position is not None:
            self.position = (float(position[0]), float(position[1]))
        if angle is not None:
            self.angle = float(angle)
        if velocity is not None:
            self.velocity = (float(velocity[0]), float(velocity[1]))
        if angular_velocity is not None:
            self.angular_velocity = float(angular_velocity)
        self.commanded_velocity = self.velocity
        self.commanded_angular_velocity = self.angular_velocity

    # ---- time integration ---------------------------------------------------------------------
    def advance(self, dt: float) -> None:
        """Integrate the pose over dt with the piecewise-constant accelerations of the command:
        the ramp's until the commanded velocity is reached (possibly inside the step), then
        none."""
        if dt <= 0.0:
            return
        (ax, ay) = self.acceleration
        vx, vy = self.velocity
        dvx = self.commanded_velocity[0] - vx
        dvy = self.commanded_velocity[1] - vy
        if ax != 0.0 or ay != 0.0:
            t_ramp = math.hypot(dvx, dvy) / self.linear_limit
            t1 = min(dt, t_ramp)
            reached = t_ramp <= dt
            nvx, nvy = (self.commanded_velocity if reached else (vx + ax * t1, vy + ay * t1))
            # ramp for t1, then coast at the new velocity for dt - t1
            px = self.position[0] + vx * t1 + 0.5 * ax * t1 * t1 + nvx * (dt - t1)
            py = self.position[1] + vy * t1 + 0.5 * ay * t1 * t1 + nvy * (dt - t1)
            self.velocity = (nvx, nvy)
        else:
            px = self.position[0] + vx * dt
            py = self.position[1] + vy * dt
        self.position = (px, py)

        al = self.angular_acceleration
        w = self.angular_velocity
        if al != 0.0:
            dw = self.commanded_angular_velocity - w
            t_ramp = abs(dw) / self.angular_limit
            t1 = min(dt, t_ramp)
            reached = t_ramp <= dt
            nw = self.commanded_angular_velocity if reached else w + al * t1
            self.angle += w * t1 + 0.5 * al * t1 * t1 + nw * (dt - t1)
            self.angular_velocity = nw
        else:
            self.angle += w * dt
        # keep the angle in (-pi, pi] so that a long spin does not lose precision
        if not -math.pi < self.angle <= math.pi:
            self.angle = math.remainder(self.angle, 2.0 * math.pi)
            if self.angle == -math.pi:
                self.angle = math.pi

    # ---- the body force in the container frame -------------------------------------------------
    def body_force(self, gravity: float):
        """(b0x, b0y, kxx, kxy, kyx, kyy, two_omega): b(r, v) = b0 + K r + two_omega (v_y, -v_x)
        in container coordinates, for world gravity (0, -gravity)."""
        ax, ay = self.acceleration
        al = self.angular_acceleration
        w = self.angular_velocity
        gx, gy = self._unrotate(-ax, -gravity - ay)
        w2 = w * w
        px, py = self.pivot
        kxx, kxy, kyx, kyy = w2, al, -al, w2
        b0x = gx - (kxx * px + kxy * py)
        b0y = gy - (kyx * px + kyy * py)
        return b0x, b0y, kxx, kxy, kyx, kyy, 2.0 * w

    # ---- container <-> world ------------------------------------------------------------------
    def _rotate(self, x, y):
        c, s = math.cos(self.angle), math.sin(self.angle)
        return c * x - s * y, s * x + c * y

    def _unrotate(self, x, y):
        c, s = math.cos(self.angle), math.sin(self.angle)
        return c * x + s * y, -s * x + c * y

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """World positions of container-frame points (n, 2)."""
        pts = np.asarray(points, dtype=np.float64)
        if self.angle == 0.0 and self.position == self.pivot:
            return pts.copy()          # the world frame itself: exact, not within round-off
        c, s = math.cos(self.angle), math.sin(self.angle)
        d = pts - np.asarray(self.pivot)
        out = np.empty_like(d)
        out[:, 0] = self.position[0] + c * d[:, 0] - s * d[:, 1]
        out[:, 1] = self.position[1] + s * d[:, 0] + c * d[:, 1]
        return out

    def velocities_to_world(self, points: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """World velocities of container-frame points moving at container-frame velocities:
        V_p + omega x R (r - r_p) + R v."""
        pts = np.asarray(points, dtype=np.float64)
        vel = np.asarray(velocities, dtype=np.float64)
        c, s = math.cos(self.angle), math.sin(self.angle)
        d = pts - np.asarray(self.pivot)
        rx = c * d[:, 0] - s * d[:, 1]
        ry = s * d[:, 0] + c * d[:, 1]
        w = self.angular_velocity
        out = np.empty_like(vel)
        out[:, 0] = self.velocity[0] - w * ry + c * vel[:, 0] - s * vel[:, 1]
        out[:, 1] = self.velocity[1] + w * rx + s * vel[:, 0] + c * vel[:, 1]
        return out


def check_command(velocity, angular_velocity, acceleration, angular_acceleration, config):
    """Validate a motion command against the config's bounds; returns the four values as
    floats ((vx, vy), w, a, alpha) or raises ValueError naming the argument, the allowed range
    and the SimConfig field that sets it."""
    try:
        vx, vy = velocity
    except (TypeError, ValueError):
        raise ValueError(f"container velocity must be a pair (vx, vy) in m/s, got {velocity!r}")
    vx, vy = _finite("container velocity x", vx, "m/s"), _finite("container velocity y", vy, "m/s")
    vmax = config.max_container_speed
    if math.hypot(vx, vy) > vmax:
        raise ValueError(f"container speed |({vx:g}, {vy:g})| = {math.hypot(vx, vy):.6g} m/s is "
                         f"not allowed: must be in [0, {vmax:g}] m/s "
                         "(SimConfig.max_container_speed)")
    w = _finite("container angular velocity", angular_velocity, "rad/s")
    wmax = config.max_container_angular_speed
    if abs(w) > wmax:
        raise ValueError(f"container angular velocity = {w!r} rad/s is not allowed: must be in "
                         f"[-{wmax:g}, {wmax:g}] rad/s (SimConfig.max_container_angular_speed)")
    a = _bound("container acceleration", acceleration, config.max_container_acceleration,
               "m/s^2", "max_container_acceleration")
    al = _bound("container angular acceleration", angular_acceleration,
                config.max_container_angular_acceleration, "rad/s^2",
                "max_container_angular_acceleration")
    return (vx, vy), w, a, al


def check_state(values: dict, current: ContainerState, size, config) -> dict:
    """The given (not None) values of a container state (position, angle, velocity,
    angular_velocity, pivot), checked: finite, the velocity twist within the config's bounds
    (what is not given kept from `current`), the pivot inside the container of `size`
    (W, H). Raises ValueError naming the value; returns them as given."""
    vals = {}
    for name, pair in (("position", True), ("angle", False), ("velocity", True),
                       ("angular_velocity", False), ("pivot", True)):
        v = values.get(name)
        if v is None:
            continue
        if not all(is_finite_number(x) for x in (_pair(name, v) if pair else (v,))):
            raise ValueError(f"container {name} = {v!r} must be finite")
        vals[name] = v
    velocity, angular_velocity = values.get("velocity"), values.get("angular_velocity")
    if velocity is not None or angular_velocity is not None:
        check_command(velocity if velocity is not None else current.velocity,
                      angular_velocity if angular_velocity is not None
                      else current.angular_velocity, None, None, config)
    pivot = values.get("pivot")
    if pivot is not None and not all(0.0 <= float(c) <= L for c, L in zip(pivot, size)):
        raise ValueError(f"container pivot = {pivot!r} m must lie in the container "
                         f"[0, {size[0]:g}] x [0, {size[1]:g}] m")
    return vals


def _pair(name, v):
    try:
        a, b = v
    except (TypeError, ValueError):
        raise ValueError(f"container {name} must be a pair of numbers, got {v!r}") from None
    return a, b


def _finite(name, v, unit):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(v)):
        raise ValueError(f"{name} = {v!r} {unit} must be a finite number")
    return float(v)


def _bound(name, v, top, unit, field):
    if v is None:
        return float(top)
    v = _finite(name, v, unit)
    if not 0.0 < v <= top:
        raise ValueError(f"{name} = {v!r} {unit} is not allowed: must be in (0, {top:g}] {unit} "
                         f"(SimConfig.{field})")
    return v
