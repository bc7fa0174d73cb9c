"""Time-step policies: an integrator and one multiple applied to every time-step limit.

The core's adaptive step is the minimum of the CFL, force and viscous limits, capped by dt_max
(SimConfig). A multiple m scales all four, so it moves whichever limit binds: the CFL limit for
the weakly compressible solver, dt_max for a solver whose own limit is larger than the cap.
Values are kept inside each field's allowed range (8 x the CFL default of 0.25 is its maximum).
"""
from __future__ import annotations

from dataclasses import dataclass

from sph_ros.core import SimConfig
from sph_ros.core.config import INTEGRATORS, field_spec

LIMITS = ("cfl_number", "force_number", "viscous_number", "dt_max")


@dataclass(frozen=True)
class Policy:
    integrator: str
    multiple: float

    @property
    def name(self) -> str:
        return f"{self.integrator} x{self.multiple:g}"

    def config(self) -> dict:
        d = SimConfig()
        out = {"integrator": self.integrator}
        for name in LIMITS:
            hi = field_spec(name).metadata["range"][1]
            out[name] = min(getattr(d, name) * self.multiple, hi)
        return out


DEFAULT = Policy(SimConfig().integrator, 1.0)


def sweep(multiples) -> list[Policy]:
    return [Policy(i, m) for i in INTEGRATORS for m in multiples]
