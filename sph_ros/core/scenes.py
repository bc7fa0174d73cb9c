"""Initial conditions: particles on a lattice of spacing dx (mass rho0 dx^2) in a container.

A scene is a function (config, **params) -> Scene. Liquid blocks are laid out row by row; for
the weakly compressible solver each row is pre-compressed to the density its equation of state
needs for hydrostatic pressure at that depth, so a liquid at rest starts at rest instead of
ringing with sound waves.

Scenes with rigid bodies (body_spec.py) leave the bodies' area free of liquid
(outside_bodies); a driven body's motion is a twist program (body_program.py) that the
Simulation runs.
"""
from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

import numpy as np

from .body_program import TwistProgram
from .body_checks import min_thickness
from .body_spec import BodySpec
from .config import SimConfig
from .density import hydrostatic_density
from .solvers import solver_class
from .validation import is_finite_number


@dataclass
class Scene:
    config: SimConfig               # with reference_height filled in by the scene
    positions: np.ndarray           # (n, 2)
    velocities: np.ndarray          # (n, 2)
    container: tuple                # (W, H)
    bodies: tuple = ()              # BodySpec of each rigid body
    programs: dict = field(default_factory=dict)   # body name -> TwistProgram


def at_reference_height(cfg: SimConfig, height: float) -> SimConfig:
    """The scene's liquid height sets c0 unless the caller chose reference_height itself."""
    return cfg if cfg.reference_height > 0.0 else cfg.replace(reference_height=float(height))


def liquid_block(cfg: SimConfig, x0: float, y0: float, width: float, height: float,
                 surface: float | None = None, precompress: bool = True,
                 fit_width: bool = False) -> np.ndarray:
    """Particles filling [x0, x0+width] x [y0, y0+height] on a dx lattice, cell-centred.
    `surface` is the height of the free surface above this block's rows (for the hydrostatic
    pre-compression); default: the block's own top.

    A side against a wall must sit half a column from it, so that the wall's mirror images
    continue the lattice; round(width / dx) columns of dx overshoot or undershoot the width by
    up to dx / 2 (at dx = 0.03 m a 2 m tank's last column sat 0.005 m from the wall and read
    1.34 rho0). With `fit_width` (a block between two walls) the columns are spaced exactly
    width / nx and the rows dx^2 / that, so every particle keeps the area dx^2 of its mass
    rho0 dx^2; the lattice is stretched by at most 1 / (2 nx) (0.5 % for 67 columns), which
    changes the lattice density sum only to second order (x and y swapped is the same lattice).
    Without it the columns are dx apart from x0 on."""
    dx = cfg.dx
    nx = max(int(round(width / dx)), 1)
    sx = width / nx if fit_width else dx
    sy = dx * dx / sx
    ny = max(int(round(height / sy)), 1)
    xs = x0 + (np.arange(nx) + 0.5) * sx
    top = y0 + ny * sy if surface is None else surface
    ys_nominal = y0 + (np.arange(ny) + 0.5) * sy
    if precompress and solver_class(cfg.solver).precompressed and cfg.gravity > 0:
        rho = hydrostatic_density(cfg.pressure_law, cfg.rest_density, cfg.c0, cfg.gravity,
                                  np.maximum(top - ys_nominal, 0.0))
        spacing = sy * cfg.rest_density / rho     # rows of equal mass, closer where denser
        ys = y0 + np.cumsum(spacing) - 0.5 * spacing
    else:
        ys = ys_nominal
    X, Y = np.meshgrid(xs, ys)
    return np.column_stack([X.ravel(), Y.ravel()])


def lattice_spacing(cfg: SimConfig, width: float) -> tuple:
    """(column, row) spacing that liquid_block(..., fit_width=True) uses for a block `width` wide."""
    sx = width / max(int(round(width / cfg.dx)), 1)
    return sx, cfg.dx * cfg.dx / sx


def _scene(cfg: SimConfig, pos: np.ndarray, container) -> Scene:
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    return Scene(cfg, pos, np.zeros_like(pos), (float(container[0]), float(container[1])))


def dam_break(cfg: SimConfig, column_width: float = 1.0, column_height: float = 2.0,
              width: float = 4.0, height: float = 3.0) -> Scene:
    """A column of liquid against the left wall, released at t = 0."""
    cfg = at_reference_height(cfg, column_height)
    return _scene(cfg, liquid_block(cfg, 0.0, 0.0, column_width, column_height), (width, height))


def tank(cfg: SimConfig, depth: float = 1.0, width: float = 2.0, height: float = 1.5) -> Scene:
    """Liquid at rest filling the container to `depth` (hydrostatics)."""
    cfg = at_reference_height(cfg, depth)
    return _scene(cfg, liquid_block(cfg, 0.0, 0.0, width, depth, fit_width=True),
                  (width, height))


def drop(cfg: SimConfig, pool_depth: float = 0.6, block_width: float = 0.6,
         block_height: float = 0.6, drop_height: float = 1.5, width: float = 3.0,
         height: float = 3.0) -> Scene:
    """A block of liquid whose bottom starts `drop_height` above the floor, falling into a pool."""
    cfg = at_reference_height(cfg, drop_height + block_height)
    pool = liquid_block(cfg, 0.0, 0.0, width, pool_depth, fit_width=True)
    # a falling block carries no pressure: not pre-compressed
    block = liquid_block(cfg, 0.5 * (width - block_width), drop_height, block_width, block_height,
                         precompress=False)
    return _scene(cfg, np.vstack([pool, block]), (width, height))


def double_dam_break(cfg: SimConfig, column_width: float = 0.8, column_height: float = 1.6,
                     width: float = 4.0, height: float = 3.0) -> Scene:
    """Two columns against the left and right walls that collide in the middle."""
    cfg = at_reference_height(cfg, column_height)
    left = liquid_block(cfg, 0.0, 0.0, column_width, column_height)
    # laid from the right wall inwards, so its last column is dx/2 from that wall too
    right = liquid_block(cfg, 0.0, 0.0, column_width, column_height)
    right[:, 0] = width - right[:, 0]
    return _scene(cfg, np.vstack([left, right]), (width, height))


def outside_bodies(positions: np.ndarray, bodies, clearance: float = 0.0) -> np.ndarray:
    """The positions at least `clearance` outside every body (BodySpec) at its start pose (to
    within 1e-6 of it: a lattice row exactly that far off a surface stays)."""
    pos = np.asarray(positions, dtype=np.float64)
    return pos[_outside(pos, bodies, clearance)]


def _outside(pos: np.ndarray, bodies, clearance: float) -> np.ndarray:
    keep = np.ones(len(pos), dtype=bool)
    for spec in bodies:
        shape = spec.make_shape()
        c, s = np.cos(spec.angle), np.sin(spec.angle)
        d = pos - spec.position
        local = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
        keep &= shape.signed_distance(local) >= clearance * (1.0 - 1e-6)
    return keep


# A scene's liquid keeps this many spacings from a body's surface, so that no liquid particle
# starts closer to the body's first layer of particles (half a spacing inside the surface) than
# to its lattice neighbours: a liquid row half a spacing off the surface is the lattice's own
# continuation, one closer would start compressed. Measured at random dx 0.015-0.04 m, the
# largest start density of the body scenes over the hydrostatic one: 0 at this clearance,
# 8-12 % at a quarter spacing (rows a quarter spacing off an unaligned surface).
BODY_CLEARANCE = 0.5


def _with_bodies(cfg, pos, container, bodies, programs=None) -> Scene:
    scene = _scene(cfg, outside_bodies(pos, bodies, BODY_CLEARANCE * cfg.dx), container)
    scene.bodies = tuple(bodies)
    scene.programs = dict(programs or {})
    return scene


def floating_box(cfg: SimConfig, depth: float = 0.6, width: float = 2.0, height: float = 1.2,
                 box_width: float = 0.4, box_height: float = 0.2,
                 density_ratio: float = 0.5) -> Scene:
    """A free box of density_ratio x rho0 floating in a tank at rest, placed at the draft
    Archimedes gives it (density_ratio x box_height)."""
    cfg = at_reference_height(cfg, depth)
    draft = min(density_ratio, 1.0) * box_height
    box = BodySpec(name="box", shape="box", kind="free", size=(box_width, box_height),
                   density=density_ratio * cfg.rest_density,
                   position=(0.5 * width, depth - draft + 0.5 * box_height))
    liquid = liquid_block(cfg, 0.0, 0.0, width, depth, fit_width=True)
    return _with_bodies(cfg, liquid, (width, height), [box])


def paddle(cfg: SimConfig, depth: float = 0.5, width: float = 3.0, height: float = 1.0,
           paddle_thickness: float = 0.08, paddle_height: float = 0.6, speed: float = 0.5,
           stroke: float = 1.0) -> Scene:
    """A driven vertical paddle, from 0.2 x depth above the floor to above the surface,
    sweeping `stroke` back and forth through a tank at rest at `speed`, starting at the left
    end of its stroke. Its thickness is raised to the thinnest a body may be at this dx
    (body_checks.min_thickness) where that is more, and then to whole spacings, so that the
    paddle is sampled as the liquid's own lattice (2.67 spacings thick, the liquid beside it
    started 2 % compressed)."""
    cfg = at_reference_height(cfg, depth)
    paddle_thickness = max(paddle_thickness, min_thickness(cfg))
    paddle_thickness = cfg.dx * math.ceil(paddle_thickness / cfg.dx - 1e-6)
    bottom = 0.2 * depth
    x0 = 0.5 * (width - stroke)
    spec = BodySpec(name="paddle", shape="box", kind="driven",
                    size=(paddle_thickness, paddle_height),
                    position=(x0, bottom + 0.5 * paddle_height), max_speed=max(speed, 5.0))
    half = stroke / speed
    program = TwistProgram(((0.0, (speed, 0.0), 0.0), (half, (-speed, 0.0), 0.0)),
                           period=2.0 * half)
    liquid = liquid_block(cfg, 0.0, 0.0, width, depth, fit_width=True)
    return _with_bodies(cfg, liquid, (width, height), [spec], {"paddle": program})


def dam_break_obstacle(cfg: SimConfig, column_width: float = 1.0, column_height: float = 2.0,
                       width: float = 4.0, height: float = 3.0, obstacle_x: float = 2.5,
                       obstacle_width: float = 0.3, obstacle_height: float = 0.6) -> Scene:
    """The dam break, against a fixed box standing on the floor at obstacle_x (its centre)."""
    cfg = at_reference_height(cfg, column_height)
    obstacle = BodySpec(name="obstacle", shape="box", kind="fixed",
                        size=(obstacle_width, obstacle_height),
                        position=(obstacle_x, 0.5 * obstacle_height))
    liquid = liquid_block(cfg, 0.0, 0.0, column_width, column_height)
    return _with_bodies(cfg, liquid, (width, height), [obstacle])


def with_bodies(scene: Scene, bodies, name: str = "the scene") -> Scene:
    """`scene` with more bodies (BodySpec) beside its own, the liquid within BODY_CLEARANCE
    spacings of them left out (as the body scenes lay theirs); a name that one of the scene's
    own bodies has is refused."""
    own = sorted(b.name for b in scene.bodies)
    taken = sorted(set(own) & {b.name for b in bodies})
    if taken:
        raise ValueError(f"body name(s) {taken} are taken by the bodies of {name} {own}: give "
                         "the added bodies other names")
    keep = _outside(scene.positions, bodies, BODY_CLEARANCE * scene.config.dx)
    if not keep.any():
        raise ValueError(f"the added bodies leave no liquid in {name}")
    return Scene(scene.config, np.ascontiguousarray(scene.positions[keep]),
                 np.ascontiguousarray(scene.velocities[keep]), scene.container,
                 tuple(scene.bodies) + tuple(bodies), dict(scene.programs))


SCENES = {f.__name__: f for f in (dam_break, tank, drop, double_dam_break, floating_box, paddle,
                                  dam_break_obstacle)}
BODY_SCENES = ("floating_box", "paddle", "dam_break_obstacle")   # the scenes with bodies


def scene_parameters(name: str) -> dict:
    """{parameter: default} of a scene."""
    fn = _lookup(name)
    return {k: p.default for k, p in list(inspect.signature(fn).parameters.items())[1:]}


def build(name: str, cfg: SimConfig, **params) -> Scene:
    fn = _lookup(name)
    allowed = scene_parameters(name)
    unknown = set(params) - set(allowed)
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)} for scene {name!r}; "
                         f"its parameters are {sorted(allowed)}")
    for k, v in params.items():
        if not is_finite_number(v) or v <= 0:
            raise ValueError(f"scene {name!r} parameter {k} = {v!r} must be a positive number (m)")
    return fn(cfg, **params)


def _lookup(name: str):
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; choose one of {sorted(SCENES)}")
    return SCENES[name]
