"""Particle state in one place. Arrays are kept in neighbour-grid cell order; `ids` maps each
row back to the particle's original index so callers see stable particle numbering."""
from __future__ import annotations

import numpy as np
from numba import njit

from .numba_config import JIT


@njit(**JIT)
def _gather_rows(src, order, out):
    for k in range(order.shape[0]):
        out[k] = src[order[k]]


@njit(**JIT)
def _gather_state(order, pos, vel, acc, rho, p, ids):
    """The six arrays every solver has, reordered in one parallel pass."""
    n = order.shape[0]
    out = (np.empty_like(pos), np.empty_like(vel), np.empty_like(acc), np.empty_like(rho),
           np.empty_like(p), np.empty_like(ids))
    for k in range(n):
        o = order[k]
        out[0][k] = pos[o]
        out[1][k] = vel[o]
        out[2][k] = acc[o]
        out[3][k] = rho[o]
        out[4][k] = p[o]
        out[5][k] = ids[o]
    return out


def gather(array: np.ndarray, order: np.ndarray) -> np.ndarray:
    """array[order] in parallel (numpy's fancy indexing is single-threaded)."""
    out = np.empty_like(array)
    _gather_rows(array, order, out)
    return out


class Particles:
    def __init__(self, positions: np.ndarray, velocities: np.ndarray, rest_density: float):
        n = positions.shape[0]
        self.pos = np.ascontiguousarray(positions, dtype=np.float64).copy()
        self.vel = np.ascontiguousarray(velocities, dtype=np.float64).copy()
        self.acc = np.zeros((n, 2))
        self.rho = np.full(n, float(rest_density))
        self.p = np.zeros(n)
        self.ids = np.arange(n, dtype=np.int64)
        self._names = ["pos", "vel", "acc", "rho", "p", "ids"]

    @property
    def n(self) -> int:
        return self.pos.shape[0]

    def add(self, name: str, array: np.ndarray) -> None:
        """Register a solver's own per-particle array so it follows every reordering."""
        if array.shape[0] != self.n:
            raise ValueError(f"per-particle array {name!r} has {array.shape[0]} rows, expected {self.n}")
        setattr(self, name, array)
        if name not in self._names:
            self._names.append(name)

    def reorder(self, order: np.ndarray) -> None:
        self.pos, self.vel, self.acc, self.rho, self.p, self.ids = _gather_state(
            order, self.pos, self.vel, self.acc, self.rho, self.p, self.ids)
        for name in self._names[6:]:
            setattr(self, name, gather(getattr(self, name), order))

    def in_id_order(self, array: np.ndarray) -> np.ndarray:
        """A copy of a per-particle array indexed by original particle id."""
        out = np.empty_like(array)
        out[self.ids] = array
        return out

    def snapshot(self) -> dict:
        return {name: getattr(self, name).copy() for name in self._names}

    def restore(self, snap: dict) -> None:
        for name, arr in snap.items():
            setattr(self, name, arr)
