"""Divergence-free SPH (Bender & Koschier, SCA 2015; IEEE TVCG 2017): the solver's step.

An implicit pressure solver: instead of a stiff equation of state, every step solves for the
pressure that keeps the liquid at rest density, so the time step is limited by the flow speed
only. One step, in the order of BK17's Algorithm 1 (neighbours, density and DFSPH factor of the
current positions, and the non-pressure accelerations a_np, come from the end of the previous
step or from initialise()):

1. a_np = gravity + laminar viscosity + interaction (Fluid.non_pressure_acceleration; the
   laminar viscosity is here, not in the pressure pass, so the force limit of max_dt sees it);
2. v += the part of Monaghan's artificial viscosity that the switch raises above what an
   explicit step carries, applied pair by pair exactly (Fluid.pairwise_viscosity, on the
   particles near the raised alphas), then predict v* = v + dt (a_np + a_p(p_prev) + the
   explicit viscosity): the previous step's pressure is the warm start (BK17 sec. 4.3),
   applied with the shared pressure pass, whose pair loop carries the base viscosity
   (_artificial_viscosity);
3. constant-density solve on v* until the mean predicted density error (rho* - rho0) / rho0,
   rho* = rho + dt D rho/Dt, is under density_tolerance (cg.py). It is a position correction
   (position.py): the drift takes its velocities, and then the particles go on
   with v* and the pressure p_prev, not with the solve's; in a flow it starts from its own
   last correction (whose push rides in the prediction's pair loop, and is taken back);
4. drift (Fluid.drift), neighbours, density and DFSPH factor at the new positions;
5. divergence solve on v* until the mean |D rho/Dt| T / rho0 is under divergence_tolerance
   (aiming at DIVERGENCE_AIM of it), T = dt (BK) or, with divergence_horizon, the flow
   horizon (divergence_horizon()); its pressure is folded into p; a_np of the new state.

Why the density solve moves positions only: its pressure corrects a density error in one
step, a stiffness of order (error) rho h^2 / dt^2, and where the particles are disordered,
as at a wall after an impact, that error changes sign from step to step. Kept in the velocity
and in the next warm start (BK's step), the correction is applied again in the next step,
which then corrects the other way: at the wall of the dam break the pressure swung between
0.04 and 1.0 rho g H every few steps. As a position correction it never enters the velocity,
and the pressure read and applied is the divergence solve's, the pressure that keeps the
velocity divergence-free: the density-invariance correction of positions and the velocity
projection are split as in the two-projection ISPH of Hu & Adams (J. Comput. Phys. 227,
2007). Two kinds of its change are kept in the velocity and the pressure: the release of a
free-surface particle's pressure (position.py), without which a liquid could not come off a
wall, and its change at a particle in an impact (v* compresses it by more than
IMPACT_COMPRESSION_RATIO x the tolerance), where v* itself is wrong. The first step after
initialise() or a change of forces, and every step while a body touches the liquid (the
added-mass coupling takes the solves' impulses as they are), is BK's whole step.

Both solves are conjugate gradients preconditioned with BK's DFSPH factor (Jacobi), matrix-free
and parallel, with the same two pair loops per iteration as BK's Jacobi sweep, which diverges
unrelaxed on the 2-D lattice (passes.py). Pressure only pushes: p >= 0 by an active set.

Walls: the images take part like fluid particles, with their source's stiffness and the wall's
reflected velocity, so a moving wall is a moving boundary that both solves see; in step 3 the
images move with the wall velocity of the coming drift. The warm-start pressure reaches the
images with the hydrostatic continuation through the wall (walls.pressure_to_ghosts), the
wall condition dp/dn = rho0 g.n; the solves' corrections on top of it are mirrored plainly.

Pressure: Simulation.pressures is p_i = rho_i kappa_i [Pa], the stiffness of BK's pressure force
that acted: the warm start and the divergence solve's part (and the density solve's kept
releases and impacts); the divergence solve's part is folded in, so the next warm start is
the whole pressure that acted (kept apart, the two parts drift against each other along the
nearly force-free constant mode). clamp_negative_pressure is a WCSPH option; DFSPH always has
p >= 0.

Time step: dt = min(CFL_FACTOR x cfl_number x h / |v|max (in a slow liquid also
PRESSURE_CFL_SHARE of that on the pressure speed sqrt(p_max / rho0)), Fluid.common_dt_limit
without a speed of sound (wall-speed CFL, force condition on |a_np|max, viscous condition,
dt_max)). Monaghan's viscosity sets no limit: its base is explicit only in steps where it is
under a share of the step's stable alpha (EXPLICIT_SHARE), and the rest, or in the other steps
all of it, is exact pair impulses (viscosity_switch.pairwise_viscosity).

Near-pressure is not applied (a NearPressureIgnoredWarning says so when near_pressure > 0): the
density solve already keeps particles apart, and near-pressure's rest state conflicts with the
density constraint, whose position correction keeps loading it (energy is created).

A liquid at rest (docs/dfsph.md, "A liquid at rest"). divergence_horizon (on by default): where
dt_max, not the flow, limits the step (a slow or resting liquid), BK's per-step test lets a
smooth velocity of tolerance x depth / dt pass unseen, so a tank "at rest" keeps moving. With
the option the error is measured over the flow horizon T = cfl h / |v|max, the density change
the remaining divergence makes while the flow moves its CFL distance; T = dt where the flow
limits the step. The solve counts as converged at BK's per-step level and keeps the best
accepted iterate while it aims lower; an aim out of reach backs off (AIM_GROWTH). In the steps
of a slow liquid (_slow) the step is also a CFL step on the pressure speed sqrt(p_max / rho0),
without which a deep resting lattice shears apart under the floor's pressure, and, in a liquid
COARSE_MIN_ROWS high or more, both solves take the coarse level (solvers/coarse.py), without
which the density solve's mean tolerance lets the smooth mode through.

Non-convergence: a solve that stops at max_iterations is counted in diagnostics()
("nonconverged_solves", "solver_converged") and reported as a DFSPHConvergenceWarning at most
once per WARN_INTERVAL simulated seconds, with the count since the previous warning.
"""
from __future__ import annotations

import math

import numpy as np

from ...integrate import norm2_max_sum
from ...kernels import kernel_dw_array, lattice_offsets, lattice_sum
from ...viscosity_switch import mark_hot
from ...walls import image_velocities
from ..base import Notice, Solver
from ..coarse import CoarseLevel
from .cg import ConstraintSolve, FactorTables, SolveArrays
from .passes import density_and_factor
from .position import near_bodies, position_correction

CFL_FACTOR = 1.6           # flow CFL = CFL_FACTOR * cfl_number * h / |v|max (0.4 at the default)
DEFICIENT_FRACTION = 0.6   # the divergence solve leaves out particles with fewer neighbours than
                           # this fraction of a full lattice neighbourhood (spray, the surface row)
WARN_INTERVAL = 1.0        # simulated seconds between two non-convergence warnings
MAX_COMPRESSION_RATIO = 50 # the density solve also iterates while one particle is predicted
                           # compressed by more than this x density_tolerance: the mean alone
                           # lets single particles at a wall compress far more
DIVERGENCE_AIM = 0.3       # the divergence solve aims at this fraction of its tolerance (and
                           # converges at the tolerance): with the density solve a position
                           # correction, what the divergence solve leaves in the velocity comes
                           # back as next step's compression; aimed at the tolerance itself the
                           # dam break at dx = 0.02 m took 3.2 density + 1.2 divergence
                           # iterations a step over its first second (at 0.3: 1.7 + 2.3), and
                           # the wall pressure's frame-to-frame roughness at H/80 read
                           # 0.11-0.62 over three spacings (at 0.3: 0.11-0.21)
IMPACT_COMPRESSION_RATIO = 30  # a particle the step's own velocities (v*) would compress by more
                           # than this x density_tolerance is in an impact: there the solve's
                           # change is kept in the velocity, as in BK's step. Position-only
                           # everywhere, the tongue's tip hit the far wall at 1.5 x the default
                           # step and reached 25 % compression (BK: 6 %); at 10 x the wall
                           # pressure's frame-to-frame roughness rose 2-3 fold, at 30 x it is
                           # unchanged
AIM_GROWTH = 1.1           # after a divergence solve that missed its aim the horizon is cut (to
                           # dt if BK's test rejected it), then may grow by this factor per step
COARSE_BLOCK = 2           # aggregates of the solves' coarse level (solvers/coarse.py, A-DEF2
                           # deflation): squares of this many neighbour-grid cells a side (0:
                           # none). It runs in the steps of a slow liquid (_slow) at least
                           # COARSE_MIN_ROWS high, where the mean tolerances let the smooth mode
                           # through: without it the floor pressure of a tank 100 rows deep
                           # swung 0.57-1.42 x rho0 g D (docs/dfsph.md, "A liquid at rest"); in
                           # a flow it does not pay for its builds (docs/dfsph_speed.md)
COARSE_MIN_ROWS = 60       # the coarse level runs only where the liquid is at least this many
                           # rows high (lowest to highest particle, over dx): one-level
                           # CG's iterations grow with the rows. Tanks at rest without it, at
                           # 22-90 rows: 0.5-1.5 iterations a step (with it 1.4-2.6); at 100
                           # rows the floor swung 0.96-1.16, at 179 the tank blew up
SLOW_SPEED_FRACTION = 0.1  # below this fraction of sqrt(2 g H_ref) the liquid is slow: its step
                           # is also a CFL step on the pressure speed, and the solves take the
                           # coarse level where it is COARSE_MIN_ROWS high
PRESSURE_CFL_SHARE = 0.75  # the pressure speed's CFL step as a share of the flow CFL (0.3 h at
                           # the default cfl_number, 0.45 dx / sqrt(g D) at a tank's floor): at
                           # 0.4 h a 22-row tank at rest took 12 divergence iterations a step
HORIZON_CFL = CFL_FACTOR * 0.25  # the flow horizon is never shorter than the flow CFL step at
                           # this CFL (the default's): with BK's per-step test a step k times
                           # shorter lets a divergence k times faster through, which the density
                           # solve turns back into motion; a dam break at cfl_number 0.02 gained
                           # energy and blew up within 0.8 s
REST_SPEED_FRACTION = 0.01 # below this fraction of sqrt(2 g H_ref), speeds no longer tighten
                           # the divergence solve (divergence_horizon)
EXPLICIT_SHARE = 0.25      # the base artificial viscosity is explicit in steps where it is under
                           # this share of its explicit step limit, else all of it is exact pair
                           # impulses: at the limit itself (share 1) the stress case
                           # artificial_viscosity = 1 gained 5 % mechanical energy (bound 1 %);
                           # the default 0.05 sits at 0.2 of the limit in a dam break at
                           # dx = 0.02 m once it flows (2 ms steps)
_EMPTY = np.zeros(0)


class DFSPHConvergenceWarning(RuntimeWarning):
    """A DFSPH solve stopped at max_iterations with its error above the tolerance."""


class NearPressureIgnoredWarning(UserWarning):
    """near_pressure > 0 with solver="dfsph": DFSPH does not apply near-pressure."""


def lattice_neighbours(support_over_dx: float) -> int:
    """Neighbours (self excluded) of a particle inside a perfect square lattice."""
    _, _, r = lattice_offsets(support_over_dx)
    return int(np.count_nonzero((r > 0) & (r < support_over_dx)))


def gradient_lattice_factor(kid: int, support_over_dx: float) -> float:
    """C = -sum_j (y_j - y_i) dW/dy_i dx^2 over a perfect lattice: the SPH gradient of a linear
    pressure field there is C times the exact one (0.997 for Wendland C2 at h = 1.5 dx, 0.963
    for spiky)."""
    _, y, r = lattice_offsets(support_over_dx)
    ok = r > 0
    dw = kernel_dw_array(kid, r[ok], float(support_over_dx))
    return float(np.sum(y[ok] ** 2 / r[ok] * -dw))


def hydrostatic_guess(pos: np.ndarray, dx: float, rho0: float, g: float) -> np.ndarray:
    """Initial pressure of a liquid at rest on the floor: rho0 g times the depth below the top
    particle of the liquid directly above (columns dx wide; a vertical gap over 1.5 dx starts a
    new surface, so a block above a pool adds nothing to the pool), where that liquid rests on
    the floor (its lowest particle within 1.5 dx of it); a block or film in the air falls
    freely and starts at zero. Zero on the free-surface row, as SPH needs: its kernel is cut
    off there, and any pressure pushes it out. It is only the first step's warm start; where
    the liquid is not at rest (a released column's face) that step's density solve releases
    it, since there it only pushes the liquid apart."""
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
    last = np.append(np.flatnonzero(new_run)[1:], len(order)) - 1
    on_floor = y[last] < 1.5 * dx                 # the run's lowest particle
    p[order] = np.where(on_floor[run], rho0 * g * (top - y), 0.0)
    return p


class DFSPH(Solver):
    name = "dfsph"
    # no Verlet skin: a step at the flow CFL moves particles further than a useful skin, so the
    # list would be rebuilt every step anyway and the skin's extra pairs only cost time
    verlet_skin = False
    # an implicit solve answers a free body's acceleration at once (added mass): bodies take
    # the step's impulses at its end, added-mass corrected (rigid_body.py)
    added_mass_coupling = True

    def __init__(self, fluid):
        super().__init__(fluid)
        self._vmax2 = 0.0
        self._amax2 = 0.0            # max |a_np|^2 of the current state
        self._nominal_dt = 0.0       # the last step max_dt() allowed (before advance() cut it)
        self._dpos = np.zeros(0)     # the last density solve's pressure change, by particle id
        self._fresh = True           # the next step follows a start or a change of forces
        # the pair gradients in float32, a row as wide as the longest neighbour row: the
        # table is what the solves' pair loops stream, and at 20 000 particles the float64
        # table at the list's width (48) ran 1.4x slower (docs/dfsph_speed.md); the sums
        # stay float64, and g_ji = -g_ij survives the rounding exactly
        self._grad = np.zeros((0, 0, 2), dtype=np.float32)
        self._grad_buf = np.zeros(0, dtype=np.float32)
        self._beta = np.zeros(0)
        self._rate = np.zeros(0)     # the compression rate at the factor pass's velocities
        self._hot = np.zeros(0, dtype=np.uint8)   # particles the viscosity sweep starts from
        self._rho_c = _EMPTY
        self._last = {"density_iterations": 0, "divergence_iterations": 0,
                      "density_solve_error": 0.0, "density_solve_compression": 0.0,
                      "density_solve_max_compression": 0.0, "divergence_solve_error": 0.0,
                      "divergence_solve_error_flow": 0.0, "divergence_horizon": 0.0,
                      "density_converged": True, "divergence_converged": True}
        self._window = _Window()
        self._aim = 1e9              # the horizon's cap in steps (divergence_horizon)
        self.total_nonconverged = 0
        self.coarse_block = COARSE_BLOCK
        # with the coarse level, the divergence solve always takes its coarse step: the
        # smooth divergence that the mean tolerance lets through sets the next warm start
        self.coarse_always = True
        self.coarse_in_flow = False  # also in flow-limited steps (sph_bench peers --coarse-block)
        self._coarse = CoarseLevel(COARSE_BLOCK)
        self._arrays = SolveArrays()     # the solves' work arrays, reused step after step
        self._set_constants()

    # ---- set-up ---------------------------------------------------------------------------
    def _set_constants(self) -> None:
        fluid = self.fluid
        cfg = fluid.config
        self.cfl = CFL_FACTOR * cfg.cfl_number
        # the solves use one kernel, the gradient kernel, for force and continuity (so that A is
        # symmetric); its own density sum is the constraint when the density kernel differs
        self._own_density = fluid.gradient_kernel != fluid.density_kernel
        lattice = lattice_sum(fluid.gradient_kernel, cfg.support / cfg.dx) \
            if self._own_density else fluid.lattice
        self.m_rho = cfg.mass / lattice
        full = lattice_neighbours(fluid.grid.radius / cfg.dx)
        self.min_neighbours = int(math.ceil(DEFICIENT_FRACTION * full))
        if cfg.near_pressure > 0.0:
            self.notices.append(Notice(
                NearPressureIgnoredWarning,
                f"near_pressure = {cfg.near_pressure:g} is not applied by the DFSPH solver: its "
                "density solve keeps particles apart, and near-pressure fights it (energy is "
                "created); use solver='wcsph' for near-pressure"))

    def configure(self) -> None:
        self._set_constants()
        self._nonpressure()
        self._fresh = True

    def forces_changed(self) -> None:
        self._nonpressure()
        self._fresh = True

    def initialise(self) -> None:
        fluid = self.fluid
        P, cfg = fluid.particles, fluid.config
        # start from the pressure whose SPH gradient holds a liquid at rest (1/C: see above)
        C = gradient_lattice_factor(fluid.gradient_kernel, cfg.support / cfg.dx)
        P.p[:] = hydrostatic_guess(P.pos, cfg.dx, cfg.rest_density, cfg.gravity) / C
        fluid.update_neighbours()
        self._density_and_factor()
        self._vmax2 = norm2_max_sum(P.vel)[0]
        self._nonpressure()
        self._fresh = True

    # ---- time step --------------------------------------------------------------------------
    def max_dt(self) -> float:
        """The step limit of the current state (its a_np are in P.acc, their maximum known)."""
        fluid = self.fluid
        cfg = fluid.config
        amax = math.sqrt(self._amax2)
        fluid.check_finite(self._vmax2, "velocities")
        dt = fluid.common_dt_limit(0.0, amax, 0.0)
        speed = math.sqrt(self._vmax2)
        if self._slow():
            # at rest the step is also a CFL step on the pressure speed sqrt(p_max / rho0): the
            # pressure acts explicitly on the particle lattice and sets its stiffness
            P = fluid.particles
            pmax = float(P.p.max()) if P.n else 0.0
            speed = max(speed, math.sqrt(max(pmax, 0.0) / cfg.rest_density)
                        / PRESSURE_CFL_SHARE)
        if speed > 0.0:
            dt = min(dt, self.cfl * cfg.h / speed)
        if not dt > 0.0:           # |v| overflowed to inf: no step can be taken
            fluid.check_finite(math.inf, "velocities")
        self._nominal_dt = dt
        return dt

    # ---- one step ---------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        fluid = self.fluid
        P = fluid.particles
        horizon = self.divergence_horizon(dt)
        coarse = self._coarse_level()
        # 2. the prediction v*; in a flow the density solve's stiffness starts from its last
        # position correction, whose push rides in the prediction's pair loop
        position_only = not self._fresh and not near_bodies(fluid).any()
        self._fresh = False
        p_star = P.p.copy()
        start = None
        if position_only and not self._slow() and self._dpos.shape[0] == P.n:
            start = np.maximum(self._dpos[P.ids], -P.p)
            P.p += start
        self._predict(dt)
        v_start = P.vel.copy()
        # 3. constant-density solve
        dens, idle, impact = self._density_solve(dt, coarse)
        if position_only:
            if self._dpos.shape[0] != P.n:
                self._dpos = np.zeros(P.n)
            self._dpos[P.ids] = P.p - p_star      # the next flow step's start
            v_next, p_next = position_correction(fluid, self._grad, self.min_neighbours,
                                                 v_start, p_star, start, impact, dt)
        # 4. drift, neighbours, density and factor at the new positions (the particles are
        # sorted into the new cells: per-particle arrays of the step so far are by id)
        fluid.drift(dt)
        if position_only:
            P.vel[:], P.p[:] = v_next, p_next
        fluid.update_neighbours()
        self._density_and_factor()
        # 5. divergence solve
        div, aim = self._divergence_solve(dt, horizon, coarse, idle)
        vmax2, vsum2 = norm2_max_sum(P.vel)
        fluid.check_finite(vsum2, "velocities")
        self._vmax2 = vmax2
        fluid.settle_bodies(dt)
        # the shared passes (viscosity) read the images' velocities
        image_velocities(P.vel, P.n, fluid.ghosts.src, fluid.ghosts.code, *fluid.walls.velocity,
                         fluid.all_vel)
        self._nonpressure()
        self._record(dt, horizon, dens, div, res_aim=aim)

    def _predict(self, dt: float) -> None:
        """v += AV impulses + dt (a_np + a_p(P.p) + AV up to its explicit limit)."""
        fluid = self.fluid
        P = fluid.particles
        acc = P.acc.copy()
        alpha_explicit = self._artificial_viscosity(dt)
        fluid.pressure_acceleration(fluid.with_ghosts(P.p, hydrostatic=True), acc,
                                    artificial_viscosity=alpha_explicit is not None,
                                    alpha=alpha_explicit)
        _, vsum2 = fluid.kick(P.vel, acc, dt)
        fluid.check_finite(vsum2, "velocities")

    def _density_solve(self, dt: float, coarse):
        """The constant-density solve on P.vel, accumulating into P.p; the images move with the
        wall velocity of the coming drift. Returns its result, which particles it left idle
        (by particle id) and which v* compresses beyond IMPACT_COMPRESSION_RATIO x the
        tolerance (an impact)."""
        fluid = self.fluid
        P, cfg = fluid.particles, fluid.config
        solve = ConstraintSolve(
            fluid, self._tables(), kind="density", dt=dt, base=_EMPTY, pressure=P.p,
            wall_velocity=fluid.walls.velocity_for(dt),
            tolerance=cfg.density_tolerance * P.n * cfg.rest_density,
            min_neighbours=self.min_neighbours,
            max_error=MAX_COMPRESSION_RATIO * cfg.density_tolerance * cfg.rest_density,
            coarse=coarse, arrays=self._arrays)
        result = solve.run()
        idle = np.zeros(P.n, dtype=bool)
        idle[P.ids[solve.active == 0]] = True
        limit = IMPACT_COMPRESSION_RATIO * cfg.density_tolerance * cfg.rest_density
        return result, idle, solve.initial_error > limit

    def _divergence_solve(self, dt: float, horizon: float, coarse, idle):
        """The divergence solve, converged at the tolerance per step (BK's test) and, with
        divergence_horizon, aiming at DIVERGENCE_AIM of it per flow horizon; its pressure is
        folded into the step's. Returns its result and aim."""
        fluid = self.fluid
        P, cfg = fluid.particles, fluid.config
        pv = np.zeros(P.n)
        per_step = cfg.divergence_tolerance * P.n * cfg.rest_density / dt
        aim = DIVERGENCE_AIM * per_step * dt / horizon
        solve = ConstraintSolve(
            fluid, self._tables(), kind="divergence", dt=dt, base=P.p, pressure=pv,
            wall_velocity=fluid.walls.velocity, tolerance=aim,
            min_neighbours=self.min_neighbours, accept=per_step, start_error=self._rate,
            coarse=coarse, coarse_always=self.coarse_always, arrays=self._arrays,
            release_step=self._nominal_dt)
        result = solve.run()
        P.p += pv                          # >= 0: the divergence solve keeps p + pv >= 0
        _drop_unheld(P.p, idle[P.ids], solve.active)
        # the viscosity switch of the next step reads the compression left in the final
        # velocities (the solve's residual D rho / Dt = -rho div v), not that of v* before
        # this solve removed it: the compression beyond what the solve may leave (its
        # acceptance, divergence_tolerance / dt), in units of the tolerance it aims at (x 1 /
        # DIVERGENCE_AIM). Read beyond 3 x the acceptance and unscaled, the impact kept too
        # little of the switch's dissipation (the run-up jet at H/80 peaked at 2.26-2.32 H;
        # so: 2.07-2.15 H); read whole, nearly every particle had a raised alpha, and the
        # exact pair impulses for them cost 1.3 ms of a 4 ms step at dx = 0.02 m
        if fluid.switched_viscosity:
            floor = cfg.divergence_tolerance / dt
            residual = -solve.e * (cfg.mass / self.m_rho) / P.rho
            fluid.set_divergence(np.minimum(residual + floor, 0.0) / DIVERGENCE_AIM)
        return result, aim

    def _coarse_level(self):
        """The solves' coarse level in the steps of a slow liquid (_slow) at least
        COARSE_MIN_ROWS high, or with coarse_in_flow in every step; else None."""
        if self.coarse_block <= 0:
            return None
        if not (self.coarse_in_flow or (self._slow() and self._rows() >= COARSE_MIN_ROWS)):
            return None
        self._coarse.block = self.coarse_block
        return self._coarse

    def _record(self, dt, horizon, dens, div, res_aim) -> None:
        """Diagnostics, the horizon's cap and non-convergence notices of a finished step."""
        cfg = self.fluid.config
        denom = self.fluid.particles.n * cfg.rest_density
        self._last = {"density_iterations": dens.iterations,
                      "divergence_iterations": div.iterations,
                      "density_solve_error": dens.residual / denom,
                      "density_solve_compression": dens.compression / denom,
                      "density_solve_max_compression": dens.max_error / cfg.rest_density,
                      "divergence_solve_error": div.residual / denom * dt,
                      "divergence_solve_error_flow": div.residual / denom * horizon,
                      "divergence_horizon": horizon, "density_converged": dens.converged,
                      "divergence_converged": div.converged}
        self._window.add(dens.iterations, div.iterations, dens.converged, div.converged)
        # an aim the solve cannot reach costs max_iterations per step: missed, the horizon's cap
        # drops to a quarter; rejected, to dt
        if not div.converged:
            self._aim = 1.0
        elif div.residual > res_aim:
            self._aim = max(1.0, 0.25 * horizon / dt)
        else:
            self._aim = min(self._aim * AIM_GROWTH, 1e9)
        failed = (not dens.converged) + (not div.converged)
        if failed:
            self.total_nonconverged += failed
            self.notices.append(self._convergence_notice(failed))

    def divergence_horizon(self, dt: float) -> float:
        """The time over which the divergence solve's error is measured [s], capped after
        missed aims (AIM_GROWTH): dt x c / cfl with c = max(cfl, HORIZON_CFL), which is dt,
        BK's per-step test, at the default cfl_number or above, also in a step cut short
        (advance() ending on a frame or sample time); or with divergence_horizon, where the
        flow does not limit the step, the flow CFL step c h / |v|max (|v|max at least
        REST_SPEED_FRACTION of the scene's reference speed sqrt(2 g H_ref)), never shorter
        than dt. Where dt_max limits the step (a slow or resting liquid), a per-step test lets
        a smooth velocity of tolerance x depth / dt pass unseen."""
        # a step under the default CFL is measured as the default's: a smaller cfl_number
        # never loosens the solve
        scale = max(1.0, HORIZON_CFL / self.cfl)
        flow = self._flow_step()
        if not self.fluid.config.divergence_horizon or flow <= self.max_dt():
            return min(dt * scale, self._aim * dt)    # the flow (or BK's test) sets the step
        return min(max(dt, flow * scale), self._aim * dt)

    def _rows(self) -> float:
        """The liquid's height in particle rows (lowest to highest particle)."""
        P = self.fluid.particles
        if P.n == 0:
            return 0.0
        y = P.pos[:, 1]
        return (float(y.max()) - float(y.min())) / self.fluid.config.dx + 1.0

    def _slow(self) -> bool:
        """The liquid is slower than SLOW_SPEED_FRACTION of the scene's reference speed: it is
        coming to rest, and neither the flow nor the flow CFL step carries it."""
        cfg = self.fluid.config
        return math.sqrt(self._vmax2) < SLOW_SPEED_FRACTION * cfg.reference_speed

    def _flow_step(self) -> float:
        """The flow CFL step cfl h / |v|max, |v|max at least REST_SPEED_FRACTION of the scene's
        reference speed [s]."""
        cfg = self.fluid.config
        return self.cfl * cfg.h / max(math.sqrt(self._vmax2),
                                      REST_SPEED_FRACTION * cfg.reference_speed)

    # ---- shared pieces ------------------------------------------------------------------------
    def _tables(self) -> FactorTables:
        rho_c = self._rho_c if self._own_density else self.fluid.particles.rho
        return FactorTables(self._grad, self._beta, rho_c, self.m_rho)

    def _artificial_viscosity(self, dt: float):
        """Apply the part of Monaghan's viscosity that an explicit step cannot carry, and return
        the (one) alpha of the part it can, for the pressure pass (None: it carries none).

        Below alpha_x = viscous_number 8 h / (c0 dt) the viscosity's explicit step is stable
        (nu = alpha c0 h / 8 in 2-D). The base alpha (artificial_viscosity) is explicit, in the
        pressure pass's pair loop, in the steps where it is under EXPLICIT_SHARE alpha_x.
        The switch raises alpha far above it where an impact compresses the liquid; that
        excess is applied as exact pair impulses (viscosity_switch), which no alpha dt can
        make unstable, on the pairs of the few particles that have one (mark_hot). In the
        other steps (long steps of a slow liquid) every pair is swept with its whole alpha."""
        fluid = self.fluid
        cfg, P = fluid.config, fluid.particles
        base = cfg.artificial_viscosity
        if base <= 0.0:
            return None
        if base > EXPLICIT_SHARE * cfg.viscous_number * 8.0 * cfg.h / (cfg.c0 * dt):
            fluid.pairwise_viscosity(P.vel, dt)
            return None
        excess = fluid.alpha - base
        if excess.max() > 0.0:
            np.maximum(excess, 0.0, out=excess)
            if self._hot.shape[0] != P.n:
                self._hot = np.empty(P.n, dtype=np.uint8)
            mark_hot(excess, P.n, fluid.grid.nbr, fluid.grid.count, fluid.ghosts.src, self._hot)
            fluid.pairwise_viscosity(P.vel, dt, alpha=excess, hot=self._hot)
        return np.full(1, base)

    def _density_and_factor(self) -> None:
        """Density (the fluid's, with its div v), gradient table and factor in one pair loop."""
        fluid = self.fluid
        cfg, P = fluid.config, fluid.particles
        nbr, count = fluid.grid.nbr, fluid.grid.count
        width = int(count.max()) if P.n else 0
        if self._grad_buf.size < nbr.size * 2:
            self._grad_buf = np.empty(nbr.size * 2, dtype=np.float32)
        self._grad = self._grad_buf[:P.n * width * 2].reshape(P.n, width, 2)
        if self._beta.shape[0] != P.n:
            self._beta = np.empty(P.n)
            self._rate = np.empty(P.n)
            self._rho_c = np.empty(P.n) if self._own_density else _EMPTY

        def fused(rho, div, with_div):
            key = (fluid.density_kernel, fluid.gradient_kernel, with_div)
            density_and_factor[key](fluid.all_pos, fluid.all_vel, P.n, nbr, count, cfg.mass,
                                    fluid.lattice, self.m_rho, cfg.support, rho, div,
                                    self._grad, self._beta, self._rho_c, self._rate)
        fluid.compute_density(fused)

    def _nonpressure(self) -> None:
        """P.acc = the non-pressure accelerations of the current state, for max_dt's force
        condition and the next step's prediction. Artificial viscosity is applied in step(), as
        pair impulses; near-pressure is not applied (see above)."""
        fluid = self.fluid
        acc = fluid.particles.acc
        fluid.non_pressure_acceleration(acc, with_near_pressure=False, with_laminar_viscosity=True)
        self._amax2, total = norm2_max_sum(acc)
        fluid.check_finite(total, "accelerations")    # in the step that made them

    def _convergence_notice(self, failed: int) -> Notice:
        d, cfg = self._last, self.fluid.config
        parts = []
        if not d["density_converged"]:
            parts.append(f"density solve: mean error {d['density_solve_error']:.3g} > "
                         f"tolerance {cfg.density_tolerance:g}")
        if not d["divergence_converged"]:
            parts.append(f"divergence solve: mean error x dt {d['divergence_solve_error']:.3g} > "
                         f"tolerance {cfg.divergence_tolerance:g}")
        return Notice(DFSPHConvergenceWarning,
                      f"DFSPH did not converge within max_iterations = {cfg.max_iterations} "
                      f"({'; '.join(parts)}). Lower the time step (cfl_number, dt_max) or raise "
                      "max_iterations / the tolerances", count=failed, interval=WARN_INTERVAL,
                      counted="solve(s) not converged")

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
        return self._vmax2, self._amax2, dict(self._last)

    def restore(self, state) -> None:
        # P.acc (a_np) came back with the particles; the neighbour list, images and factor
        # belong to the state that was thrown away
        self._vmax2, self._amax2, last = state
        self._last = dict(last)
        self.fluid.update_neighbours()
        self._density_and_factor()


def _drop_unheld(p, dens_idle, div_active) -> None:
    """Pressure that neither solve holds (a particle idle in both, too little to release
    exactly) leaves the bookkeeping: kept, every warm start pushes the particle with it again,
    and at a free surface it throws particles up (docs/dfsph.md, "Safeguards of the solves")."""
    p[dens_idle & (div_active == 0)] = 0.0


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
