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
wall, so a dam break's tongue leaves the corner faster than it arrived. With alpha near
alpha_max where the tongue hits, that energy is dissipated as a real impact's is (by
turbulence, splash and sound); a surge along a floor, a tank at rest, a film sliding along a wall and a rigid motion
have div v <= 0 nowhere faster than the switch's scale and keep alpha_min.
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw_r, specialise
from .numba_config import JIT
from .walls import BOTTOM, LEFT, RIGHT, TOP, _mirror

# The switch's sensitivity: x = 1 at a compression rate of SWITCH_SCALE c0 / h. With 0.005 and
# alpha_max 3 the particles where the tongue of the Marrone dam break hits the far wall reach
# alpha 2.3-2.8 (H/80, H/40); the highest particle on the wall then peaks at 1.7-2.3 H at H/40
# and H/80 for both solvers, where 0.02 and alpha_max 1 let it reach the lid at H/80. alpha_max
# 5 gives DFSPH no lower run-up (2.04-2.37 H at H/80 against 2.20-2.32) and slows WCSPH's
# coarse surge (first impact at T = 2.84 at H/20, against 2.74)
SWITCH_SCALE = 0.005
# blocks a thread takes at a time in the sweep (numba.parallel_chunksize): most blocks of a
# splashed liquid's bounding box are empty and the full ones sit together, so one equal share
# of the blocks per thread would leave a thread idle
CHUNK = 4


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


@njit(**JIT)
def _velocity_of(vel, j, n, s, c, vW, vH):
    """Velocity of neighbour j: a fluid particle's own, or an image's (its source s mirrored
    across the walls of code c about their velocity)."""
    if j < n:
        return vel[j, 0], vel[j, 1]
    return (_mirror(c, LEFT, RIGHT, 0.0, vel[s, 0], 0.0, vW)[1],
            _mirror(c, BOTTOM, TOP, 0.0, vel[s, 1], 0.0, vH)[1])


@njit(**JIT)
def _partner(i, j, n, src, code):
    """(s, c) of the pair (i, j) that the sweep takes from i: j itself (c = 0) or, for an
    image, its source s and reflection code c; s = -1 where the pair is taken from the other
    side (each fluid pair once, from its lower index; an image pair with its mirror, from s;
    a body's boundary particle, after the images, never: Fluid.pairwise_viscosity)."""
    if j < n:
        return (j, 0) if j > i else (-1, 0)
    if j - n >= src.shape[0]:
        return (-1, 0)     # a body's boundary particle: bodies.py takes those pairs
    s = src[j - n]
    return (s, code[j - n]) if s >= i else (-1, 0)


@njit(**JIT)
def _kick_pair(vel, i, j, n, s, c, fx, fy):
    """i gets (fx, fy), its partner the opposite: fluid j directly, an image's source s the
    mirror image across the walls of c (a particle's own image follows it)."""
    vel[i, 0] += fx
    vel[i, 1] += fy
    if j < n:
        vel[j, 0] -= fx
        vel[j, 1] -= fy
    elif s != i:
        vel[s, 0] -= -fx if c & (LEFT | RIGHT) else fx
        vel[s, 1] -= -fy if c & (BOTTOM | TOP) else fy


# inlined into the sweep's closure, where kid is a constant: a closure that holds a compiled
# function instead of ints would miss numba's cache in every process (its key pickles the
# function, with an id new to each process) and recompile
@njit(inline="always", **JIT)
def _block_impulses(kid, first, stop, pos, rho, vel, n, nbr, count, src, code, vW, vH, alpha,
                    eps, k, R, hot):
    """Monaghan's artificial viscosity applied as pair impulses, each pair solved exactly.

    For one approaching pair (u = v_ij . r_ij < 0) the viscosity of pressure_force.py alone
    gives du/dt = -lam u with lam = -2 (alpha_i + alpha_j) c0 h m F r^2 / ((r^2 + 0.01 h^2)
    (rho_i + rho_j)), F = (dW/dr)/r < 0. The pair is given the exact solution over dt,
    u -> u exp(-lam dt), as equal and opposite velocity changes along r_ij, and the pairs are
    taken one after another, each from the velocities the previous ones left (Shardlow 2003's
    splitting of dissipative particle dynamics). No pair's approach is ever reversed, however
    large alpha dt is, so the step needs no viscous limit; momentum is conserved pair by pair
    and every update only removes kinetic energy. A wall image moves with its source, so a
    pair (i, image of s) and its mirror (s, image of i) are one pair: they have the same
    approach speed, and taken together (once, from the lower index) i gets f r_ij and s the
    mirror image of -f r_ij, which decays u exactly and keeps the momentum along the wall (the
    wall pushes only along its normal). A particle's pair with its own image gives it f r_ij
    alone: its image follows it. These are the pair impulses of particles first..stop-1, in
    index order."""
    last = alpha.shape[0] - 1
    every = hot.shape[0] == 0
    for i in range(first, stop):
        if not every and hot[i] == 0:
            continue
        xi, yi, ri = pos[i, 0], pos[i, 1], rho[i]
        ai = alpha[0] if last == 0 else alpha[i]
        for kk in range(count[i]):
            j = nbr[i, kk]
            a_ij = ai + alpha[min(j, last)]
            if a_ij <= 0.0:
                continue              # no viscosity left to this pair
            s, c = _partner(i, j, n, src, code)
            if s < 0:
                continue
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            r2 = dx * dx + dy * dy
            if r2 <= 0.0:
                continue
            vjx, vjy = _velocity_of(vel, j, n, s, c, vW, vH)
            u = (vel[i, 0] - vjx) * dx + (vel[i, 1] - vjy) * dy
            if u >= 0.0:
                continue
            lam_dt = k * a_ij * kernel_dw_r(kid, math.sqrt(r2), R) * (
                r2 / ((r2 + eps) * (ri + rho[j])))
            # half the change of u, along r_ij / r^2, to each side
            f = 0.5 * u * (math.exp(-lam_dt) - 1.0) / r2
            _kick_pair(vel, i, j, n, s, c, f * dx, f * dy)


def _pairwise_viscosity(kid):
    """Monaghan's artificial viscosity as exact pair impulses (_block_impulses), on all threads.

    Each pair stays exact and the sweep still conserves momentum. The particles are in cell
    order on the neighbour list's grid, numbered row by row, whose cells a support spans
    `reach` of (neighbours.py), and a pair is taken from its lower index, so the pairs of cell
    (cx, cy) touch only cells cx..cx+reach of row cy and cx-reach..cx+reach of rows
    cy+1..cy+reach (a mirror pair's source lies within the support of i as its image does).
    Blocks of 2 reach cells of a row fall into 2 (reach + 1) classes by their row modulo
    reach + 1 and the parity of their number in it, and two blocks of one class touch
    disjoint particles: the sweep takes the classes one after another, the blocks of a class
    in parallel (CHUNK at a time: the caller sets numba.parallel_chunksize) and the pairs of a
    block in index order. The order, and so the result, does not depend on the number of
    threads."""
    @njit(parallel=True, **JIT)
    def pairwise_viscosity(pos, rho, vel, n, nbr, count, src, code, vW, vH, mass, R, h, alpha,
                           c0, dt, cell_start, nx, reach, hot):
        """cell_start[c]:cell_start[c + 1] is cell c of the fluid (cell order, nx cells a row,
        `reach` cells to a support)."""
        eps = 0.01 * h * h
        k = -2.0 * c0 * h * mass * dt
        rows = (cell_start.shape[0] - 1) // nx
        width = 2 * reach                  # cells of a block
        blocks = (nx + width - 1) // width
        stride = reach + 1                 # rows between two blocks of one class
        for cls in range(2 * stride):
            row0, block0 = cls // 2, cls % 2
            nr, nb = (rows - row0 + stride - 1) // stride, (blocks - block0 + 1) // 2
            for t in prange(nr * nb):
                r = stride * (t // nb) + row0
                b = 2 * (t % nb) + block0
                first = cell_start[r * nx + b * width]
                stop = cell_start[r * nx + min((b + 1) * width, nx)]
                _block_impulses(kid, first, stop, pos, rho, vel, n, nbr, count, src, code, vW,
                                vH, alpha, eps, k, R, hot)
    return pairwise_viscosity


pairwise_viscosity = specialise(_pairwise_viscosity)


@njit(**JIT)
def mark_hot(alpha, n, nbr, count, src, hot):
    """hot[i] = 1 for every fluid particle with alpha_i > 0 and for its neighbours (an image's
    source; a body's boundary particle has none): the particles a pair with some viscosity
    starts from."""
    hot[:] = 0
    for e in range(n):
        if alpha[e] > 0.0:
            hot[e] = 1
            for kk in range(count[e]):
                j = nbr[e, kk]
                if j - n < src.shape[0]:          # not a body's boundary particle
                    hot[j if j < n else src[j - n]] = 1
