"""The public simulation object: particle state, container, neighbour grid and a solver.

    sim = Simulation.from_scene("dam_break", dx=0.02, solver="wcsph")
    sim.advance(0.1); sim.resize(3.0, 2.0); sim.diagnostics()

The solver (solvers/) owns the pressure method; this class owns everything the solvers share:
the neighbour search, the density sum, the non-pressure forces, the drift with its wall clamp,
the adaptive time step's common limits, and the divergence guard.
"""
from __future__ import annotations

import math
import time as _time
import warnings
from dataclasses import dataclass

import numba
import numpy as np

from . import scenes as _scenes
from .config import SimConfig, field_names
from .density import density_pass, near_pressure
from .integrate import drift_and_clamp, point_interaction, set_gravity
from .kernels import KERNEL_PAIRS, NEAR_KERNEL, lattice_sum
from .neighbours import NeighbourList
from .numba_config import pass_threads
from .particles import Particles
from .pressure_force import pressure_acceleration
from .walls import Container, Ghosts, allowed_size, copy_to_ghosts, pressure_to_ghosts

# The drift's clamp keeps particles this many spacings inside the walls (integrate.py says why);
# a liquid's first row sits at dx/2, so only a particle that flew at a wall is ever clamped.
WALL_INSET = 0.25

# Fields that change the particle set, the kernel tables or the solver: applied by rebuilding.
REBUILD_FIELDS = frozenset({"dx", "smoothing_ratio", "rest_density", "solver", "kernel",
                            "reference_height", "neighbour_skin"})


class SimulationDiverged(RuntimeError):
    """A step produced a non-finite value, or a density beyond config.guard_density_ratio (a
    finite blow-up). The simulation is left at its last good state."""

    def __init__(self, step: int, time: float, quantity: str, what: str | None = None):
        self.step, self.time, self.quantity = step, time, quantity
        super().__init__(f"simulation diverged at step {step} (t = {time:.6g} s): "
                         f"{what or 'non-finite ' + quantity}; state restored to the last good "
                         "step")


class ContainerClampWarning(UserWarning):
    """A requested container size was below the smallest allowed and was clamped."""


@dataclass(frozen=True)
class ResizeResult:
    width: float
    height: float
    clamped: str | None   # why the request was changed, or None


@dataclass(frozen=True)
class Interaction:
    x: float
    y: float
    radius: float
    strength: float   # m/s^2 at the centre; > 0 attracts, < 0 repels


class Simulation:
    def __init__(self, config: SimConfig, positions, container, velocities=None):
        positions = np.asarray(positions, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] != 2 or positions.shape[0] < 1:
            raise ValueError(f"positions must have shape (n, 2) with n >= 1, got {positions.shape}")
        W, H = (float(v) for v in container)
        if not np.all(np.isfinite(positions)):
            raise ValueError("positions must be finite")
        if (positions.min(axis=0) < 0).any() or positions[:, 0].max() > W or positions[:, 1].max() > H:
            raise ValueError(f"all particles must start inside the container [0, {W:g}] x [0, {H:g}] m")
        vel = np.zeros_like(positions) if velocities is None else np.asarray(velocities, np.float64)
        self.config = config
        self.particles = Particles(positions, vel, config.rest_density)
        self.walls = Container(W, H, config.wall_speed)
        self._density_kernel, self._gradient_kernel = KERNEL_PAIRS[config.kernel]
        R = config.support
        self._lattice = lattice_sum(self._density_kernel, R / config.dx)
        skin = config.neighbour_skin * R if _solver_class(config.solver).verlet_skin else 0.0
        self.grid = NeighbourList(R, skin=skin)
        self.ghosts = Ghosts()
        self.all_rho = np.empty(0)
        self.interaction: Interaction | None = None
        self.time = 0.0
        self.steps = 0
        self._last = {"dt": 0.0, "substeps": 0, "wall_corrections": 0, "step_ms": 0.0,
                      "neighbour_builds": 0}
        self._corrections = 0
        self._near = None
        self.solver = _make_solver(config.solver, self)
        self.solver.initialise()

    # ---- construction ---------------------------------------------------------------------
    @classmethod
    def from_scene(cls, name: str, **overrides) -> "Simulation":
        """Build a scene; keywords are SimConfig fields or the scene's own parameters."""
        fields = set(field_names())
        cfg = SimConfig(**{k: v for k, v in overrides.items() if k in fields})
        scene = _scenes.build(name, cfg, **{k: v for k, v in overrides.items() if k not in fields})
        sim = cls(scene.config, scene.positions, scene.container, scene.velocities)
        sim.scene = name
        return sim

    # ---- public state (copies in stable particle order) -------------------------------------
    @property
    def n(self) -> int:
        return self.particles.n

    @property
    def positions(self) -> np.ndarray:
        return self.particles.in_id_order(self.particles.pos)

    @property
    def velocities(self) -> np.ndarray:
        return self.particles.in_id_order(self.particles.vel)

    @property
    def densities(self) -> np.ndarray:
        return self.particles.in_id_order(self.particles.rho)

    @property
    def pressures(self) -> np.ndarray:
        return self.particles.in_id_order(self.particles.p)

    @property
    def container(self):
        """Current (W, H) of the walls [m]; during a resize this moves toward `container_target`."""
        return self.walls.size

    @property
    def container_target(self):
        return self.walls.target

    @property
    def dx(self) -> float:
        return self.config.dx

    # ---- control ----------------------------------------------------------------------------
    def resize(self, width, height) -> ResizeResult:
        """Send the walls toward a new size; they travel at config.wall_speed and push the liquid.
        Too small a size is clamped to the smallest allowed (with a ContainerClampWarning);
        non-finite, non-positive or too large sizes raise ValueError and change nothing."""
        cfg = self.config
        W, H, reason = allowed_size(width, height, rest_area=self.n * cfg.dx ** 2,
                                    min_fill_ratio=cfg.min_fill_ratio, min_side=self.min_side,
                                    max_side=cfg.max_container_size)
        if reason:
            warnings.warn(reason, ContainerClampWarning, stacklevel=2)
        self.walls.target = (W, H)
        return ResizeResult(W, H, reason)

    @property
    def min_side(self) -> float:
        """Smallest container side: two neighbour-list radii (support + skin), so no particle is
        near both opposite walls and needs two images across one axis."""
        return 2.0 * self.grid.radius

    def set_interaction(self, x: float, y: float, radius: float, strength: float) -> None:
        vals = dict(x=x, y=y, radius=radius, strength=strength)
        for k, v in vals.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"interaction {k} = {v!r} must be a finite number")
        if not 0.0 < radius <= self.config.max_container_size:
            raise ValueError(f"interaction radius = {radius!r} m must be in (0, "
                             f"{self.config.max_container_size:g}] m")
        if abs(strength) > 1e4:
            raise ValueError(f"interaction strength = {strength!r} m/s^2 must be in [-1e4, 1e4]")
        self.interaction = Interaction(float(x), float(y), float(radius), float(strength))

    def clear_interaction(self) -> None:
        self.interaction = None

    def update_config(self, **changes) -> None:
        """Change live-tunable settings (from the next step on). Fields that need a rebuild
        (REBUILD_FIELDS) and invalid values raise ValueError and change nothing."""
        rebuild = sorted(set(changes) & REBUILD_FIELDS)
        if rebuild:
            raise ValueError(f"{rebuild} cannot change on a running simulation; rebuild it "
                             "(Simulation.from_scene) to apply them")
        self.config = self.config.replace(**changes)
        self.walls.wall_speed = self.config.wall_speed
        self.solver.configure()

    # ---- stepping -----------------------------------------------------------------------------
    def step(self) -> float:
        """One sub-step at the solver's time-step limit; returns its dt."""
        dt = self.solver.max_dt()
        self._run(lambda: self._substep(dt), 1)
        return dt

    def advance(self, duration: float) -> int:
        """Advance simulated time by `duration` seconds in as many sub-steps as the time-step
        limits require; returns the number of sub-steps."""
        if isinstance(duration, bool) or not math.isfinite(float(duration)) or duration < 0:
            raise ValueError(f"duration = {duration!r} s must be a finite number >= 0")
        t_end = self.time + float(duration)
        count = [0]

        def loop():
            while t_end - self.time > 1e-12 * max(1.0, t_end):
                dt = self.solver.max_dt()
                remaining = t_end - self.time
                if remaining <= dt:
                    dt = remaining
                elif remaining < 2.0 * dt:
                    dt = 0.5 * remaining   # two even steps instead of one tiny one
                self._substep(dt)
                count[0] += 1
            self.time = t_end if count[0] else self.time

        self._run(loop, None, count)
        return count[0]

    def _run(self, body, nsteps, count=None):
        snap = self._snapshot()
        self._corrections = 0
        builds = self.grid.builds
        threads = numba.get_num_threads()
        numba.set_num_threads(pass_threads(self.n))
        t0 = _time.perf_counter()
        try:
            body()
        except SimulationDiverged:
            self._restore(snap)
            raise
        finally:
            numba.set_num_threads(threads)
        k = nsteps if nsteps is not None else count[0]
        ms = (_time.perf_counter() - t0) * 1e3
        self._last = {"dt": self._last_dt, "substeps": k, "wall_corrections": self._corrections,
                      "step_ms": ms / k if k else 0.0,
                      "neighbour_builds": self.grid.builds - builds}

    def _substep(self, dt: float) -> None:
        self.solver.step(dt)
        self.time += dt
        self.steps += 1
        self._last_dt = dt

    _last_dt = 0.0

    def _snapshot(self):
        return (self.particles.snapshot(), self.time, self.steps, self.walls.size,
                self.walls.velocity, self.solver.snapshot())

    def _restore(self, snap) -> None:
        parts, self.time, self.steps, size, self.walls.velocity, solver_state = snap
        self.particles.restore(parts)
        self.grid.invalidate()           # the restored arrays are in an older particle order
        self.walls.width, self.walls.height = size
        self.solver.restore(solver_state)

    # ---- shared passes used by the solvers ------------------------------------------------------
    def update_neighbours(self) -> None:
        """While the Verlet list still holds (neighbours.py), move the wall images with their
        particles; else counting-sort the particles into cell order, mirror the images and
        rebuild the list. Either way refreshes the combined fluid + image arrays."""
        P = self.particles
        W, H = self.walls.size
        vW, vH = self.walls.velocity
        if self.grid.still_valid(P.pos, (W, H)):
            self.ghosts.refresh(P.pos, P.vel, W, H, vW, vH)
        else:
            P.reorder(self.grid.sort(P.pos))
            self.ghosts.build(P.pos, P.vel, W, H, vW, vH, self.grid.radius)
            self.grid.build(P.pos, self.ghosts.grid, (W, H))
        self.all_pos, self.all_vel = self.ghosts.all_pos, self.ghosts.all_vel
        if self.all_rho.shape[0] != self.all_pos.shape[0]:
            self.all_rho = np.empty(self.all_pos.shape[0])

    def compute_density(self) -> None:
        """rho of every particle by the SPH sum (images included); images get their source's."""
        P, cfg = self.particles, self.config
        density_pass[self._density_kernel](self.all_pos, P.n, self.grid.nbr, self.grid.count,
                                           cfg.mass, cfg.support, self._lattice, self.all_rho)
        P.rho[:] = self.all_rho[:P.n]
        copy_to_ghosts(P.rho, P.n, self.ghosts.src, self.all_rho)
        self._check_density(P.rho)

    def _check_density(self, rho: np.ndarray) -> None:
        """The guard for finite blow-ups: an early DFSPH stress run reached 702 m/s and 77 832 %
        compression with every value finite. A NaN density is caught here too."""
        cfg = self.config
        top = float(rho.max())
        if not top <= cfg.guard_density_ratio * cfg.rest_density:
            what = None if not math.isfinite(top) else (
                f"density {top / cfg.rest_density:.3g} x rho0 exceeds guard_density_ratio = "
                f"{cfg.guard_density_ratio:g}")
            raise SimulationDiverged(self.steps + 1, self.time, "densities", what)

    def with_ghosts(self, values: np.ndarray, hydrostatic: bool = False) -> np.ndarray:
        """A per-particle value extended to the wall images (pressure: with the hydrostatic
        continuation through the wall)."""
        P, cfg = self.particles, self.config
        out = np.empty(self.all_pos.shape[0])
        out[:P.n] = values
        if hydrostatic:
            pressure_to_ghosts(values, P.pos, P.n, self.ghosts.src, self.ghosts.pos,
                               cfg.rest_density, cfg.gravity, cfg.clamp_negative_pressure, out)
        else:
            copy_to_ghosts(values, P.n, self.ghosts.src, out)
        return out

    def pressure_acceleration(self, p_all: np.ndarray, acc: np.ndarray,
                              artificial_viscosity: bool = False,
                              laminar_viscosity: bool = False) -> None:
        """acc += the pressure pair force over fluid and wall images; the viscosities asked for
        (and switched on in the config) ride in the same pair loop."""
        P, cfg = self.particles, self.config
        alpha = cfg.artificial_viscosity if artificial_viscosity else 0.0
        nu = cfg.viscosity if laminar_viscosity else 0.0
        pressure_acceleration[self._gradient_kernel, alpha > 0.0, nu > 0.0](
            self.all_pos, self.all_vel, self.all_rho, p_all, P.n, self.grid.nbr, self.grid.count,
            cfg.mass, cfg.support, cfg.h, alpha, cfg.c0, nu, acc)

    def non_pressure_acceleration(self, acc: np.ndarray, with_near_pressure: bool = True,
                                  with_laminar_viscosity: bool = False) -> None:
        """acc = gravity + each enabled non-pressure term, in a fixed order. Terms that are off are
        not called, so a scene pays nothing for them. WCSPH adds the viscosities inside its
        pressure pass instead (one pair loop); DFSPH needs the laminar one here, before its
        pressure solves (the same pass with zero pressure), and no near-pressure."""
        P, cfg = self.particles, self.config
        set_gravity(acc, cfg.gravity)
        if with_laminar_viscosity and cfg.viscosity > 0.0:
            self.pressure_acceleration(np.zeros(self.all_pos.shape[0]), acc,
                                       laminar_viscosity=True)
        if with_near_pressure and cfg.near_pressure > 0.0:
            self._near_pressure(acc)
        if self.interaction is not None:
            it = self.interaction
            point_interaction(P.pos, it.x, it.y, it.radius, it.strength, acc)

    def _near_pressure(self, acc: np.ndarray) -> None:
        P, cfg = self.particles, self.config
        n = P.n
        if self._near is None or self._near[0].shape[0] != n:
            R_over_dx = cfg.support / cfg.dx
            rest = cfg.rest_density * lattice_sum(NEAR_KERNEL, R_over_dx)
            self._near = (np.empty(n), np.empty(n), rest)
        rho_near, p_near, rest = self._near
        # the near-density is the density sum with the sharp kernel and no lattice scaling
        density_pass[NEAR_KERNEL](self.all_pos, n, self.grid.nbr, self.grid.count, cfg.mass,
                                  cfg.support, 1.0, rho_near)
        near_pressure(rho_near, rest, cfg.near_pressure * cfg.c0 ** 2, p_near)
        pressure_acceleration[NEAR_KERNEL, False, False](
            self.all_pos, self.all_vel, self.all_rho, self.with_ghosts(p_near), n, self.grid.nbr,
            self.grid.count, cfg.mass, cfg.support, cfg.h, 0.0, cfg.c0, 0.0, acc)

    def drift(self, dt: float) -> None:
        """Move the walls, then x += dt v with the wall clamp; checks positions are finite."""
        self.walls.advance(dt)
        W, H = self.walls.size
        vW, vH = self.walls.velocity
        corrected, total = drift_and_clamp(self.particles.pos, self.particles.vel, dt, W, H, vW, vH,
                                           WALL_INSET * self.config.dx)
        self._corrections += corrected
        self.check_finite(total, "positions")

    def check_finite(self, value: float, quantity: str) -> None:
        if not math.isfinite(value):
            P = self.particles
            for name, arr in (("positions", P.pos), ("velocities", P.vel), ("densities", P.rho),
                              ("pressures", P.p), ("accelerations", P.acc)):
                if not np.all(np.isfinite(arr)):
                    quantity = name
                    break
            raise SimulationDiverged(self.steps + 1, self.time, quantity)

    def common_dt_limit(self, vmax: float, amax: float, sound_speed: float) -> float:
        """CFL 0.25 h/(c + |v|max + wall speed), force 0.25 sqrt(h/|a|max), viscous 0.125 h^2/nu,
        capped by dt_max (factors from the config). `sound_speed` is 0 for incompressible solvers."""
        cfg = self.config
        h = cfg.h
        wall = cfg.wall_speed if self.walls.moving else 0.0
        dt = cfg.dt_max
        speed = sound_speed + vmax + wall
        if speed > 0.0:
            dt = min(dt, cfg.cfl_number * h / speed)
        if amax > 0.0:
            dt = min(dt, cfg.force_number * math.sqrt(h / amax))
        if cfg.viscosity > 0.0:
            dt = min(dt, cfg.viscous_number * h * h / cfg.viscosity)
        return dt

    # ---- diagnostics ------------------------------------------------------------------------------
    def diagnostics(self) -> dict:
        """Scalars describing the state after the last step()/advance()."""
        P, cfg = self.particles, self.config
        v2 = np.einsum("ij,ij->i", P.vel, P.vel)
        compression = np.maximum(P.rho / cfg.rest_density - 1.0, 0.0)
        W, H = self.walls.size
        d = {
            "time": self.time,
            "steps": self.steps,
            "n": P.n,
            "dt": self._last["dt"],
            "substeps": self._last["substeps"],
            "step_ms": self._last["step_ms"],
            "kinetic_energy": 0.5 * cfg.mass * float(v2.sum()),
            "potential_energy": cfg.mass * cfg.gravity * float(P.pos[:, 1].sum()),
            "density_error_max": float(compression.max()),
            "density_error_mean": float(compression.mean()),
            "max_speed": float(np.sqrt(v2.max())),
            "wall_corrections": self._last["wall_corrections"],
            "container_width": W,
            "container_height": H,
            "mean_neighbours": self.grid.mean_neighbours,     # list entries, skin included
            "neighbour_builds": self._last["neighbour_builds"],
        }
        d.update(self.solver.diagnostics())
        return d


def _solver_class(name: str):
    from .solvers import SOLVERS
    if name not in SOLVERS:
        raise ValueError(f"solver {name!r} is not available; available: {sorted(SOLVERS)}")
    return SOLVERS[name]


def _make_solver(name: str, sim: Simulation):
    return _solver_class(name)(sim)
