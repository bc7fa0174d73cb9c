"""A coarse level for the pressure solves' conjugate gradients: deflation with piecewise-constant
aggregates, A-DEF2 of Tang, Nabben, Vuik & Erlangga, "Comparison of two-level preconditioners
derived from deflation, domain decomposition and multigrid methods", J. Sci. Comput. 39, 2009
(coarse space of Nicolaides, SIAM J. Numer. Anal. 24(2), 1987).

CG preconditioned with the diagonal alone (BK's DFSPH factor) removes a local error in a few
iterations, but a smooth error the size of the liquid takes O(rows) of them. With Z_ia = 1 when
particle i lies in aggregate a and is in the solve's active set, E = Z^T A Z, Q = Z E^-1 Z^T and
P = I - A Q:

    x0 = Q r0 (the coarse step),    z = P^T M^-1 r + Q r  (every iteration, M = diag).

After the coarse step the residual is orthogonal to the coarse space (Z^T r = 0), and A-DEF2's
directions keep it so; A-DEF2 is symmetric only on such residuals, so every (re)start of CG on an
active set takes the coarse step first. Unlike an additive coarse correction (D^-1 + Q), the
residual the loose tolerance leaves then has no smooth part, and a smooth residual divergence
is what becomes the next warm start's pressure error.

Both pieces need no pass over A Z. The solves' operator is a Gram matrix, A = kappa B^T B with
(B q)_i = sum_j (q_i + q_j) g_ij over fluid i (an image j has its source's q; the continuity
pass with image velocities reflected is exactly B^T), kappa = c dt m_rho m. With W = B Z (one
pass over the pairs, rows of at most 4 aggregates at block >= 2):
- E = kappa W^T W, the exact Galerkin matrix (test/test_coarse.py), banded when the aggregates
  are numbered along the shorter side (half-band: that side + 1), factorised by a banded
  Cholesky;
- the coarse step's velocity change is -dt m W E^-1 Z^T r (no push pass);
- (AZ)^T z = kappa W^T B z, and B z is the push the next direction needs anyway.

Aggregates are squares of `block` x `block` cells of the neighbour grid (cell = the kernel
support R), so a particle's neighbours lie in its own aggregate or the 8 around it. The coarse
space belongs to one active set: a restart whose active set differs builds it again.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..numba_config import JIT

SLOTS = 4          # aggregates one particle's row of W can touch (block >= 2)
MATRIX_PARTS = 4   # particle ranges of coarse_matrix, each summed into its own partial E


@njit(**JIT)
def aggregate_map(pos, n, size, agg):
    """agg[i] = the aggregate (a square of side `size` on the fluid's bounding box) of fluid
    particle i, numbered along the shorter side of the aggregate grid. Returns (number of
    aggregates, half-band of E)."""
    if n == 0:
        return 0, 0
    xmin = ymin = np.inf
    xmax = ymax = -np.inf
    for i in range(n):
        xmin = min(xmin, pos[i, 0])
        xmax = max(xmax, pos[i, 0])
        ymin = min(ymin, pos[i, 1])
        ymax = max(ymax, pos[i, 1])
    inv = 1.0 / size
    nx = int((xmax - xmin) * inv) + 1
    ny = int((ymax - ymin) * inv) + 1
    by_rows = nx <= ny          # x is the fast index when x is the shorter side
    for i in range(n):
        cx = min(int((pos[i, 0] - xmin) * inv), nx - 1)
        cy = min(int((pos[i, 1] - ymin) * inv), ny - 1)
        agg[i] = cy * nx + cx if by_rows else cx * ny + cy
    fast = nx if by_rows else ny
    # a row of W touches a 2 x 2 square of aggregates (block >= 2, coarse_push), so E couples
    # aggregates at most one apart along each axis: offsets up to fast + 1
    return nx * ny, min(fast + 1, nx * ny - 1)


@njit(**JIT)
def band_cholesky(E):
    """In place: E (banded lower, E[a, k] = E_{a, a-k}) becomes L with L L^T = E. A row without
    weight (an aggregate with no active particle), or one that is not positive after
    elimination, is decoupled with an infinite diagonal: its coarse value is 0 (a particle that
    joins the active set there later gets the diagonal preconditioner only). Returns the
    number of such rows."""
    m = E.shape[0]
    hb = E.shape[1] - 1
    dead = 0
    for j in range(m):
        d0 = E[j, 0]
        s = d0
        for k in range(1, min(j, hb) + 1):
            s -= E[j, k] * E[j, k]
        if not (d0 > 0.0 and s > 1e-12 * d0):
            E[j, 0] = np.inf
            for k in range(1, hb + 1):
                E[j, k] = 0.0
            for i in range(j + 1, min(m - 1, j + hb) + 1):
                E[i, i - j] = 0.0
            dead += 1
            continue
        ljj = math.sqrt(s)
        E[j, 0] = ljj
        for i in range(j + 1, min(m - 1, j + hb) + 1):
            t = E[i, i - j]
            lo = max(i - hb, 0)
            for k in range(lo, j):
                t -= E[i, i - k] * E[j, j - k]
            E[i, i - j] = t / ljj
    return dead


@njit(**JIT)
def band_solve(L, b):
    """In place: b becomes x with L L^T x = b (L from band_cholesky)."""
    m = L.shape[0]
    hb = L.shape[1] - 1
    for i in range(m):
        t = b[i]
        for k in range(max(i - hb, 0), i):
            t -= L[i, i - k] * b[k]
        b[i] = t / L[i, 0]
    for i in range(m - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, min(m - 1, i + hb) + 1):
            t -= L[k, k - i] * b[k]
        b[i] = t / L[i, 0]


@njit(**JIT)
def active_aggregates(agg, mask, n, src, out):
    """out[j] = the aggregate of fluid particle j if it is in the active set, else -1; an
    image (j >= n) takes its source's. One gather per pair in coarse_push instead of three."""
    for i in range(n):
        out[i] = agg[i] if mask[i] else -1
    for g in range(src.shape[0]):
        out[n + g] = out[src[g]]


@njit(parallel=True, **JIT)
def coarse_push(n, nbr, count, grad, agg_all, wid, wval, wcnt):
    """W = B Z row by row: W_ia = sum_j (z_a,i + z_a,j) g_ij over fluid i (z_a: the active
    particles of aggregate a, agg_all from active_aggregates), the velocity change per unit
    stiffness on aggregate a (up to the factor -dt m of the push). A row touches at most
    SLOTS aggregates (block >= 2: a neighbour lies within R of i along each axis, and an
    aggregate is at least 2R wide); the sums stay in registers. Returns the entries that did
    not fit (0)."""
    over = 0
    for i in prange(n):
        a0 = agg_all[i]
        a1 = a2 = a3 = -1
        m = 1 if a0 >= 0 else 0
        x0 = y0 = x1 = y1 = x2 = y2 = x3 = y3 = 0.0
        sx = 0.0
        sy = 0.0
        for k in range(count[i]):
            gx = grad[i, k, 0]
            gy = grad[i, k, 1]
            sx += gx
            sy += gy
            a = agg_all[nbr[i, k]]
            if a < 0:
                continue
            if a == a0:
                x0 += gx
                y0 += gy
            elif a == a1:
                x1 += gx
                y1 += gy
            elif a == a2:
                x2 += gx
                y2 += gy
            elif a == a3:
                x3 += gx
                y3 += gy
            elif m == 0:
                a0, x0, y0, m = a, gx, gy, 1
            elif m == 1:
                a1, x1, y1, m = a, gx, gy, 2
            elif m == 2:
                a2, x2, y2, m = a, gx, gy, 3
            elif m == 3:
                a3, x3, y3, m = a, gx, gy, 4
            else:
                over += 1
        if agg_all[i] >= 0:          # the own term z_a,i sum_j g_ij
            x0 += sx
            y0 += sy
        wid[i, 0], wid[i, 1], wid[i, 2], wid[i, 3] = a0, a1, a2, a3
        wval[i, 0, 0], wval[i, 0, 1], wval[i, 1, 0], wval[i, 1, 1] = x0, y0, x1, y1
        wval[i, 2, 0], wval[i, 2, 1], wval[i, 3, 0], wval[i, 3, 1] = x2, y2, x3, y3
        wcnt[i] = m
    return over


@njit(parallel=True, **JIT)
def coarse_matrix(n, wid, wval, wcnt, kappa, parts, E):
    """E = kappa W^T W (banded lower storage, E[a, k] = E_{a, a-k}), which is Z^T A Z: A is the
    Gram matrix kappa B^T B over the fluid rows, the images included exactly (an image's
    velocity change is its source's reflected, and the continuity pass is the adjoint of the
    push). The particles are summed in parts.shape[0] fixed ranges, one partial E each, added
    in order: the same E on any number of threads. Returns the entries outside the band (0)."""
    hb = E.shape[1] - 1
    n_parts = parts.shape[0]
    size = (n + n_parts - 1) // n_parts
    out = 0
    for c in prange(n_parts):
        Ec = parts[c]
        Ec[:, :] = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            for u in range(wcnt[i]):
                a = wid[i, u]
                for v in range(wcnt[i]):
                    d = a - wid[i, v]
                    if 0 <= d <= hb:
                        Ec[a, d] += wval[i, u, 0] * wval[i, v, 0] + wval[i, u, 1] * wval[i, v, 1]
                    elif d > hb:
                        out += 1
    for a in prange(E.shape[0]):
        for k in range(hb + 1):
            t = 0.0
            for c in range(n_parts):
                t += parts[c, a, k]
            E[a, k] = kappa * t
    return out


@njit(**JIT)
def _w_row(y, wid, wval, wcnt, i):
    """Row i of W y: sum over the aggregates u that particle i's w touches of y_u w_iu."""
    dx = 0.0
    dy = 0.0
    for u in range(wcnt[i]):
        c = y[wid[i, u]]
        dx += c * wval[i, u, 0]
        dy += c * wval[i, u, 1]
    return dx, dy


@njit(**JIT)
def coarse_step(r, mask, agg, wid, wval, wcnt, L, scale, y, p, dp):
    """The coarse part of the solution of A x = r: p = Z E^-1 Z^T r, and its velocity change
    dp = scale W E^-1 Z^T r (scale = -dt m, the push's) without a pair pass. Returns r . p."""
    y[:] = 0.0
    for i in range(r.shape[0]):
        if mask[i]:
            y[agg[i]] += r[i]
    rc = y.copy()
    band_solve(L, y)
    s = 0.0
    for a in range(y.shape[0]):
        s += rc[a] * y[a]
    for i in range(r.shape[0]):
        p[i] = y[agg[i]] if mask[i] else 0.0
        dx, dy = _w_row(y, wid, wval, wcnt, i)
        dp[i, 0] = scale * dx
        dp[i, 1] = scale * dy
    return s


@njit(**JIT)
def deflate(r, mask, agg, wid, wval, wcnt, L, cm, scale, y, z, dz):
    """A-DEF2 (Tang et al. 2009) on z = M^-1 r, the one-level preconditioned residual, with dz
    its velocity change (the push of z): z <- z + Z E^-1 (Z^T r - (AZ)^T z) = P^T M^-1 r + Q r,
    and dz with it. (AZ)^T z = kappa W^T B z = -cm W^T dz (A = -cm C scale B, kappa = -cm
    scale), so no pass over AZ. Returns the change of r . z."""
    y[:] = 0.0
    n = r.shape[0]
    for i in range(n):
        if mask[i]:
            y[agg[i]] += r[i]
        for u in range(wcnt[i]):
            y[wid[i, u]] += cm * (wval[i, u, 0] * dz[i, 0] + wval[i, u, 1] * dz[i, 1])
    band_solve(L, y)
    s = 0.0
    for i in range(n):
        if mask[i]:
            c = y[agg[i]]
            z[i] += c
            s += r[i] * c
        dx, dy = _w_row(y, wid, wval, wcnt, i)
        dz[i, 0] += scale * dx
        dz[i, 1] += scale * dy
    return s


class CoarseLevel:
    """The coarse space of one solve, on one active set: build(), then step() for the coarse
    part of the solution at a (re)start of CG, and deflate() after each one-level
    preconditioning. A solve whose active set changes builds it again (same())."""

    def __init__(self, block: int):
        self.block = int(block)
        self._check_block()
        self.agg = np.zeros(0, dtype=np.int64)
        self.mask = np.zeros(0, dtype=np.int8)
        self.L = np.zeros((0, 1))
        self.parts = np.zeros((MATRIX_PARTS, 0, 1))
        self.y = np.zeros(0)
        self.dead = self.overflow = self.builds = 0
        self._key = None

    def _check_block(self) -> None:
        if self.block < 2:
            raise ValueError(f"coarse block = {self.block}: an aggregate is block x block cells "
                             "of the neighbour grid, block >= 2 (0 in the solver: no coarse "
                             "level)")

    def build(self, pos, n, cell, nbr, count, grad, src, active, kappa) -> None:
        if self._key != (n, pos.shape[0], self.block):
            self._check_block()
            self._key = (n, pos.shape[0], self.block)
            self.agg = np.empty(n, dtype=np.int64)
            # -1 (no aggregate) in the rows after the images, the bodies' boundary particles,
            # which active_aggregates does not write
            self.agg_all = np.full(pos.shape[0], -1, dtype=np.int32)
            self.wid = np.zeros((n, SLOTS), dtype=np.int64)
            self.wval = np.zeros((n, SLOTS, 2))
            self.wcnt = np.zeros(n, dtype=np.int64)
        m, hb = aggregate_map(pos, n, self.block * cell, self.agg)
        if self.L.shape != (m, hb + 1):
            self.L = np.empty((m, hb + 1))
            self.parts = np.empty((MATRIX_PARTS, m, hb + 1))
            self.y = np.empty(m)
        self.mask = active.copy()
        active_aggregates(self.agg, self.mask, n, src, self.agg_all)
        self.overflow = coarse_push(n, nbr, count, grad, self.agg_all, self.wid, self.wval,
                                    self.wcnt)
        self.overflow += coarse_matrix(n, self.wid, self.wval, self.wcnt, kappa, self.parts,
                                       self.L)
        self.dead = band_cholesky(self.L)
        self.builds += 1

    def same(self, active) -> bool:
        return np.array_equal(active, self.mask)

    def step(self, r, scale, p, dp) -> float:
        return coarse_step(r, self.mask, self.agg, self.wid, self.wval, self.wcnt, self.L, scale,
                           self.y, p, dp)

    def deflate(self, r, cm, scale, z, dz) -> float:
        return deflate(r, self.mask, self.agg, self.wid, self.wval, self.wcnt, self.L, cm, scale,
                       self.y, z, dz)
