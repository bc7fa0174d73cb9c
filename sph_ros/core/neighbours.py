"""Uniform-grid neighbour search, written once and reused by every pass.

Each step the particles are counting-sorted by grid cell (O(N)) and the caller reorders all
particle arrays into that cell order, so neighbours sit close in memory. With cell size equal
to the kernel support and row-major cell numbering, the 3x3 stencil of a particle is three
contiguous index ranges (one per grid row), which the list builder scans directly.

The result is a fixed-width neighbour list `nbr[i, :count[i]]` (self excluded). Every pass
(density, pressure, viscosity, ...) loops over it, so the passes read like the equations.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .numba_config import JIT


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
    return keys, nx, ny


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


@njit(parallel=True, **JIT)
def _fill_neighbours(pos, keys_sorted, cell_start, nx, ny, radius, nbr, count):
    """nbr[i, :count[i]] = particles within `radius` of i (self excluded). A count larger than
    nbr.shape[1] means the list overflowed and the caller must widen it and call again."""
    n = pos.shape[0]
    width = nbr.shape[1]
    r2max = radius * radius
    for i in prange(n):
        key = keys_sorted[i]
        cy = key // nx
        cx = key - cy * nx
        c0 = max(cx - 1, 0)
        c1 = min(cx + 1, nx - 1)
        xi, yi = pos[i, 0], pos[i, 1]
        k = 0
        for row in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
            for j in range(cell_start[row * nx + c0], cell_start[row * nx + c1 + 1]):
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                if dx * dx + dy * dy < r2max and j != i:
                    if k < width:
                        nbr[i, k] = j
                    k += 1
        count[i] = k


class NeighbourGrid:
    """Cell-ordered uniform grid and the neighbour list built from it."""

    def __init__(self, radius: float, width: int = 48):
        self.radius = float(radius)
        self.width = int(width)
        self.nbr = np.zeros((0, self.width), dtype=np.int32)
        self.count = np.zeros(0, dtype=np.int32)
        self.shape = (0, 0)

    def sort(self, pos: np.ndarray) -> np.ndarray:
        """Counting-sort particles by cell; returns `order` (apply it to every particle array)."""
        n = pos.shape[0]
        keys, nx, ny = _cell_keys(pos, self.radius, max(4 * n, 1024))
        order, self._cell_start = _counting_sort(keys, nx * ny)
        self._keys_sorted = keys[order]
        self.shape = (nx, ny)
        return order

    def build(self, pos_sorted: np.ndarray) -> None:
        """Neighbour list for particles already in the order returned by `sort`."""
        n = pos_sorted.shape[0]
        nx, ny = self.shape
        while True:
            if self.nbr.shape != (n, self.width):
                self.nbr = np.empty((n, self.width), dtype=np.int32)
                self.count = np.empty(n, dtype=np.int32)
            _fill_neighbours(pos_sorted, self._keys_sorted, self._cell_start, nx, ny,
                             self.radius, self.nbr, self.count)
            most = int(self.count.max()) if n else 0
            if most <= self.width:
                return
            self.width = int(most * 1.25) + 4  # clustered liquid: widen and rebuild once

    def update(self, pos: np.ndarray) -> np.ndarray:
        """sort + build in one call for callers that keep no other per-particle arrays."""
        order = self.sort(pos)
        self.build(pos[order])
        return order

    @property
    def mean_neighbours(self) -> float:
        return float(self.count.mean()) if self.count.size else 0.0
