"""Scenes at any dx, not only at spacings that divide the container.

A block against a wall must end half a column from it, so that the wall's mirror images continue
the lattice; a column closer than that reads its images as a compressed layer and the liquid
starts with a jet. Checked three ways: the geometry and the start density at random dx
(hypothesis, cheap), the tank staying at rest for 0.5 s at seeded random dx with both solvers,
and every scene at a random dx never running away. The speed guard turns a runaway that stays
finite into SimulationDiverged. tools/rest_sweep.py runs the same checks at 20 dx per scene.
"""
import math

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from containment import inside
from sph_ros.core import SimConfig, Simulation, SimulationDiverged
from sph_ros.core.scenes import SCENES, build, scene_parameters

G = 9.81
# which walls each scene's liquid touches at the start (the scene's default geometry)
TOUCHES = {"tank": ("left", "right", "floor"), "drop": ("left", "right", "floor"),
           "dam_break": ("left", "floor"), "double_dam_break": ("left", "right", "floor"),
           "floating_box": ("left", "right", "floor"), "paddle": ("left", "right", "floor"),
           "dam_break_obstacle": ("left", "floor")}
DX = st.floats(min_value=0.012, max_value=0.1, allow_nan=False)


def edge_gaps(pos, container):
    W, _ = container
    return {"left": pos[:, 0].min(), "right": W - pos[:, 0].max(), "floor": pos[:, 1].min()}


def column_spacing(pos, side, W):
    """Spacing of the two columns nearest a side wall."""
    xs = np.unique(np.round(pos[:, 0], 12))
    return xs[1] - xs[0] if side == "left" else xs[-1] - xs[-2]


@pytest.mark.parametrize("name", sorted(SCENES))
@settings(max_examples=12, deadline=None)
@given(dx=DX)
def test_lattice_ends_half_a_spacing_from_every_wall_it_touches(name, dx):
    scene = build(name, SimConfig(dx=dx))
    pos, (W, H) = scene.positions, scene.container
    assert np.all((pos > 0) & (pos < [W, H]))
    gaps = edge_gaps(pos, (W, H))
    for side in TOUCHES[name]:
        if side == "floor":
            rows = np.unique(np.round(pos[:, 1], 12))
            spacing = rows[1] - rows[0]
        else:
            spacing = column_spacing(pos, side, W)
        # spacing: dx, or dx stretched by at most 1 / (2 columns) to fit between two walls
        assert abs(spacing - dx) <= 0.5 * dx / max(round(scene_parameters(name).get(
            "width", W) / dx), 1) + 0.02 * dx
        # the WCSPH floor row is pre-compressed by < 1 %: half its spacing, to that
        assert gaps[side] == pytest.approx(0.5 * spacing, rel=0.01), side


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
@settings(max_examples=6, deadline=None)
@given(dx=st.floats(min_value=0.015, max_value=0.1, allow_nan=False))
@example(dx=0.0815)   # the floating box 2.45 spacings tall: its core off its centre read 1.0104
@example(dx=0.03)     # the paddle 2.67 spacings thick, off the lattice: 1.020
def test_start_density_is_the_hydrostatic_one_at_any_dx(name, solver, dx):
    # WCSPH starts pre-compressed to rho0 (1 + g depth / c0^2) (0.5 % at the floor of a scene
    # whose c0 is 10 sqrt(2 g H)); DFSPH at rho0. A column 0.005 m from a wall read 1.34 rho0.
    sim = Simulation.from_scene(name, dx=dx, solver=solver)
    rho = sim.densities / sim.config.rest_density
    hydro = G * sim.config.reference_height / sim.config.c0 ** 2 if solver == "wcsph" else 0.0
    assert rho.max() <= 1.0 + hydro + 0.01


def seeded_dx(seed, count, lo, hi):
    return [round(float(v), 5) for v in np.random.default_rng(seed).uniform(lo, hi, count)]


REST_CASES = ([("wcsph", dx) for dx in seeded_dx(13, 2, 0.03, 0.07)]
              + [("dfsph", dx) for dx in seeded_dx(31, 2, 0.03, 0.07)])


@pytest.mark.parametrize("solver, dx", REST_CASES)
def test_tank_at_any_dx_stays_at_rest(solver, dx):
    # at rest: max speed < 1 % of sqrt(2 g H) after 0.5 s. DFSPH measures its divergence error
    # over the flow horizon (divergence_horizon, the default): at BK's per-step test a tank
    # keeps moving at 0.1-0.25 m/s whatever dx (docs/dfsph.md), which the next test bounds.
    # DFSPH also holds the floor pressure at rho0 g depth within 2 % at every 0.1 s (measured
    # 0.1-0.8 %; with the divergence solve's pressure left out of the next warm start it swings
    # by 4-7 %).
    sim = Simulation.from_scene("tank", dx=dx, solver=solver)
    for _ in range(5):
        sim.advance(0.1)
        if solver == "dfsph":
            y, p = sim.positions[:, 1], sim.pressures
            floor = y < dx
            depth = y.max() + 0.5 * dx - np.median(y[floor])
            assert np.median(p[floor]) == pytest.approx(1000.0 * G * depth, rel=0.02)
    ref = math.sqrt(2 * G * 1.0)
    assert sim.diagnostics()["max_speed"] < 0.01 * ref
    assert inside(sim)


@pytest.mark.parametrize("dx", seeded_dx(47, 1, 0.03, 0.07))
def test_dfsph_tank_with_the_per_step_test_stays_slow(dx):
    # regression bound near 2 x the measured 0.11-0.52 m/s (dx 0.03-0.07): the per-step test
    # lets a velocity of tolerance x depth / dt pass, and the pressure speed of a slow liquid
    # shortens its resting step below dt_max
    sim = Simulation.from_scene("tank", dx=dx, solver="dfsph", divergence_horizon=False)
    top = 0.0
    for _ in range(5):
        sim.advance(0.1)
        top = max(top, sim.diagnostics()["max_speed"])
    assert top < 1.0


@pytest.mark.parametrize("name", ["dam_break", "drop", "double_dam_break"])
@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_moving_scenes_at_a_random_dx_never_run_away(name, solver):
    # Energy bounds the bulk speed: liquid released from rest reaches sqrt(2 g H0) from the
    # top of the liquid, H0 = the scene's reference height. Splashes and colliding fronts throw
    # jets faster (up to 2.3 x, measured by tools/rest_sweep.py at 20 dx per scene); a runaway
    # is well beyond: the bound is 3 x.
    dx = seeded_dx(len(name) * 7 + (solver == "dfsph"), 1, 0.04, 0.08)[0]
    sim = Simulation.from_scene(name, dx=dx, solver=solver)
    limit = 3.0 * math.sqrt(2 * G * sim.config.reference_height)
    for _ in range(6):
        sim.advance(0.05)
        assert sim.diagnostics()["max_speed"] < limit, dx
        assert inside(sim)
    assert sim.diagnostics()["max_speed"] > 0.1 * limit    # it is moving


def misfit_tank(solver, sound_speed):
    """A tank whose last column sits 0.005 m from the right wall (the lattice that did not fit)."""
    sim = Simulation.from_scene("tank", dx=0.1, solver=solver, sound_speed=sound_speed)
    pos = sim.positions
    right = pos[:, 0] > pos[:, 0].max() - 1e-9
    pos[right, 0] = sim.container[0] - 0.005
    return Simulation(sim.config, pos, sim.container)


def test_speed_guard_stops_a_finite_runaway_and_keeps_the_last_good_state():
    # with c0 = 10 km/s the mis-fitted column is thrown at ~200 m/s in one step, every value
    # finite and the density under its guard: the speed guard (148.5 m/s here) must stop it
    sim = misfit_tank("wcsph", 1e4)
    sim.advance(0.0)
    pos, vel, t, steps = sim.positions, sim.velocities, sim.time, sim.steps
    assert sim.speed_limit == pytest.approx(
        20 * (math.sqrt(2 * G * 1.5) + 0.0 + sim.config.wall_speed), rel=1e-12)
    with pytest.raises(SimulationDiverged) as err:
        sim.advance(0.002)
    assert err.value.quantity == "velocities" and "speed" in str(err.value)
    assert sim.time == t and sim.steps == steps
    np.testing.assert_array_equal(sim.positions, pos)
    np.testing.assert_array_equal(sim.velocities, vel)
    # the same liquid on a lattice that fits runs at the same sound speed without a guard
    good = Simulation.from_scene("tank", dx=0.1, sound_speed=1e4)
    good.advance(0.002)
    assert good.diagnostics()["max_speed"] < 0.01


def test_speed_limit_follows_the_wall_and_interaction_speeds_and_never_drops():
    sim = Simulation.from_scene("tank", dx=0.1)
    base = sim.speed_limit
    sim.set_interaction(1.0, 0.5, 0.5, 1e3)
    raised = sim.speed_limit
    assert raised == pytest.approx(base + 20 * math.sqrt(2 * 1e3 * 0.5), rel=1e-12)
    sim.clear_interaction()
    assert sim.speed_limit == raised        # the dragged liquid keeps its speed for a while
    sim.update_config(wall_speed=10.0)      # 20 x 8 m/s more: still below the raised cap
    assert sim.speed_limit == raised
    sim.update_config(wall_speed=50.0)      # 20 x 48 m/s more: above it
    assert sim.speed_limit == pytest.approx(base + 20 * 48.0, rel=1e-12)
