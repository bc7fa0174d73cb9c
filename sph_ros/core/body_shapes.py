"""Rigid-body shapes in their own frame: circles and convex polygons (a box is one), their mass
properties, their distance field, and the boundary particles that stand for them in the liquid.

A body's frame has its origin at the shape's centroid. Its boundary particles are laid in
layers parallel to the surface, each one spacing dx thick, as deep as the kernel reaches (or to
the centre): layer k's particles lie on the curve at depth (k + 1/2) dx, evenly spaced along it,
as many as round(length / dx). The band between depths k dx and (k + 1) dx has area
length x dx exactly (its middle curve's length: a circle's ring, a convex polygon's inner
offset polygon, Steiner's formula), so every particle stands for the area dx^2 of a liquid
particle to within dx / (2 length), and carries the liquid's particle mass rho0 dx^2 in every
pass. A box whose sides are whole multiples of dx is sampled as the liquid's own square lattice
(a layer starts at a corner). This is the dummy-particle boundary of several layers (Adami,
Hu & Adams 2012 use such wall particles): a liquid particle next to a body sees a full
neighbourhood, as it does next to a mirrored wall, so no per-particle volume is needed (Akinci et
al. 2012 give each particle of a single layer the volume 1 / sum_k W_bk instead, which the
passes here, with one mass for every neighbour, cannot carry).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .numba_config import JIT

CIRCLE, POLYGON = 0, 1
MAX_VERTICES = 16        # a convex polygon's vertex limit (the distance pass loops over them)
OUTLINE_SEGMENTS = 64    # a circle's outline for drawing and overlap checks


class Shape:
    """A circle (radius) or a convex polygon (counter-clockwise vertices), centred on its
    centroid. Build with circle(), box() or polygon()."""

    def __init__(self, kind: int, radius: float = 0.0, vertices=None):
        self.kind = kind
        self.radius = float(radius)
        self.vertices = np.zeros((0, 2)) if vertices is None else np.asarray(vertices, float)
        self.circumradius = (self.radius if kind == CIRCLE else      # the farthest surface point
                             float(np.hypot(self.vertices[:, 0], self.vertices[:, 1]).max()))

    # ---- mass properties ------------------------------------------------------------------
    @property
    def area(self) -> float:
        if self.kind == CIRCLE:
            return math.pi * self.radius ** 2
        return _polygon_moments(self.vertices)[0]

    @property
    def polar_moment(self) -> float:
        """J = integral of |r|^2 dA about the centroid [m^4]: moment of inertia = density x J."""
        if self.kind == CIRCLE:
            return 0.5 * math.pi * self.radius ** 4
        return _polygon_moments(self.vertices)[3]

    @property
    def half_extents(self) -> tuple:
        """Half the width and height of the shape in its own frame (a box: its half sides)."""
        if self.kind == CIRCLE:
            return self.radius, self.radius
        v = self.vertices
        return 0.5 * float(np.ptp(v[:, 0])), 0.5 * float(np.ptp(v[:, 1]))

    @property
    def inradius(self) -> float:
        """The radius of the largest circle inside: half the smallest thickness of a box."""
        if self.kind == CIRCLE:
            return self.radius
        lo, hi = 0.0, self.circumradius
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _offset_polygon(self.vertices, mid) is not None else (lo, mid)
        return lo

    # ---- geometry -----------------------------------------------------------------------
    def outline(self) -> np.ndarray:
        """The surface as a closed polygon (first point repeated), body frame."""
        if self.kind == CIRCLE:
            a = np.linspace(0.0, 2.0 * math.pi, OUTLINE_SEGMENTS + 1)
            return self.radius * np.column_stack([np.cos(a), np.sin(a)])
        return np.vstack([self.vertices, self.vertices[:1]])

    def surface_moments(self) -> tuple:
        """(S, R): S = the integral of n n^T over the surface (2 x 2, body frame) [m] and
        R = the integral of (r x n)^2 [m^3], with n the outward normal and r from the
        centroid: how much surface a pressure change pushes on along each axis, and in
        turning."""
        if self.kind == CIRCLE:
            return math.pi * self.radius * np.eye(2), 0.0
        S = np.zeros((2, 2))
        R = 0.0
        v = self.vertices
        for i in range(len(v)):
            e = v[(i + 1) % len(v)] - v[i]
            L = math.hypot(*e)
            n = np.array([e[1], -e[0]]) / L
            S += L * np.outer(n, n)
            c = v[i, 0] * n[1] - v[i, 1] * n[0]      # r x n at the edge's start; d/ds = -1
            R += c * c * L - c * L * L + L ** 3 / 3.0
        return S, R

    def distance_table(self) -> tuple:
        """(kind, radius, vertices padded to MAX_VERTICES, vertex count) for the numba passes."""
        verts = np.zeros((MAX_VERTICES, 2))
        verts[:len(self.vertices)] = self.vertices
        return self.kind, self.radius, verts, len(self.vertices)

    def signed_distance(self, points) -> np.ndarray:
        """Distance of body-frame points from the surface [m]: negative inside."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        kind, radius, verts, nv = self.distance_table()
        out = np.empty(len(pts))
        for k, (x, y) in enumerate(pts):
            out[k] = surface_distance(x, y, kind, radius, verts, nv)[0]
        return out

    # ---- boundary particles ---------------------------------------------------------------
    def boundary_particles(self, dx: float, depth: float) -> np.ndarray:
        """Body-frame positions of the boundary particles: layers dx thick down to `depth`
        (at least one layer, and the whole inside of a body thinner than that)."""
        if self.kind == CIRCLE:
            return _rings(self.radius, dx, depth)
        return _polygon_layers(self.vertices, dx, depth, self.inradius)


# ---- constructors -----------------------------------------------------------------------------
def circle(radius: float) -> Shape:
    return Shape(CIRCLE, radius=radius)


def box(width: float, height: float) -> Shape:
    w, h = 0.5 * float(width), 0.5 * float(height)
    return Shape(POLYGON, vertices=[(-w, -h), (w, -h), (w, h), (-w, h)])


def polygon(vertices) -> Shape:
    """A convex polygon from its vertices in either orientation, moved so that its centroid is
    the origin. ValueError for fewer than 3 or more than MAX_VERTICES vertices, a non-convex
    or degenerate polygon."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or not 3 <= len(v) <= MAX_VERTICES:
        raise ValueError(f"a polygon needs 3 to {MAX_VERTICES} vertices (x, y), got shape "
                         f"{v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("polygon vertices must be finite")
    x, y = v[:, 0], v[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0.0:
        v = v[::-1]                                   # counter-clockwise
    e = np.roll(v, -1, axis=0) - v
    turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    size = float(np.ptp(v, axis=0).max())
    if size <= 0.0 or np.any(turn <= 1e-12 * size * size):
        raise ValueError("polygon vertices must form a convex polygon with no three in a line "
                         "and no repeated vertex")
    _, cx, cy, _ = _polygon_moments(v)
    return Shape(POLYGON, vertices=v - (cx, cy))


# ---- mass properties and offsets of a polygon ----------------------------------------------
def _polygon_moments(v: np.ndarray) -> tuple:
    """(signed area, centroid x, centroid y, polar moment about the centroid) of a simple
    polygon (the shoelace formulas)."""
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    ixx = ((y * y + y * yn + yn * yn) * cross).sum() / 12.0   # about the origin
    iyy = ((x * x + x * xn + xn * xn) * cross).sum() / 12.0
    polar = abs(ixx + iyy) - abs(area) * (cx * cx + cy * cy)
    return area, cx, cy, polar


def _offset_polygon(v: np.ndarray, d: float) -> np.ndarray | None:
    """The convex polygon v moved inward by d (each edge along its inward normal), or None
    where that is no polygon any more (an edge reversed)."""
    e = np.roll(v, -1, axis=0) - v
    length = np.hypot(e[:, 0], e[:, 1])
    nrm = np.column_stack([-e[:, 1], e[:, 0]]) / length[:, None]   # inward for CCW
    c = (nrm * v).sum(axis=1) + d
    # vertex i of the offset polygon: lines i-1 and i meet
    a1, c1 = np.roll(nrm, 1, axis=0), np.roll(c, 1)
    det = a1[:, 0] * nrm[:, 1] - a1[:, 1] * nrm[:, 0]
    x = (c1 * nrm[:, 1] - c * a1[:, 1]) / det
    y = (a1[:, 0] * c - nrm[:, 0] * c1) / det
    out = np.column_stack([x, y])
    f = np.roll(out, -1, axis=0) - out
    if np.any((f * e).sum(axis=1) <= 0.0):
        return None
    return out


def _along(loop: np.ndarray, count: int) -> np.ndarray:
    """`count` points evenly spaced by arc length along a closed polygon, from its vertex 0."""
    closed = np.vstack([loop, loop[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.arange(count) * (s[-1] / count)
    return np.column_stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])])


def _perimeter(loop: np.ndarray) -> float:
    return float(np.hypot(*np.diff(np.vstack([loop, loop[:1]]), axis=0).T).sum())


def _polygon_layers(v: np.ndarray, dx: float, depth: float, inradius: float) -> np.ndarray:
    layers = []
    k = 0
    while (k + 1) * dx <= inradius + 1e-9 * dx and k * dx < depth:
        mid = _offset_polygon(v, (k + 0.5) * dx)
        layers.append(_along(mid, max(int(round(_perimeter(mid) / dx)), 1)))
        k += 1
    if k * dx < depth and k * dx < inradius:
        # the core thinner than a layer: its area at the dx^2 a particle stands for, on its
        # centre line (a strip narrower than dx is sampled by one row down its middle; rows
        # half way to each side sat closer to the liquid than its lattice would, and liquid
        # next to a box 2.5 spacings thick started 1 % compressed)
        core = _offset_polygon(v, k * dx)
        area = abs(_polygon_moments(core)[0]) if core is not None else 0.0
        count = int(round(area / (dx * dx)))
        mid = _offset_polygon(v, min((k + 0.5) * dx, inradius * (1.0 - 1e-6)))
        if count > 0 and mid is not None:
            layers.append(_along(mid, count))
    return np.vstack(layers) if layers else np.zeros((0, 2))


def _rings(radius: float, dx: float, depth: float) -> np.ndarray:
    layers = []
    k = 0
    while (k + 1) * dx <= radius + 1e-9 * dx and k * dx < depth:
        r = radius - (k + 0.5) * dx
        count = max(int(round(2.0 * math.pi * r / dx)), 1)
        # alternate layers half a spacing apart, so that no spoke of particles runs inward
        a = (np.arange(count) + 0.5 * (k % 2)) * (2.0 * math.pi / count)
        layers.append(r * np.column_stack([np.cos(a), np.sin(a)]))
        k += 1
    core = radius - k * dx
    if k * dx < depth and core > 0.0:
        count = int(round(math.pi * core * core / (dx * dx)))
        if count == 1:
            layers.append(np.zeros((1, 2)))
        elif count > 1:
            a = np.arange(count) * (2.0 * math.pi / count)
            layers.append(0.5 * core * np.column_stack([np.cos(a), np.sin(a)]))
    return np.vstack(layers) if layers else np.zeros((0, 2))


# ---- the distance field (numba) -----------------------------------------------------------------
@njit(**JIT)
def surface_distance(x, y, kind, radius, verts, nv):
    """(signed distance, outward normal x, y) of the body-frame point (x, y) from the surface
    of a circle (kind CIRCLE) or a convex polygon (verts[:nv], counter-clockwise): negative
    inside, where the normal is that of the nearest edge."""
    if kind == CIRCLE:
        r = math.sqrt(x * x + y * y)
        if r > 0.0:
            return r - radius, x / r, y / r
        return -radius, 0.0, 1.0
    best = -math.inf
    bx = 0.0
    by = 1.0
    for i in range(nv):
        j = (i + 1) % nv
        ex = verts[j, 0] - verts[i, 0]
        ey = verts[j, 1] - verts[i, 1]
        inv = 1.0 / math.sqrt(ex * ex + ey * ey)
        nx, ny = ey * inv, -ex * inv          # outward for counter-clockwise vertices
        s = (x - verts[i, 0]) * nx + (y - verts[i, 1]) * ny
        if s > best:
            best, bx, by = s, nx, ny
    if best <= 0.0:
        return best, bx, by
    # outside: the nearest point of the boundary (an edge or a vertex)
    d2 = math.inf
    for i in range(nv):
        j = (i + 1) % nv
        ex = verts[j, 0] - verts[i, 0]
        ey = verts[j, 1] - verts[i, 1]
        t = ((x - verts[i, 0]) * ex + (y - verts[i, 1]) * ey) / (ex * ex + ey * ey)
        t = min(max(t, 0.0), 1.0)
        qx = x - (verts[i, 0] + t * ex)
        qy = y - (verts[i, 1] + t * ey)
        q2 = qx * qx + qy * qy
        if q2 < d2:
            d2, bx, by = q2, qx, qy
    d = math.sqrt(d2)
    return d, bx / d, by / d
