"""Independent references: each subject against an analytic result or a naive twin, never
against itself.

- free fall for both integrators: the exact discrete trajectories of kick-drift-kick and
  symplectic Euler with constant g;
- the linear and Tait laws against their formulas, and round-tripped through the hydrostatic
  start (scene -> density sum -> law -> rho0 g depth);
- (dW/dr) / r times r against dW/dr for every kernel (the passes use the former);
- the SPH gradient of a linear pressure field on a lattice against its lattice factor;
- near-density and near-pressure against naive twins;
- the drift's wall clamp at each wall;
- the Verlet criterion on a head-on pair and on a particle approaching a moving wall;
- kinetic and potential energy recomputed from the public arrays.
"""
import math

import numpy as np
import pytest

import naive
from sph_ros.core import SimConfig, Simulation
from sph_ros.core.density import (density_pass, hydrostatic_density, near_pressure,
                                  pressure_linear, pressure_tait)
from sph_ros.core.integrate import drift_and_clamp
from sph_ros.core.kernels import (KERNEL_IDS, NEAR_KERNEL, kernel_dw, kernel_dw_array,
                                  kernel_dw_r, kernel_w_array)
from sph_ros.core.neighbours import NeighbourList
from sph_ros.core.pressure_force import pressure_acceleration
from sph_ros.core.walls import Ghosts

G = 9.81


# ---- free fall -----------------------------------------------------------------------------------
def lone_particle(solver, integrator, vy0=0.0):
    """One particle high in a big box: no neighbour, no image, density below rho0 (p clamped to
    0), so the only force is gravity."""
    cfg = SimConfig(dx=0.1, solver=solver, integrator=integrator, reference_height=1.0,
                    gravity=G, dt_max=2e-3)
    return Simulation(cfg, [[5.0, 80.0]], (10.0, 100.0), [[0.0, vy0]])


@pytest.mark.parametrize("solver, integrator", [("wcsph", "kdk"), ("wcsph", "euler"),
                                                ("dfsph", "kdk")])
def test_free_fall_follows_the_exact_discrete_trajectory(solver, integrator):
    # kick-drift-kick with constant g is exact: y = y0 + v0 t - g t^2 / 2 for any steps.
    # Symplectic Euler (kick dt, then drift with the new v) adds -g dt^2 per step on top of the
    # exact drift: y = y0 + v0 t - g (t^2 + sum dt^2) / 2. DFSPH predicts v* = v + dt a, then
    # drifts with v*: symplectic Euler whatever the integrator setting.
    sim = lone_particle(solver, integrator, vy0=1.5)
    y0, v0 = 80.0, 1.5
    t = 0.0
    sum_dt2 = 0.0
    for _ in range(300):
        dt = sim.step()
        t += dt
        sum_dt2 += dt * dt
    euler = solver == "dfsph" or integrator == "euler"
    y_exact = y0 + v0 * t - 0.5 * G * (t * t + (sum_dt2 if euler else 0.0))
    (x, y), = sim.positions
    (vx, vy), = sim.velocities
    assert t > 0.2                               # it fell for real: > 0.2 s
    assert vy == pytest.approx(v0 - G * t, rel=0, abs=1e-11)
    assert y == pytest.approx(y_exact, rel=0, abs=1e-11)
    assert x == 5.0 and vx == 0.0
    # the two integrators differ measurably here, so the test tells them apart
    assert 0.5 * G * sum_dt2 > 1e3 * 1e-11


# ---- equations of state ------------------------------------------------------------------------
def test_linear_and_tait_laws_match_their_formulas():
    rng = np.random.default_rng(1)
    rho0, c0 = 1000.0, 44.3
    rho = rho0 * (1.0 + rng.uniform(-0.05, 0.05, 200))
    p = np.empty_like(rho)
    pressure_linear(rho, rho0, c0, False, p)
    np.testing.assert_allclose(p, c0 ** 2 * (rho - rho0), rtol=1e-13, atol=1e-9)
    B = rho0 * c0 ** 2 / 7.0
    pressure_tait(rho, rho0, c0, False, p)
    np.testing.assert_allclose(p, B * ((rho / rho0) ** 7 - 1.0), rtol=1e-12, atol=1e-8)
    # clamped: negative pressures become exactly zero, positive ones are unchanged
    for law in (pressure_linear, pressure_tait):
        law(rho, rho0, c0, False, p)
        q = np.empty_like(rho)
        law(rho, rho0, c0, True, q)
        np.testing.assert_array_equal(q, np.maximum(p, 0.0))
    # Tait and linear agree to first order in the compression: dp/drho = c0^2 at rho0
    eps = 1e-6
    pressure_tait(np.array([rho0 * (1 + eps)]), rho0, c0, False, p[:1])
    assert p[0] == pytest.approx(c0 ** 2 * rho0 * eps, rel=1e-5)


@pytest.mark.parametrize("law", ["linear", "tait"])
def test_hydrostatic_density_round_trips_through_the_law(law):
    rho0, c0 = 1000.0, 44.3
    depth = np.linspace(0.0, 2.0, 41)
    rho = hydrostatic_density(law, rho0, c0, G, depth)
    p = np.empty_like(rho)
    (pressure_linear if law == "linear" else pressure_tait)(rho, rho0, c0, False, p)
    np.testing.assert_allclose(p, rho0 * G * depth, rtol=1e-10, atol=1e-7)


@pytest.mark.parametrize("law", ["linear", "tait"])
def test_tank_starts_with_the_hydrostatic_pressure(law):
    # The whole chain: the scene's pre-compressed rows, the density sum over fluid and images,
    # the law. Away from the surface row (where the kernel is cut off) p = rho0 g depth to the
    # lattice error of the density sum (the pre-compression is ~1 %, its error a few % of that).
    sim = Simulation.from_scene("tank", dx=0.05, pressure_law=law)
    y, p = sim.positions[:, 1], sim.pressures
    top = y.max() + 0.5 * sim.dx
    deep = y < top - 4 * sim.dx
    expect = 1000.0 * G * (top - y[deep])
    np.testing.assert_allclose(p[deep], expect, rtol=0.03, atol=0.02 * 1000.0 * G * sim.dx)
    # and later it still holds the liquid up: the floor row reads the full column, averaged over
    # 0.1-0.3 s (two periods of the column's acoustic mode, 4 D / c0 = 0.09 s, which the start
    # excites by +-10 %)
    sim.advance(0.1)
    ratio = []
    for _ in range(20):
        sim.advance(0.01)
        y = sim.positions[:, 1]
        floor = y < sim.dx
        ratio.append(np.median(sim.pressures[floor]) / (1000.0 * G * (top - np.median(y[floor]))))
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.03)


# ---- kernels -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name, kid", sorted(KERNEL_IDS.items()))
def test_gradient_factor_times_r_is_the_derivative(name, kid):
    # the passes form grad W = kernel_dw_r * r_ij; kernel_dw is checked against finite
    # differences (test_kernels), so kernel_dw_r * r must equal it
    R = 0.3
    for r in np.linspace(0.003, 0.999 * R, 137):
        assert kernel_dw_r(kid, r, R) * r == pytest.approx(kernel_dw(kid, r, R), rel=1e-12,
                                                          abs=1e-14)
    assert kernel_dw_r(kid, 1.01 * R, R) == 0.0


def lattice_patch(m, dx):
    i = np.arange(-m, m + 1, dtype=np.float64)
    X, Y = np.meshgrid(i * dx, i * dx)
    return np.column_stack([X.ravel(), Y.ravel()])


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_pressure_gradient_of_a_linear_field_on_a_lattice(kernel):
    # On a lattice at uniform density rho0, the symmetric pressure force of p = a y + b gives
    # a_i = -(C / rho0) a y-hat in the interior, with C = sum_j (dy^2 / r) (-dW/dr) dx^2 the
    # lattice factor: a quadrature of pi int r^2 (-W') dr = 2 pi int r W dr = 1, so C is 1 up
    # to the lattice error (measured 0.963 for spiky and 0.997 for Wendland C2 at h = 1.5 dx).
    # A sign error, a wrong constant or W in place of dW/dr breaks both the value and the
    # comparison with the naive factor below.
    dx, rho0, a, b = 0.1, 1000.0, 2500.0, 4000.0
    cfg = SimConfig(dx=dx, kernel=kernel)
    R = cfg.support
    pos = lattice_patch(8, dx)
    n = pos.shape[0]
    nl = NeighbourList(R)
    order = nl.sort(pos)
    pos = pos[order]
    nl.build(pos)
    rho = np.full(n, rho0)
    p = a * pos[:, 1] + b
    acc = np.zeros((n, 2))
    kid = KERNEL_IDS["spiky" if kernel == "poly6_spiky" else "wendland_c2"]
    pressure_acceleration[kid, False, False](pos, np.zeros((n, 2)), rho, p, n, nl.nbr, nl.count,
                                             cfg.mass, R, cfg.h, np.zeros(1), 0.0, 0.0, acc)
    centre = int(np.argmin(np.hypot(pos[:, 0], pos[:, 1])))
    r = np.hypot(*(pos - pos[centre]).T)
    ok = (r > 0) & (r < R)
    dy = (pos[ok, 1] - pos[centre, 1])
    C = float(np.sum(dy ** 2 / r[ok] * -kernel_dw_array(kid, r[ok], R)) * dx * dx)
    assert 0.95 < C < 1.01
    assert acc[centre, 1] == pytest.approx(-C * a / rho0, rel=1e-10)
    assert abs(acc[centre, 0]) < 1e-9 * abs(acc[centre, 1])


# ---- near-density and near-pressure ---------------------------------------------------------------
def test_near_density_and_near_pressure_match_naive_twins():
    rng = np.random.default_rng(9)
    R, mass = 0.12, 1.6
    pos = rng.uniform(0.0, 1.0, (250, 2))
    n = pos.shape[0]
    nl = NeighbourList(R)
    order = nl.sort(pos)
    pos = pos[order]
    nl.build(pos)
    rho_near = np.empty(n)
    density_pass[NEAR_KERNEL](pos, np.zeros_like(pos), n, nl.nbr, nl.count, mass, R, 1.0,
                              rho_near, np.empty(0))
    expect = naive.density(pos, np.zeros((0, 2)), mass, NEAR_KERNEL, R, 1.0)
    np.testing.assert_allclose(rho_near, expect, rtol=1e-12)
    rest, k = float(np.median(rho_near)), 3.7e5
    p_near = np.empty(n)
    near_pressure(rho_near, rest, k, p_near)
    np.testing.assert_allclose(p_near, k * np.maximum(rho_near - rest, 0.0), rtol=1e-13)
    assert (p_near > 0).sum() > n // 3 and (p_near == 0).sum() > n // 3
    # the near-pressure force: the pressure pass with the sharp kernel, against the naive sum
    rho = np.full(n, 1000.0) * (1 + rng.uniform(-0.02, 0.02, n))
    acc = np.zeros((n, 2))
    pressure_acceleration[NEAR_KERNEL, False, False](pos, np.zeros((n, 2)), rho, p_near, n,
                                                     nl.nbr, nl.count, mass, R, 0.06,
                                                     np.zeros(1), 0.0, 0.0, acc)
    want = naive.pressure_acceleration(pos, rho, p_near, np.zeros((0, 2)), np.zeros(0),
                                       np.zeros(0), mass, NEAR_KERNEL, R)
    np.testing.assert_allclose(acc, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


# ---- the wall clamp ------------------------------------------------------------------------------
W, H, INSET = 2.0, 1.5, 0.01


@pytest.mark.parametrize("wall, start, vel, wall_vel, where, vel_after", [
    # particle moving out through each wall: put at the inset, outward velocity (relative to
    # the wall) removed, tangential velocity kept
    ("left", (0.02, 0.7), (-3.0, 0.4), (0.0, 0.0), (INSET, 0.7 + 0.01 * 0.4), (0.0, 0.4)),
    ("right", (1.98, 0.7), (3.0, -0.4), (0.0, 0.0), (W - INSET, 0.7 - 0.004), (0.0, -0.4)),
    ("bottom", (1.0, 0.02), (0.5, -3.0), (0.0, 0.0), (1.005, INSET), (0.5, 0.0)),
    ("top", (1.0, 1.48), (-0.5, 3.0), (0.0, 0.0), (0.995, H - INSET), (-0.5, 0.0)),
    # moving walls: faster outward than the wall -> the wall's velocity; the right wall moves
    # out at 1 m/s, the top wall in at -2 m/s (the clamp uses the wall's position after the
    # drift: W, H are the new size)
    ("right moving", (1.98, 0.7), (3.0, 0.0), (1.0, 0.0), (W - INSET, 0.7), (1.0, 0.0)),
    ("top moving in", (1.0, 1.488), (0.0, 0.5), (0.0, -2.0), (1.0, H - INSET), (0.0, -2.0)),
])
def test_clamp_at_each_wall(wall, start, vel, wall_vel, where, vel_after):
    dt = 0.01
    pos = np.array([start, [1.0, 0.7]])
    v = np.array([vel, [0.3, -0.2]])
    corrected, total = drift_and_clamp(pos, v, dt, W, H, *wall_vel, INSET)
    np.testing.assert_allclose(pos[0], where, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v[0], vel_after, rtol=0, atol=1e-12)
    # the free particle drifted and kept its velocity; only the clamped one is counted
    np.testing.assert_allclose(pos[1], [1.003, 0.698], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(v[1], [0.3, -0.2])
    assert corrected == 1
    assert total == pytest.approx(pos.sum(), rel=1e-14)
    # resting against the wall with its outward velocity back (gravity, pressure): held at the
    # inset again, not counted again
    v[0] = vel
    corrected, _ = drift_and_clamp(pos, v, dt, W, H, *wall_vel, INSET)
    assert corrected == 0
    assert pos[0, 0] == pytest.approx(where[0], abs=1e-12) or pos[0, 1] == pytest.approx(
        where[1], abs=1e-12)


def test_clamp_leaves_inward_motion_alone():
    pos = np.array([[0.005, 0.7], [1.0, 0.005]])     # already inside the inset band
    v = np.array([[2.0, 0.0], [0.0, 2.0]])            # moving back in
    corrected, _ = drift_and_clamp(pos, v, 0.01, W, H, 0.0, 0.0, INSET)
    np.testing.assert_allclose(pos, [[0.025, 0.7], [1.0, 0.025]], atol=1e-12)
    np.testing.assert_array_equal(v, [[2.0, 0.0], [0.0, 2.0]])
    assert corrected == 0


# ---- the Verlet criterion ---------------------------------------------------------------------------
def test_verlet_list_is_rebuilt_before_a_head_on_pair_closes_the_skin():
    # Two particles just outside radius + skin approach head on, each moving by d. They close
    # by 2 d, so the list is complete only while 2 d < skin; with d = 0.8 skin they end at
    # R + skin - 1.6 skin < R, a pair the old list does not hold.
    R, skin, eps = 0.1, 0.01, 1e-4
    nl = NeighbourList(R, skin=skin)
    gap = R + skin + eps
    pos = np.array([[1.0, 1.0], [1.0 + gap, 1.0]])
    order = nl.sort(pos)
    pos = pos[order]
    nl.build(pos, container=(3.0, 3.0))
    assert nl.count.tolist() == [0, 0]
    direction = np.sign(pos[1, 0] - pos[0, 0])
    for d, valid in ((0.3 * skin, True), (0.45 * skin, True), (0.55 * skin, False),
                     (0.8 * skin, False)):
        moved = pos.copy()
        moved[0, 0] += direction * d
        moved[1, 0] -= direction * d
        closer = abs(moved[1, 0] - moved[0, 0])
        assert nl.still_valid(moved, (3.0, 3.0)) is valid, (d, closer)
        if valid:
            assert closer >= R      # kept only while no new pair can have formed
    # the miss the criterion exists for
    moved[0, 0] = pos[0, 0] + direction * 0.8 * skin
    moved[1, 0] = pos[1, 0] - direction * 0.8 * skin
    assert abs(moved[1, 0] - moved[0, 0]) < R


def test_verlet_list_is_rebuilt_before_a_particle_meets_its_image_at_a_moving_wall():
    # A particle in front of the right wall; its image is 2 d away (d = distance to the wall).
    # The particle moves toward the wall by a and the wall toward it by w: the pair closes by
    # 2 (a + w), so the list must be rebuilt once 2 (a + w) >= skin. Checked against what the
    # list holds: whenever still_valid says True, every pair within R is in the kept list.
    R, skin = 0.1, 0.02
    W0, Hc = 1.0, 1.0
    d0 = 0.5 * (R + skin) + 1e-4            # image just outside the list radius
    pos0 = np.array([[W0 - d0, 0.5], [0.5, 0.5]])
    vel = np.zeros_like(pos0)
    nl = NeighbourList(R, skin=skin)
    order = nl.sort(pos0)
    pos0 = pos0[order]
    g = Ghosts()
    g.build(pos0, vel, W0, Hc, 0.0, 0.0, nl.radius)
    nl.build(pos0, g.grid, (W0, Hc))
    i = int(np.argmax(pos0[:, 0]))
    assert nl.count[i] == 0
    seen_invalid = seen_valid = False
    for a in np.linspace(0.0, 0.6 * skin, 7):
        for w in np.linspace(0.0, 0.6 * skin, 7):
            pos = pos0.copy()
            pos[i, 0] += a
            W = W0 - w
            valid = nl.still_valid(pos, (W, Hc))
            assert valid == (2.0 * (a + w) < skin), (a, w)
            if valid:
                seen_valid = True
                g.refresh(pos, vel, W, Hc, 0.0, 0.0)
                d = np.linalg.norm(g.all_pos - g.all_pos[i], axis=1)
                need = set(np.flatnonzero(d < R)) - {i}
                assert need <= set(nl.nbr[i, :nl.count[i]].tolist())
            else:
                seen_invalid = True
                # and a rebuild here would hold a pair the old list missed, for some (a, w)
    assert seen_valid and seen_invalid
    # the pair that makes the rule necessary: a + w = 0.6 skin puts the image inside R
    assert 2 * (d0 - 0.6 * skin) < R


# ---- energies from the public arrays ------------------------------------------------------------------
@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_energies_are_recomputed_from_the_public_arrays(solver):
    sim = Simulation.from_scene("dam_break", dx=0.1, solver=solver)
    sim.advance(0.15)
    d = sim.diagnostics()
    m = sim.config.mass
    v, x = sim.velocities, sim.positions
    assert d["kinetic_energy"] == pytest.approx(0.5 * m * float((v ** 2).sum()), rel=1e-12)
    assert d["potential_energy"] == pytest.approx(m * sim.config.gravity * float(x[:, 1].sum()),
                                                  rel=1e-12)
    assert d["kinetic_energy"] > 0.01 * d["potential_energy"]    # it is moving
    assert d["max_speed"] == pytest.approx(float(np.sqrt((v ** 2).sum(axis=1)).max()), rel=1e-12)
    # energy is conserved to the method's dissipation: the column released from rest has lost
    # potential energy to kinetic energy and viscosity, never gained
    sim0 = Simulation.from_scene("dam_break", dx=0.1, solver=solver)
    e0 = sim0.diagnostics()["kinetic_energy"] + sim0.diagnostics()["potential_energy"]
    e1 = d["kinetic_energy"] + d["potential_energy"]
    assert 0.9 * e0 < e1 < 1.001 * e0
