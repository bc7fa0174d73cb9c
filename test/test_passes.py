"""Each fast pass equals its naive all-pairs twin; pair forces conserve momentum."""
import numpy as np
import pytest

import naive
from sph_ros.core import SimConfig, Simulation


def random_sim(kernel, rng, n=300, W=1.0, H=0.8, gravity=9.81, **kw):
    cfg = SimConfig(dx=0.04, kernel=kernel, gravity=gravity, reference_height=0.5, **kw)
    pos = rng.uniform(0.0, 1.0, (n, 2)) * [W, H]
    vel = rng.normal(0.0, 0.5, (n, 2))
    return Simulation(cfg, pos, (W, H), vel)


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_density_and_pressure_passes_match_naive(kernel):
    rng = np.random.default_rng(5)
    sim = random_sim(kernel, rng)
    cfg, P = sim.config, sim.particles
    images, _, src = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    rho = naive.density(P.pos, images, cfg.mass, sim.fluid.density_kernel, cfg.support, sim.fluid.lattice)
    np.testing.assert_allclose(P.rho, rho, rtol=1e-12)

    acc = np.zeros_like(P.pos)
    p_all = sim.fluid.with_ghosts(P.p, hydrostatic=True)
    sim.fluid.pressure_acceleration(p_all, acc)
    img_p = np.maximum(P.p[src] + cfg.rest_density * cfg.gravity * (P.pos[src, 1] - images[:, 1]), 0.0)
    expect = naive.pressure_acceleration(P.pos, P.rho, P.p, images, P.rho[src], img_p, cfg.mass,
                                         sim.fluid.gradient_kernel, cfg.support)
    np.testing.assert_allclose(acc, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())

    # the same pass with Monaghan's artificial viscosity in the pair term, one alpha for all
    sim.update_config(artificial_viscosity=0.3, artificial_viscosity_max=0.3)
    images, img_vel, src = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    acc = np.zeros_like(P.pos)
    sim.fluid.pressure_acceleration(p_all, acc, artificial_viscosity=True)
    expect = naive.pressure_acceleration(P.pos, P.rho, P.p, images, P.rho[src], img_p, cfg.mass,
                                         sim.fluid.gradient_kernel, cfg.support, P.vel, img_vel,
                                         cfg.h, 0.3, cfg.c0)
    np.testing.assert_allclose(acc, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())

    # and with the laminar viscosity as well, alone and together with the artificial one
    for alpha in (0.0, 0.3):
        sim.update_config(artificial_viscosity=alpha, artificial_viscosity_max=0.3, viscosity=0.05)
        acc = np.zeros_like(P.pos)
        sim.fluid.pressure_acceleration(p_all, acc, artificial_viscosity=True, laminar_viscosity=True)
        expect = naive.pressure_acceleration(P.pos, P.rho, P.p, images, P.rho[src], img_p,
                                             cfg.mass, sim.fluid.gradient_kernel, cfg.support, P.vel,
                                             img_vel, cfg.h, alpha, cfg.c0, nu=0.05)
        np.testing.assert_allclose(acc, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_switched_viscosity_matches_naive(kernel):
    # div v from the density pass, each particle's alpha from it (Morris & Monaghan's switch at
    # its fixed point), and the pair term with alpha_ij = (alpha_i + alpha_j) / 2
    from sph_ros.core.viscosity_switch import SWITCH_SCALE
    rng = np.random.default_rng(11)
    sim = random_sim(kernel, rng, artificial_viscosity=0.05, artificial_viscosity_max=1.0)
    cfg, P, fluid = sim.config, sim.particles, sim.fluid
    images, img_vel, src = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    div = naive.velocity_divergence(P.pos, P.vel, P.rho, images, img_vel, cfg.mass,
                                    fluid.gradient_kernel, cfg.support)
    np.testing.assert_allclose(fluid.divergence, div, rtol=1e-9, atol=1e-9 * np.abs(div).max())
    x = np.maximum(-div * cfg.h / (SWITCH_SCALE * cfg.c0), 0.0)
    alpha = 0.05 + 0.95 * x / (1.0 + x)
    assert (alpha > 0.5).sum() > 10 and (alpha < 0.06).sum() > 10    # both regimes occur
    np.testing.assert_allclose(fluid.alpha[:P.n], alpha, rtol=1e-9)
    assert fluid.alpha_peak == pytest.approx(alpha.max(), rel=1e-12)

    acc = np.zeros_like(P.pos)
    p_all = fluid.with_ghosts(P.p, hydrostatic=True)
    fluid.pressure_acceleration(p_all, acc, artificial_viscosity=True)
    img_p = np.maximum(P.p[src] + cfg.rest_density * cfg.gravity * (P.pos[src, 1] - images[:, 1]), 0.0)
    expect = naive.pressure_acceleration(P.pos, P.rho, P.p, images, P.rho[src], img_p, cfg.mass,
                                         fluid.gradient_kernel, cfg.support, P.vel, img_vel,
                                         cfg.h, np.concatenate([alpha, alpha[src]]), cfg.c0)
    np.testing.assert_allclose(acc, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
@pytest.mark.parametrize("switched", [False, True])
def test_dfsph_density_and_factor_pass_matches_naive(kernel, switched):
    """DFSPH's one pair loop at new positions: rho as the density sum, div v (viscosity switch
    on), the gradient table g_ij = dW/dr (x_i - x_j) / r of the gradient kernel, the factor
    beta_i = 1 / (m_rho m (|sum_j g_ij|^2 + sum_j |g_ij|^2)), and with poly6 density and
    spiky gradients the gradient kernel's own density rho_c = m_rho sum_j W_ij; and the
    compression rate m_rho sum_j (v_i - v_j) . g_ij over the table, the divergence solve's
    starting error."""
    rng = np.random.default_rng(7)
    alpha_max = 1.0 if switched else 0.05
    sim = random_sim(kernel, rng, solver="dfsph", artificial_viscosity=0.05,
                     artificial_viscosity_max=alpha_max)
    cfg, P, fluid = sim.config, sim.particles, sim.fluid
    solver = sim.solver
    images, img_vel, src = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    rho = naive.density(P.pos, images, cfg.mass, fluid.density_kernel, cfg.support,
                        fluid.lattice)
    np.testing.assert_allclose(P.rho, rho, rtol=1e-12)
    if switched:
        div = naive.velocity_divergence(P.pos, P.vel, P.rho, images, img_vel, cfg.mass,
                                        fluid.gradient_kernel, cfg.support)
        np.testing.assert_allclose(fluid.divergence, div, rtol=1e-9, atol=1e-9 * np.abs(div).max())
    else:
        assert fluid.divergence.shape == (0,)
    tables = solver._tables()
    allp = np.vstack([P.pos, images])
    g_sum = np.empty((P.n, 2))
    g2 = np.empty(P.n)
    w_sum = np.empty(P.n)
    for i in range(P.n):
        d = P.pos[i] - allp
        r = np.linalg.norm(d, axis=1)
        m = (r > 0) & (r < cfg.support)
        g = (naive.kernel_dw_array(fluid.gradient_kernel, r[m], cfg.support) / r[m])[:, None] * d[m]
        g_sum[i], g2[i] = g.sum(axis=0), (g * g).sum()
        w_sum[i] = naive.kernel_w_array(fluid.gradient_kernel, r[m], cfg.support).sum()
    cnt = fluid.grid.count
    table_sum = np.array([tables.grad[i, :cnt[i]].astype(np.float64).sum(axis=0)
                          for i in range(P.n)])
    scale = np.abs(g_sum).max() + np.sqrt(g2).max()
    np.testing.assert_allclose(table_sum, g_sum, rtol=0, atol=1e-6 * scale)   # float32 table
    beta = 1.0 / (tables.m_rho * cfg.mass * ((g_sum * g_sum).sum(axis=1) + g2))
    np.testing.assert_allclose(tables.beta, beta, rtol=1e-5)
    w0 = naive.kernel_w_array(fluid.gradient_kernel, 0.0, cfg.support)
    own = fluid.gradient_kernel != fluid.density_kernel
    assert own == (kernel == "poly6_spiky")
    rho_c = tables.m_rho * (w0 + w_sum) if own else rho
    np.testing.assert_allclose(tables.rho_c, rho_c, rtol=1e-12)
    # the compression rate over the table's gradients: the divergence solve's starting error
    vel = fluid.all_vel
    nbr = fluid.grid.nbr
    rate = np.array([tables.m_rho * np.sum((vel[i] - vel[nbr[i, :cnt[i]]])
                                           * tables.grad[i, :cnt[i]].astype(np.float64))
                     for i in range(P.n)])
    np.testing.assert_allclose(solver._rate, rate, rtol=0, atol=1e-12 * np.abs(rate).max())


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_internal_forces_conserve_momentum(kernel):
    # A blob far from the walls, gravity off, every pair term on: the total momentum may change
    # only by round-off, because every pair force is antisymmetric.
    rng = np.random.default_rng(2)
    cfg = SimConfig(dx=0.02, kernel=kernel, gravity=0.0, sound_speed=20.0, artificial_viscosity=0.3,
                    viscosity=1e-3, near_pressure=0.05, clamp_negative_pressure=False)
    pos = rng.uniform(1.7, 2.3, (900, 2))          # randomly packed: strong pressure forces
    vel = rng.normal(0.0, 0.3, (900, 2))
    sim = Simulation(cfg, pos, (4.0, 4.0), vel)
    p0 = cfg.mass * sim.velocities.sum(axis=0)
    sim.advance(0.01)
    assert sim.ghosts.n == 0  # no wall is near: only internal forces acted
    steps = sim.diagnostics()["steps"]
    p1 = cfg.mass * sim.velocities.sum(axis=0)
    # scale: the momentum the forces moved, sum_steps sum_i m |a_i| dt, bounded by m n vmax
    moved = cfg.mass * np.abs(sim.velocities).sum()
    assert steps > 10
    assert np.all(np.abs(p1 - p0) <= 1e-12 * moved * steps)


def _interior_blob(kernel, alpha, n=400, seed=3):
    # a random blob far from every wall, gravity off: only fluid pairs (no wall images)
    rng = np.random.default_rng(seed)
    cfg = SimConfig(dx=0.02, kernel=kernel, gravity=0.0, sound_speed=20.0,
                    artificial_viscosity=alpha, artificial_viscosity_max=alpha)
    pos = rng.uniform(1.8, 2.2, (n, 2))
    vel = rng.normal(0.0, 0.5, (n, 2))
    sim = Simulation(cfg, pos, (4.0, 4.0), vel)
    assert sim.ghosts.n == 0
    return sim


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_pairwise_viscosity_is_monaghans_viscosity_over_a_short_step(kernel):
    # DFSPH's exact pair impulses and the explicit pair term of the pressure pass are the same
    # viscosity: over a step short against the pairs' decay time the velocity change is
    # dt x the explicit acceleration, to first order in alpha c0 h dt / r^2
    sim = _interior_blob(kernel, 0.3)
    fluid, P = sim.fluid, sim.particles
    acc = np.zeros_like(P.pos)
    fluid.pressure_acceleration(np.zeros(fluid.all_pos.shape[0]), acc, artificial_viscosity=True)
    assert np.abs(acc).max() > 1.0                   # the viscosity acts
    for dt in (1e-6, 1e-7):
        vel = P.vel.copy()
        fluid.pairwise_viscosity(vel, dt)
        np.testing.assert_allclose((vel - P.vel) / dt, acc, rtol=0, atol=2e4 * dt * np.abs(acc).max())


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_pairwise_viscosity_conserves_momentum_and_only_removes_energy(kernel):
    # a step 1000 x the explicit viscous limit: the pair impulses are equal and opposite, and
    # each one brings its pair's approach speed toward zero without reversing it
    sim = _interior_blob(kernel, 1.0)
    fluid, P, cfg = sim.fluid, sim.particles, sim.config
    dt = 1000 * cfg.viscous_number * 8.0 * cfg.h / cfg.c0
    vel = P.vel.copy()
    fluid.pairwise_viscosity(vel, dt)
    moved = np.abs(vel - P.vel).sum()
    assert moved > 0.1 * np.abs(P.vel).sum()         # a strong viscosity did act
    np.testing.assert_allclose(vel.sum(axis=0), P.vel.sum(axis=0), rtol=0, atol=1e-12 * moved)
    assert (vel ** 2).sum() < (P.vel ** 2).sum()
    assert np.all(np.isfinite(vel))


def test_pairwise_viscosity_decays_one_pair_exactly_and_never_reverses_it():
    # two particles approaching head-on: the approach speed after dt is u exp(-lam dt), so two
    # steps of dt give what one of 2 dt gives, and no step however long turns it into a recession
    cfg = SimConfig(dx=0.02, gravity=0.0, sound_speed=20.0, artificial_viscosity=1.0,
                    artificial_viscosity_max=1.0)
    pos = np.array([[1.0, 1.0], [1.0 + 0.8 * cfg.dx, 1.0]])
    vel = np.array([[0.5, 0.0], [-0.5, 0.0]])
    sim = Simulation(cfg, pos, (2.0, 2.0), vel)

    def approach(dt, times=1):
        v = sim.particles.vel.copy()
        for _ in range(times):
            sim.fluid.pairwise_viscosity(v, dt)
        assert v.sum(axis=0) == pytest.approx(vel.sum(axis=0), abs=1e-15)
        return v[0, 0] - v[1, 0]

    u0 = vel[0, 0] - vel[1, 0]
    dt = 1e-3
    once = approach(dt) / u0
    assert 0.0 < once < 0.99
    assert approach(2 * dt) / u0 == pytest.approx(once ** 2, rel=1e-12)
    assert approach(dt, times=2) / u0 == pytest.approx(once ** 2, rel=1e-12)
    assert 0.0 < approach(1e3) / u0 < 1e-12            # stopped, not reversed


def test_pairwise_viscosity_blocks_of_one_class_touch_disjoint_particles():
    # The sweep takes blocks of cells in parallel (viscosity_switch.pairwise_viscosity); that
    # is race-free only if every pair it takes from a particle of cell (cx, cy) touches cells
    # cx..cx+reach of row cy and cx-reach..cx+reach of rows cy+1..cy+reach alone (for a wall
    # image: its source's cell), reach = the cells a support spans. Checked on a dam break
    # thrown against the far wall, where images of the floor, the walls and the corners all
    # take part.
    from sph_ros.core.neighbours import FLUID_REACH as reach
    sim = Simulation.from_scene("dam_break", dx=0.04, solver="dfsph")
    sim.advance(0.9)
    fluid, n = sim.fluid, sim.n
    cells, nx = fluid.grid.cell_start, fluid.grid.geometry[3]
    assert cells[-1] == n and nx > 8 * reach
    cell_of = np.repeat(np.arange(cells.size - 1), np.diff(cells))
    cx, cy = cell_of % nx, cell_of // nx
    src, nbr, count = fluid.ghosts.src, fluid.grid.nbr, fluid.grid.count
    allowed = {(dx, 0) for dx in range(reach + 1)} | {
        (dx, dy) for dx in range(-reach, reach + 1) for dy in range(1, reach + 1)}
    taken = images = 0
    steps = set()
    for i in range(n):
        for j in nbr[i, :count[i]]:
            s = j if j < n else src[j - n]
            if (j < n and j <= i) or (j >= n and s < i):
                continue                                  # the sweep takes it from s
            taken += 1
            images += j >= n
            step = (cx[s] - cx[i], cy[s] - cy[i])
            steps.add(step)
            assert step in allowed, (i, j, s, step)
    assert taken > 5 * n and images > 0.1 * n
    # the grid's cells are as fine as the reach says: pairs do reach `reach` cells away
    assert max(dy for _, dy in steps) == reach


def test_viscosity_sweep_from_the_hot_particles_equals_the_full_sweep():
    # DFSPH applies the switch's excess alpha as pair impulses from the particles mark_hot
    # flags (those with an excess and their neighbours, an image counting as its source). Any
    # pair it misses would change the result: at the impact on the far wall, where the excess
    # sits at the wall and its images take part, the flagged sweep must equal the sweep over
    # every particle bit for bit, while flagging only part of the liquid.
    from sph_ros.core.viscosity_switch import mark_hot
    sim = Simulation.from_scene("dam_break", dx=0.04, solver="dfsph")
    fluid, n, cfg = sim.fluid, sim.n, sim.config
    sim.advance(0.8)
    while sim.time < 1.2:                       # the moment of the impact
        sim.advance(0.01)
        excess = np.maximum(fluid.alpha - cfg.artificial_viscosity, 0.0)
        near_wall = sim.positions[:, 0] > sim.container[0] - cfg.support
        if excess[:n][near_wall].max() > 0.5 and (excess[n:] > 0).any():
            break
    assert excess.shape[0] == fluid.all_pos.shape[0]
    assert excess[:n][near_wall].max() > 0.5 and (excess[n:] > 0).any()
    hot = np.empty(n, dtype=np.uint8)
    mark_hot(excess, n, fluid.grid.nbr, fluid.grid.count, fluid.ghosts.src, hot)
    assert 0 < hot.sum() < 0.5 * n
    dt = 2e-3
    every, flagged = sim.particles.vel.copy(), sim.particles.vel.copy()
    fluid.pairwise_viscosity(every, dt, alpha=excess)
    fluid.pairwise_viscosity(flagged, dt, alpha=excess, hot=hot)
    assert np.abs(every - sim.particles.vel).max() > 1e-3     # the excess does act
    np.testing.assert_array_equal(flagged, every)


@pytest.mark.parametrize("kernel", ["poly6_spiky", "wendland_c2"])
def test_continuity_density_rate_matches_naive(kernel):
    # WCSPH's continuity density (density_model "continuity"): the continuity sum and the
    # delta-SPH diffusion with the hydrostatic part taken out, images continued through the
    # wall along rho0 g / c0^2
    from sph_ros.core.continuity import continuity_rate, density_with_images
    rng = np.random.default_rng(11)
    sim = random_sim(kernel, rng, solver="wcsph", density_model="continuity")
    cfg, P, fluid = sim.config, sim.particles, sim.fluid
    P.rho[:] = cfg.rest_density * (1.0 + rng.uniform(-0.01, 0.01, P.n))
    fluid.all_rho[:P.n] = P.rho
    rho_all = density_with_images(fluid, P.rho)
    drho, div = np.empty(P.n), np.empty(P.n)
    diffusion = cfg.density_diffusion * cfg.h * cfg.c0
    k = cfg.rest_density / cfg.c0 ** 2
    continuity_rate[fluid.gradient_kernel, True](
        fluid.all_pos, fluid.all_vel, rho_all, P.n, fluid.grid.nbr, fluid.grid.count, cfg.mass,
        cfg.support, diffusion, k, 0.0, -cfg.gravity, 0.0, 0.0, 0.0, 0.0, drho, div)
    images, img_vel, src = naive.mirror_images(P.pos, P.vel, *sim.container, cfg.support)
    img_rho = P.rho[src] + k * cfg.gravity * (P.pos[src, 1] - images[:, 1])
    expect = naive.continuity_rate(P.pos, P.vel, P.rho, images, img_vel, img_rho, cfg.mass,
                                   fluid.gradient_kernel, cfg.support, diffusion, k,
                                   (0.0, -cfg.gravity))
    np.testing.assert_allclose(drho, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())
    # its div v is the density pass's (for the viscosity switch): sum_j m (v_j - v_i) . grad
    # W_ij / rho_i, with the continuity density as rho_i
    allp, allv = np.vstack([P.pos, images]), np.vstack([P.vel, img_vel])
    d = P.pos[:, None, :] - allp[None, :, :]
    r = np.linalg.norm(d, axis=2)
    dw = naive.kernel_dw_array(fluid.gradient_kernel, r, cfg.support) / np.where(r > 0, r, 1.0)
    dv = allv[None, :, :] - P.vel[:, None, :]
    expect_div = cfg.mass * np.einsum("ijk,ijk->i", dv, d * dw[:, :, None]) / P.rho
    np.testing.assert_allclose(div, expect_div, rtol=1e-9, atol=1e-9 * np.abs(expect_div).max())
