"""Divergence-free SPH (Bender & Koschier, SCA 2015; IEEE TVCG 2017).

An implicit pressure solver: instead of a stiff equation of state, every step solves for the
pressure that keeps the liquid at rest density, so the time step is limited by the flow speed
only. One step, in the order of BK17's Algorithm 1 (neighbours, density and DFSPH factor of the
current positions come from the end of the previous step, or from initialise()):

1. non-pressure accelerations a_np (gravity, laminar viscosity, interaction:
   Simulation.non_pressure_acceleration; near-pressure is not applied, see below) and the time
   step (max_dt; the laminar viscosity must be in a_np for the force limit: with it moved into
   the pressure pass, the stress case viscosity = 1 gained 940 % energy);
2. predict v* = v + dt (a_np + a_AV + a_p(p_prev)): the previous step's pressure is the warm
   start of the density solve (BK17 sec. 4.3), applied with the shared pressure pass, which
   also carries Monaghan's artificial viscosity in the same pair loop;
3. constant-density solve on v* until the mean predicted density error (rho* - rho0) / rho0,
   rho* = rho + dt D rho/Dt, is under density_tolerance (|.| where a particle is under
   pressure, compression only where it is not: dfsph_passes);
4. drift x += dt v* (walls move, particles are clamped: Simulation.drift), neighbours, density
   and DFSPH factor at the new positions;
5. divergence solve until the mean |D rho/Dt| T / rho0 is under divergence_tolerance, T = dt
   (BK) or, with divergence_horizon, the flow CFL step (= dt where the flow limits the step; it
   then counts as converged at BK's per-step test); v = v*.

Both solves (dfsph_passes.py, formulas there) are conjugate gradients preconditioned with BK's
DFSPH factor, i.e. Jacobi-preconditioned, matrix-free and parallel, with the same two pair
loops per iteration as BK's Jacobi sweep; plain Jacobi (omega = 1) diverges on the 2-D lattice
and relaxed Jacobi needs O(rows^2) sweeps for a smooth error (measured, docs/dfsph.md).
Pressure only pushes: p >= 0 by an active set (BK's clamped source terms).

Walls: the images take part like fluid particles, with their source's stiffness and the wall's
reflected velocity, so a moving wall is a moving boundary that both solves see; in step 3 the
images move with the wall velocity of the coming drift. The warm-start pressure reaches the
images with WCSPH's hydrostatic continuation through the wall (walls.pressure_to_ghosts): the
wall condition dp/dn = rho0 g.n; the solves' corrections on top of it are mirrored plainly.

Pressure: sim.pressures is p_i = rho_i kappa_i [Pa], the stiffness of BK's pressure force
summed over the warm start and both solves of the step (the divergence solve's part is folded
in, so the next warm start is the whole pressure that acted; kept apart, the two drift against
each other along the nearly force-free constant mode: measured, the floor pressure read 2.4 x
rho0 g H). clamp_negative_pressure is a WCSPH equation-of-state option; DFSPH always has p >= 0.

Time step (an explicit choice): dt = min(CFL_FACTOR x cfl_number x h / |v|max (= 0.4 h/|v|max at
the default cfl_number 0.25, BK's range), the core's limits without a speed of sound
(Simulation.common_dt_limit: wall-speed CFL, force condition on |a_np|max, viscous condition,
dt_max), the explicit limit of Monaghan's viscosity viscous_number x 8 h / (alpha c0).

Near-pressure does not make sense here and is not applied (a NearPressureIgnoredWarning says so
when near_pressure > 0): the density solve already keeps particles apart, and near-pressure's
rest state (the lattice near-density) conflicts with the density constraint, whose position
correction keeps loading it: measured on the dam break (dx = 0.1 m, 0.15 s), mechanical energy
+0.2 % at near_pressure = 0.05 but +52 % at 1 and at 10, even with the step cut to near-
pressure's own CFL (WCSPH: +1.2 % at 10).

Tolerances: BK's stopping test for the divergence solve is per step, mean |D rho/Dt| dt / rho0
under the tolerance. Where dt_max, not the flow, limits the step (a slow or resting liquid), that
test lets a smooth velocity of tolerance x depth / dt pass unseen (0.2 m/s in a 1 m tank at
dt = 5 ms): a tank "at rest" keeps moving at 0.2-0.3 m/s and its floor pressure swings 0.1-2.5 x
rho0 g H between steps (measured). The option divergence_horizon measures the error over the
flow horizon T = cfl h / |v|max instead (divergence_horizon()): the density change the remaining
divergence makes while the flow moves its CFL distance. Where the flow limits the step T = dt
and nothing changes (dam break: same iterations and wall time); at rest T grows until |v|max
reaches REST_SPEED_FRACTION of sqrt(2 g H_ref), and tanks at dx 0.02-0.08 m hold their floor
pressure within 0.3 % at about one divergence iteration per step. The solve counts as converged
at BK's per-step level and keeps the best accepted iterate while it aims lower (CG with an active
set is not monotone); where the aim is out of reach (dt_max = 10 ms at dx = 0.02 m) the horizon
backs off after each miss (AIM_GROWTH). It is not the default: at dx = 0.01 m (100 rows) CG
needs 30-50 iterations per step for the tighter aim, the liquid does not come to rest, and one
run blew up (docs/dfsph.md).

Non-convergence: a solve that stops at max_iterations is counted in diagnostics()
("nonconverged_solves", "solver_converged") and reported by a DFSPHConvergenceWarning at most once
per WARN_INTERVAL simulated seconds, with the count since the previous warning.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..dfsph_passes import (cg_setup, cg_update, clamp_held, continuity_error, dfsph_factor,
                            direction, push, release_held,
                            release_negative, speeds, with_images)
from ..integrate import kick, max_norm2
from ..kernels import kernel_dw_array, lattice_sum
from ..walls import image_velocities

CFL_FACTOR = 1.6           # flow CFL = CFL_FACTOR * cfl_number * h / |v|max (0.4 at the default)
DEFICIENT_FRACTION = 0.6   # the divergence solve leaves out particles with fewer neighbours than
                           # this fraction of a full lattice neighbourhood (spray, the surface row)
RELEASE_FRACTION = 0.1     # pressure to release is released exactly when its effect on the
                           # density exceeds this fraction of the tolerance, else clamped
WARN_INTERVAL = 1.0        # simulated seconds between two non-convergence warnings
MAX_COMPRESSION_RATIO = 50 # the density solve also iterates while one particle is predicted
                           # compressed by more than this x density_tolerance (5 % at the
                           # default): the mean alone let a particle reach 19 % against a wall
                           # in a 2 m drop (sph_bench stress, TEST scale)
AIM_GROWTH = 1.1           # after a divergence solve that missed its aim the horizon is cut (to
                           # dt if BK's test rejected it), then may grow by this factor per step
REST_SPEED_FRACTION = 0.01 # below this fraction of sqrt(2 g H_ref), speeds no longer tighten
                           # the divergence solve (divergence_horizon)
_EMPTY = np.zeros(0)


class DFSPHConvergenceWarning(RuntimeWarning):
    """A DFSPH solve stopped at max_iterations with its error above the tolerance."""


class NearPressureIgnoredWarning(UserWarning):
    """near_pressure > 0 with solver="dfsph": DFSPH does not apply near-pressure."""


def lattice_neighbours(support_over_dx: float) -> int:
    """Neighbours (self excluded) of a particle inside a perfect square lattice."""
    m = int(math.ceil(support_over_dx)) + 1
    i = np.arange(-m, m + 1)
    x, y = np.meshgrid(i, i)
    r = np.hypot(x, y)
    return int(np.count_nonzero((r > 0) & (r < support_over_dx)))


def gradient_lattice_factor(kid: int, support_over_dx: float) -> float:
    """C = -sum_j (y_j - y_i) dW/dy_i dx^2 over a perfect lattice: the SPH gradient of a linear
    pressure field there is C times the exact one (0.997 for Wendland C2 at h = 1.5 dx, 0.963
    for spiky)."""
    m = int(math.ceil(support_over_dx)) + 1
    i = np.arange(-m, m + 1, dtype=np.float64)
    x, y = np.meshgrid(i, i)
    r = np.hypot(x, y)
    ok = r > 0
    dw = kernel_dw_array(kid, r[ok], float(support_over_dx))
    return float(np.sum(y[ok] ** 2 / r[ok] * -dw))


def hydrostatic_guess(pos: np.ndarray, dx: float, rho0: float, g: float) -> np.ndarray:
    """Initial pressure of a liquid at rest: rho0 g times the depth below the top particle of
    the liquid directly above (columns dx wide; a vertical gap over 1.5 dx starts a new surface,
    so a block above a pool adds nothing to the pool). Zero on the free-surface row, as SPH
    needs: its kernel is cut off there, and any pressure pushes it out. It is only the first
    density solve's warm start; where the liquid is not at rest (a falling block) that solve
    releases it, since there it only pushes the liquid apart."""
    p = np.zeros(pos.shape[0])
    if g <= 0.0 or pos.shape[0] == 0:
        return p
    col = np.floor(pos[:, 0] / dx).astype(np.int64)
    order = np.lexsort((-pos[:, 1], col))         # by column, top first
    c, y = col[order], pos[order, 1]
    new_run = np.ones(len(order), dtype=bool)
    new_run[1:] = (c[1:] != c[:-1]) | (y[:-1] - y[1:] > 1.5 * dx)
    run = np.cumsum(new_run) - 1
    top = y[new_run][run]                         # y of the first particle of each run
    p[order] = rho0 * g * (top - y)
    return p


class DFSPH:
    name = "dfsph"
    # no Verlet skin: a step at the flow CFL moves particles further than a useful skin, so the
    # list was rebuilt every step anyway and the skin's extra pairs made the dam break at 16k
    # 2.4x slower (sph_bench throughput --quick)
    verlet_skin = False

    def __init__(self, sim):
        self.sim = sim
        self.configure()
        self._vmax2 = 0.0
        self._np_token = None
        self._grad = np.zeros((0, 0, 2))
        self._beta = np.zeros(0)
        self._last = {"density_iterations": 0, "divergence_iterations": 0,
                      "density_solve_error": 0.0, "density_solve_compression": 0.0,
                      "density_solve_max_compression": 0.0, "divergence_solve_error": 0.0,
                      "divergence_solve_error_flow": 0.0, "divergence_horizon": 0.0,
                      "density_converged": True, "divergence_converged": True}
        self._window = _Window()
        self._aim = 1e9              # the horizon's cap in steps (divergence_horizon)
        self.total_nonconverged = 0
        self._unreported = 0
        self._warned_at = -math.inf

    # ---- set-up ---------------------------------------------------------------------------
    def configure(self) -> None:
        sim = self.sim
        cfg = sim.config
        self.cfl = CFL_FACTOR * cfg.cfl_number
        # the solves use one kernel, the gradient kernel, for force and continuity (so that A is
        # symmetric); its own density sum is the constraint when the density kernel differs
        self._own_density = sim._gradient_kernel != sim._density_kernel
        lattice = lattice_sum(sim._gradient_kernel, cfg.support / cfg.dx) \
            if self._own_density else sim._lattice
        self.m_rho = cfg.mass / lattice
        full = lattice_neighbours(sim.grid.radius / cfg.dx)
        self.min_neighbours = int(math.ceil(DEFICIENT_FRACTION * full))
        self._np_token = None
        if cfg.near_pressure > 0.0:
            warnings.warn(f"near_pressure = {cfg.near_pressure:g} is not applied by the DFSPH "
                          "solver: its density solve keeps particles apart, and near-pressure "
                          "fights it (energy is created); use solver='wcsph' for near-pressure",
                          NearPressureIgnoredWarning, stacklevel=2)

    def initialise(self) -> None:
        sim = self.sim
        P, cfg = sim.particles, sim.config
        # start from the pressure whose SPH gradient holds a liquid at rest (1/C: see above)
        C = gradient_lattice_factor(sim._gradient_kernel, cfg.support / cfg.dx)
        P.p[:] = hydrostatic_guess(P.pos, cfg.dx, cfg.rest_density, cfg.gravity) / C
        sim.update_neighbours()
        self._density_and_factor()
        self._vmax2 = max_norm2(P.vel)

    # ---- time step --------------------------------------------------------------------------
    def max_dt(self) -> float:
        sim = self.sim
        cfg = sim.config
        self._nonpressure()
        amax = math.sqrt(max_norm2(sim.particles.acc))
        sim.check_finite(amax, "accelerations")
        sim.check_finite(self._vmax2, "velocities")
        dt = sim.common_dt_limit(0.0, amax, 0.0)
        vmax = math.sqrt(self._vmax2)
        if vmax > 0.0:
            dt = min(dt, self.cfl * cfg.h / vmax)
        if cfg.artificial_viscosity > 0.0:
            # Monaghan's viscosity is nu = alpha c0 h / 8 in 2-D, integrated explicitly
            dt = min(dt, cfg.viscous_number * 8.0 * cfg.h / (cfg.artificial_viscosity * cfg.c0))
        if not dt > 0.0:           # |v| overflowed to inf: no step can be taken
            sim.check_finite(math.inf, "velocities")
        return dt

    # ---- one step ---------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        sim = self.sim
        P, cfg = sim.particles, sim.config
        self._nonpressure()
        self._np_token = None
        horizon = self.divergence_horizon(dt)

        # 2. v* = v + dt (a_np + a_AV + a_p(warm start))
        acc = P.acc.copy()
        sim.pressure_acceleration(sim.with_ghosts(P.p, hydrostatic=True), acc,
                                  artificial_viscosity=True)
        _, vsum2 = kick(P.vel, acc, dt)
        sim.check_finite(vsum2, "velocities")

        # 3. constant-density solve; the images move with the wall velocity of the coming drift
        n = P.n
        it_rho, res, comp, ok_rho, e_max = self._cg(
            True, dt, _EMPTY, P.p, sim.walls.velocity_for(dt),
            cfg.density_tolerance * n * cfg.rest_density, 0,
            max_error=MAX_COMPRESSION_RATIO * cfg.density_tolerance * cfg.rest_density)

        # 4. drift, neighbours, density and factor at the new positions
        sim.drift(dt)
        sim.update_neighbours()
        self._density_and_factor()

        # 5. divergence solve, converged at the tolerance per step (BK's test) and, with
        # divergence_horizon, aiming at it per flow horizon; its pressure is then folded into
        # the step's pressure
        n = P.n
        pv = np.zeros(n)
        per_step = cfg.divergence_tolerance * n * cfg.rest_density / dt
        aim = per_step * dt / horizon
        it_div, res_v, _, ok_div, _ = self._cg(
            False, dt, P.p, pv, sim.walls.velocity, aim, self.min_neighbours,
            accept_sum=per_step)
        P.p += pv                          # >= 0: the divergence solve keeps p + pv >= 0
        vmax2, vsum2 = speeds(P.vel)
        sim.check_finite(vsum2, "velocities")
        self._vmax2 = vmax2
        # the shared passes of the next step (viscosity) read the images' velocities
        image_velocities(P.vel, n, sim.ghosts.src, sim.ghosts.code, *sim.walls.velocity,
                         sim.all_vel)

        denom = n * cfg.rest_density
        self._last = {"density_iterations": it_rho, "divergence_iterations": it_div,
                      "density_solve_error": res / denom, "density_solve_compression": comp / denom,
                      "density_solve_max_compression": e_max / cfg.rest_density,
                      "divergence_solve_error": res_v / denom * dt,
                      "divergence_solve_error_flow": res_v / denom * horizon,
                      "divergence_horizon": horizon, "density_converged": ok_rho,
                      "divergence_converged": ok_div}
        self._window.add(it_rho, it_div, ok_rho, ok_div)
        # an aim the solve cannot reach costs max_iterations per step (at dt = 10 ms, dx = 0.02 m,
        # half the steps): missed, the horizon's cap drops to a quarter; rejected, to dt
        if not ok_div:
            self._aim = 1.0
        elif res_v > aim:
            self._aim = max(1.0, 0.25 * horizon / dt)
        else:
            self._aim = min(self._aim * AIM_GROWTH, 1e9)
        failed = (not ok_rho) + (not ok_div)
        if failed:
            self.total_nonconverged += failed
            self._unreported += failed
            self._maybe_warn()

    def divergence_horizon(self, dt: float) -> float:
        """The time over which the divergence solve's error is measured [s]: dt (BK), or with
        divergence_horizon the flow CFL step cfl h / |v|max, never shorter than dt, with |v|max
        at least REST_SPEED_FRACTION of the scene's reference speed sqrt(2 g H_ref), capped
        after missed aims (AIM_GROWTH). Where the flow limits the step this is dt, BK's
        per-step test; where dt_max does (a slow or resting liquid), a per-step test lets a
        smooth velocity of tolerance x depth / dt pass unseen (0.2 m/s in a 1 m tank)."""
        cfg = self.sim.config
        if not cfg.divergence_horizon:
            return dt
        v = max(math.sqrt(self._vmax2), REST_SPEED_FRACTION * cfg.reference_speed)
        return min(max(dt, self.cfl * cfg.h / v), self._aim * dt)

    def _cg(self, density, dt, P_base, P_acc, wall_velocity, tol_sum, min_neighbours,
            accept_sum=None, max_error=0.0):
        """Jacobi-preconditioned conjugate gradients for one solve (density: the predicted
        compression, else the compression rate) on the particle velocities, accumulating the
        pressure into P_acc (the held pressure is P_base + P_acc, kept >= 0 by the active set,
        dfsph_passes). Iterates until the residual is under tol_sum and no particle's error is
        over max_error (0: no cap); converged means a residual under accept_sum (default
        tol_sum) at the end. Returns (iterations, residual sum, compression sum, converged,
        largest error of one particle)."""
        sim = self.sim
        cfg, P = sim.config, sim.particles
        n = P.n
        vel, rho, pos, src, code = P.vel, P.rho, sim.all_pos, sim.ghosts.src, sim.ghosts.code
        rho_c = self._rho_c if self._own_density else rho    # the constraint's density
        nbr, cnt, grad, beta = sim.grid.nbr, sim.grid.count, self._grad, self._beta
        vW, vH = wall_velocity
        c = dt if density else 1.0
        rho0 = cfg.rest_density if density else 0.0
        cdt, cm = c * dt, c * self.m_rho
        kick_scale = -dt * cfg.mass
        e, z, Ap, q = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        p, p_old, dv = np.zeros(n), np.zeros(n), np.empty((n, 2))
        active = np.empty(n, dtype=np.int8)
        # fluid + image copies for the pair loops (an image has its source's q and the
        # source's velocity reflected about the wall)
        n_all = pos.shape[0]
        q_all, v_all = np.empty(n_all), np.empty((n_all, 2))

        emax = 0.0                  # largest e (the cap on one particle's compression)

        def fresh_error():
            nonlocal emax
            image_velocities(vel, n, src, code, vW, vH, v_all)
            continuity_error(v_all, n, rho_c, nbr, cnt, grad, cm, rho0, density, e)
            emax = float(e.max()) if n else 0.0

        def release(q_rel):
            with_images(q_rel, n, src, q_all)
            push(q_all, n, nbr, cnt, grad, kick_scale, vel, True)
            release_held(q_rel, P_base, P_acc)
            fresh_error()

        def setup():
            """(r.z, residual, compression) of the active set of the current state; held
            pressure of idle particles is released first unless its effect is negligible."""
            rz, res, held, comp = cg_setup(e, beta, rho, P_base, P_acc, cnt, min_neighbours,
                                           cdt, active, q, z)
            if held > RELEASE_FRACTION * tol_sum:
                release(q)
                rz, res, held, comp = cg_setup(e, beta, rho, P_base, P_acc, cnt,
                                               min_neighbours, cdt, active, q, z)
            self._held_res = held
            return rz, res + held, comp

        def project():
            """p >= 0 after CG: release what went negative (exactly, unless negligible)."""
            if release_negative(rho, beta, P_base, P_acc, active, cdt, q) > \
                    RELEASE_FRACTION * tol_sum:
                release(q)
            else:
                clamp_held(P_base, P_acc)

        fresh_error()
        rz, res, comp = setup()
        it = 0
        b = 0.0
        neg = 0
        # Beyond the acceptance level (a tighter aim, or the cap on one particle's compression)
        # the best accepted iterate is kept: CG with an active set is not monotone, and 100
        # iterations aiming lower once ended at 1.4 x the acceptance level.
        accept = tol_sum if accept_sum is None else accept_sum
        best = None

        def capped():
            return max_error > 0.0 and emax > max_error

        def go_on():
            return (res > tol_sum or capped()) and it < cfg.max_iterations and rz > 0.0

        def keep():
            """Snapshot an accepted state that CG is about to leave."""
            nonlocal best
            if not neg and res <= accept and (best is None or res < best[0]) and go_on():
                best = (res, comp, vel.copy(), P_acc.copy())

        keep()
        while go_on():
            p, p_old = p_old, p
            direction(z, b, p_old, p)
            with_images(p, n, src, q_all)
            push(q_all, n, nbr, cnt, grad, kick_scale, dv, False)      # dv = velocity change of p
            image_velocities(dv, n, src, code, 0.0, 0.0, v_all)    # a difference: walls at rest
            continuity_error(v_all, n, rho, nbr, cnt, grad, -cm, 0.0, False, Ap)
            pap = float(np.dot(p, Ap))
            if not pap > 0.0:
                break
            rz_old = rz
            rz, res_a, res_i, comp, neg, emax = cg_update(rz / pap, p, dv, Ap, e, vel, rho,
                                                          P_base, P_acc, active, beta, cnt,
                                                          min_neighbours, cdt, z)
            res = res_a + res_i + self._held_res
            it += 1
            b = rz / rz_old
            if (res_a <= tol_sum and not capped()) or res_i > res_a:
                # converged on the active set, or idle particles got compressed: project the
                # pressure onto p >= 0 and go on with the active set of the current state
                if neg:
                    project()
                    neg = 0
                rz, res, comp = setup()
                b = 0.0
            keep()
        if neg:
            project()
            rz, res, comp = setup()
        if best is not None and res > best[0]:
            res, comp = best[0], best[1]
            vel[:] = best[2]
            P_acc[:] = best[3]
            fresh_error()
        if density:
            # a particle idle here and too sparse for the divergence solve is kept by neither
            # solve: pressure it holds (too small to release exactly) would push it again at
            # every warm start (a surface particle at a wall kept 279 Pa for 20 steps and was
            # thrown out at 0.77 m/s), so it leaves the bookkeeping (idle: in the last set-up)
            P_acc[(active == 0) & (cnt < self.min_neighbours)] = 0.0
        sim.check_finite(res, "velocities")
        return it, res, comp, bool(res <= accept), emax

    # ---- shared pieces ------------------------------------------------------------------------
    def _density_and_factor(self) -> None:
        sim = self.sim
        cfg, P = sim.config, sim.particles
        sim.compute_density()
        nbr = sim.grid.nbr
        if self._grad.shape[:2] != nbr.shape:
            self._grad = np.empty((nbr.shape[0], nbr.shape[1], 2))
        if self._beta.shape[0] != P.n:
            self._beta = np.empty(P.n)
            self._rho_c = np.empty(P.n) if self._own_density else _EMPTY
        dfsph_factor[sim._gradient_kernel](sim.all_pos, P.n, nbr, sim.grid.count, cfg.mass,
                                           self.m_rho, cfg.support, self._grad, self._beta,
                                           self._rho_c)

    def _nonpressure(self) -> None:
        """P.acc = non-pressure accelerations of the current state, computed once per step
        (max_dt needs them for the force condition, step for the prediction)."""
        sim = self.sim
        token = (sim.steps, sim.particles.n, sim.config, sim.interaction)
        last = self._np_token
        if last is not None and last[:2] == token[:2] and last[2] is token[2] \
                and last[3] is token[3]:
            return
        # artificial viscosity is added in step(), fused with the warm-start pressure pass;
        # near-pressure is not applied by this solver (see the module docstring)
        sim.non_pressure_acceleration(sim.particles.acc, with_near_pressure=False,
                                      with_laminar_viscosity=True)
        self._np_token = token

    def _maybe_warn(self) -> None:
        t = self.sim.time
        if t - self._warned_at < WARN_INTERVAL:
            return
        d = self._last
        cfg = self.sim.config
        parts = []
        if not d["density_converged"]:
            parts.append(f"density solve: mean error {d['density_solve_error']:.3g} > "
                         f"tolerance {cfg.density_tolerance:g}")
        if not d["divergence_converged"]:
            parts.append(f"divergence solve: mean error x dt {d['divergence_solve_error']:.3g} > "
                         f"tolerance {cfg.divergence_tolerance:g}")
        warnings.warn(
            f"DFSPH did not converge within max_iterations = {cfg.max_iterations} at t = {t:.4g} s "
            f"(step {self.sim.steps + 1}; {'; '.join(parts)}); {self._unreported} solve(s) not "
            f"converged since the last warning. Lower the time step (cfl_number, dt_max) or "
            f"raise max_iterations / the tolerances.", DFSPHConvergenceWarning,
            stacklevel=7)   # the caller of Simulation.advance()/step()
        self._warned_at = t
        self._unreported = 0

    # ---- interface ------------------------------------------------------------------------------
    def diagnostics(self) -> dict:
        d = dict(self._last)
        d["solver_converged"] = bool(d.pop("density_converged") and d.pop("divergence_converged"))
        d.update(self._window.summary())
        d["nonconverged_solves_total"] = self.total_nonconverged
        d["cfl_flow"] = self.cfl
        d["near_pressure_applied"] = False
        return d

    def snapshot(self):
        # a snapshot is taken at the start of every step()/advance(): the diagnostics window
        # ("..._mean", "..._max", "nonconverged_solves") covers the sub-steps of that call
        self._window = _Window()
        return self._vmax2, dict(self._last)

    def restore(self, state) -> None:
        self._vmax2, last = state
        self._last = dict(last)
        self._np_token = None
        # the neighbour list, images and factor belong to the state that was thrown away
        self.sim.update_neighbours()
        self._density_and_factor()


class _Window:
    """Iteration counts over the sub-steps of one step()/advance() call."""

    def __init__(self):
        self.steps = 0
        self.rho_sum = self.div_sum = 0
        self.rho_max = self.div_max = 0
        self.failed = 0

    def add(self, it_rho, it_div, ok_rho, ok_div):
        self.steps += 1
        self.rho_sum += it_rho
        self.div_sum += it_div
        self.rho_max = max(self.rho_max, it_rho)
        self.div_max = max(self.div_max, it_div)
        self.failed += (not ok_rho) + (not ok_div)

    def summary(self) -> dict:
        k = max(self.steps, 1)
        return {"density_iterations_mean": self.rho_sum / k, "density_iterations_max": self.rho_max,
                "divergence_iterations_mean": self.div_sum / k,
                "divergence_iterations_max": self.div_max, "nonconverged_solves": self.failed}
