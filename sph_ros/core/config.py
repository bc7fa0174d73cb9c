"""One validated configuration for a simulation run, in SI units.

Every field carries its description, unit and allowed range (or choices) next to it, so the
same table validates Python callers, documents the README and declares the ROS parameters.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from .solver_names import SOLVER_NAMES
from .validation import allows, describe_allowed


def _num(default, lo, hi, unit, doc, *, lo_open=False, integer=False):
    return field(default=default, metadata={
        "range": (lo, hi), "lo_open": lo_open, "unit": unit, "doc": doc, "integer": integer})


def _choice(default, choices, doc):
    return field(default=default, metadata={"choices": tuple(choices), "doc": doc})


def _flag(default, doc):
    return field(default=default, metadata={"bool": True, "doc": doc})


SOLVERS = SOLVER_NAMES
KERNELS = ("poly6_spiky", "wendland_c2")
PRESSURE_LAWS = ("linear", "tait")
INTEGRATORS = ("kdk", "euler")
DENSITY_MODELS = ("summation", "continuity")


@dataclass(frozen=True)
class SimConfig:
    """Physical and numerical settings. Build with keywords; `validate()` runs on creation."""

    dx: float = _num(0.02, 1e-3, 0.5, "m", "particle spacing of the initial lattice")
    smoothing_ratio: float = _num(1.5, 1.0, 3.0, "1",
                                  "smoothing length h / dx; the kernel support radius is 2h")
    rest_density: float = _num(1000.0, 1.0, 1e5, "kg/m^3", "rest density rho0")
    gravity: float = _num(9.81, 0.0, 1000.0, "m/s^2", "gravity magnitude, acting along -y")
    solver: str = _choice("wcsph", SOLVERS,
                          "pressure solver: weakly compressible (wcsph) or divergence-free (dfsph)")
    kernel: str = _choice("wendland_c2", KERNELS,
                          "smoothing kernels: poly6 density + spiky gradient, or Wendland C2 for both")
    pressure_law: str = _choice("linear", PRESSURE_LAWS,
                                "WCSPH equation of state: p = c0^2 (rho - rho0) or Tait (gamma = 7)")
    density_model: str = _choice("summation", DENSITY_MODELS,
                                 "WCSPH: density by the kernel sum over the neighbours "
                                 "(summation) or by the continuity equation with delta-SPH "
                                 "density diffusion (continuity)")
    density_diffusion: float = _num(0.1, 0.0, 1.0, "1",
                                    "WCSPH with density_model continuity: delta of the "
                                    "delta-SPH density diffusion, delta h c0 (0 = off)")
    sound_speed: float = _num(0.0, 0.0, 1e4, "m/s",
                              "numerical speed of sound c0; 0 = sound_speed_factor x sqrt(2 g H_ref)")
    sound_speed_factor: float = _num(10.0, 1.0, 100.0, "1",
                                     "c0 as a multiple of the scene's reference speed sqrt(2 g H_ref)")
    reference_height: float = _num(0.0, 0.0, 1e3, "m",
                                   "liquid height H_ref for the reference speed; 0 = set by the scene")
    clamp_negative_pressure: bool = _flag(True, "clamp p >= 0 (free surface without tensile clumping)")
    artificial_viscosity: float = _num(0.05, 0.0, 1.0, "1",
                                       "Monaghan artificial viscosity alpha (0 = off)")
    artificial_viscosity_max: float = _num(3.0, 0.0, 10.0, "1",
                                           "alpha where the liquid is compressed fast (wall "
                                           "impacts): the compression switch raises each "
                                           "particle's alpha toward this (<= "
                                           "artificial_viscosity: one alpha everywhere)")
    viscosity: float = _num(0.0, 0.0, 1.0, "m^2/s", "physical kinematic viscosity nu (0 = off)")
    near_pressure: float = _num(0.0, 0.0, 10.0, "1",
                                "near-pressure stiffness as a multiple of c0^2 (0 = off)")
    integrator: str = _choice("kdk", INTEGRATORS,
                              "symplectic time integrator: kick-drift-kick or symplectic Euler")
    # the step factors stop at 1e-6: a subnormal one makes dt 0
    cfl_number: float = _num(0.25, 1e-6, 2.0, "1", "CFL factor: dt <= cfl h / (c0 + |v|max)")
    viscous_number: float = _num(0.125, 1e-6, 2.0, "1",
                                 "viscous factor: dt <= f h^2 / (2 nu) for the laminar "
                                 "viscosity, f 8 h / (alpha c0) for the artificial")
    force_number: float = _num(0.25, 1e-6, 2.0, "1", "force factor: dt <= f sqrt(h / |a|max)")
    dt_max: float = _num(5e-3, 1e-7, 0.1, "s", "upper bound of the adaptive time step")
    wall_speed: float = _num(2.0, 1e-3, 50.0, "m/s", "speed at which walls travel to a new size")
    max_container_size: float = _num(100.0, 0.1, 1e4, "m", "largest allowed container side")
    min_fill_ratio: float = _num(1.1, 1.0, 10.0, "1",
                                 "smallest container area as a multiple of the liquid's rest area")
    neighbour_skin: float = _num(0.1, 0.0, 0.5, "1",
                                 "WCSPH: Verlet skin of the neighbour list as a fraction of the "
                                 "kernel support; the list is rebuilt only when particles or walls "
                                 "may have closed it (0 = rebuild every step; DFSPH always "
                                 "rebuilds: its steps move particles further than a skin)")
    guard_density_ratio: float = _num(10.0, 1.1, 1000.0, "1",
                                      "divergence guard: a density above this multiple of rho0 "
                                      "is a blow-up, like a non-finite value (a liquid never "
                                      "compresses that far)")
    density_tolerance: float = _num(1e-3, 1e-6, 0.1, "1",
                                    "DFSPH: mean compression tolerance of the density solve",)
    divergence_tolerance: float = _num(1e-3, 1e-6, 1.0, "1",
                                       "DFSPH: tolerance of the divergence solve, per time "
                                       "step (a step under the default CFL counts as the "
                                       "default's) or per flow CFL step with "
                                       "divergence_horizon")
    divergence_horizon: bool = _flag(True, "DFSPH: measure the divergence error over the flow "
                                     "CFL step, not dt, so a liquid at rest comes to rest")
    max_iterations: int = _num(100, 1, 10000, "1", "DFSPH: iteration limit of each solve",
                               integer=True)
    max_container_speed: float = _num(20.0, 0.0, 1e3, "m/s",
                                      "largest speed of the container's pivot that a motion "
                                      "command may ask for", lo_open=True)
    max_container_angular_speed: float = _num(20.0, 0.0, 1e3, "rad/s",
                                              "largest container angular velocity a motion "
                                              "command may ask for", lo_open=True)
    max_container_acceleration: float = _num(50.0, 0.0, 1e4, "m/s^2",
                                             "largest acceleration of the container's pivot; a "
                                             "motion command reaches its velocity at this "
                                             "acceleration or a lower one it gives",
                                             lo_open=True)
    max_container_angular_acceleration: float = _num(100.0, 0.0, 1e4, "rad/s^2",
                                                     "largest angular acceleration of the "
                                                     "container", lo_open=True)

    def __post_init__(self):
        self.validate()

    # ---- derived constants (computed once, PySPH style) -------------------------------
    @property
    def h(self) -> float:
        """Smoothing length [m]."""
        return self.smoothing_ratio * self.dx

    @property
    def support(self) -> float:
        """Kernel support radius 2h [m]; also the neighbour-grid cell size."""
        return 2.0 * self.h

    @property
    def mass(self) -> float:
        """Particle mass rho0 dx^2 [kg per m of depth]."""
        return self.rest_density * self.dx * self.dx

    @property
    def reference_speed(self) -> float:
        """sqrt(2 g H_ref) [m/s]: the speed of a liquid falling the scene's reference height."""
        href = self.reference_height if self.reference_height > 0.0 else 1.0
        return math.sqrt(2.0 * max(self.gravity, 1e-3) * href)

    @property
    def c0(self) -> float:
        if self.sound_speed > 0.0:
            return self.sound_speed
        return self.sound_speed_factor * self.reference_speed

    # ---- validation ---------------------------------------------------------------------
    def validate(self) -> None:
        for f in dataclasses.fields(self):
            check_field(f, getattr(self, f.name))

    def replace(self, **changes) -> "SimConfig":
        unknown = set(changes) - set(field_names())
        if unknown:
            raise ValueError(f"unknown SimConfig field(s) {sorted(unknown)}; known: {field_names()}")
        return dataclasses.replace(self, **changes)


def field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(SimConfig)]


def field_spec(name: str) -> dataclasses.Field:
    for f in dataclasses.fields(SimConfig):
        if f.name == name:
            return f
    raise ValueError(f"unknown SimConfig field {name!r}; known: {field_names()}")


def describe_range(f: dataclasses.Field) -> str:
    return describe_allowed(f.metadata)


def check_field(f: dataclasses.Field, value: Any) -> None:
    """Raise ValueError naming the field and its allowed range when `value` is not allowed."""
    if not allows(f.metadata, value):
        raise ValueError(f"SimConfig.{f.name} = {value!r} is not allowed: must be "
                         f"{describe_range(f)} ({f.metadata['doc']})")
