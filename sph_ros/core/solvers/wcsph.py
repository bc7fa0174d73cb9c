"""Weakly compressible SPH (Monaghan 1994; Becker & Teschner 2007).

Pressure from the density error through an equation of state with a numerical speed of sound
c0 (about 10x the flow speed, so density varies ~1 %); explicit symplectic time integration
(kick-drift-kick or symplectic Euler) with the time step limited by the speed of sound.
"""
from __future__ import annotations

import math

from ..density import equation_of_state
from ..integrate import kick, max_norm2


class WCSPH:
    name = "wcsph"
    verlet_skin = True      # a step moves particles ~1 % of the support: the list is reused

    def __init__(self, sim):
        self.sim = sim
        self.configure()
        self._vmax2 = 0.0

    def configure(self) -> None:
        cfg = self.sim.config
        self._eos = equation_of_state(cfg.pressure_law)

    def initialise(self) -> None:
        sim = self.sim
        sim.update_neighbours()
        self._accelerations()
        self._vmax2 = max_norm2(sim.particles.vel)

    def _accelerations(self) -> None:
        sim = self.sim
        cfg, P = sim.config, sim.particles
        sim.compute_density()
        self._eos(P.rho, cfg.rest_density, cfg.c0, cfg.clamp_negative_pressure, P.p)
        sim.non_pressure_acceleration(P.acc)
        # the viscosities ride in the pressure pair loop: one traversal for every pair force
        sim.pressure_acceleration(sim.with_ghosts(P.p, hydrostatic=True), P.acc,
                                  artificial_viscosity=True, laminar_viscosity=True)

    def max_dt(self) -> float:
        sim = self.sim
        amax = math.sqrt(max_norm2(sim.particles.acc))
        sim.check_finite(amax, "accelerations")
        return sim.common_dt_limit(math.sqrt(self._vmax2), amax, sim.config.c0)

    def step(self, dt: float) -> None:
        sim = self.sim
        P = sim.particles
        kdk = sim.config.integrator == "kdk"
        vmax2, vsum2 = kick(P.vel, P.acc, 0.5 * dt if kdk else dt)
        sim.drift(dt)
        sim.update_neighbours()
        self._accelerations()
        if kdk:
            vmax2, vsum2 = kick(P.vel, P.acc, 0.5 * dt)
        sim.check_finite(vsum2, "velocities")
        self._vmax2 = vmax2

    def diagnostics(self) -> dict:
        return {"sound_speed": self.sim.config.c0}

    def snapshot(self):
        return self._vmax2

    def restore(self, state) -> None:
        self._vmax2 = state
