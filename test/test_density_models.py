"""WCSPH's density models (SimConfig.density_model): the kernel sum and the continuity equation
with delta-SPH diffusion (core/continuity.py), against hydrostatics and a sheet of liquid."""
import numpy as np
import pytest

from sph_ros.bench import gauges
from sph_ros.core import SimConfig, Simulation


def test_a_tank_at_rest_keeps_the_hydrostatic_pressure_with_the_continuity_density():
    # the diffusion leaves the hydrostatic density alone (its part is taken out), so the floor
    # pressure stays rho0 g D (within the 1 % the summation density holds) and nothing moves
    sim = Simulation.from_scene("tank", dx=0.04, depth=1.0, width=2.0, height=1.5,
                                density_model="continuity")
    cfg = sim.config
    D = sim.n * cfg.dx ** 2 / sim.container[0]
    ratios = []
    while sim.time < 1.5:
        sim.advance(0.05)
        if sim.time > 0.75:
            ratios.append(gauges.floor_pressure(sim.positions, sim.pressures, cfg.rest_density,
                                                cfg.gravity, cfg.dx)
                          / (cfg.rest_density * cfg.gravity * D))
    assert np.all(np.abs(np.array(ratios) - 1.0) < 0.01)
    assert sim.diagnostics()["max_speed"] < 0.01 * np.sqrt(cfg.gravity * D)
    # the free surface is at rho0 (at zero pressure), not short of it by the cut kernel
    assert sim.densities.min() >= cfg.rest_density * (1.0 - 1e-3)


@pytest.mark.parametrize("model", ["summation", "continuity"])
def test_a_sheet_in_free_flight_reads_its_own_compression(model):
    # a sheet three particles thick, moving uniformly (gravity off, far from the walls): it is
    # not compressed, so the continuity density stays rho0 where the kernel sum of its outer
    # rows, whose kernel is cut by the free surface, reads far less (and its pressure is then
    # the clamp's zero either way)
    cfg = SimConfig(dx=0.02, gravity=0.0, reference_height=0.5, density_model=model)
    xs, ys = 1.0 + np.arange(3) * 0.02, 1.0 + np.arange(40) * 0.02
    X, Y = np.meshgrid(xs, ys)
    pos = np.column_stack([X.ravel(), Y.ravel()])
    vel = np.tile([0.5, 0.2], (pos.shape[0], 1))
    sim = Simulation(cfg, pos, (3.0, 3.0), vel)
    sim.advance(0.1)
    rho = sim.densities / cfg.rest_density
    if model == "continuity":
        np.testing.assert_allclose(rho, 1.0, atol=1e-6)
    else:
        assert rho.min() < 0.8
    np.testing.assert_allclose(sim.velocities, vel, atol=1e-9)
