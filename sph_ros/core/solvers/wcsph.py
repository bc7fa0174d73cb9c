"""Weakly compressible SPH (Monaghan 1994; Becker & Teschner 2007).

Pressure from the density error through an equation of state with a numerical speed of sound
c0 (about 10x the flow speed, so density varies ~1 %); explicit symplectic time integration
(kick-drift-kick or symplectic Euler) with the time step limited by the speed of sound.

Density (SimConfig.density_model): the kernel sum over the neighbours at the new positions
(summation, the default), or the continuity equation with delta-SPH density diffusion
(continuity.py), advanced over the step with the velocities that drift the particles
(rho += dt d rho/dt at the new positions and the drift's velocities). The continuity density
starts from the kernel sum, raised to rho0 where the sum is short of it (a free surface,
whose kernel is cut: the liquid there is at the surface's pressure, zero).
"""
from __future__ import annotations

import math

import numpy as np

from ..continuity import continuity_rate, density_with_images
from ..density import equation_of_state
from ..integrate import norm2_max_sum
from .base import Solver


class WCSPH(Solver):
    name = "wcsph"
    verlet_skin = True      # a step moves particles ~1 % of the support: the list is reused
    precompressed = True    # the equation of state needs hydrostatic compression at rest

    def __init__(self, fluid):
        super().__init__(fluid)
        self._vmax2 = 0.0
        self.configure()

    def configure(self) -> None:
        self._eos = equation_of_state(self.fluid.config.pressure_law)

    def initialise(self) -> None:
        fluid = self.fluid
        fluid.update_neighbours()
        fluid.compute_density()
        if fluid.config.density_model == "continuity":
            P, rho0 = fluid.particles, fluid.config.rest_density

            def raised(rho, div, with_div):      # div v stays the kernel sum's
                np.maximum(P.rho, rho0, out=rho[:P.n])
            fluid.compute_density(raised)
        self._accelerations()
        self._vmax2 = norm2_max_sum(self.fluid.particles.vel)[0]

    def _density(self, dt: float) -> None:
        """The density of the new positions: the kernel sum, or rho + dt d rho/dt."""
        fluid = self.fluid
        cfg, P = fluid.config, fluid.particles
        if cfg.density_model != "continuity":
            fluid.compute_density()
            return
        n = P.n
        # images carry their source's density continued hydrostatically through the wall
        rho_all = density_with_images(fluid, P.rho)
        b = fluid.frame.body_force(cfg.gravity)[:6] if not fluid.frame.inertial else \
            (0.0, -cfg.gravity, 0.0, 0.0, 0.0, 0.0)

        def continuity(rho, div, with_div):
            drho = np.empty(n)
            continuity_rate[fluid.gradient_kernel, with_div](
                fluid.all_pos, fluid.all_vel, rho_all, n, fluid.grid.nbr, fluid.grid.count,
                cfg.mass, cfg.support, cfg.density_diffusion * cfg.h * cfg.c0,
                cfg.rest_density / cfg.c0 ** 2, *b, drho, div)
            rho[:n] = P.rho + dt * drho
        fluid.compute_density(continuity)

    def _accelerations(self) -> None:
        fluid = self.fluid
        cfg, P = fluid.config, fluid.particles
        self._eos(P.rho, cfg.rest_density, cfg.c0, cfg.clamp_negative_pressure, P.p)
        fluid.non_pressure_acceleration(P.acc)
        # the viscosities ride in the pressure pair loop: one traversal for every pair force
        fluid.pressure_acceleration(fluid.with_ghosts(P.p, hydrostatic=True), P.acc,
                                    artificial_viscosity=True, laminar_viscosity=True)

    def max_dt(self) -> float:
        fluid = self.fluid
        amax = math.sqrt(norm2_max_sum(fluid.particles.acc)[0])
        fluid.check_finite(amax, "accelerations")
        cfg = fluid.config
        dt = fluid.common_dt_limit(math.sqrt(self._vmax2), amax, cfg.c0)
        if fluid.alpha_peak > 0.0:
            # Monaghan's viscosity, nu = alpha c0 h / 8 in 2-D, is explicit here: below alpha 4
            # the sound-speed CFL is the tighter limit
            dt = min(dt, cfg.viscous_number * 8.0 * cfg.h / (fluid.alpha_peak * cfg.c0))
        return dt

    def step(self, dt: float) -> None:
        fluid = self.fluid
        P = fluid.particles
        kdk = fluid.config.integrator == "kdk"
        vmax2, vsum2 = fluid.kick(P.vel, P.acc, 0.5 * dt if kdk else dt)
        fluid.drift(dt)
        fluid.update_neighbours()
        self._density(dt)
        self._accelerations()
        if kdk:
            vmax2, vsum2 = fluid.kick(P.vel, P.acc, 0.5 * dt)
        fluid.check_finite(vsum2, "velocities")
        self._vmax2 = vmax2

    def diagnostics(self) -> dict:
        return {"sound_speed": self.fluid.config.c0}

    def snapshot(self):
        return self._vmax2

    def restore(self, state) -> None:
        self._vmax2 = state
