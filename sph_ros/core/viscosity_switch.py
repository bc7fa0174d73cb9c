"""The compression switch of Monaghan's artificial viscosity: alpha rises where the liquid is
compressed fast (an impact, a jet landing) and stays at its base value elsewhere.

Morris & Monaghan (1997, J. Comput. Phys. 136, 41) give every particle its own alpha, raised by
the compression rate and relaxing back over a time tau:

    d alpha/dt = -(alpha - alpha_min) / tau + max(-div v, 0) (alpha_max - alpha)

Here alpha takes, at every step, the value at which the two terms balance, with
tau = h / (SWITCH_SCALE c0):

    alpha = alpha_min + (alpha_max - alpha_min) x / (1 + x),   x = max(-div v, 0) h / (SWITCH_SCALE c0)

So alpha has no memory: it follows the compression at once, with no rise time (a wall impact
lasts about a millisecond, less than any useful tau) and no decay after it.

A free-slip impact is otherwise elastic in SPH: the compression a wall impact stores in the
particles (c0^2 (drho/rho)^2 / 2 per unit mass, equal to the kinetic energy it stopped, whatever
c0 is) is given back within a millisecond, and the only free direction in a corner is up the
wall, so a dam break's tongue leaves the corner faster than it arrived. With alpha near 1 where
the tongue hits, that energy is dissipated as a real impact's is (by turbulence, splash and
sound); a surge along a floor, a tank at rest, a film sliding along a wall and a rigid motion
have div v <= 0 nowhere faster than the switch's scale and keep alpha_min.
"""
from __future__ import annotations

import math

from numba import njit

from .numba_config import JIT

# The switch's sensitivity: x = 1 at a compression rate of SWITCH_SCALE c0 / h. Where the tongue
# of the Buchner dam break hits the far wall at 4.5 m/s (H/40) the largest x reads 4 (WCSPH) and
# 2.6 (DFSPH) at instants 2.5 ms apart; a WCSPH tank at rest keeps alpha below 0.053
# (x < 0.003), an accelerated tank single surface particles at 0.14 (x ~ 0.1)
SWITCH_SCALE = 0.02


@njit(**JIT)
def compression_switch(div, h, c0, alpha_min, alpha_max, alpha):
    """alpha_i of every particle from its velocity divergence div_i [1/s]; returns the largest.
    Written as 1 - 1/(1 + x) so that a speed of sound too small to divide by (x = inf) gives
    alpha_max, not NaN."""
    denom = SWITCH_SCALE * c0
    k = h / denom if denom > 0.0 else math.inf
    span = alpha_max - alpha_min
    peak = alpha_min
    for i in range(div.shape[0]):
        x = -div[i] * k if div[i] < 0.0 else 0.0
        a = alpha_min + span * (1.0 - 1.0 / (1.0 + x))
        alpha[i] = a
        peak = max(peak, a)
    return peak
