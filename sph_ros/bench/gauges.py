"""Flow observables measured from particle state, as an experimenter's gauge would.

- `surge_front`: a line gauge along the floor. The front is the far end of the liquid that is
  connected to the back wall along the floor: particles below the gauge height, walked from the
  back wall in x, until the first gap wider than `max_gap` (a droplet that far ahead no longer
  interacts with the liquid behind it, so it is spray, not front).
- `floor_pressure`: the pressure the bottom particles extrapolate to y = 0 along the hydrostatic
  gradient (p_i + rho0 g y_i), averaged, so a particle's height above the floor is not an error.
"""
from __future__ import annotations

import numpy as np


def surge_front(positions: np.ndarray, gauge_height: float, max_gap: float) -> float:
    """x of the front of the floor-connected liquid [m]; 0 when no particle is below the gauge."""
    x = np.sort(positions[positions[:, 1] < gauge_height, 0])
    if x.size == 0:
        return 0.0
    gaps = np.flatnonzero(np.diff(x) > max_gap)
    # The liquid starts at the back wall x = 0; a first particle far from it is spray too.
    if x[0] > max_gap:
        return 0.0
    return float(x[gaps[0]] if gaps.size else x[-1])


def floor_pressure(positions: np.ndarray, pressures: np.ndarray, rest_density: float,
                   gravity: float, layer: float) -> float:
    """Mean of p + rho0 g y over particles with y < layer [Pa]."""
    bottom = positions[:, 1] < layer
    if not bottom.any():
        return float("nan")
    return float(np.mean(pressures[bottom] + rest_density * gravity * positions[bottom, 1]))
