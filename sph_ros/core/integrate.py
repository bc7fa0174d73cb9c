"""Time-integration passes: kicks, drift with the wall clamp, and external accelerations.

Each returns cheap reductions (sums propagate NaN/inf, maxima feed the time step) so that the
divergence guard costs no extra pass over the particles.
"""
from __future__ import annotations

import math

from numba import njit

from .numba_config import JIT


@njit(**JIT)
def kick(vel, acc, dt):
    """v += dt a. Returns (max |v|^2, sum |v|^2)."""
    vmax2 = 0.0
    vsum2 = 0.0
    for i in range(vel.shape[0]):
        vel[i, 0] += dt * acc[i, 0]
        vel[i, 1] += dt * acc[i, 1]
        v2 = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        vmax2 = max(vmax2, v2)
        vsum2 += v2
    return vmax2, vsum2


@njit(**JIT)
def drift_and_clamp(pos, vel, dt, W, H, vW, vH):
    """x += dt v, then keep every particle in [0,W]x[0,H]: a particle found outside is put on the
    wall and loses the velocity component that carries it further out (relative to the wall's
    own velocity). Returns (number corrected, sum of coordinates for the finiteness check)."""
    corrected = 0
    total = 0.0
    for i in range(pos.shape[0]):
        x = pos[i, 0] + dt * vel[i, 0]
        y = pos[i, 1] + dt * vel[i, 1]
        hit = 0
        if x < 0.0:
            x = 0.0
            vel[i, 0] = max(vel[i, 0], 0.0)
            hit = 1
        elif x > W:
            x = W
            vel[i, 0] = min(vel[i, 0], vW)
            hit = 1
        if y < 0.0:
            y = 0.0
            vel[i, 1] = max(vel[i, 1], 0.0)
            hit = 1
        elif y > H:
            y = H
            vel[i, 1] = min(vel[i, 1], vH)
            hit = 1
        pos[i, 0] = x
        pos[i, 1] = y
        corrected += hit
        total += x + y
    return corrected, total


@njit(**JIT)
def set_gravity(acc, g):
    for i in range(acc.shape[0]):
        acc[i, 0] = 0.0
        acc[i, 1] = -g


@njit(**JIT)
def point_interaction(pos, cx, cy, radius, strength, acc):
    """Attract (strength > 0) or repel (< 0) within `radius` of (cx, cy), like a mouse drag:
    a = strength (1 - r/radius) toward the point [m/s^2]."""
    for i in range(pos.shape[0]):
        dx = cx - pos[i, 0]
        dy = cy - pos[i, 1]
        r = math.sqrt(dx * dx + dy * dy)
        if 0.0 < r < radius:
            f = strength * (1.0 - r / radius) / r
            acc[i, 0] += f * dx
            acc[i, 1] += f * dy


@njit(**JIT)
def max_norm2(a):
    m = 0.0
    for i in range(a.shape[0]):
        m = max(m, a[i, 0] * a[i, 0] + a[i, 1] * a[i, 1])
    return m
