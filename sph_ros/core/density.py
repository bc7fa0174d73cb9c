"""Density by the SPH interpolation sum, near-density, and the equations of state.

    rho_i = (m W(0) + sum_j m W(r_ij)) / S                 (self term and wall images included)
    rho_near_i = m (W_near(0) + sum_j W_near(r_ij))         (Clavet et al. 2005)

S is the kernel's sum over a perfect lattice (sum dx^2 W, e.g. 1.0023 for poly6 at h = 1.5 dx),
so a liquid at rest reads exactly rho0 instead of a kernel-dependent offset that the equation
of state would turn into a spurious pressure (c0^2 times the offset, comparable to the
hydrostatic pressure). Passes loop over the fluid particles i < n; j indexes the combined
fluid + ghost arrays of the neighbour list.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernels import kernel_dw_r, kernel_w, specialise
from .numba_config import JIT


def _density_pass(kid, gid=-1):
    """rho_i = (m / lattice) (W(0) + sum_j W(r_ij)): the density sum (lattice = S) or, with the
    near kernel and lattice = 1, the near-density (Clavet et al. 2005: large only where
    particles cluster). With a gradient kernel gid (density_pass[kid, gid]) the same pair loop
    also gives the velocity divergence div v_i = (1 / rho_i) sum_j m (v_j - v_i) . grad W_ij,
    which viscosity_switch.py turns into each particle's artificial viscosity; without one,
    vel and div are not read."""
    with_div = gid >= 0

    @njit(parallel=True, **JIT)
    def density_pass(pos, vel, n, nbr, count, mass, R, lattice, rho, div):
        scale = mass / lattice
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            s = kernel_w(kid, 0.0, R)
            d = 0.0
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r = math.sqrt(dx * dx + dy * dy)
                s += kernel_w(kid, r, R)
                if with_div:
                    d += ((vel[j, 0] - vel[i, 0]) * dx
                          + (vel[j, 1] - vel[i, 1]) * dy) * kernel_dw_r(gid, r, R)
            rho[i] = scale * s
            if with_div:
                div[i] = mass * d / rho[i]
    return density_pass


density_pass = specialise(_density_pass)


@njit(**JIT)
def pressure_linear(rho, rho0, c0, clamp, p):
    """p = c0^2 (rho - rho0)."""
    k = c0 * c0
    for i in range(rho.shape[0]):
        v = k * (rho[i] - rho0)
        p[i] = max(v, 0.0) if clamp else v


@njit(**JIT)
def pressure_tait(rho, rho0, c0, clamp, p):
    """p = B ((rho/rho0)^7 - 1), B = rho0 c0^2 / 7 (Monaghan 1994; Becker & Teschner 2007)."""
    B = rho0 * c0 * c0 / 7.0
    for i in range(rho.shape[0]):
        v = B * ((rho[i] / rho0) ** 7 - 1.0)
        p[i] = max(v, 0.0) if clamp else v


@njit(**JIT)
def near_pressure(rho_near, rest, k_near, p_near):
    """Near-pressure from the near-density excess over its lattice rest value (self term
    included in both), so a liquid at rest
    feels none and only clustering (particles closer than the rest spacing) is pushed apart."""
    for i in range(rho_near.shape[0]):
        p_near[i] = k_near * max(rho_near[i] - rest, 0.0)


def equation_of_state(law: str):
    return {"linear": pressure_linear, "tait": pressure_tait}[law]


def hydrostatic_density(law: str, rho0: float, c0: float, g: float, depth):
    """Density that the equation of state needs to hold p = rho0 g depth (for scene set-up)."""
    p = rho0 * g * np.asarray(depth, dtype=np.float64)
    if law == "linear":
        return rho0 + p / (c0 * c0)
    B = rho0 * c0 * c0 / 7.0
    return rho0 * (1.0 + p / B) ** (1.0 / 7.0)
