"""A one-level constraint solve (cg.py) as one compiled call: the CG loop, its restarts on the
active set, the releases, the projection onto p >= 0 and the best accepted iterate, with no
Python between the passes. Each call into numba checks and unboxes its arguments (5-10 us for
the fifteen arrays of a pass), and a solve makes three such calls an iteration and two to three
a restart: at 5 000 particles that was a tenth of a step.

The control flow is ConstraintSolve's (cg.py documents what each part is for), statement for
statement, so the solve takes the same iterations to the same rounding: compiled without
fastmath (numba_config.JIT_EXACT), the scalar arithmetic between the passes is Python's, and
the passes are the same compiled functions that the Python loop calls.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ...numba_config import JIT_EXACT
from ...walls import image_velocities
from .passes import (apply_matrix, cg_setup, cg_update, clamp_held, continuity_error, direction,
                     push, release_held, release_negative, with_images)

@njit(**JIT_EXACT)
def _largest(e, n):
    """max(e), NaN if any entry is NaN (as numpy's), 0 without particles."""
    if n == 0:
        return 0.0
    m = e[0]
    for i in range(1, n):
        x = e[i]
        if x > m or x != x:
            m = x
            if x != x:
                return x
    return m


# The arguments travel in four tuples (numba unpacks them at no cost), one per kind:
#   pairs  = (n, nbr, count, grad, src, code, vW, vH, all_vel, rigid_start): the pair loops'
#            lists, the walls' velocity and the bodies' rows (from rigid_start on; n_all without)
#   fields = (vel, rho, rho_c, beta, base, pressure): what the solve reads and changes
#   work   = (e, z, Ap, q, dv, p, p_old, active, q_all, v_all, best_vel, best_pressure)
#   const  = (cdt, cm, rho0, density, kick_scale, release_scale, tolerance, accept, max_error,
#             max_iterations, active_min, release_fraction, stall, neg_restart):
#            ConstraintSolve's numbers


@njit(**JIT_EXACT)
def fresh_error(pairs, fields, work, const):
    """e of the current velocities (ConstraintSolve._fresh_error); returns max e. The bodies'
    rows move at their rigid velocity in the pass and hold no velocity change after it."""
    n, nbr, cnt, grad, src, code, vW, vH, all_vel, rigid_start = pairs
    vel, rho, rho_c, beta, base, pressure = fields
    e, z, Ap, q, dv, p, p_old, active, q_all, v_all, best_vel, best_pressure = work
    cdt, cm, rho0, density = const[0], const[1], const[2], const[3]
    image_velocities(vel, n, src, code, vW, vH, v_all)
    for r in range(rigid_start, v_all.shape[0]):
        v_all[r, 0] = all_vel[r, 0]
        v_all[r, 1] = all_vel[r, 1]
    continuity_error(v_all, n, rho_c, nbr, cnt, grad, cm, rho0, density, e)
    for r in range(rigid_start, v_all.shape[0]):
        v_all[r, 0] = 0.0
        v_all[r, 1] = 0.0
    return _largest(e, n)


@njit(**JIT_EXACT)
def _release(pairs, fields, work, const):
    """Push the release q, zero the released pressure, the fresh error (ConstraintSolve._release);
    returns max e."""
    n, nbr, cnt, grad, src, code, vW, vH, all_vel, rigid_start = pairs
    vel, rho, rho_c, beta, base, pressure = fields
    q, q_all = work[3], work[8]
    with_images(q, n, src, q_all)
    push(q_all, n, nbr, cnt, grad, const[4], vel, True)
    release_held(q, base, pressure)
    return fresh_error(pairs, fields, work, const)


@njit(**JIT_EXACT)
def _cg_setup(pairs, fields, work, const):
    vel, rho, rho_c, beta, base, pressure = fields
    e, z, q, active = work[0], work[1], work[3], work[7]
    return cg_setup(e, beta, rho, base, pressure, pairs[2], const[10], const[0], const[5], active,
                    q, z)


@njit(**JIT_EXACT)
def _setup(iterations, setup_res, emax, pairs, fields, work, const):
    """ConstraintSolve._setup without the coarse level: returns (r.z, residual, compression,
    held residual, emax, active count); the residual is the next restart's setup_res."""
    tolerance, release_fraction, stall = const[6], const[11], const[12]
    rz, r, h, comp, k = _cg_setup(pairs, fields, work, const)
    if h > release_fraction * tolerance:
        emax = _release(pairs, fields, work, const)
        rz, r, h, comp, k = _cg_setup(pairs, fields, work, const)
    elif (r <= tolerance and tolerance < r + h and iterations > 0
          and r + h >= stall * setup_res):
        release_held(work[3], fields[4], fields[5])
        rz, r, h, comp, k = _cg_setup(pairs, fields, work, const)
    return rz, r + h, comp, h, emax, k


@njit(**JIT_EXACT)
def _project(emax, pairs, fields, work, const):
    """ConstraintSolve._project: p >= 0 (released exactly unless negligible); returns emax."""
    vel, rho, rho_c, beta, base, pressure = fields
    if release_negative(rho, beta, base, pressure, work[7], const[0], work[3]) > \
            const[11] * const[6]:
        return _release(pairs, fields, work, const)
    clamp_held(base, pressure)
    return emax


@njit(**JIT_EXACT)
def _restore_best(pairs, fields, work, const):
    """The best accepted iterate back in vel and pressure, with its error; returns max e."""
    fields[0][:] = work[10]
    fields[5][:] = work[11]
    return fresh_error(pairs, fields, work, const)


@njit(**JIT_EXACT)
def solve_one_level(pairs, fields, work, const, emax):
    """ConstraintSolve.run from its starting error e (and its max, emax): set-up, CG iterations
    with restarts, the final projection, and the best accepted iterate where it beats the
    last. Returns (iterations, residual, compression, emax)."""
    n, nbr, cnt, grad, src, code, vW, vH, all_vel, rigid_start = pairs
    vel, rho, rho_c, beta, base, pressure = fields
    e, z, Ap, q, dv, p, p_old, active, q_all, v_all, best_vel, best_pressure = work
    (cdt, cm, rho0, density, kick_scale, release_scale, tolerance, accept, max_error,
     max_iterations, active_min, release_fraction, stall, neg_restart) = const
    iterations = neg = 0
    has_best, best_res, best_comp = False, 0.0, 0.0
    rz, res, comp, held, emax, n_active = _setup(0, 0.0, emax, pairs, fields, work, const)
    setup_res = res
    none2 = np.zeros((0, 2))     # no velocity change to carry (direction)
    b = 0.0
    first = True
    while True:
        if not first:
            # _iterate(p): one CG step along p
            p, p_old = p_old, p
            direction(z, none2, b, p_old, none2, p, none2)
            pap = apply_matrix(p, dv, True, n, src, code, nbr, cnt, grad, kick_scale, cm, rho,
                               q_all, v_all, Ap)
            if not pap > 0.0:
                break
            rz_old = rz
            rz, res_a, res_i, comp, neg, emax = cg_update(
                rz / pap, p, dv, Ap, e, vel, rho, base, pressure, active, beta, cnt,
                active_min, cdt, z)
            res = res_a + res_i + held
            iterations += 1
            capped = max_error > 0.0 and emax > max_error
            if ((res_a <= tolerance and (neg != 0 or not capped)) or res_i > res_a
                    or (neg > neg_restart * n_active and res > accept and not density)):
                if neg != 0:
                    emax = _project(emax, pairs, fields, work, const)
                    neg = 0
                rz, res, comp, held, emax, n_active = _setup(iterations, setup_res, emax, pairs,
                                                             fields, work, const)
                setup_res = res
                b = 0.0
            else:
                b = rz / rz_old
        first = False
        go_on = ((res > tolerance or (max_error > 0.0 and emax > max_error))
                 and iterations < max_iterations and rz > 0.0)
        # _keep: the best accepted state that CG is about to leave
        if neg == 0 and res <= accept and go_on and (not has_best or res < best_res):
            best_vel[:] = vel
            best_pressure[:] = pressure
            has_best, best_res, best_comp = True, res, comp
        if not go_on:
            break
    if neg != 0:
        emax = _project(emax, pairs, fields, work, const)
        rz, res, comp, held, emax, _ = _setup(iterations, setup_res, emax, pairs, fields,
                                              work, const)
    if has_best and res > best_res:
        return iterations, best_res, best_comp, _restore_best(pairs, fields, work, const)
    return iterations, res, comp, emax
