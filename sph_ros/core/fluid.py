"""The fluid: particles, container walls, their mirror images, the neighbour list, the kernel
tables, and the passes every solver shares (neighbour update, density sum, pressure and
non-pressure accelerations, drift with the wall clamp, the finiteness guard, the common time-step
limits). Solvers (solvers/) call these; the fluid knows nothing of solvers or of the clock.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .bodies import Bodies
from .body_force import apply_body_force, pressure_to_images
from .config import SimConfig
from .density import density_pass, near_pressure
from .frame import ContainerFrame
from .guards import DivergenceGuard
from .integrate import drift_and_clamp, kick, point_interaction, set_gravity
from .kernels import KERNEL_PAIRS, NEAR_KERNEL, lattice_sum
from .neighbours import FLUID_REACH, NeighbourList
from .particles import Particles
from .pressure_force import pressure_acceleration
from .viscosity_switch import CHUNK as SWEEP_CHUNK, compression_switch, pairwise_viscosity
from .wall_wrench import empty_wrench, image_sources, wall_table, wall_wrench, wrench_dict
from .body_passes import BodyPasses
from .validation import is_finite_number
from .walls import Container, Ghosts, copy_to_ghosts, pressure_to_ghosts

_NO_HOT = np.zeros(0, dtype=np.uint8)   # the sweep's 'every particle' (no flags)

# The drift's clamp keeps particles this many spacings inside the walls (integrate.py says why);
# a liquid's first row sits at dx/2, so only a particle that flew at a wall is ever clamped.
WALL_INSET = 0.25

# The laminar viscosity's explicit step is dt <= LAMINAR_SHARE viscous_number h^2 / nu. It acts
# on every pair and on a particle's own wall images, whose velocity mirrors its own, so its
# stable step is shorter than the artificial viscosity's (which acts on approaching pairs):
# a tank at rest (dx = 0.05 m, nu = 0.3 m^2/s, DFSPH) started moving at 0.4-0.6 m/s with
# viscous_number 0.11-0.125 alone and stayed at rest at 0.1 and below; at 0.5 x 0.125 the
# tanks at smoothing_ratio 1, 1.5 and 3 and WCSPH's stay at rest.
LAMINAR_SHARE = 0.5

# the alpha argument of a pair pass without artificial viscosity (and the unread div argument
# of a density pass without the divergence)
_NO_ALPHA = np.zeros(1)


@dataclass(frozen=True)
class Interaction:
    x: float
    y: float
    radius: float
    strength: float   # m/s^2 at the centre; > 0 attracts, < 0 repels

    @classmethod
    def checked(cls, x, y, radius, strength, max_radius: float) -> "Interaction":
        """An interaction from numbers that must be finite, with radius in (0, max_radius] m
        and strength in [-1e4, 1e4] m/s^2; ValueError naming the value otherwise."""
        for k, v in dict(x=x, y=y, radius=radius, strength=strength).items():
            if not is_finite_number(v):
                raise ValueError(f"interaction {k} = {v!r} must be a finite number")
        if not 0.0 < radius <= max_radius:
            raise ValueError(f"interaction radius = {radius!r} m must be in (0, "
                             f"{max_radius:g}] m")
        if abs(strength) > 1e4:
            raise ValueError(f"interaction strength = {strength!r} m/s^2 must be in [-1e4, 1e4]")
        return cls(float(x), float(y), float(radius), float(strength))


class Fluid:
    """State of the particles and walls, and the passes over them. Arrays are in neighbour-grid
    cell order (particles.py); all_pos/all_vel/all_rho hold the fluid followed by its images
    and then the bodies' boundary particles (bodies.py), whose side of the passes is
    `body_passes` (body_passes.py). Without bodies both are None and nothing of theirs runs.
    """

    def __init__(self, config: SimConfig, positions, velocities, container, verlet_skin: bool,
                 bodies=(), added_mass: bool = False):
        self.config = config
        self.particles = Particles(positions, velocities, config.rest_density)
        self.walls = Container(*container, config.wall_speed)
        # the container's motion (frame.py): it moves and turns about its floor centre
        self.frame = ContainerFrame((0.5 * float(container[0]), 0.0))
        self.density_kernel, self.gradient_kernel = KERNEL_PAIRS[config.kernel]
        self.lattice = lattice_sum(self.density_kernel, config.support / config.dx)
        skin = config.neighbour_skin * config.support if verlet_skin else 0.0
        self.grid = NeighbourList(config.support, skin=skin)
        self.ghosts = Ghosts()
        self.all_pos = np.empty((0, 2))
        self.all_vel = np.empty((0, 2))
        self.all_rho = np.empty(0)
        # artificial viscosity of the fluid + images (one value when the switch is off) and its
        # largest value, which bounds an explicit step
        self.alpha = np.full(1, config.artificial_viscosity)
        self.alpha_peak = config.artificial_viscosity
        self._div = np.empty(0)
        self.interaction: Interaction | None = None
        self.wall_corrections = 0      # particles the clamp stopped at a wall, in total
        self._near: tuple | None = None
        self.guard = DivergenceGuard(self)   # the divergence guard (guards.py)
        # rigid bodies (bodies.py), coupled as the solver integrates (added_mass: DFSPH's)
        self.bodies = Bodies(bodies, config, added_mass) if len(bodies) else None
        self.body_passes = BodyPasses(self, self.bodies) if self.bodies else None

    def set_config(self, config: SimConfig) -> None:
        """A live config change (fields outside simulation.REBUILD_FIELDS)."""
        self.config = config
        self.walls.wall_speed = config.wall_speed
        self._set_alpha()

    @property
    def min_side(self) -> float:
        """Smallest container side: two neighbour-list radii (support + skin), so no particle is
        near both opposite walls and needs two images across one axis."""
        return 2.0 * self.grid.radius

    # ---- state for the divergence guard -------------------------------------------------------
    def snapshot(self):
        return (self.particles.snapshot(), self.walls.size, self.walls.velocity,
                self.frame.snapshot(), self.bodies.snapshot() if self.bodies else None)

    def restore(self, snap) -> None:
        parts, size, self.walls.velocity, frame, bodies = snap
        self.particles.restore(parts)
        self.frame.restore(frame)
        if bodies is not None:
            self.bodies.restore(bodies)
        self.grid.invalidate()           # the restored arrays are in an older particle order
        self.walls.width, self.walls.height = size

    # ---- neighbours and density ---------------------------------------------------------------
    def update_neighbours(self) -> None:
        """While the Verlet list still holds (neighbours.py), move the wall images with their
        particles; else counting-sort the particles into cell order, mirror the images and
        rebuild the list. Either way refreshes the combined fluid + image arrays."""
        P, B = self.particles, self.bodies
        W, H = self.walls.size
        vW, vH = self.walls.velocity
        if self.grid.still_valid(P.pos, (W, H), B.travel() if B else 0.0):
            self.ghosts.refresh(P.pos, P.vel, W, H, vW, vH)
        else:
            P.reorder(self.grid.sort(P.pos))
            self.ghosts.build(P.pos, P.vel, W, H, vW, vH, self.grid.radius, B.count if B else 0)
            self.grid.build(P.pos, self.ghosts.grid, (W, H),
                            B.grid(self.grid.radius) if B else None)
            if B:
                B.built(P.n + self.ghosts.n, self.grid.nbr, self.grid.count)
        self.all_pos, self.all_vel = self.ghosts.all_pos, self.ghosts.all_vel
        if self.all_rho.shape[0] != self.all_pos.shape[0]:
            self.all_rho = np.empty(self.all_pos.shape[0])
        if B:
            B.write_rows(self.all_pos, self.all_vel, self.all_rho, self.config.rest_density)

    @property
    def switched_viscosity(self) -> bool:
        """Whether each particle's alpha follows the compression switch (viscosity_switch.py)."""
        cfg = self.config
        return 0.0 < cfg.artificial_viscosity < cfg.artificial_viscosity_max

    @property
    def divergence(self) -> np.ndarray:
        """div v of every particle [1/s] from the last density pass (empty with the switch off)."""
        return self._div if self.switched_viscosity else np.empty(0)

    def set_divergence(self, div: np.ndarray) -> None:
        """div v of every particle from a solver that knows it better than the density pass
        (DFSPH, after its divergence solve), and the alphas that follow from it."""
        self._div = np.ascontiguousarray(div, dtype=np.float64)
        self._set_alpha()

    def _set_alpha(self) -> None:
        """Each particle's alpha from the last density pass's div v (switch on), else one."""
        cfg, n = self.config, self.particles.n
        if self.switched_viscosity and self._div.shape[0] == n:
            alpha = np.empty(n)
            self.alpha_peak = compression_switch(self._div, cfg.h, cfg.c0,
                                                 cfg.artificial_viscosity,
                                                 cfg.artificial_viscosity_max, alpha)
            self.alpha = self.with_ghosts(alpha)
            if self.bodies:
                self.body_passes.base_alpha(self.alpha)
        else:
            self.alpha = np.full(1, cfg.artificial_viscosity)
            self.alpha_peak = cfg.artificial_viscosity

    def compute_density(self, fused_pass=None) -> None:
        """rho of every particle by the SPH sum (images included); images get their source's.
        With the viscosity switch the same pair loop measures div v, which sets each alpha.
        `fused_pass(rho, div, with_div)`, if given, is a solver's pair loop that sums the same
        rho (and div v) along with its own work (DFSPH's factor pass)."""
        P, cfg = self.particles, self.config
        div = _NO_ALPHA
        if self.switched_viscosity:
            if self._div.shape[0] != P.n:
                self._div = np.empty(P.n)
            div = self._div
        if fused_pass is not None:
            fused_pass(self.all_rho, div, self.switched_viscosity)
        else:
            args = (self.all_pos, self.all_vel, P.n, self.grid.nbr, self.grid.count, cfg.mass,
                    cfg.support, self.lattice, self.all_rho, div)
            if self.switched_viscosity:
                density_pass[self.density_kernel, self.gradient_kernel](*args)
            else:
                density_pass[self.density_kernel](*args)
        P.rho[:] = self.all_rho[:P.n]
        self._set_alpha()
        copy_to_ghosts(P.rho, P.n, self.ghosts.src, self.all_rho)
        self.guard.check_density(P.rho)

    def with_ghosts(self, values: np.ndarray, hydrostatic: bool = False) -> np.ndarray:
        """A per-particle value extended to the wall images (pressure: with the hydrostatic
        continuation through the wall)."""
        P, cfg = self.particles, self.config
        out = np.empty(self.all_pos.shape[0])
        out[:P.n] = values
        if hydrostatic and not self.frame.inertial:
            b = self.frame.body_force(cfg.gravity)[:6]
            pressure_to_images(values, P.pos, P.n, self.ghosts.src, self.ghosts.pos,
                               cfg.rest_density, *b, cfg.clamp_negative_pressure, out)
        elif hydrostatic:
            pressure_to_ghosts(values, P.pos, P.n, self.ghosts.src, self.ghosts.pos,
                               cfg.rest_density, cfg.gravity, cfg.clamp_negative_pressure, out)
        else:
            copy_to_ghosts(values, P.n, self.ghosts.src, out)
        if self.bodies:
            self.body_passes.boundary_values(values, out, hydrostatic)
        return out

    # ---- accelerations ---------------------------------------------------------------------
    def pressure_acceleration(self, p_all: np.ndarray, acc: np.ndarray,
                              artificial_viscosity: bool = False,
                              laminar_viscosity: bool = False, alpha=None) -> None:
        """acc += the pressure pair force over fluid and wall images; the viscosities asked for
        (and switched on in the config) ride in the same pair loop."""
        P, cfg = self.particles, self.config
        with_av = artificial_viscosity and cfg.artificial_viscosity > 0.0
        nu = cfg.viscosity if laminar_viscosity else 0.0
        alpha = self.alpha if alpha is None else alpha
        pressure_acceleration[self.gradient_kernel, with_av, nu > 0.0](
            self.all_pos, self.all_vel, self.all_rho, p_all, P.n, self.grid.nbr, self.grid.count,
            cfg.mass, cfg.support, cfg.h, alpha, cfg.c0, nu, acc)
        if self.bodies:
            self.body_passes.reaction(self.gradient_kernel, with_av, nu, p_all, alpha)

    def pairwise_viscosity(self, vel: np.ndarray, dt: float, alpha=None, hot=None) -> None:
        """vel (of the fluid) after Monaghan's artificial viscosity over dt, applied pair by pair
        exactly (viscosity_switch.pairwise_viscosity): stable at any alpha dt. Reads the
        positions and densities of the current state. `alpha`: the alphas to apply (fluid then
        images) instead of the switch's; `hot`: flags of the particles whose pairs are taken
        (viscosity_switch.mark_hot), every particle's without."""
        P, cfg = self.particles, self.config
        if cfg.artificial_viscosity <= 0.0:
            return
        alpha = self.alpha if alpha is None else alpha
        hot = _NO_HOT if hot is None else hot
        # the sweep's blocks are cells of the last sort, which the neighbour list was built on
        cells, nx = self.grid.cell_start, self.grid.geometry[3]
        if cells[-1] != P.n or nx == 0:
            cells, nx = np.array([0, P.n]), 1   # not in the order of a sort: one cell, serially
        with numba.parallel_chunksize(SWEEP_CHUNK):
            pairwise_viscosity[self.gradient_kernel](
                self.all_pos, self.all_rho, vel, P.n, self.grid.nbr, self.grid.count,
                self.ghosts.src, self.ghosts.code, *self.walls.velocity, cfg.mass, cfg.support,
                cfg.h, alpha, cfg.c0, dt, cells, nx, FLUID_REACH, hot)
        if self.bodies:     # the pairs with a body's particles, which the sweep leaves out
            self.body_passes.viscous_impulses(vel, dt, alpha, hot)

    def non_pressure_acceleration(self, acc: np.ndarray, with_near_pressure: bool = True,
                                  with_laminar_viscosity: bool = False) -> None:
        """acc = gravity + each enabled non-pressure term, in a fixed order. Terms that are off are
        not called, so a scene pays nothing for them. The laminar viscosity is here only when
        asked for (a solver that does not fuse it into its pressure pass)."""
        P, cfg = self.particles, self.config
        apply_body_force(self.frame, cfg.gravity, P.pos, P.vel, acc, set_gravity)
        if self.bodies:
            self.bodies.force[:] = 0.0      # it mirrors acc's pair forces from here on
        if with_laminar_viscosity and cfg.viscosity > 0.0:
            self.pressure_acceleration(np.zeros(self.all_pos.shape[0]), acc,
                                       laminar_viscosity=True)
        if with_near_pressure and cfg.near_pressure > 0.0:
            self._near_pressure(acc)
        if self.interaction is not None:
            it = self.interaction
            point_interaction(P.pos, it.x, it.y, it.radius, it.strength, acc)

    def body_acceleration(self, acc: np.ndarray) -> None:
        """acc = the external accelerations alone: gravity with the container's motion, and
        the interaction."""
        P = self.particles
        apply_body_force(self.frame, self.config.gravity, P.pos, P.vel, acc, set_gravity)
        if self.interaction is not None:
            it = self.interaction
            point_interaction(P.pos, it.x, it.y, it.radius, it.strength, acc)

    def wall_wrench(self) -> dict:
        """The wall images' pair forces on the container in the current state (wall_wrench.py):
        total force, torque about the frame's pivot, each wall's outward normal force."""
        return wrench_dict(self._wall_pass())

    def wall_forces(self) -> np.ndarray:
        """The force of the liquid on each wall [N/m], (4, 2): rows left, right, bottom, top;
        columns x, y (e.g. [1, 0]: the horizontal push on the right wall, outward = +x)."""
        return wall_table(self._wall_pass())

    def _wall_pass(self) -> np.ndarray:
        P, cfg = self.particles, self.config
        out = empty_wrench()
        if self.ghosts.n:
            rows = image_sources(self.ghosts.src)
            cx, cy = self.frame.pivot
            p_all = self.with_ghosts(P.p, hydrostatic=True)
            nu = cfg.viscosity
            args = (self.grid.nbr, self.grid.count, self.ghosts.code, rows, cfg.mass,
                    cfg.support, cfg.h)
            wall_wrench[self.gradient_kernel, cfg.artificial_viscosity > 0.0, nu > 0.0](
                self.all_pos, self.all_vel, self.all_rho, p_all, P.n, *args, self.alpha, cfg.c0,
                nu, cx, cy, out)
            if self._near is not None and cfg.near_pressure > 0.0:
                wall_wrench[NEAR_KERNEL, False, False](
                    self.all_pos, self.all_vel, self.all_rho, self.with_ghosts(self._near[1]),
                    P.n, *args, _NO_ALPHA, cfg.c0, 0.0, cx, cy, out)
        return out

    def _near_pressure(self, acc: np.ndarray) -> None:
        P, cfg = self.particles, self.config
        n = P.n
        if self._near is None or self._near[0].shape[0] != n:
            rest = cfg.rest_density * lattice_sum(NEAR_KERNEL, cfg.support / cfg.dx)
            self._near = (np.empty(n), np.empty(n), rest)
        rho_near, p_near, rest = self._near
        # the near-density is the density sum with the sharp kernel and no lattice scaling
        density_pass[NEAR_KERNEL](self.all_pos, self.all_vel, n, self.grid.nbr, self.grid.count,
                                  cfg.mass, cfg.support, 1.0, rho_near, _NO_ALPHA)
        near_pressure(rho_near, rest, cfg.near_pressure * cfg.c0 ** 2, p_near)
        p_all = self.with_ghosts(p_near)
        pressure_acceleration[NEAR_KERNEL, False, False](
            self.all_pos, self.all_vel, self.all_rho, p_all, n, self.grid.nbr,
            self.grid.count, cfg.mass, cfg.support, cfg.h, _NO_ALPHA, cfg.c0, 0.0, acc)
        if self.bodies:
            self.body_passes.reaction(NEAR_KERNEL, False, 0.0, p_all, _NO_ALPHA)

    def check_finite(self, value: float, quantity: str) -> None:
        """Raise Diverged when a reduction of `quantity` is not finite (guards.py)."""
        self.guard.check_finite(value, quantity)

    # ---- motion -----------------------------------------------------------------
    def drift(self, dt: float) -> None:
        """Move the walls, then x += dt v with the wall clamp; checks positions are finite."""
        self.walls.advance(dt)
        self.frame.advance(dt)
        W, H = self.walls.size
        vW, vH = self.walls.velocity
        corrected, total = drift_and_clamp(self.particles.pos, self.particles.vel, dt, W, H, vW, vH,
                                           WALL_INSET * self.config.dx)
        self.wall_corrections += corrected
        if self.bodies:
            self.body_passes.drift(dt, WALL_INSET * self.config.dx)
        self.check_finite(total, "positions")

    def common_dt_limit(self, vmax: float, amax: float, sound_speed: float) -> float:
        """CFL h/(c + |v|max + wall speed), force sqrt(h/|a|max), viscous LAMINAR_SHARE h^2/nu,
        each times its factor in the config, capped by dt_max. `sound_speed` is 0 for
        incompressible solvers."""
        cfg = self.config
        h = cfg.h
        wall = cfg.wall_speed if self.walls.moving else 0.0
        dt = cfg.dt_max
        speed = sound_speed + vmax + wall
        if self.bodies:
            speed += self.bodies.max_speed
            dt = min(dt, self.bodies.step_limit(sound_speed, h))
        if speed > 0.0:
            dt = min(dt, cfg.cfl_number * h / speed)
        if amax > 0.0:
            dt = min(dt, cfg.force_number * math.sqrt(h / amax))
        if cfg.viscosity > 0.0:
            dt = min(dt, LAMINAR_SHARE * cfg.viscous_number * h * h / cfg.viscosity)
        return dt

    # ---- the bodies' side of the solvers' steps (body_passes.py; none without bodies) ------
    @property
    def body_rows(self):
        """The rows of the bodies' boundary particles in the combined arrays (a slice), or
        None without bodies."""
        return slice(self.bodies.start, None) if self.bodies else None

    def kick(self, vel: np.ndarray, acc: np.ndarray, dt: float):
        """v += dt a (integrate.kick, whose (max |v|^2, sum |v|^2) it returns); with bodies,
        they take the reaction to the pair part of acc over the same dt (bodies.Bodies.kick:
        acc must be what the Fluid's passes made it since non_pressure_acceleration)."""
        out = kick(vel, acc, dt)
        if self.bodies:
            self.body_passes.kick(dt)
        return out

    def bodies_solve_start(self, pressure: np.ndarray):
        """Before a pressure solve that accumulates into `pressure`: what it holds now (None
        without bodies), for bodies_solve_impulse."""
        return pressure.copy() if self.bodies else None

    def bodies_solve_impulse(self, pressure: np.ndarray, before, dt: float) -> None:
        """After that solve: the bodies take its impulse (BodyPasses.solve_impulse)."""
        if self.bodies:
            self.body_passes.solve_impulse(pressure, before, dt)

    def settle_bodies(self, dt: float) -> None:
        """The end of a step with the added-mass coupling (BodyPasses.settle)."""
        if self.bodies:
            self.body_passes.settle(dt)
