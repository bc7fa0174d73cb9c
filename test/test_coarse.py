"""The pressure solves' coarse level (sph_ros/core/solvers/coarse.py)."""
import warnings

import numpy as np
import pytest

from sph_ros.core.simulation import Simulation
from sph_ros.core.solvers.coarse import (CoarseLevel, band_cholesky, band_solve, coarse_step)
from sph_ros.core.solvers.dfsph.cg import ConstraintSolve
from sph_ros.core.solvers.dfsph.passes import apply_matrix, continuity_error, push, with_images
from sph_ros.core.walls import image_velocities


def divergence_solve_of_a_tank():
    """A small tank after one step (walls on three sides, so images), and a divergence solve
    set up on it (its active set), for the solves' own operator."""
    sim = Simulation.from_scene("tank", dx=0.05, solver="dfsph", depth=0.6, width=0.9,
                                height=1.0)
    sim.step()
    s, f = sim.solver, sim.solver.fluid
    cs = ConstraintSolve(f, s._tables(), kind="divergence", dt=0.004, base=f.particles.p,
                         pressure=np.zeros(f.particles.n), wall_velocity=f.walls.velocity,
                         tolerance=1.0, min_neighbours=s.min_neighbours)
    cs._fresh_error()
    cs._setup()
    return f, cs


def apply(f, cs, p):
    """(A p, its velocity change dv, p . A p) as the solves apply A (apply_matrix)."""
    n = cs.n
    Ap, dv = np.empty(n), np.empty((n, 2))
    q_all, v_all = np.empty(f.all_pos.shape[0]), np.empty((f.all_pos.shape[0], 2))
    pap = apply_matrix(np.ascontiguousarray(p), dv, True, n, cs.src, cs.code, cs.nbr, cs.cnt,
                       cs.grad, cs.kick_scale, cs.cm, cs.rho, q_all, v_all, Ap)
    return Ap, dv, pap


def operator_columns(f, cs, Z):
    """A Z column by column, as the solves apply A."""
    return np.stack([apply(f, cs, Z[:, a])[0] for a in range(Z.shape[1])], axis=1)


def test_the_solves_matrix_is_the_kinetic_energy_of_its_push():
    """A is a Gram matrix: p . A p = (c m_rho / (dt m)) sum_i |dv_i|^2 over the fluid, the
    work of a stiffness field equals the kinetic energy its push gives (images reflected
    about the walls: the continuity pass is the push's adjoint), so A is symmetric and
    positive. Checked on random fields of a tank with wall images, against the passes
    composed one by one (with_images, push, image_velocities, continuity_error)."""
    f, cs = divergence_solve_of_a_tank()
    assert f.ghosts.src.shape[0] > 0
    rng = np.random.default_rng(7)
    p, q = rng.random(cs.n), rng.standard_normal(cs.n)
    Ap, dv, pap = apply(f, cs, p)
    Aq, _, _ = apply(f, cs, q)
    energy = -cs.cm / cs.kick_scale * np.sum(dv * dv)
    assert pap > 0.0 and abs(pap - energy) < 1e-10 * energy
    assert abs(pap - p @ Ap) < 1e-12 * abs(pap)
    assert abs(q @ Ap - p @ Aq) < 1e-10 * np.sqrt(pap * (q @ Aq))
    q_all, v_all, dv1, Ap1 = (np.empty(f.all_pos.shape[0]), np.empty((f.all_pos.shape[0], 2)),
                              np.empty((cs.n, 2)), np.empty(cs.n))
    with_images(p, cs.n, cs.src, q_all)
    push(q_all, cs.n, cs.nbr, cs.cnt, cs.grad, cs.kick_scale, dv1, False)
    image_velocities(dv1, cs.n, cs.src, cs.code, 0.0, 0.0, v_all)
    continuity_error(v_all, cs.n, cs.rho, cs.nbr, cs.cnt, cs.grad, -cs.cm, 0.0, False, Ap1)
    assert np.array_equal(dv1, dv) and np.array_equal(Ap1, Ap)


def test_coarse_matrix_is_the_galerkin_product_of_the_solves_operator():
    """E = kappa W^T W, from one pass, is Z^T A Z with A as the solves apply it, the wall
    images included; and the coarse step's velocity change is the push of its pressure."""
    f, cs = divergence_solve_of_a_tank()
    assert f.ghosts.src.shape[0] > 0 and 0 < cs.active.sum() < cs.n
    level = CoarseLevel(2)
    level.build(f.all_pos, cs.n, f.grid.radius, cs.nbr, cs.cnt, cs.grad, cs.src, cs.active,
                cs.kappa)
    assert level.overflow == 0 and level.dead == 0
    m, hb1 = level.L.shape
    Z = np.zeros((cs.n, m))
    Z[np.arange(cs.n), level.agg] = cs.active
    exact = Z.T @ operator_columns(f, cs, Z)
    assert np.abs(exact - exact.T).max() < 1e-12 * np.abs(exact).max()
    L = np.zeros((m, m))
    for a in range(m):
        for k in range(hb1):
            if a - k >= 0:
                L[a, a - k] = level.L[a, k]
    np.testing.assert_allclose(L @ L.T, exact, rtol=0, atol=1e-10 * np.abs(exact).max())
    # the coarse step: p = Z E^-1 Z^T r, dp = the push of p
    r = np.random.default_rng(4).normal(size=cs.n)
    p, dp = np.empty(cs.n), np.empty((cs.n, 2))
    rp = level.step(r, cs.kick_scale, p, dp)
    y = np.linalg.solve(exact, Z.T @ r)
    np.testing.assert_allclose(p, Z @ y, rtol=1e-9, atol=1e-12 * np.abs(y).max())
    assert rp == pytest.approx(float(r @ p), rel=1e-9)
    q_all = np.empty(f.all_pos.shape[0])
    with_images(p, cs.n, cs.src, q_all)
    pushed = np.empty((cs.n, 2))
    push(q_all, cs.n, cs.nbr, cs.cnt, cs.grad, cs.kick_scale, pushed, False)
    np.testing.assert_allclose(dp, pushed, rtol=0, atol=1e-10 * np.abs(pushed).max())


def test_deflated_directions_keep_the_residual_orthogonal_to_the_coarse_space():
    """A-DEF2: z = P^T M^-1 r + Q r has Z^T A z = Z^T r (its P^T part makes no coarse
    residual), so once the coarse step has made Z^T r = 0, CG's residuals stay orthogonal to
    the coarse space."""
    f, cs = divergence_solve_of_a_tank()
    level = CoarseLevel(2)
    level.build(f.all_pos, cs.n, f.grid.radius, cs.nbr, cs.cnt, cs.grad, cs.src, cs.active,
                cs.kappa)
    m = level.L.shape[0]
    Z = np.zeros((cs.n, m))
    Z[np.arange(cs.n), level.agg] = cs.active
    z = cs.z.copy()                                    # the one-level z of the solve's r
    dz = np.empty((cs.n, 2))
    q_all = np.empty(f.all_pos.shape[0])
    with_images(z, cs.n, cs.src, q_all)
    push(q_all, cs.n, cs.nbr, cs.cnt, cs.grad, cs.kick_scale, dz, False)
    level.deflate(cs.e, cs.cm, cs.kick_scale, z, dz)
    Az = operator_columns(f, cs, z[:, None])[:, 0]
    Zr = Z.T @ cs.e
    assert np.abs(Zr).max() > 1e-3 * np.abs(Z.T @ np.abs(Az)).max()     # not trivially
    np.testing.assert_allclose(Z.T @ Az, Zr, rtol=0, atol=1e-9 * np.abs(Z.T @ np.abs(Az)).max())


def test_band_cholesky_solves_a_banded_spd_system():
    rng = np.random.default_rng(3)
    m, hb = 40, 5
    full = np.zeros((m, m))
    for a in range(m):
        for b in range(max(0, a - hb), a):
            full[a, b] = full[b, a] = rng.uniform(-1, 1)
    full += np.diag(2 * hb + 1 + rng.uniform(0, 1, m))
    L = np.array([[full[a, a - k] if a - k >= 0 else 0.0 for k in range(hb + 1)]
                  for a in range(m)])
    assert band_cholesky(L) == 0
    b = rng.normal(size=m)
    x = b.copy()
    band_solve(L, x)
    np.testing.assert_allclose(x, np.linalg.solve(full, b), rtol=1e-10, atol=1e-12)


def test_an_aggregate_without_active_particles_gets_no_coarse_value():
    """An empty aggregate is decoupled: a particle that joins the active set there later gets
    nothing from the coarse level (an identity row would add its raw residual, in the wrong
    units)."""
    L = np.array([[4.0, 0.0], [0.0, 0.0], [9.0, 0.0]])      # aggregate 1 has no weight
    assert band_cholesky(L) == 1
    r = np.array([1.0, 5.0, 3.0])
    agg = np.array([0, 1, 2])
    p, dp = np.empty(3), np.empty((3, 2))
    none = np.zeros((3, 1), dtype=np.int64)
    s = coarse_step(r, np.ones(3, dtype=np.int8), agg, none, np.zeros((3, 1, 2)),
                    np.zeros(3, dtype=np.int64), L, 1.0, np.empty(3), p, dp)
    np.testing.assert_allclose(p, [1.0 / 4.0, 0.0, 3.0 / 9.0])
    assert s == pytest.approx(1.0 / 4.0 + 9.0 / 9.0)


def iterations(block, steps=25, dx=0.015, width=0.6):
    sim = Simulation.from_scene("tank", dx=dx, solver="dfsph", width=width, depth=1.0,
                                height=1.3)
    sim.solver.coarse_block = block
    total = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(steps):
            sim.step()
            d = sim.diagnostics()
            total += d["density_iterations"] + d["divergence_iterations"]
    return total / steps, sim


def test_the_coarse_level_cuts_the_iterations_of_a_deep_tank():
    """67 rows: with one-level CG the tank needs several iterations per step for the smooth
    error; with the coarse level (the default) about half as many or fewer, both solves
    counted; the solves still converge (warnings are errors here)."""
    with_coarse, sim = iterations(2)
    without, _ = iterations(0)
    assert sim.solver._coarse.builds > 0
    assert with_coarse < 0.6 * without
    assert sim.diagnostics()["nonconverged_solves_total"] == 0


def test_a_shallow_liquid_at_rest_builds_no_coarse_level():
    """Under COARSE_MIN_ROWS rows one-level CG holds a tank at rest in fewer iterations than the
    coarse level does (docs/dfsph.md, "A liquid at rest"), so it is not built; at 67 rows it
    is (above)."""
    from sph_ros.core.solvers.dfsph.solver import COARSE_MIN_ROWS
    dx = 0.02
    _, sim = iterations(2, steps=10, dx=dx, width=1.0)        # 50 rows
    assert (sim.positions[:, 1].max() - sim.positions[:, 1].min()) / dx + 1 < COARSE_MIN_ROWS
    assert sim.solver._coarse.builds == 0


def test_a_coarse_block_under_two_cells_is_refused_by_name():
    """coarse_push keeps a row of W in four register slots, which holds for aggregates at least
    two cells (2R) wide; a narrower block is refused, naming the block and its range."""
    with pytest.raises(ValueError, match=r"coarse block = 1: .*block >= 2"):
        CoarseLevel(1)
    sim = Simulation.from_scene("tank", dx=0.015, solver="dfsph", width=0.6, depth=1.0,
                                height=1.3)
    sim.solver.coarse_block = 1
    with pytest.raises(ValueError, match="coarse block = 1"):
        for _ in range(5):
            sim.step()
