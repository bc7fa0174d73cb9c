"""Divergence-free SPH (solver="dfsph"): both solves converge, hydrostatics, the dam break,
momentum, walls and resize, non-convergence reporting, the divergence guard."""
import copy
import math
import warnings

import numpy as np
import pytest

from containment import inside, shrink_and_hold
from sph_ros.core import (ContainerClampWarning, SimConfig, Simulation, SimulationDiverged)
from sph_ros.core.solvers.dfsph import (DFSPHConvergenceWarning, NearPressureIgnoredWarning,
                                        hydrostatic_guess)


def solves_converged(d, cfg):
    return (d["nonconverged_solves"] == 0 and d["solver_converged"]
            and d["density_solve_error"] <= cfg.density_tolerance
            and d["divergence_solve_error"] <= cfg.divergence_tolerance)


def test_tank_at_rest_holds_hydrostatic_pressure_with_the_flow_horizon():
    # With BK's per-step divergence test a smooth velocity of tolerance x D / dt passes unseen at
    # rest (0.2 m/s here), and the floor pressure swung 0.2-2.6 x rho0 g D; measured over the
    # flow horizon (divergence_horizon) the pressure error left is at most about
    # tolerance x D / (g dt horizon) of rho0 g D, at the default tolerances.
    depth, g = 1.0, 9.81
    sim = Simulation.from_scene("tank", dx=0.05, solver="dfsph", depth=depth, width=1.0,
                                height=1.3, divergence_horizon=True)
    cfg = sim.config
    D = sim.n * cfg.dx ** 2 / sim.container[0]
    floor_p, speeds, iterations = [], [], 0
    while sim.time < 2.0:
        sim.step()
        d = sim.diagnostics()
        assert solves_converged(d, cfg)
        assert d["density_error_mean"] < cfg.density_tolerance
        iterations += d["divergence_iterations"] + d["density_iterations"]
        if sim.time > 1.5:
            y, p = sim.positions[:, 1], sim.pressures
            floor = y < cfg.dx                  # extrapolated along the hydrostatic gradient
            floor_p.append(np.mean(p[floor] + cfg.rest_density * g * y[floor]))
            speeds.append(d["max_speed"])
            assert np.all(p >= 0.0)
    assert iterations > 0                       # the solves did work, and report it
    assert d["wall_corrections"] == 0
    band = cfg.divergence_tolerance * D / (g * d["dt"] * d["divergence_horizon"])
    assert 0.0 < band < 0.1
    ratio = np.array(floor_p) / (cfg.rest_density * g * D)
    assert np.all(np.abs(ratio - 1.0) < band)
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.01)     # the 1 %
    assert max(speeds) < 0.03 * math.sqrt(2 * g * depth)


def rest_run(sim, duration, sample_from):
    """Step a tank at rest: (iterations per step, floor pressure / rho0 g D at every step after
    sample_from, the last diagnostics); every solve must converge."""
    from sph_ros.bench import gauges
    cfg = sim.config
    D = sim.n * cfg.dx ** 2 / sim.container[0]
    iterations, steps, floor = 0, 0, []
    while sim.time < duration:
        sim.step()
        d = sim.diagnostics()
        assert solves_converged(d, cfg)
        iterations += d["density_iterations"] + d["divergence_iterations"]
        steps += 1
        if sim.time > sample_from:
            floor.append(gauges.floor_pressure(sim.positions, sim.pressures, cfg.rest_density,
                                               cfg.gravity, cfg.dx))
    return iterations / steps, np.array(floor) / (cfg.rest_density * cfg.gravity * D), d


@pytest.mark.parametrize("n, duration, sample_from", [(16000, 1.3, 0.5), (1000, 2.0, 1.5)],
                         ids=["90-rows", "22-rows"])
def test_a_throughput_tank_stays_at_rest_in_few_iterations(n, duration, sample_from):
    # sph_bench throughput's tanks at dx = 0.01 m; parts of a slow liquid's step each is there
    # for (docs/dfsph.md, "A liquid at rest"). 90 rows (16 000 particles, 0.89 m deep): at the
    # 5 ms step of dt_max the square lattice shears apart under the floor's pressure (floor
    # 0.62-1.19 x rho0 g D), and idle particles' held pressure, too small to release yet over
    # the tolerance with the rest, kept a solve restarting until max_iterations. 22 rows (990
    # particles, 0.22 m deep): at the flow CFL's 0.4 h (0.6 dx / sqrt(g D)) the resting lattice
    # sits near its shear threshold and the divergence solve spent 12 iterations a step.
    from sph_ros.bench.throughput import tank
    sim = tank(n, "dfsph")
    per_step, ratio, d = rest_run(sim, duration, sample_from)
    assert np.all(np.abs(ratio - 1.0) < 0.01)          # at every step, within 1 %
    assert per_step < 4.0
    assert d["max_speed"] < 0.01 * sim.config.reference_speed


def test_a_deep_narrow_tank_stays_at_rest_with_the_coarse_level():
    # 100 rows at dx = 0.01 m, 50 columns (1 m deep, 0.5 m wide). One-level CG does not hold a
    # liquid this deep: without the coarse level the floor pressure swung 0.57-1.42 x rho0 g D
    # within 0.75 s (docs/dfsph.md, "A liquid at rest"); with it 0.13-0.58 % over 2 s.
    sim = Simulation.from_scene("tank", dx=0.01, solver="dfsph", depth=1.0, width=0.5,
                                height=1.3)
    assert sim.n * sim.config.dx / sim.container[0] >= 100   # rows: the coarse level runs
    _, ratio, _ = rest_run(sim, 1.0, 0.25)
    assert np.all(np.abs(ratio - 1.0) < 0.01)          # at every step, within 1 %


def test_the_free_surface_of_a_tank_at_rest_stays_down():
    # The 2 m x 1 m tank at dx = 0.01 m (100 rows) for 2 s. Surface particles idle in both
    # solves held pressure too small to release (35-67 Pa at 2 mm depth against 17-19 Pa
    # hydrostatic); re-applied at every warm start it threw one up at 0.47 m/s and swung the
    # floor to 0.959 x rho0 g D within the last 0.5 s. Pressure neither solve holds is dropped.
    sim = Simulation.from_scene("tank", dx=0.01, solver="dfsph", depth=1.0, width=2.0,
                                height=1.5)
    _, ratio, d = rest_run(sim, 2.0, 1.5)
    assert np.all(np.abs(ratio - 1.0) < 0.01)          # at every step, within 1 %
    assert d["max_speed"] < 0.01 * sim.config.reference_speed


def test_a_sparse_idle_particle_does_not_keep_its_pressure():
    # A pair of drops in the air is idle in the density solve and too sparse for the divergence
    # solve, so neither solve keeps it: pressure it held used to stay (its exact release was
    # skipped as negligible) and push it apart again at every warm start.
    cfg = SimConfig(dx=0.05, solver="dfsph")
    # the skipped release was judged against the whole liquid: a big pool makes it negligible
    pool = np.array([(x, y) for x in np.arange(0.025, 4.0, 0.05)
                     for y in np.arange(0.025, 1.0, 0.05)])
    drops = np.array([(0.5, 1.5), (0.55, 1.5)])
    sim = Simulation(cfg, np.vstack([pool, drops]), (4.0, 2.0))
    i = np.arange(len(pool), sim.n)
    sim.particles.p[i] = 300.0
    sim.step()
    assert np.all(sim.grid.count[i] < sim.solver.min_neighbours)
    assert np.all(sim.pressures[i] == 0.0)
    gap = np.diff(sim.velocities[i, 0])[0]
    sim.step()
    assert np.diff(sim.velocities[i, 0])[0] == pytest.approx(gap, abs=1e-12)   # no more push


@pytest.mark.parametrize("horizon", [True, False])
def test_tank_with_default_tolerances_converges_every_step(horizon):
    sim = Simulation.from_scene("tank", dx=0.05, solver="dfsph", depth=0.8, width=1.0,
                                height=1.2, divergence_horizon=horizon)
    for _ in range(5):
        sim.advance(0.1)
        d = sim.diagnostics()
        assert solves_converged(d, sim.config)
        if horizon:                  # at rest dt_max, not the flow, limits the step
            assert d["divergence_horizon"] > d["dt"]
        else:                        # BK's per-step test
            assert d["divergence_horizon"] == d["dt"]
        assert d["density_error_mean"] < sim.config.density_tolerance


def test_dam_break_density_error_dt_and_front():
    dx = 0.05
    sim = Simulation.from_scene("dam_break", dx=dx, solver="dfsph")
    wc = Simulation.from_scene("dam_break", dx=dx, solver="wcsph")
    cfg = sim.config
    dts = []
    for _ in range(6):
        sim.advance(0.05)
        d = sim.diagnostics()
        assert solves_converged(d, cfg)
        assert d["density_error_mean"] < cfg.density_tolerance
        assert d["density_iterations_max"] >= 1     # a moving liquid needs the density solve
        dts.append(0.05 / d["substeps"])
    wc.advance(0.05)
    dt_wc = 0.05 / wc.diagnostics()["substeps"]
    assert min(dts) >= 10 * dt_wc                   # limited by the flow speed, not c0
    # Martin & Moyce: at T = t sqrt(2g/a) = 1.33 the front has reached about Z = 1.9
    assert 1.4 < sim.positions[:, 0].max() < 2.6
    assert inside(sim) and np.all(np.isfinite(sim.velocities))


@pytest.mark.parametrize("dx", [0.01, 0.0102])
def test_fine_dam_break_collapse_converges_every_step(dx):
    # 20 000 particles collapsing: where a particle stays compressed beyond the solve's
    # per-particle cap while the mean has converged, CG goes on for it; it must not let the
    # rest of the active set's pressures go negative meanwhile (projected only at
    # max_iterations, thousands of them undo the solve: mean error 11x and 19x the tolerance
    # at t = 0.31 and 0.24 s at these spacings; when it happens is chaotic, so two spacings).
    # Every step of the first 0.4 s converges.
    sim = Simulation.from_scene("dam_break", dx=dx, solver="dfsph")
    cfg = sim.config
    while sim.time < 0.4:
        sim.step()
        d = sim.diagnostics()
        assert solves_converged(d, cfg), (sim.steps, sim.time)
        assert d["density_error_mean"] < cfg.density_tolerance
    assert d["nonconverged_solves_total"] == 0


def test_pair_forces_conserve_momentum():
    # A blob away from the walls, gravity off, every pair term on, both solves working hard
    # (random packing): total momentum changes only by round-off.
    rng = np.random.default_rng(2)
    cfg = SimConfig(dx=0.02, solver="dfsph", gravity=0.0, sound_speed=20.0,
                    artificial_viscosity=0.3, viscosity=1e-3)
    pos = rng.uniform(1.7, 2.3, (900, 2))
    vel = rng.normal(0.0, 0.3, (900, 2))
    sim = Simulation(cfg, pos, (4.0, 4.0), vel)
    p0 = cfg.mass * sim.velocities.sum(axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DFSPHConvergenceWarning)
        sim.advance(0.02)
    d = sim.diagnostics()
    assert sim.ghosts.n == 0
    assert d["density_iterations_max"] > 0 and d["divergence_iterations_max"] > 0
    p1 = cfg.mass * sim.velocities.sum(axis=0)
    moved = cfg.mass * np.abs(sim.velocities).sum()
    iterations = d["steps"] * (2 + d["density_iterations_max"] + d["divergence_iterations_max"])
    assert np.all(np.abs(p1 - p0) <= 1e-12 * moved * iterations)
    assert np.abs(p1 - p0).max() < 1e-9 * moved


def test_no_particle_leaves_during_a_fast_shrink():
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph", wall_speed=5.0)
    sim.advance(0.2)
    with pytest.warns(ContainerClampWarning):
        r = sim.resize(0.1, 0.1)
    n = sim.n
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DFSPHConvergenceWarning)
        arrivals = shrink_and_hold(sim, (r.width, r.height), max_steps=3000, settle_steps=100)
    # the images' pressure does the holding: 315 clamp arrivals in 459 steps of 800 particles
    # when measured; a regression limit at 2x
    assert arrivals < 650
    assert sim.n == n and np.all(np.isfinite(sim.velocities))
    # squeezed to 1.1 x its rest area, the liquid is still held near rest density
    assert sim.diagnostics()["density_error_mean"] < 0.01


def test_moving_wall_pushes_the_liquid_through_the_solves():
    sim = Simulation.from_scene("tank", dx=0.05, solver="dfsph", depth=0.5, width=2.0,
                                height=1.5, wall_speed=1.0)
    x_before = sim.positions[:, 0].max()
    sim.resize(1.2, 1.5)
    pushing = []
    for _ in range(6):
        moving = sim.walls.moving
        sim.advance(0.2)
        d = sim.diagnostics()
        assert d["density_error_mean"] < 2 * sim.config.density_tolerance
        if moving:
            pushing.append(d["wall_corrections"])
    assert sim.container[0] == pytest.approx(1.2)
    assert sim.positions[:, 0].max() <= 1.2 < x_before
    assert sim.positions[:, 1].max() > 0.5 + 0.1          # pushed liquid rose
    # pushed by pressure, not by the clamp: while the wall moved (0.8 s), hardly any particle
    # needed correcting. A free-surface particle has no pressure, and one that the advancing
    # wall catches rides it at the clamp's inset, one correction per step (measured: 15-17
    # corrections in one 0.2 s window, 0-1 in the others; the bulk, 400 particles, none). The
    # bound is 0.2 s of steps for one such particle; a liquid pushed by the clamp would need
    # one per particle per step. (After the wall stops, the sloshing wave's run-up film touches
    # the walls a few times per 0.2 s: that is the clamp's job.)
    steps_per_window = 0.2 / sim.config.dt_max
    assert len(pushing) == 4 and max(pushing) <= max(0.01 * sim.n, steps_per_window)


def test_non_convergence_is_reported_and_throttled():
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph", max_iterations=1,
                                density_tolerance=1e-6, divergence_tolerance=1e-6)
    with pytest.warns(DFSPHConvergenceWarning, match="did not converge") as record:
        sim.advance(0.5)
    d = sim.diagnostics()
    assert not d["solver_converged"]
    assert d["nonconverged_solves"] > 10
    assert d["nonconverged_solves_total"] >= d["nonconverged_solves"]
    assert d["density_iterations_max"] <= 1 and d["divergence_iterations_max"] <= 1
    ours = [w for w in record if issubclass(w.category, DFSPHConvergenceWarning)]
    assert len(ours) == 1                     # at most one per simulated second
    with pytest.warns(DFSPHConvergenceWarning):
        sim.advance(1.0)                       # the next second warns again


def test_live_config_changes_apply():
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph")
    sim.advance(0.2)
    dt = sim.solver.max_dt()
    sim.update_config(cfl_number=0.05)
    assert sim.solver.max_dt() < dt
    sim.update_config(max_iterations=1, density_tolerance=1e-6)
    with pytest.warns(DFSPHConvergenceWarning):
        sim.advance(0.05)


def test_divergence_is_caught_and_the_last_good_state_kept():
    cfg = SimConfig(dx=0.05, solver="dfsph", reference_height=1.0)
    pos = np.array([[0.5, 0.5], [0.52, 0.5], [1.0, 1.0]])
    vel = np.array([[1e300, 0.0], [0.0, 0.0], [0.0, 0.0]])  # finite, but |v|^2 overflows
    sim = Simulation(cfg, pos, (2.0, 2.0), vel)
    with pytest.raises(SimulationDiverged) as err:
        sim.advance(0.1)
    assert err.value.step == 1
    assert sim.time == 0.0 and np.array_equal(sim.velocities, vel)
    assert np.array_equal(sim.positions, pos)


def test_viscosity_and_interaction_run_with_the_solver():
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph", viscosity=1e-3)
    sim.set_interaction(0.5, 1.0, 0.3, -200.0)
    sim.advance(0.1)
    d = sim.diagnostics()
    assert solves_converged(d, sim.config) and np.all(np.isfinite(sim.velocities))
    x, y = sim.positions.T
    near = np.hypot(x - 0.5, y - 1.0) < 0.1
    assert not near.any()                     # repelled from the point


def test_hydrostatic_guess_starts_each_surface_at_zero_and_only_liquid_on_the_floor_is_held():
    dx = 0.1
    pool = np.array([[0.05, 0.05], [0.05, 0.15]])
    block = np.array([[0.05, 1.05], [0.05, 1.15]])    # above a gap: in the air, falls freely
    column = np.array([[0.15, 0.05], [0.15, 0.15], [0.15, 0.25]])
    p = hydrostatic_guess(np.vstack([pool, block, column]), dx, 1000.0, 10.0)
    np.testing.assert_allclose(p, [1000.0, 0.0, 0.0, 0.0, 2000.0, 1000.0, 0.0])


def test_near_pressure_is_not_applied_and_says_so():
    with pytest.warns(NearPressureIgnoredWarning, match="not applied"):
        sim = Simulation.from_scene("dam_break", dx=0.1, solver="dfsph", near_pressure=1.0)
    ref = Simulation.from_scene("dam_break", dx=0.1, solver="dfsph")
    e0 = sum(sim.diagnostics()[k] for k in ("kinetic_energy", "potential_energy"))
    sim.advance(0.15)
    ref.advance(0.15)
    d = sim.diagnostics()
    assert d["near_pressure_applied"] is False
    np.testing.assert_allclose(sim.positions, ref.positions, rtol=0, atol=1e-12)
    assert d["kinetic_energy"] + d["potential_energy"] <= e0 * 1.005


def test_a_very_viscous_liquid_creates_no_energy():
    # The stress case at the top of the viscosity range (nu = 1 m^2/s), dx = 0.05 m: the laminar
    # viscosity must be among the non-pressure accelerations that set the force time-step
    # limit; fused into the pressure pass it was not, and this run gained 940 % energy.
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph", viscosity=1.0)

    def energy():
        d = sim.diagnostics()
        return d["kinetic_energy"] + d["potential_energy"]

    e0, most = energy(), energy()
    for _ in range(25):
        sim.advance(0.01)
        most = max(most, energy())
    assert most <= e0 + 0.02 * abs(e0)




@pytest.mark.parametrize("solver, dx, nu, extra", [
    ("dfsph", 0.05, 0.3, {}), ("wcsph", 0.1, 1.0, {"sound_speed_factor": 2.0})])
def test_a_viscous_tank_at_rest_stays_at_rest(solver, dx, nu, extra):
    # The laminar viscosity's own step limit binds here; at viscous_number h^2 / nu these
    # tanks started moving at 0.4-0.6 m/s (an unstable explicit viscous step)
    sim = Simulation.from_scene("tank", dx=dx, solver=solver, viscosity=nu, **extra)
    rest = 0.01 * math.sqrt(2.0 * sim.config.gravity * 1.0)
    fastest = 0.0
    while sim.time < 1.0:
        sim.advance(0.05)
        if sim.time > 0.5:
            fastest = max(fastest, sim.diagnostics()["max_speed"])
    assert fastest < rest

def test_a_shorter_step_creates_no_energy():
    # A tenth of the default CFL: BK's per-step test alone lets a divergence ten times faster
    # through, which the density solve turns back into motion; this dam break gained energy
    # and blew up within 0.8 s. Nothing here can add energy (fixed walls, no forcing).
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph", cfl_number=0.02)

    def energy():
        d = sim.diagnostics()
        return d["kinetic_energy"] + d["potential_energy"]

    e0 = energy()
    while sim.time < 1.0:
        sim.advance(0.05)
        assert energy() <= e0 + 0.005 * abs(e0), sim.time

def test_the_flow_horizon_backs_off_where_its_aim_is_out_of_reach():
    # With too few iterations to reach the tighter aim, every miss must cut the horizon to a
    # quarter (in steps) or to dt, so an unreachable aim cannot cost max_iterations every step.
    sim = Simulation.from_scene("tank", dx=0.05, solver="dfsph", depth=1.0, width=1.0,
                                height=1.3, divergence_horizon=True, max_iterations=3)
    tol = sim.config.divergence_tolerance
    previous, misses = None, 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DFSPHConvergenceWarning)
        for _ in range(200):
            sim.step()
            d = sim.diagnostics()
            if previous is not None and previous["divergence_solve_error_flow"] > tol:
                misses += 1
                cap = max(1.0, 0.25 * previous["divergence_horizon"] / previous["dt"])
                assert d["divergence_horizon"] <= cap * d["dt"] * (1.0 + 1e-9)
            assert d["divergence_horizon"] >= d["dt"]
            previous = d
    assert misses > 0
    assert inside(sim)


def test_a_step_cut_short_keeps_the_pressure_of_the_liquid_under_it():
    # advance() cuts a step short to land on a frame or sample time. The active set's release
    # test is measured over the step max_dt() allowed: measured over the short step itself,
    # releasing a particle's pressure changes its error too little to keep it, and a step of
    # 0.05 dt dropped the pressure of 12 % of the particles under more than 10 cm of water
    # (56 of 458). Now, over five states, a short step takes 1.0-1.6 % of them and a whole
    # step from the same states 0.4-1.6 % (its own releases at the splashing front; the flow is
    # chaotic, and which particles go depends on the last bits of the trajectory).
    sim = Simulation.from_scene("dam_break", dx=0.05, solver="dfsph")
    held_n = short_n = 0
    for t in (1.3, 1.4, 1.5, 1.6, 1.7):
        sim.advance(t - sim.time)
        dt = sim.solver.max_dt()
        held = sim.pressures > 0.2 * sim.config.rest_density * sim.config.gravity * 0.1
        short = copy.deepcopy(sim)
        short.advance(0.05 * dt)
        held_n += held.sum()
        short_n += (held & (short.pressures == 0.0)).sum()
    assert held_n > 1500
    assert short_n < 0.04 * held_n

