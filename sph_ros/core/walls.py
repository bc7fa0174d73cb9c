"""Container walls: x in [0, W], y in [0, H], with the right and top walls movable.

Wall model: behind each wall lie layers of resting boundary liquid at rest density, arranged
as the fluid's own lattice rows (spacing dx, the first row dx/2 behind the wall) but summed
analytically along the wall, so nothing needs regenerating when the container is resized.
This is Akinci et al. (2012) boundary handling with the boundary sum precomputed as a
function of wall distance, in the spirit of the density maps of Koschier & Bender (2017).
Keeping the layers discrete across the wall (not a continuum) matters: a liquid lattice next
to the wall then sees a mirror image of itself, and uniform pressure gives no spurious force
on the first rows. For a particle at signed distances (a, b, ...) from the walls,

    boundary sum = sum_walls I(d) - sum_corners Q(a, b)

(inclusion-exclusion: two walls' layers overlap only in a corner's quadrant), with

    I(d)    = sum over the layers of one wall of dx^2 W (rows summed as line integrals)
    Q(a, b) = sum over the corner's quadrant lattice of dx^2 W,

and gradients from L(d) = -dI/dd and M(a, b) = -dQ/da. Walls then add rho0 * sum to the
density and the mirrored-pressure force -2 rho0 p_i / rho_i^2 * grad(sum) to the pressure
acceleration. A final clamp keeps every particle inside and is counted.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from .kernels import kernel_dw_array, kernel_w_array
from .numba_config import JIT

_FINE = 1201     # quadrature points of the line integrals across [-R, R]
_TABLE1D = 1201  # wall-distance table resolution
_TABLE2D = 161   # corner table resolution per axis


class WallTables:
    """I, L (1-D) and Q, M (2-D) sampled on [-R, R] for one kernel, support R and spacing dx."""

    def __init__(self, kid: int, R: float, dx: float):
        self.kid, self.R, self.dx = kid, float(R), float(dx)
        self.I, self.L, self.Q, self.M = _tables(kid, float(R), float(dx))

    def arrays(self):
        return self.I, self.L, self.Q, self.M


@lru_cache(maxsize=16)
def _tables(kid: int, R: float, dx: float):
    # Line integrals along a wall-parallel row at perpendicular distance s, and d/ds of it.
    s = np.linspace(-R, R, _FINE)
    S, T = np.meshgrid(s, s, indexing="ij")
    r = np.hypot(S, T)
    du = s[1] - s[0]
    line = np.trapezoid(kernel_w_array(kid, r, R), dx=du, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        radial = np.where(r > 0, kernel_dw_array(kid, r, R) * S / r, 0.0)
    dline = np.trapezoid(radial, dx=du, axis=1)

    rows = (np.arange(int(math.ceil(2 * R / dx)) + 2) + 0.5) * dx   # layer offsets behind a wall

    def interp(x, f):
        return np.interp(x, s, f, left=0.0, right=0.0)

    d = np.linspace(-R, R, _TABLE1D)
    sk = d[:, None] + rows[None, :]
    I = dx * interp(sk, line).sum(axis=1)
    L = -dx * interp(sk, dline).sum(axis=1)

    a = np.linspace(-R, R, _TABLE2D)
    sa = a[:, None] + rows[None, :]                       # (n, K) distances to the layers
    A = sa[:, None, :, None]
    B = sa[None, :, None, :]
    rr = np.hypot(A, B)
    Q = dx * dx * kernel_w_array(kid, rr, R).sum(axis=(2, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        ga = np.where(rr > 0, kernel_dw_array(kid, rr, R) * A / rr, 0.0)
    M = -dx * dx * ga.sum(axis=(2, 3))
    out = tuple(np.ascontiguousarray(x, dtype=np.float64) for x in (I, L, Q, M))
    for x in out:
        x.setflags(write=False)
    return out


@njit(**JIT)
def _lerp1(tab, d, R):
    if d >= R:
        return tab[-1]
    if d <= -R:
        return tab[0]
    t = (d + R) / (2.0 * R) * (tab.shape[0] - 1)
    k = min(int(t), tab.shape[0] - 2)
    f = t - k
    return tab[k] * (1.0 - f) + tab[k + 1] * f


@njit(**JIT)
def _lerp2(tab, a, b, R):
    n = tab.shape[0] - 1
    ta = (min(max(a, -R), R) + R) / (2.0 * R) * n
    tb = (min(max(b, -R), R) + R) / (2.0 * R) * n
    ka = min(int(ta), n - 1)
    kb = min(int(tb), n - 1)
    fa = ta - ka
    fb = tb - kb
    return ((tab[ka, kb] * (1.0 - fb) + tab[ka, kb + 1] * fb) * (1.0 - fa)
            + (tab[ka + 1, kb] * (1.0 - fb) + tab[ka + 1, kb + 1] * fb) * fa)


@njit(**JIT)
def wall_integral(x, y, W, H, I, L, Q, M, R):
    """(integral of W over the outside of [0,W]x[0,H], d/dx of it, d/dy of it) at (x, y)."""
    dl, dr, db, dt = x, W - x, y, H - y
    val = 0.0
    gx = 0.0
    gy = 0.0
    # walls: d/dx I(d) = -L(d) * n_x, n the inward normal
    if dl < R:
        val += _lerp1(I, dl, R)
        gx -= _lerp1(L, dl, R)
    if dr < R:
        val += _lerp1(I, dr, R)
        gx += _lerp1(L, dr, R)
    if db < R:
        val += _lerp1(I, db, R)
        gy -= _lerp1(L, db, R)
    if dt < R:
        val += _lerp1(I, dt, R)
        gy += _lerp1(L, dt, R)
    # corners: -Q(a, b), gradient +M(a, b) n_a + M(b, a) n_b
    if dl < R:
        if db < R:
            val -= _lerp2(Q, dl, db, R)
            gx += _lerp2(M, dl, db, R)
            gy += _lerp2(M, db, dl, R)
        if dt < R:
            val -= _lerp2(Q, dl, dt, R)
            gx += _lerp2(M, dl, dt, R)
            gy -= _lerp2(M, dt, dl, R)
    if dr < R:
        if db < R:
            val -= _lerp2(Q, dr, db, R)
            gx -= _lerp2(M, dr, db, R)
            gy += _lerp2(M, db, dr, R)
        if dt < R:
            val -= _lerp2(Q, dr, dt, R)
            gx -= _lerp2(M, dr, dt, R)
            gy -= _lerp2(M, dt, dr, R)
    return val, gx, gy


class Container:
    """Current size (W, H) and the size the walls are travelling to, at a bounded speed."""

    def __init__(self, width: float, height: float, wall_speed: float):
        self.width, self.height = float(width), float(height)
        self.target = (self.width, self.height)
        self.wall_speed = float(wall_speed)
        self.velocity = (0.0, 0.0)  # of the right and top walls during the last step

    @property
    def size(self):
        return (self.width, self.height)

    @property
    def moving(self) -> bool:
        return self.target != (self.width, self.height)

    def advance(self, dt: float) -> None:
        """Move the right and top walls toward the target by at most wall_speed * dt."""
        step = self.wall_speed * dt
        newW = self.width + min(max(self.target[0] - self.width, -step), step)
        newH = self.height + min(max(self.target[1] - self.height, -step), step)
        self.velocity = ((newW - self.width) / dt, (newH - self.height) / dt) if dt > 0 else (0.0, 0.0)
        self.width, self.height = newW, newH


def allowed_size(width: float, height: float, *, rest_area: float, min_fill_ratio: float,
                 min_side: float, max_side: float):
    """Validate a requested size. Returns (W, H, reason) where reason is None if the request is
    used as is, or says why it was clamped up to the smallest allowed size. Raises ValueError
    for sizes that are not finite, not positive, or larger than max_side."""
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
            raise ValueError(f"container {name} must be a number, got {v!r}")
        if not math.isfinite(v) or v <= 0.0 or v > max_side:
            raise ValueError(f"container {name} = {v!r} m is not allowed: must be finite and in "
                             f"(0, {max_side:g}] m")
    W, H = float(width), float(height)
    reasons = []
    min_area = rest_area * min_fill_ratio
    if W * H < min_area:
        s = math.sqrt(min_area / (W * H))
        W, H = W * s, H * s
        reasons.append(f"area below {min_fill_ratio:g} x the liquid's rest area "
                       f"({min_area:.4g} m^2)")
    if W < min_side or H < min_side:
        reasons.append(f"side below the minimum {min_side:.4g} m")
        W, H = max(W, min_side), max(H, min_side)
    if W > max_side or H > max_side:
        W, H = min(W, max_side), min(H, max_side)
    if reasons:
        return W, H, (f"requested container {width:g} x {height:g} m clamped to {W:.4g} x "
                      f"{H:.4g} m: " + "; ".join(reasons))
    return W, H, None
