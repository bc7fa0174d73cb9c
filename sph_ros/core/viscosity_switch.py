"""The compression switch of Monaghan's artificial viscosity: alpha rises where the liquid is
compressed fast (an impact, a jet landing) and stays at its base value elsewhere.

Morris & Monaghan (1997, J. Comput. Phys. 136, 41) give every particle its own alpha, driven by
the compression rate and relaxing back over a few sound-crossing times:

    d alpha/dt = -(alpha - alpha_min) / tau + max(-div v, 0) (alpha_max - alpha),  tau = h / (l c0)

The relaxation time tau is a fraction of a WCSPH step's sound-crossing time and shorter than a
DFSPH step, so alpha is used at its quasi-steady value, the fixed point of that equation:

    alpha = alpha_min + (alpha_max - alpha_min) x / (1 + x),   x = max(-div v, 0) h / (l c0)

A free-slip impact is otherwise elastic in SPH: the compression a wall impact stores in the
particles (c0^2 (drho/rho)^2 / 2 per unit mass, equal to the kinetic energy it stopped, whatever
c0 is) is given back within a millisecond, and the only free direction in a corner is up the
wall, so a dam break's tongue leaves the corner faster than it arrived. With alpha near 1 where
the tongue hits, that energy is dissipated as a real impact's is (by turbulence, splash and
sound); a surge along a floor, a tank at rest, a film sliding along a wall and a rigid motion
have div v <= 0 nowhere faster than the switch's scale and keep alpha_min.
"""
from __future__ import annotations

from numba import njit

from .numba_config import JIT

# l of the switch: x = 1 at a compression rate of SWITCH_SCALE c0 / h (a pair closing a kernel
# radius in 1 / SWITCH_SCALE sound-crossing times): a wall impact at the flow speed gives
# x ~ 10-40, the acoustic noise of a weakly compressible liquid x < 0.1
SWITCH_SCALE = 0.02


@njit(**JIT)
def compression_switch(div, h, c0, alpha_min, alpha_max, alpha):
    """alpha_i of every particle from its velocity divergence div_i [1/s]; returns the largest."""
    k = h / (SWITCH_SCALE * c0)
    span = alpha_max - alpha_min
    peak = alpha_min
    for i in range(div.shape[0]):
        x = max(-div[i] * k, 0.0)
        a = alpha_min + span * x / (1.0 + x)
        alpha[i] = a
        peak = max(peak, a)
    return peak
