"""One constraint solve of DFSPH: Jacobi-preconditioned conjugate gradients with an active set
(p >= 0), matrix-free on the particle velocities, optionally deflated (A-DEF2, coarse.py). The formulas are in passes.py."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...walls import image_velocities
from .one_level import solve_one_level
from .passes import (apply_matrix, cg_setup, cg_update, clamp_held, continuity_error, direction,
                     push, release_held, release_negative, with_images)

RELEASE_FRACTION = 0.1     # pressure to release is released exactly when its effect on the
                           # density exceeds this fraction of the tolerance, else clamped
STALL = 0.99               # a restart whose residual is over this fraction of the last one's
                           # gained nothing
NEG_RESTART = 0.02         # a divergence solve over its acceptance level restarts CG on the
                           # current active set (projected onto p >= 0) once more than this
                           # fraction of the set holds a negative pressure: CG is descending
                           # toward a solution that p >= 0 forbids. At the drop scene's impact
                           # (dx 0.025 m) one ran 28 iterations with up to 430 of 3 000 active
                           # particles negative, and the next step's stopped unconverged at
                           # max_iterations; with the restart none failed at dx 0.025-0.04 m.
                           # In both solves (with or without the acceptance test) the
                           # validation's P1 error at H/80 rose from 0.163-0.182 to 0.178-0.236
COARSE_STEP_FRACTION = 1e-8 # a (re)start of CG takes the coarse step unless its energy gain
                           # is under this fraction of r.z: a restart after convergence on the
                           # active set leaves round-off there, and the step costs an iteration;
                           # skipped where it is not negligible, A-DEF2 stagnates (it is
                           # symmetric only on residuals orthogonal to the coarse space)


@dataclass(frozen=True)
class FactorTables:
    """The DFSPH factor pass's output at the current positions (solver.py)."""
    grad: np.ndarray        # (n, longest neighbour row, 2) pair gradients g_ij, float32
    beta: np.ndarray        # (n,) DFSPH factor
    rho_c: np.ndarray       # (n,) the constraint's density
    m_rho: float            # the density sum's particle mass


@dataclass(frozen=True)
class SolveResult:
    iterations: int
    residual: float         # the residual sum over the particles (kg/m^3, or kg/m^3/s)
    compression: float      # its compression part
    converged: bool         # residual within the acceptance level
    max_error: float        # the largest error of one particle


_NONE2 = np.zeros((0, 2))   # no velocity change to carry (direction)


class _Accepted(NamedTuple):
    residual: float
    compression: float
    vel: np.ndarray
    pressure: np.ndarray


class SolveArrays:
    """The work arrays of the constraint solves, kept by the solver across solves and steps:
    at 64 000 particles a solve's arrays take 10 MB, and allocating (and zeroing) them per
    solve cost the tank at rest 1-2 ms a step. The solves of one step run one after the
    other, so they share one set; a solve reads only its own arrays after it has run (its e)."""

    def __init__(self):
        self.n = self.n_all = -1

    def fit(self, n: int, n_all: int) -> "SolveArrays":
        if (n, n_all) != (self.n, self.n_all):
            self.n, self.n_all = n, n_all
            for name in ("e", "z", "Ap", "q", "p", "p_old", "best_pressure"):
                setattr(self, name, np.empty(n))
            for name in ("dv", "dz", "dp", "dp_old", "best_vel"):
                setattr(self, name, np.empty((n, 2)))
            self.active = np.empty(n, dtype=np.int8)
            # zeros: rows after the images (bodies' boundary particles) are never written by
            # with_images or image_velocities and hold stiffness 0 and no velocity change
            self.q_all, self.v_all = np.zeros(n_all), np.zeros((n_all, 2))
        return self


class ConstraintSolve:
    """The density solve (kind="density": predicted compression e = rho + dt Drho/Dt - rho0)
    or the divergence solve (kind="divergence": e = Drho/Dt) on fluid.particles.vel,
    accumulating the stiffness into `pressure` (the held pressure is base + pressure, kept
    >= 0 by the active set). Iterates until the residual is under `tolerance` and no
    particle's error is over `max_error` (0: no cap); converged means a residual under
    `accept` (default: tolerance). The divergence solve leaves out particles with fewer than
    `min_neighbours` neighbours; the density solve drops what such a particle holds idle.
    `release_step` (>= dt; default dt): the step over which the active set's release test
    measures what releasing a particle's pressure would do. A step that advance() cuts short
    to land on a frame or sample time is a fraction of the step the flow allows; measured over
    that fraction, the release of a particle's pressure changes its error too little to keep
    it, and the pressure of a resting liquid's interior is dropped wholesale (a fifth of the
    particles in a step of 0.15 dt, and the wall pressure with them)."""

    # the one-level solve runs as one compiled call (one_level.py); False: the same solve step
    # by step in Python, the reference the compiled one is tested against
    compiled = True

    def __init__(self, fluid, tables: FactorTables, *, kind: str, dt: float, base, pressure,
                 wall_velocity, tolerance: float, min_neighbours: int, accept=None,
                 max_error: float = 0.0, coarse=None, coarse_always: bool = False,
                 arrays: SolveArrays | None = None, start_error=None,
                 release_step: float | None = None):
        cfg, P = fluid.config, fluid.particles
        self.fluid, self.density = fluid, kind == "density"
        n = self.n = P.n
        self.vel, self.rho, self.rho_c = P.vel, P.rho, tables.rho_c
        self.src, self.code = fluid.ghosts.src, fluid.ghosts.code
        self.nbr, self.cnt = fluid.grid.nbr, fluid.grid.count
        self.grad, self.beta = tables.grad, tables.beta
        self.wall_velocity = wall_velocity
        c = dt if self.density else 1.0
        self.rho0 = cfg.rest_density if self.density else 0.0
        self.cdt, self.cm = c * dt, c * tables.m_rho
        # u scales with dt^2 (density solve) or dt (divergence solve)
        ratio = max(1.0, (release_step or dt) / dt)
        self.release_scale = ratio * ratio if self.density else ratio
        self.kick_scale = -dt * cfg.mass
        self.dt = dt
        self.base, self.pressure = base, pressure
        self.tolerance, self.max_error = tolerance, max_error
        self.accept = tolerance if accept is None else accept
        self.max_iterations = cfg.max_iterations
        self.min_neighbours = min_neighbours
        self.active_min = 0 if self.density else min_neighbours
        # fluid + image copies q_all, v_all for the pair loops (an image has its source's q
        # and the source's velocity reflected about the wall)
        w = self.work = (arrays or SolveArrays()).fit(n, fluid.all_pos.shape[0])
        self.e, self.z, self.Ap, self.q, self.dv, self.dz = w.e, w.z, w.Ap, w.q, w.dv, w.dz
        self.active, self.q_all, self.v_all = w.active, w.q_all, w.v_all
        self.emax = self.held = self.rz = self.res = self.comp = self.setup_res = 0.0
        self.iterations = self.neg = self.n_active = 0
        self.best: _Accepted | None = None
        # a coarse level (solvers/coarse.py) deflates every preconditioning; it is built when
        # the solve first iterates, and again when a restart changes the active set
        self.coarse, self.coarse_built, self.coarse_pending = coarse, False, False
        self.coarse_always = coarse_always
        # the error of the starting velocities where a pass already summed it (the divergence
        # solve's, from the density and factor pass), else None: a fresh continuity pass
        self.start_error = start_error
        self.kappa = self.cdt * tables.m_rho * cfg.mass     # A = kappa B^T B (coarse.py)

    # ---- the residual and the active set ---------------------------------------------------
    def _fresh_error(self) -> None:
        n = self.n
        image_velocities(self.vel, n, self.src, self.code, *self.wall_velocity, self.v_all)
        rigid = self.fluid.body_rows
        if rigid is not None:            # the bodies' particles move at their rigid velocity
            self.v_all[rigid] = self.fluid.all_vel[rigid]
        continuity_error(self.v_all, n, self.rho_c, self.nbr, self.cnt, self.grad, self.cm,
                         self.rho0, self.density, self.e)
        if rigid is not None:            # and a velocity change (apply_matrix) never moves them
            self.v_all[rigid] = 0.0
        self.emax = float(self.e.max()) if n else 0.0

    def _release(self, q_rel) -> None:
        with_images(q_rel, self.n, self.src, self.q_all)
        push(self.q_all, self.n, self.nbr, self.cnt, self.grad, self.kick_scale, self.vel, True)
        release_held(q_rel, self.base, self.pressure)
        self._fresh_error()

    def _setup(self) -> None:
        """r.z, residual and compression of the active set of the current state; held pressure
        of idle particles is released first unless its effect is negligible, and dropped from
        the bookkeeping where it alone stalls a restart over the tolerance."""
        def once():
            return cg_setup(self.e, self.beta, self.rho, self.base, self.pressure, self.cnt,
                            self.active_min, self.cdt, self.release_scale, self.active, self.q,
                            self.z)
        rz, res, held, comp, self.n_active = once()
        if held > RELEASE_FRACTION * self.tolerance:
            self._release(self.q)
            rz, res, held, comp, self.n_active = once()
        elif (res <= self.tolerance < res + held and self.iterations > 0
              and res + held >= STALL * self.setup_res):
            # held pressure too small to release alone keeps the residual over the tolerance,
            # and the restart gained nothing: kept, every restart would find the same state
            # until max_iterations. It leaves the bookkeeping (its push in this step's
            # velocities is under RELEASE_FRACTION of the tolerance)
            release_held(self.q, self.base, self.pressure)
            rz, res, held, comp, self.n_active = once()
        self.held = held
        self.setup_res = res + held
        if self.coarse_built:
            self.coarse_pending = True
            if not self.coarse.same(self.active):
                self.coarse_built = False          # the coarse space is built on one set
        self.rz, self.res, self.comp = rz, res + held, comp

    def _build_coarse(self) -> None:
        f = self.fluid
        self.coarse.build(f.all_pos, self.n, f.grid.radius, self.nbr, self.cnt, self.grad,
                          self.src, self.active, self.kappa)
        self.coarse_built = self.coarse_pending = True

    def _deflate(self) -> None:
        """z (one-level) -> the deflated preconditioned residual, and dz, its velocity change."""
        n = self.n
        with_images(self.z, n, self.src, self.q_all)
        push(self.q_all, n, self.nbr, self.cnt, self.grad, self.kick_scale, self.dz, False)
        self.rz += self.coarse.deflate(self.e, self.cm, self.kick_scale, self.z, self.dz)

    def _project(self) -> None:
        """p >= 0 after CG: release what went negative (exactly, unless negligible)."""
        if release_negative(self.rho, self.beta, self.base, self.pressure, self.active, self.cdt,
                            self.q) > RELEASE_FRACTION * self.tolerance:
            self._release(self.q)
        else:
            clamp_held(self.base, self.pressure)
        self.neg = 0

    # ---- the iteration -----------------------------------------------------------------------
    def _capped(self) -> bool:
        return self.max_error > 0.0 and self.emax > self.max_error

    def _go_on(self) -> bool:
        return ((self.res > self.tolerance or self._capped())
                and self.iterations < self.max_iterations and self.rz > 0.0)

    def _keep(self) -> None:
        """Keep an accepted state that CG is about to leave: beyond the acceptance level CG
        with an active set is not monotone, so the best accepted iterate is the answer."""
        if (not self.neg and self.res <= self.accept and self._go_on()
                and (self.best is None or self.res < self.best.residual)):
            w = self.work
            np.copyto(w.best_vel, self.vel)
            np.copyto(w.best_pressure, self.pressure)
            self.best = _Accepted(self.res, self.comp, w.best_vel, w.best_pressure)

    def _iterate(self, p, dp=None) -> float | None:
        """One CG iteration along p (dp: its velocity change, if known); the next beta, or None
        where p is no descent direction."""
        with_push = dp is None
        if with_push:
            dp = self.dv
        pap = apply_matrix(p, dp, with_push, self.n, self.src, self.code, self.nbr, self.cnt,
                           self.grad, self.kick_scale, self.cm, self.rho, self.q_all, self.v_all,
                           self.Ap)
        if not pap > 0.0:
            return None
        rz_old = self.rz
        self.rz, res_a, res_i, self.comp, self.neg, self.emax = cg_update(
            self.rz / pap, p, dp, self.Ap, self.e, self.vel, self.rho, self.base,
            self.pressure, self.active, self.beta, self.cnt, self.active_min, self.cdt, self.z)
        self.res = res_a + res_i + self.held
        self.iterations += 1
        if ((res_a <= self.tolerance and (self.neg or not self._capped())) or res_i > res_a
                or (self.neg > NEG_RESTART * self.n_active and self.res > self.accept
                    and not self.density)):
            # converged on the active set, idle particles got compressed, or (NEG_RESTART)
            # too many active ones went negative: project onto p >= 0 and go on with the
            # active set of the current state. Where one particle is still compressed beyond
            # max_error (_capped) CG goes on for it, but not with negative pressures piling up
            # elsewhere meanwhile: projected only at the end, thousands of them undo the solve
            if self.neg:
                self._project()
            self._setup()
            return 0.0
        if self.coarse_built:
            self._deflate()
        return self.rz / rz_old

    def _one_level(self) -> None:
        w = self.work
        p, p_old = w.p, w.p_old
        b = 0.0
        while self._go_on():
            p, p_old = p_old, p
            direction(self.z, _NONE2, b, p_old, _NONE2, p, _NONE2)
            b = self._iterate(p)
            if b is None:
                break
            self._keep()

    def _deflated(self) -> None:
        """A-DEF2: every (re)start of CG on an active set first takes the coarse part of the
        solution, after which the residual is orthogonal to the coarse space, and the deflated
        directions keep it so (their A p is). With coarse_always the first step is taken even
        where the one-level test already passes: it removes the smooth error that the mean
        tolerance lets through."""
        w = self.work
        p, p_old, dp, dp_old = w.p, w.p_old, w.dp, w.dp_old
        b = 0.0
        first = self.coarse_always and self.rz > 0.0
        while (self._go_on() or first) and self.iterations < self.max_iterations:
            if not self.coarse_built:
                self._build_coarse()
            if self.coarse_pending:
                self.coarse_pending = False
                rp = self.coarse.step(self.e, self.kick_scale, p, dp)
                if rp > 0.0 and (first or rp > COARSE_STEP_FRACTION * self.rz):
                    first = False
                    self.rz = rp
                    if self._iterate(p, dp) is None:
                        break
                    b = 0.0
                    self._keep()
                    continue
                first = False
                self._deflate()
                b = 0.0
                if not self._go_on():
                    break
            p, p_old = p_old, p
            dp, dp_old = dp_old, dp
            direction(self.z, self.dz, b, p_old, dp_old, p, dp)
            b = self._iterate(p, dp)
            if b is None:
                break
            self._keep()

    def _compiled_one_level(self) -> None:
        """_setup, _keep, _one_level and the end of run() in one numba call (one_level.py)."""
        w, fluid = self.work, self.fluid
        rigid = fluid.body_rows
        pairs = (self.n, self.nbr, self.cnt, self.grad, self.src, self.code,
                 float(self.wall_velocity[0]), float(self.wall_velocity[1]), fluid.all_vel,
                 self.q_all.shape[0] if rigid is None else rigid.start)
        fields = (self.vel, self.rho, self.rho_c, self.beta, self.base, self.pressure)
        work = (self.e, self.z, self.Ap, self.q, self.dv, w.p, w.p_old, self.active, self.q_all,
                self.v_all, w.best_vel, w.best_pressure)
        const = (self.cdt, self.cm, self.rho0, self.density, self.kick_scale, self.release_scale,
                 self.tolerance, self.accept, self.max_error, self.max_iterations,
                 self.active_min, RELEASE_FRACTION, STALL, NEG_RESTART)
        self.iterations, self.res, self.comp, self.emax = solve_one_level(
            pairs, fields, work, const, self.emax)
        self.neg = 0

    def run(self) -> SolveResult:
        held = self.fluid.bodies_solve_start(self.pressure)
        if self.start_error is None:
            self._fresh_error()
        else:
            np.copyto(self.e, self.start_error)
            self.emax = float(self.e.max()) if self.n else 0.0
        self.initial_error = self.e.copy()   # each particle's error before the iterations
        if self.coarse is None and self.compiled:
            self._compiled_one_level()
        else:
            self._setup()
            self._keep()
            if self.coarse is None:
                self._one_level()
            else:
                self._deflated()
            if self.neg:
                self._project()
                self._setup()
            best = self.best
            if best is not None and self.res > best.residual:
                self.res, self.comp = best.residual, best.compression
                self.vel[:] = best.vel
                self.pressure[:] = best.pressure
                self._fresh_error()
        # the stiffness this solve pushed, also through the bodies' particles: their impulse
        self.fluid.bodies_solve_impulse(self.pressure, held, self.dt)
        if self.density:
            # a particle idle here and too sparse for the divergence solve is kept by neither
            # solve: pressure it holds would push it again at every warm start
            self.pressure[(self.active == 0) & (self.cnt < self.min_neighbours)] = 0.0
        self.fluid.check_finite(self.res, "velocities")
        return SolveResult(self.iterations, self.res, self.comp, bool(self.res <= self.accept),
                           self.emax)
