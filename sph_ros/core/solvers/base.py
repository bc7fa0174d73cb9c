"""The interface of a pressure solver.

A solver is one module (or package) under solvers/ with a class derived from Solver, listed in
solvers.SOLVERS under its `name` (the value of SimConfig.solver). The Simulation builds it with
the Fluid and then calls, in this order:

    initialise()        once: neighbours, densities, whatever step() and max_dt() need
    max_dt() -> float   per sub-step: the largest stable dt of the current state (a query: it
                        changes nothing, so it may be called any number of times)
    step(dt)            per sub-step: the whole step, drift included (Fluid.drift); the
                        liquid is kicked by its accelerations with Fluid.kick, which also
                        kicks rigid bodies with their reaction; with added_mass_coupling the
                        step ends with Fluid.settle_bodies(dt) and its pressure solves book
                        their impulse on the bodies (Fluid.bodies_solve_*); without bodies
                        none of this does more than the plain kick
    configure()         after a live config change (fluid.config is the new one)
    forces_changed()    after the external forces changed (fluid.interaction)
    snapshot() / restore(state)   the solver's own state, around calls that may diverge
    diagnostics() -> dict         solver scalars merged into Simulation.diagnostics()

A solver reads and writes fluid.particles through the Fluid's passes, and reports a
non-finite or exploding state by letting the Fluid's Diverged propagate. It does not warn:
it appends Notices to self.notices, which the Simulation issues to its own caller.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..fluid import Fluid


@dataclass(frozen=True)
class Notice:
    """A warning for the Simulation to issue. With interval > 0 it is issued at most once per
    `interval` simulated seconds, with the number of events (`count` each) since the last one."""
    category: type
    message: str
    count: int = 1
    interval: float = 0.0
    counted: str = "event(s)"       # what `count` counts, for the message


class Solver:
    name = ""
    verlet_skin = False     # the neighbour list keeps a skin and is reused while it holds
    precompressed = False   # scenes lay rows out at the density its equation of state needs
    added_mass_coupling = False   # free bodies take the liquid's impulses at each kick
                                  # (True: at the end of the step, bodies.py)

    def __init__(self, fluid: Fluid):
        self.fluid = fluid
        self.notices: list[Notice] = []

    def initialise(self) -> None:
        raise NotImplementedError

    def max_dt(self) -> float:
        raise NotImplementedError

    def step(self, dt: float) -> None:
        raise NotImplementedError

    def configure(self) -> None:
        """Re-read fluid.config."""

    def forces_changed(self) -> None:
        """fluid.interaction changed."""

    def diagnostics(self) -> dict:
        return {}

    def snapshot(self):
        return None

    def restore(self, state) -> None:
        """Back to a snapshot; fluid.restore() has already put the particles back."""

    def take_notices(self) -> list[Notice]:
        out, self.notices = self.notices, []
        return out
