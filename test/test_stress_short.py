"""Short versions of the stress cases: sph_bench stress at its TEST scale (dx = 0.1 m, impacts
0.05 m).

Each case must lose nothing (no divergence, NaN, particle outside the container, particle-count
change), keep its density error under the case's bound and, where no wall does work, not create
mechanical energy. The bounds are physical (10 %, the water hammer) tightened to twice the values
measured at this scale (stress_baseline.py), so a defect that doubles a result fails. The divergence guard must turn a NaN into SimulationDiverged with the step and
the quantity, and keep the last good state. The full-size cases are `sph_bench stress`.
"""
import functools

import numpy as np
import pytest

from sph_ros.bench import measure, stress
from sph_ros.core import Simulation, SimulationDiverged
from sph_ros.core.config import SOLVERS

# every solver the core registers; one that fails must fail here, not be skipped
AVAILABLE = list(SOLVERS)
NAMES = [c.name for c in stress.cases(stress.TEST, "wcsph") if not c.expect_divergence]


@functools.lru_cache(maxsize=None)
def outcome(solver: str, name: str) -> stress.Outcome:
    """Each case runs once per session; the tests below judge different aspects of it."""
    case = next(c for c in stress.cases(stress.TEST, solver) if c.name == name)
    return stress.run_case(case, progress=False)


def params(keep=lambda case: True):
    cases = {c.name: c for c in stress.cases(stress.TEST, "wcsph")}
    return [pytest.param(s, n, id=f"{s}-{n}") for s in AVAILABLE for n in NAMES if keep(cases[n])]


@pytest.mark.parametrize("solver, name", params())
def test_nothing_is_lost(solver, name):
    o = outcome(solver, name)
    rec = o.record
    assert rec.steps > 0 and rec.checks > 2, "the case did not run"
    assert rec.lost == []
    assert rec.nan_count == 0 and rec.outside_max == 0 and rec.n_end == rec.n_start
    assert np.isfinite(o.sim.positions).all() and np.isfinite(o.sim.velocities).all()


def density_params():
    return params(lambda c: c.density_bound is not None)


@pytest.mark.parametrize("solver, name", density_params())
def test_density_error_stays_bounded(solver, name):
    o = outcome(solver, name)
    error, bound = o.record.density_error_max, o.density_bound
    assert error <= bound, "; ".join(o.why)


def test_every_bounded_case_has_a_measured_regression_limit():
    # a case without one falls back to the loose physical bound: every TEST case must have one
    for solver in AVAILABLE:
        for case in stress.cases(stress.TEST, solver):
            if case.density_bound is not None or case.energy_bound is not None:
                assert case.regression is not None, (solver, case.name)


@pytest.mark.parametrize("solver, name", params(lambda c: c.energy_bound is not None))
def test_mechanical_energy_is_not_created(solver, name):
    o = outcome(solver, name)
    gain, bound = o.record.energy_gain, o.energy_bound
    assert gain <= bound, "; ".join(o.why)


@pytest.mark.parametrize("solver, name", params(lambda c: c.group == "bodies"))
def test_the_body_cases_keep_their_bodies_whole(solver, name):
    # no liquid particle inside a body and no body outside the container at any check, and
    # each case's own end state (the heavy body at rest on the floor, the light one up)
    o = outcome(solver, name)
    assert o.passed, "; ".join(o.why)
    assert len(o.record.samples) == o.record.checks - 1 > 10


def test_the_body_judge_fails_a_particle_inside_a_body():
    """The body cases' verdict rests on this check: it must fire."""
    case = next(c for c in stress.cases(stress.TEST, "wcsph") if c.group == "bodies")
    sim = case.build()
    body = sim.fluid.bodies.items[0]
    sim.particles.pos[0] = body.position             # a particle at the paddle's centre
    rec = measure.RunRecord(label="x", samples=[stress.body_health(sim)])
    assert any("inside" in w or "clamp distance" in w for w in case.judge(sim, rec))


@pytest.mark.parametrize("solver", AVAILABLE)
def test_resizes_reach_the_extremes(solver):
    """The resize case is only a stress test if it asked for sizes the core had to clamp."""
    name = next(n for n in NAMES if n.startswith("resize: random, walls at 5"))
    o = outcome(solver, name)
    log = o.case.meta["resizes"]
    assert any(kind == "minimum" and clamped for _, kind, _, _, clamped in log)
    assert len(log) >= 3


@pytest.mark.parametrize("solver", AVAILABLE)
def test_guard_raises_with_step_and_quantity_and_keeps_last_good_state(solver):
    sim = Simulation.from_scene("dam_break", dx=0.1, solver=solver)
    sim.advance(0.05)
    pos, vel, t, steps = sim.positions, sim.velocities, sim.time, sim.steps
    stress.corrupt_acceleration(sim)
    with pytest.raises(SimulationDiverged) as err:
        sim.advance(0.05)
    assert err.value.step == steps + 1
    assert err.value.quantity in ("positions", "velocities", "densities", "pressures",
                                  "accelerations")
    assert str(err.value.step) in str(err.value) and err.value.quantity in str(err.value)
    assert sim.time == t and sim.steps == steps
    np.testing.assert_array_equal(sim.positions, pos)
    np.testing.assert_array_equal(sim.velocities, vel)


@pytest.mark.parametrize("solver", AVAILABLE)
def test_bench_runner_reports_a_divergence_instead_of_a_silent_nan(solver):
    case = next(c for c in stress.cases(stress.TEST, solver) if c.expect_divergence)
    o = stress.run_case(case, progress=False)
    assert o.passed, o.why
    assert o.record.diverged is not None and not o.record.silent_nan
    assert o.record.lost and "diverged at step" in o.record.lost[0]


class _FakeState:
    """Just enough of a Simulation for measure.health."""

    def __init__(self, positions, container=(1.0, 1.0)):
        self.positions = np.asarray(positions, float)
        self.velocities = np.zeros_like(self.positions)
        self.densities = np.full(len(self.positions), 1000.0)
        self.pressures = np.zeros(len(self.positions))
        self.container = container


def test_health_check_sees_particles_outside_and_non_finite():
    """Every verdict above relies on this check; it must fire on the cases it exists for."""
    assert measure.health(_FakeState([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])) == (0, 0)  # walls: in
    assert measure.health(_FakeState([[1.0 + 1e-12, 0.5], [0.5, -1e-12], [0.5, 0.5]])) == (0, 2)
    assert measure.health(_FakeState([[np.nan, 0.5], [0.5, 0.5]])) == (1, 0)
