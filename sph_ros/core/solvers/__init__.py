"""Pressure solvers, registered by the name SimConfig.solver uses.

A solver implements: initialise(), step(dt), max_dt(), configure(), diagnostics() -> dict,
snapshot()/restore(state). It reads and writes sim.particles and uses the shared passes of
Simulation (neighbours, density, non-pressure forces, drift).
"""
from .dfsph import DFSPH
from .wcsph import WCSPH

SOLVERS = {WCSPH.name: WCSPH, DFSPH.name: DFSPH}
