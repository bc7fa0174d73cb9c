"""Uniform-grid neighbour search, written once and reused by every pass.

Each step the particles are counting-sorted by grid cell (O(N)) and the caller reorders all
particle arrays into that cell order, so neighbours sit close in memory. The fluid's cells are
half the support wide (FLUID_REACH = 2 cells reach the support) and numbered row-major, so the
5x5 stencil of a particle is five contiguous index ranges (one per grid row), which the list
builder scans directly: a square 2.5 supports wide, where support-wide cells scan one 3
supports wide (at 5 000 particles the build takes 21 % less time). The wall images' and the
bodies' grids are sparse: their cells are a support wide (reach 1).

The result is a fixed-width neighbour list `nbr[i, :count[i]]` (self excluded) over the fluid
and the wall ghosts (walls.py). Every pass (density, pressure, viscosity, ...) loops over it,
so the passes read like the equations and walls need no code of their own in them.

Verlet list: the list holds every pair within the support plus a skin, and is kept until a pair
may have closed the skin (Verlet 1967; Allen & Tildesley ch. 5). Two particles approach each
other by at most twice the largest displacement since the build, and a particle and a wall
image by at most that plus twice the wall's travel, so the list stays complete while
2 (max displacement + wall travel) < skin. The kernels are zero beyond the support, so the
extra pairs add nothing but their cost. A weakly compressible step moves particles ~1 % of
the support, so the list (the most expensive pass) is rebuilt every several steps.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .numba_config import JIT

# cells of the fluid's grid a support spans: the stencil is 2 FLUID_REACH + 1 cells a side
FLUID_REACH = 2


@njit(**JIT)
def _cell_keys(pos, cell, max_cells):
    """Cell index of every particle on a grid spanning the particles' bounding box."""
    n = pos.shape[0]
    xmin = ymin = np.inf
    xmax = ymax = -np.inf
    for i in range(n):
        x, y = pos[i, 0], pos[i, 1]
        xmin = min(xmin, x)
        xmax = max(xmax, x)
        ymin = min(ymin, y)
        ymax = max(ymax, y)
    if n == 0:
        xmin = ymin = 0.0
        xmax = ymax = 0.0
    # A sparse spray over a huge container must not blow up the cell count: cells larger
    # than the support are still correct for a 3x3 stencil, only less selective.
    size = cell
    nx = int((xmax - xmin) / size) + 1
    ny = int((ymax - ymin) / size) + 1
    while nx * ny > max_cells:
        size *= 1.5
        nx = int((xmax - xmin) / size) + 1
        ny = int((ymax - ymin) / size) + 1
    keys = np.empty(n, dtype=np.int64)
    inv = 1.0 / size
    for i in range(n):
        cx = min(int((pos[i, 0] - xmin) * inv), nx - 1)
        cy = min(int((pos[i, 1] - ymin) * inv), ny - 1)
        keys[i] = cy * nx + cx
    return keys, nx, ny, xmin, ymin, size


@njit(**JIT)
def _counting_sort(keys, ncells):
    """Stable counting sort: order[k] = old index of the k-th particle in cell order, and
    cell_start[c]..cell_start[c+1] the sorted range of cell c."""
    n = keys.shape[0]
    cell_start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(n):
        cell_start[keys[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = keys[i]
        order[fill[k]] = i
        fill[k] += 1
    return order, cell_start


@njit(**JIT)
def sort_by_cell(pos, cell, budget):
    """Bin points into cells of size >= `cell`, at most max(4 budget, 1024) cells (memory stays
    O(budget)). Returns (order, cell_start, geometry): order[k] is the old index of the k-th
    point in cell order, cell_start[c]:cell_start[c+1] the sorted range of cell c,
    geometry = (x0, y0, size, nx, ny)."""
    keys, nx, ny, x0, y0, size = _cell_keys(pos, cell, max(4 * budget, 1024))
    order, cell_start = _counting_sort(keys, nx * ny)
    return order, cell_start, (x0, y0, size, nx, ny)


@njit(**JIT)
def _scan(i, xi, yi, gpos, cell_start, geometry, reach, r2max, same, offset, nbr, k):
    """Append grid points within the radius of (xi, yi) to nbr[i, k:]; returns the new count.
    `reach`: cells of this grid that the radius spans (cells at least radius / reach wide)."""
    x0, y0, size, nx, ny = geometry
    inv = 1.0 / size
    cx = min(max(int(math.floor((xi - x0) * inv)), 0), nx - 1)
    cy = min(max(int(math.floor((yi - y0) * inv)), 0), ny - 1)
    c0 = max(cx - reach, 0)
    c1 = min(cx + reach, nx - 1)
    last = nbr.shape[1] - 1
    for row in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
        # cells c0..c1 of one row are contiguous in cell order: one index range per row
        for j in range(cell_start[row * nx + c0], cell_start[row * nx + c1 + 1]):
            dx = xi - gpos[j, 0]
            dy = yi - gpos[j, 1]
            inside = dx * dx + dy * dy < r2max and not (same and j == i)
            # branch-free append: always write, advance only for a neighbour (in a disordered
            # liquid the test is unpredictable, and a mispredicted branch costs more)
            nbr[i, min(k, last)] = offset + j
            k += inside
    return k


@njit(parallel=True, **JIT)
def _fill(pos, fstart, fgeo, gpos, gstart, ggeo, radius, nbr, count):
    """Neighbours of every fluid point among the fluid (indices j; its grid's cells are
    radius / FLUID_REACH wide) and the ghosts (n + g; cells a radius wide). On overflow
    count[i] exceeds nbr.shape[1], so the caller widens the list and calls again."""
    n = pos.shape[0]
    r2max = radius * radius
    ghosts = gpos.shape[0] > 0
    for i in prange(n):
        xi, yi = pos[i, 0], pos[i, 1]
        k = _scan(i, xi, yi, pos, fstart, fgeo, FLUID_REACH, r2max, True, 0, nbr, 0)
        if ghosts:
            k = _scan(i, xi, yi, gpos, gstart, ggeo, 1, r2max, False, n, nbr, k)
        count[i] = k


@njit(parallel=True, **JIT)
def _append(pos, bpos, bstart, bgeo, radius, offset, nbr, count):
    """Append the neighbours of every fluid point among a further grid of points (indices
    offset + b) to its row (the bodies' boundary particles, after the ghosts)."""
    r2max = radius * radius
    for i in prange(pos.shape[0]):
        count[i] = _scan(i, pos[i, 0], pos[i, 1], bpos, bstart, bgeo, 1, r2max, False, offset,
                         nbr, count[i])


@njit(**JIT)
def max_displacement2(pos, ref):
    """max_i |pos_i - ref_i|^2."""
    m = 0.0
    for i in range(pos.shape[0]):
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        m = max(m, dx * dx + dy * dy)
    return m


_NO_GHOSTS = (np.zeros((0, 2)), np.zeros(2, dtype=np.int64), (0.0, 0.0, 1.0, 1, 1))


class NeighbourList:
    """Fixed-width neighbour list of the fluid particles: fluid neighbours first (indices < n),
    then wall ghosts (indices n + g), so every pass indexes one combined array. It lists every
    pair closer than `radius` (and some up to radius + skin: see the module docstring)."""

    def __init__(self, radius: float, width: int = 48, skin: float = 0.0):
        self.skin = float(skin)
        self.radius = float(radius) + self.skin
        self.width = int(width)
        self.nbr = np.zeros((0, self.width), dtype=np.int32)
        self.count = np.zeros(0, dtype=np.int32)
        self.builds = 0
        self._ref = None        # positions and container size at the last build
        self.cell_start = np.zeros(1, dtype=np.int64)   # of the last sort (sort_by_cell)
        self.geometry = (0.0, 0.0, self.radius, 0, 0)

    def sort(self, pos: np.ndarray) -> np.ndarray:
        """Cell order of the fluid particles (the caller reorders every particle array), on
        cells radius / FLUID_REACH wide (or wider: sort_by_cell's cap on the cell count)."""
        order, self.cell_start, self.geometry = sort_by_cell(pos, self.radius / FLUID_REACH,
                                                             pos.shape[0])
        return order

    def still_valid(self, pos: np.ndarray, container, travel: float = 0.0) -> bool:
        """Whether the last list still holds every pair within the support for these positions
        (same particle order) and this container size; `travel`: how far the points of the
        third grid (build's `boundary`) moved since."""
        if self._ref is None or self.skin == 0.0 or self._ref[0].shape != pos.shape:
            return False
        ref, (W0, H0) = self._ref
        W, H = container
        moved = math.sqrt(max_displacement2(pos, ref)) + math.hypot(W - W0, H - H0) + travel
        return 2.0 * moved < self.skin

    def invalidate(self) -> None:
        """Force a rebuild on the next step (the particle order changed under the list)."""
        self._ref = None

    def build(self, pos_sorted: np.ndarray, ghosts=None, container=(0.0, 0.0),
              boundary=None) -> None:
        """Neighbour list for the fluid, already in the order `sort` returned, and the ghosts
        (sorted positions, cell_start, geometry) of walls.Ghosts; `container` is the (W, H)
        the ghosts were mirrored in, which still_valid compares against. `boundary`: a third
        grid of points in the same form (the bodies' boundary particles), listed after the
        ghosts as indices n + ghosts + b."""
        n = pos_sorted.shape[0]
        self.builds += 1
        self._ref = (pos_sorted.copy(), tuple(container))
        gpos, gstart, ggeo = ghosts if ghosts is not None and ghosts[0].shape[0] else _NO_GHOSTS
        while True:
            if self.nbr.shape != (n, self.width):
                self.nbr = np.empty((n, self.width), dtype=np.int32)
                self.count = np.empty(n, dtype=np.int32)
            _fill(pos_sorted, self.cell_start, self.geometry, gpos, gstart, ggeo, self.radius,
                  self.nbr, self.count)
            if boundary is not None:
                _append(pos_sorted, *boundary, self.radius, n + gpos.shape[0], self.nbr,
                        self.count)
            most = int(self.count.max()) if n else 0
            if most <= self.width:
                return
            self.width = int(most * 1.25) + 4  # clustered liquid: widen and rebuild once

    @property
    def mean_neighbours(self) -> float:
        return float(self.count.mean()) if self.count.size else 0.0
