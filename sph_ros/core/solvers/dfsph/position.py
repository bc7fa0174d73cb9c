"""The density solve as a position correction (solver.py, "Why the density solve moves
positions only"): what of its work the velocity and the pressure keep."""
from __future__ import annotations

import numpy as np

from .passes import push, with_images

FREE_SURFACE_DENSITY = 0.98  # below this fraction of rho0 (a cut kernel) a particle is at a
                             # free surface: the density solve's release of its pressure is kept


def position_correction(fluid, grad, min_neighbours: int, v_start, p_star, start, impact,
                        dt: float):
    """(velocity, pressure) after a density solve that corrects positions only, with the
    solve's own velocities and pressure still in fluid.particles (the drift's). The particles
    go on with v* and the pressure p* that made it (the warm start), except where the solve
    released the pressure of a particle at a free surface (fewer than min_neighbours
    neighbours or a density under FREE_SURFACE_DENSITY rho0): there the release is kept, and
    the liquid separates; and where a particle is in an impact (`impact`: v* compresses it by
    more than the solver's IMPACT_COMPRESSION_RATIO x the tolerance): there the velocity itself
    is wrong, and the solve's change is kept whole. `v_start` is v* with the push of the
    solve's starting stiffness `start` (None: none), which is taken back. The solver takes
    BK's whole step while a body touches the liquid (near_bodies), so no body is reached."""
    cfg, P = fluid.config, fluid.particles
    surface = (fluid.grid.count < min_neighbours) | (
        P.rho < FREE_SURFACE_DENSITY * cfg.rest_density)
    released = surface & (P.p <= 0.0) & (p_star > 0.0)
    keep = np.where(impact, P.p - p_star, np.where(released, -p_star, 0.0))
    change = keep if start is None else keep - start      # against v_start
    v_next = v_start.copy()
    if change.any():
        # zeros: rows after the images (bodies' boundary particles) hold no stiffness
        q_all = np.zeros(fluid.all_pos.shape[0])
        with_images(change / (P.rho * P.rho), P.n, fluid.ghosts.src, q_all)
        push(q_all, P.n, fluid.grid.nbr, fluid.grid.count, grad, -dt * cfg.mass, v_next, True)
    return v_next, p_star + keep


def near_bodies(fluid) -> np.ndarray:
    """Which fluid particles have a body's boundary particle among their neighbours. While
    any has, the added-mass coupling (rigid_body.py) takes the solves' impulses as they are,
    and the density solve's change is kept whole (BK's step): position-only around a heavy
    body dropped into a tank, the liquid under it compressed to 3.9 % against 2.2 %."""
    P = fluid.particles
    if not fluid.bodies:
        return np.zeros(P.n, dtype=bool)
    nbr, count = fluid.grid.nbr[:P.n], fluid.grid.count[:P.n]
    listed = np.arange(nbr.shape[1])[None, :] < count[:, None]
    return np.any(listed & (nbr >= fluid.bodies.start), axis=1)
