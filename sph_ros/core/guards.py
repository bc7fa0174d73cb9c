"""The divergence guard: the checks that stop a step whose state blew up, non-finite or still
finite, so that the Simulation can put back its last good state (SimulationDiverged).

- a density beyond config.guard_density_ratio x rho0 (a finite blow-up a NaN check misses);
- a speed beyond speed_limit (a finite runaway below the density guard);
- a reduction (a sum or maximum a pass returns) that is not finite, named after the first
  particle array holding a non-finite value.
"""
from __future__ import annotations

import math

import numpy as np

from .integrate import norm2_max_sum

# The speed guard: no scene moves faster than this multiple of the fastest speed it can produce
# (a fall from the reference height or the container's top, plus the start, wall and interaction
# speeds); faster is a blow-up that is still finite (a tank at dx = 0.0112 m whose last column
# sat 0.0008 m from the wall reached 2 254 m/s in 0.01 s with every density below the guard).
GUARD_SPEED_FACTOR = 20.0


class Diverged(RuntimeError):
    """A pass found a non-finite value or a density beyond the guard; the Simulation turns it
    into SimulationDiverged with the step and time, and restores the last good state."""

    def __init__(self, quantity: str, what: str | None = None):
        self.quantity, self.what = quantity, what
        super().__init__(what or f"non-finite {quantity}")


class DivergenceGuard:
    """The guard of `fluid` (a Fluid), reading its particles, walls, interaction and config at
    every check."""

    def __init__(self, fluid):
        self.fluid = fluid
        self.start_speed = math.sqrt(norm2_max_sum(fluid.particles.vel)[0])
        self.speed_cap = 0.0      # the highest limit so far

    def check_density(self, rho: np.ndarray) -> None:
        """The guard for finite blow-ups, which a NaN check alone misses; NaN is caught too."""
        cfg = self.fluid.config
        top = float(rho.max())
        if not top <= cfg.guard_density_ratio * cfg.rest_density:
            what = None if not math.isfinite(top) else (
                f"density {top / cfg.rest_density:.3g} x rho0 exceeds guard_density_ratio = "
                f"{cfg.guard_density_ratio:g}")
            raise Diverged("densities", what)

    @property
    def speed_limit(self) -> float:
        """The speed guard's limit [m/s]: GUARD_SPEED_FACTOR x (sqrt(2 g H) with H the larger of
        the reference height and the container height, + the fastest start speed + the wall
        speed), + the speed the interaction can give (sqrt(2 |strength| radius)); never lower
        than it was at an earlier step (a liquid that fell under a stronger gravity, or was
        dragged by an interaction since cleared, keeps its speed for a while)."""
        F = self.fluid
        cfg = F.config
        g = max(cfg.gravity, 1e-3)
        fall = math.sqrt(2.0 * g * max(cfg.reference_height, F.walls.height,
                                       F.walls.target[1]))
        limit = GUARD_SPEED_FACTOR * (fall + self.start_speed + cfg.wall_speed)
        if F.interaction is not None:
            it = F.interaction
            limit += GUARD_SPEED_FACTOR * math.sqrt(2.0 * abs(it.strength) * it.radius)
        self.speed_cap = max(self.speed_cap, limit)
        return self.speed_cap

    def check_speed(self) -> None:
        """The guard for finite runaways that stay below the density guard."""
        top = math.sqrt(norm2_max_sum(self.fluid.particles.vel)[0])
        limit = self.speed_limit
        if not top <= limit:
            what = None if not math.isfinite(top) else (
                f"speed {top:.4g} m/s exceeds the speed guard's {limit:.4g} m/s")
            raise Diverged("velocities", what)

    def check_finite(self, value: float, quantity: str) -> None:
        """Raise Diverged when a reduction of `quantity` is not finite, naming the first
        particle array that holds a non-finite value."""
        if not math.isfinite(value):
            P = self.fluid.particles
            for name, arr in (("positions", P.pos), ("velocities", P.vel), ("densities", P.rho),
                              ("pressures", P.p), ("accelerations", P.acc)):
                if not np.all(np.isfinite(arr)):
                    quantity = name
                    break
            raise Diverged(quantity)
