"""Density by the continuity equation with delta-SPH density diffusion (WCSPH's second density
model; SimConfig.density_model = "continuity").

    d rho_i / dt = rho_i sum_j V_j (v_i - v_j) . grad W_ij
                   + delta h c0 sum_j V_j psi_ij . grad W_ij,      V_j = m / rho_j,
    psi_ij = 2 (rho_j^D - rho_i^D) (x_j - x_i) / |x_ij|^2,
    rho_j^D - rho_i^D = (rho_j - rho_i) - rho0 b . (x_j - x_i) / c0^2

The first sum is the SPH continuity equation (Monaghan 1992); the second is the density
diffusion of delta-SPH (Molteni & Colagrossi 2009; Antuono et al. 2010, "Free-surface flows
solved by means of SPH schemes with numerical diffusive terms", Comput. Phys. Commun. 181),
which damps the density's high-frequency noise that a continuity density otherwise keeps. The
hydrostatic part of the density difference is taken out of the diffusion (Fourtakas et al.
2019, "Local uniform stencil (LUST) boundary condition for arbitrary 3-D boundaries in
parallel smoothed particle hydrodynamics (SPH) models", Comput. Fluids 190), so a liquid at
rest keeps its hydrostatic density instead of diffusing it away; b is the body acceleration
(gravity, and the container's motion, body_force.py) at the pair's midpoint and the linear
equation of state's c0^2 converts pressure to density.

Why a second model: the summation density of a thin sheet is short of rho0 by the part of the
kernel that lies outside it (a film two spacings thick reads 0.8-0.9 rho0), so its pressure is
zero until the sheet has thickened; the continuity density follows the sheet's own compression
instead. The wall images take part with their source's density continued hydrostatically
through the wall (walls.pressure_to_ghosts applied to the density), so the diffusion sees no
jump at a wall.
"""
from __future__ import annotations

import math

from numba import njit, prange

import numpy as np

from .body_force import pressure_to_images
from .kernels import kernel_dw_r, specialise
from .numba_config import JIT
from .walls import pressure_to_ghosts


def _continuity_rate(kid, with_div):
    @njit(parallel=True, **JIT)
    def continuity_rate(pos, vel, rho, n, nbr, count, mass, R, diffusion, rho0_c2, b0x, b0y,
                        kxx, kxy, kyx, kyy, drho, div):
        """drho_i = d rho_i / dt (module docstring) over fluid and images (rho: the fluid's
        densities, then the images' continued hydrostatically); with_div also div v_i, as
        density.density_pass gives it, for the viscosity switch. diffusion = delta h c0."""
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            vxi, vyi, ri = vel[i, 0], vel[i, 1], rho[i]
            sc = 0.0
            sd = 0.0
            dv = 0.0
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r2 = dx * dx + dy * dy
                if r2 <= 0.0:
                    continue
                c = kernel_dw_r(kid, math.sqrt(r2), R)        # grad W_ij = c (x_i - x_j)
                vj = mass / rho[j]
                vr = (vxi - vel[j, 0]) * dx + (vyi - vel[j, 1]) * dy
                sc += vj * c * vr
                mx = 0.5 * (xi + pos[j, 0])
                my = 0.5 * (yi + pos[j, 1])
                bx = b0x + kxx * mx + kxy * my
                by = b0y + kyx * mx + kyy * my
                hyd = rho0_c2 * (bx * (pos[j, 0] - xi) + by * (pos[j, 1] - yi))
                # psi_ij . grad W_ij = -2 (rho_j^D - rho_i^D) c
                sd -= vj * 2.0 * (rho[j] - ri - hyd) * c
                if with_div:
                    dv -= vr * c
            drho[i] = ri * sc + diffusion * sd
            if with_div:
                div[i] = mass * dv / ri
    return continuity_rate


continuity_rate = specialise(_continuity_rate)


def density_with_images(fluid, rho: np.ndarray) -> np.ndarray:
    """The fluid's densities, then each image's: its source's continued through the wall along
    the hydrostatic gradient rho0 b / c0^2 (the pressure's continuation, Fluid.with_ghosts,
    through the linear equation of state); a body's boundary particles keep theirs."""
    P, cfg = fluid.particles, fluid.config
    out = fluid.all_rho.copy()
    out[:P.n] = rho
    k = cfg.rest_density / cfg.c0 ** 2
    if not fluid.frame.inertial:
        b = fluid.frame.body_force(cfg.gravity)[:6]
        pressure_to_images(rho, P.pos, P.n, fluid.ghosts.src, fluid.ghosts.pos, k, *b, False,
                           out)
    else:
        pressure_to_ghosts(rho, P.pos, P.n, fluid.ghosts.src, fluid.ghosts.pos, k, cfg.gravity,
                           False, out)
    return out
