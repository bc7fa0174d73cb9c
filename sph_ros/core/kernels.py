"""Smoothing kernels normalised in 2-D, each with its radial derivative.

All kernels take the support radius R = 2h (zero for r >= R). The radial derivative dW/dr is
returned so that a pass forms the gradient as dW/dr * r_ij / |r_ij|; this keeps every pair
gradient exactly antisymmetric (r_ji = -r_ij bit for bit).

- poly6   (Mueller et al. 2003) W = 4 / (pi R^8) (R^2 - r^2)^3          density
- spiky   (Desbrun & Gascuel 1996) W = 10 / (pi R^5) (R - r)^3         pressure gradient
- spiky4  the sharper spiky variant W = 15 / (pi R^6) (R - r)^4        near-density (Clavet 2005)
- wendland_c2 (Wendland 1995) W = 7 / (pi R^2) (1 - q)^4 (1 + 4q), q = r/R   smooth, both roles
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .numba_config import JIT

POLY6, SPIKY, SPIKY4, WENDLAND_C2 = 0, 1, 2, 3
KERNEL_IDS = {"poly6": POLY6, "spiky": SPIKY, "spiky4": SPIKY4, "wendland_c2": WENDLAND_C2}

# config.kernel -> (density kernel, gradient kernel)
KERNEL_PAIRS = {"poly6_spiky": (POLY6, SPIKY), "wendland_c2": (WENDLAND_C2, WENDLAND_C2)}
NEAR_KERNEL = SPIKY4


# Every kernel is written branch-free: the support cut-off is a max(., 0) clamp instead of an
# early return, so the pair loops that call them compile to straight-line code that LLVM can
# vectorise (together with `specialise` below).


class specialise:
    """Compiled variants of a pair pass, one per set of compile-time choices (the kernel id,
    and for some passes whether a term is on). `factory(*key)` defines and returns a jitted
    pass whose choices are closure constants, so numba resolves them at compile time instead
    of branching on them in every pair: a branch on a runtime choice keeps the pair loops
    from vectorising.
    A closure over ints and bools caches like any other function; variants compile on first
    use. A closure over a compiled function does not: numba's cache key pickles it with an id
    new to each process, so it would compile again in every process (call a global jitted
    function with the closure's constants instead).

        density_pass = specialise(_density_pass)   ...   density_pass[kid](args)
    """

    def __init__(self, factory):
        self._factory = factory
        self._variants = {}
        self.__doc__ = factory.__doc__

    def __getitem__(self, key):
        key = key if isinstance(key, tuple) else (key,)
        fn = self._variants.get(key)
        if fn is None:
            fn = self._variants[key] = self._factory(*key)
        return fn


@njit(**JIT)
def kernel_w(kid, r, R):
    """W(r) for kernel `kid` with support radius R (0 for r >= R)."""
    if kid == POLY6:
        d = max(R * R - r * r, 0.0)
        return 4.0 / (math.pi * R ** 8) * d * d * d
    if kid == SPIKY:
        d = max(R - r, 0.0)
        return 10.0 / (math.pi * R ** 5) * d * d * d
    if kid == SPIKY4:
        d = max(R - r, 0.0)
        return 15.0 / (math.pi * R ** 6) * d * d * d * d
    q = r / R
    d = max(1.0 - q, 0.0)
    return 7.0 / (math.pi * R * R) * d * d * d * d * (1.0 + 4.0 * q)


@njit(**JIT)
def kernel_dw(kid, r, R):
    """dW/dr (<= 0) for kernel `kid` with support radius R (0 for r >= R)."""
    if kid == POLY6:
        d = max(R * R - r * r, 0.0)
        return -24.0 / (math.pi * R ** 8) * r * d * d
    if kid == SPIKY:
        d = max(R - r, 0.0)
        return -30.0 / (math.pi * R ** 5) * d * d
    if kid == SPIKY4:
        d = max(R - r, 0.0)
        return -60.0 / (math.pi * R ** 6) * d * d * d
    q = r / R
    d = max(1.0 - q, 0.0)
    return -140.0 / (math.pi * R ** 3) * q * d * d * d


@njit(**JIT)
def kernel_dw_r(kid, r, R):
    """(dW/dr) / r, so a pass forms grad W_ij = kernel_dw_r * r_ij. Poly6 and Wendland C2 need no
    division by r (their derivative has a factor r); the spiky family divides by max(r, 1e-9 R),
    which is finite at r = 0, where r_ij = 0 makes the gradient zero anyway."""
    if kid == POLY6:
        d = max(R * R - r * r, 0.0)
        return -24.0 / (math.pi * R ** 8) * d * d
    if kid == SPIKY:
        d = max(R - r, 0.0)
        return -30.0 / (math.pi * R ** 5) * d * d / max(r, 1e-9 * R)
    if kid == SPIKY4:
        d = max(R - r, 0.0)
        return -60.0 / (math.pi * R ** 6) * d * d * d / max(r, 1e-9 * R)
    d = max(1.0 - r / R, 0.0)
    return -140.0 / (math.pi * R ** 4) * d * d * d


@njit(parallel=True, **JIT)
def _w_1d(kid, r, R, derivative):
    out = np.empty_like(r)
    for i in prange(r.size):
        out[i] = kernel_dw(kid, r[i], R) if derivative else kernel_w(kid, r[i], R)
    return out


def kernel_w_array(kid: int, r, R: float) -> np.ndarray:
    """Vectorised W(r) for any array shape (for tests, tables and quadrature)."""
    r = np.asarray(r, dtype=np.float64)
    return _w_1d(kid, r.ravel(), float(R), False).reshape(r.shape)


def kernel_dw_array(kid: int, r, R: float) -> np.ndarray:
    """Vectorised dW/dr for any array shape."""
    r = np.asarray(r, dtype=np.float64)
    return _w_1d(kid, r.ravel(), float(R), True).reshape(r.shape)


def lattice_offsets(support_over_dx: float):
    """(x, y, r) of the nodes of a square lattice of unit spacing around the origin, out to
    past the support (in units of dx), as 2-D float arrays; the origin is included (r = 0)."""
    m = int(math.ceil(support_over_dx)) + 1
    i = np.arange(-m, m + 1, dtype=np.float64)
    x, y = np.meshgrid(i, i)
    return x, y, np.hypot(x, y)


def lattice_sum(kid: int, support_over_dx: float) -> float:
    """Sum of dx^2 W over an infinite square lattice at the origin (the rest density / rho0
    that a perfect lattice reads), used to calibrate rest values of the near-density."""
    _, _, r = lattice_offsets(support_over_dx)
    return float(kernel_w_array(kid, r, float(support_over_dx)).sum())
