"""The body coupling passes equal their naive all-pairs twins (test/naive.py), and exchange
momentum exactly: the neighbour list with boundary particles, the density, the pair forces'
reaction on each body, the boundary pressure, DFSPH's stiffness impulse, the pair impulses of
the artificial viscosity, the clamp, and a body out of the liquid's reach, which must change
nothing."""
import numpy as np
import pytest

import naive
from sph_ros.core import BodySpec, SimConfig, Simulation, scenes


def bodies_sim(rng, kernel="wendland_c2", solver="wcsph", n=500, **cfg):
    """Random liquid around a rotated free box and a fixed circle, in a 1.2 x 1.0 m container."""
    cfg = SimConfig(dx=0.04, kernel=kernel, solver=solver, reference_height=0.5, **cfg)
    specs = [BodySpec(name="box", shape="box", kind="free", size=(0.24, 0.12), density=600.0,
                      position=(0.4, 0.45), angle=0.4, velocity=(0.3, -0.2),
                      angular_velocity=1.5),
             BodySpec(name="disc", shape="circle", kind="driven", size=(0.1,),
                      position=(0.85, 0.5), velocity=(-0.2, 0.1), angular_velocity=-2.0)]
    pos = rng.uniform(0.0, 1.0, (n, 2)) * [1.2, 1.0]
    pos = scenes.outside_bodies(pos, specs, 0.3 * cfg.dx)
    vel = rng.normal(0.0, 0.5, pos.shape)
    sim = Simulation(cfg, pos, (1.2, 1.0), vel, bodies=specs)
    sim.set_body_motion("disc", (0.5, 0.0), 1.0)      # a ramp: the driven body accelerates
    return sim


def state(sim):
    """(fluid, liquid arrays, boundary particles' positions, velocities, owner, centres)."""
    f = sim.fluid
    B = f.bodies
    return (f, f.particles, f.all_pos[B.start:], f.all_vel[B.start:], B.owner,
            np.array([b.position for b in B.items]))


def test_boundary_rows_follow_their_bodies():
    sim = bodies_sim(np.random.default_rng(1))
    f, P, bpos, bvel, owner, _ = state(sim)
    B = f.bodies
    poses = np.array([(*b.position, b.angle) for b in B.items])
    twists = np.array([(*b.velocity, b.angular_velocity) for b in B.items])
    pos, vel = naive.rigid_points(B.local, owner, poses, twists)
    np.testing.assert_allclose(bpos, pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(bvel, vel, rtol=0, atol=1e-12)
    # every boundary particle lies inside its body
    for k, b in enumerate(B.items):
        assert np.all(b.shape.signed_distance(b.to_body(bpos[owner == k])) < 0.0)


def test_neighbour_list_holds_exactly_the_boundary_pairs_in_reach():
    sim = bodies_sim(np.random.default_rng(2))
    f, P, bpos, _, _, _ = state(sim)
    B = f.bodies
    radius = f.grid.radius
    d = np.linalg.norm(P.pos[:, None, :] - bpos[None, :, :], axis=2)
    for i in range(P.n):
        listed = {j - B.start for j in f.grid.nbr[i, :f.grid.count[i]] if j >= B.start}
        assert listed == set(np.flatnonzero(d[i] < radius))
    assert set(B.rows) == {i for i in range(P.n) if (d[i] < radius).any()}
    assert len(B.rows) > 20


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_density_counts_the_boundary_particles_as_liquid(kernel):
    sim = bodies_sim(np.random.default_rng(3), kernel)
    f, P, bpos, _, _, _ = state(sim)
    cfg = sim.config
    images, _, _ = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    rho = naive.density(P.pos, np.vstack([images, bpos]), cfg.mass, f.density_kernel,
                        cfg.support, f.lattice)
    np.testing.assert_allclose(P.rho, rho, rtol=1e-12)


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_boundary_pressure_is_adamis_extrapolation(kernel):
    sim = bodies_sim(np.random.default_rng(4), kernel, clamp_negative_pressure=False)
    f, P, bpos, _, owner, centres = state(sim)
    B = f.bodies
    P.p[:] = np.random.default_rng(5).uniform(-200.0, 2000.0, P.n)
    p_all = f.with_ghosts(P.p, hydrostatic=True)
    # each particle's acceleration: the driven disc's ramp (centroid and angular) and, for
    # both bodies, the centripetal -omega^2 r of their rotation (a free body's own
    # acceleration is left out: bodies.Bodies.accelerations)
    accel = np.zeros((B.count, 2))
    disc = B.items[1]
    assert np.hypot(*disc.acceleration) > 1.0 and abs(disc.angular_acceleration) > 1.0
    for k, body in enumerate(B.items):
        rel = bpos - body.position
        w = body.angular_velocity
        a, al = (disc.acceleration, disc.angular_acceleration) if k == 1 else ((0, 0), 0.0)
        accel[owner == k] = (np.asarray(a) + al * np.column_stack([-rel[:, 1], rel[:, 0]])
                             - w * w * rel)[owner == k]
    expect = naive.boundary_pressure(P.pos, P.rho, P.p, bpos, f.density_kernel, sim.config.support,
                                     (0.0, -sim.config.gravity), accel, clamp=False)
    np.testing.assert_allclose(p_all[B.start:], expect, rtol=1e-10, atol=1e-9)
    assert (expect != 0).sum() > 20 and (expect < 0).any()
    # without the hydrostatic continuation (a plain value per particle) the bodies hold none
    assert not f.with_ghosts(P.p)[B.start:].any()


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
@pytest.mark.parametrize("av, nu", [(0.0, 0.0), (0.3, 0.0), (0.3, 0.05)])
def test_body_reaction_is_minus_the_pair_forces(kernel, av, nu):
    sim = bodies_sim(np.random.default_rng(6), kernel, artificial_viscosity=av,
                     artificial_viscosity_max=av, viscosity=nu)
    f, P, bpos, bvel, owner, centres = state(sim)
    B, cfg = f.bodies, sim.config
    P.p[:] = np.random.default_rng(7).uniform(0.0, 3000.0, P.n)
    p_all = f.with_ghosts(P.p, hydrostatic=True)
    B.force[:] = 0.0
    acc = np.zeros((P.n, 2))
    f.pressure_acceleration(p_all, acc, artificial_viscosity=True, laminar_viscosity=True)
    expect = naive.body_reaction(P.pos, P.vel, P.rho, P.p, bpos, bvel, f.all_rho[B.start:],
                                 p_all[B.start:], owner, centres, cfg.mass, f.gradient_kernel,
                                 cfg.support, cfg.h, av, av, cfg.c0, nu)
    scale = np.abs(expect).max()
    np.testing.assert_allclose(B.force, expect, rtol=1e-9, atol=1e-9 * scale)
    assert scale > 1.0
    # Newton's third law: the liquid got exactly what the bodies lost
    acc_without = np.zeros((P.n, 2))
    p_cut = p_all.copy()
    count = f.grid.count.copy()
    for i in range(P.n):                     # the same pass with the boundary pairs left out
        row = f.grid.nbr[i, :count[i]]
        keep = row[row < B.start]
        f.grid.nbr[i, :len(keep)] = keep
        f.grid.count[i] = len(keep)
    f.pressure_acceleration(p_cut, acc_without, artificial_viscosity=True,
                            laminar_viscosity=True)
    f.grid.count[:] = count
    given = cfg.mass * (acc - acc_without).sum(axis=0)
    np.testing.assert_allclose(given, -B.force[:, :2].sum(axis=0), rtol=1e-9,
                               atol=1e-9 * scale)


def test_stiffness_impulse_matches_naive():
    sim = bodies_sim(np.random.default_rng(8), solver="dfsph")
    f, P, bpos, _, owner, centres = state(sim)
    B, cfg = f.bodies, sim.config
    before = np.random.default_rng(9).uniform(0.0, 500.0, P.n)
    after = before + np.random.default_rng(10).uniform(-100.0, 800.0, P.n)
    B.liquid[:] = 0.0
    f.bodies_solve_impulse(after, before, 2e-3)
    expect = naive.stiffness_impulse(P.pos, (after - before) / P.rho ** 2, bpos, owner,
                                     centres, cfg.mass, f.gradient_kernel, cfg.support, 2e-3)
    np.testing.assert_allclose(B.liquid, expect, rtol=1e-10, atol=1e-12)
    assert np.abs(expect).max() > 1e-3


def single_pair(kind="fixed", vx=-1.0, alpha=0.5):
    """One liquid particle moving at vx toward a box's right face, half a spacing off it."""
    cfg = SimConfig(dx=0.04, gravity=0.0, reference_height=0.5, artificial_viscosity=alpha,
                    artificial_viscosity_max=alpha, solver="dfsph")
    box = BodySpec(name="box", shape="box", kind=kind, size=(0.2, 0.2), density=500.0,
                   position=(0.5, 0.5))
    return Simulation(cfg, [(0.62, 0.5)], (1.0, 1.0), [(vx, 0.0)], bodies=[box])


def test_viscous_pair_impulses_are_exact_and_conserve_momentum():
    sim = single_pair()
    f = sim.fluid
    B, P, cfg = f.bodies, f.particles, sim.config
    dt = 0.01
    v0 = P.vel.copy()
    B.liquid[:] = 0.0
    f.pairwise_viscosity(P.vel, dt)
    # the particle's momentum change went to the body, all of it
    np.testing.assert_allclose(cfg.mass * (P.vel - v0).sum(axis=0), -B.liquid[0, :2],
                               rtol=1e-12)
    # each pair took u -> u exp(-lam dt), one after another: the velocity only along the
    # pairs' lines, decayed, never reversed; along x (the approach) it stays negative
    assert -1.0 < P.vel[0, 0] < 0.0 and P.vel[0, 0] > v0[0, 0]
    # a receding particle is left alone
    away = single_pair(vx=+1.0)
    v = away.fluid.particles.vel.copy()
    away.fluid.pairwise_viscosity(away.fluid.particles.vel, dt)
    np.testing.assert_array_equal(away.fluid.particles.vel, v)


@pytest.mark.parametrize("kind", ["fixed", "free"])
def test_clamp_moves_particles_out_and_conserves_momentum(kind):
    sim = single_pair(kind=kind, vx=-2.0)
    f = sim.fluid
    B, P, cfg = f.bodies, f.particles, sim.config
    body = B.items[0]
    P.pos[0] = (0.59, 0.52)            # inside the box, 0.01 m from its right face
    P.vel[0] = (-2.0, 0.3)
    p_before = cfg.mass * P.vel[0].copy()
    B.liquid[:] = 0.0
    B.pending[:] = 0.0
    f.drift(0.0)
    d = body.shape.signed_distance(body.to_body(P.pos))[0]
    assert d == pytest.approx(0.25 * cfg.dx, abs=1e-12)
    assert B.corrections == 1
    np.testing.assert_allclose(P.pos[0, 1], 0.52, atol=1e-12)   # moved along the normal only
    np.testing.assert_allclose(cfg.mass * P.vel[0] + B.liquid[0, :2], p_before, rtol=1e-12)
    if kind == "fixed":
        assert P.vel[0, 0] == pytest.approx(0.0, abs=1e-12) and P.vel[0, 1] == 0.3
    else:
        # inelastic at the pair's reduced mass (the body's at the contact, rotation included):
        # particle and body point leave at one normal speed
        m, M, I = cfg.mass, body.mass, body.inertia
        arm = (P.pos[0] - body.position) @ (0.0, -1.0)      # r x n for n = +x
        k = 1.0 / (1.0 / m + 1.0 / M + arm * arm / I)
        assert P.vel[0, 0] == pytest.approx(-2.0 * (1.0 - k / m), rel=1e-12)
        assert 0.05 < 1.0 - k / m < 0.1        # mostly stopped: the body is 12 x heavier


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_a_body_out_of_reach_changes_nothing_in_the_liquid(solver):
    # the coupling is local: with a fixed body that no liquid particle reaches, every liquid
    # particle follows the same path, bit for bit, as without it
    with_body = Simulation.from_scene("dam_break", dx=0.05, solver=solver, width=4.0)
    far = BodySpec(name="far", shape="box", kind="fixed", size=(0.3, 0.3), position=(3.7, 2.7))
    base = Simulation(with_body.config, with_body.positions, with_body.container)
    with_body = Simulation(with_body.config, with_body.positions, with_body.container,
                           bodies=[far])
    for sim in (base, with_body):
        sim.advance(0.3)
    assert with_body.fluid.bodies.rows.size == 0
    np.testing.assert_array_equal(with_body.positions, base.positions)
    np.testing.assert_array_equal(with_body.velocities, base.velocities)
    np.testing.assert_array_equal(with_body.pressures, base.pressures)
