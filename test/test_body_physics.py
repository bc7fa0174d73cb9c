"""Rigid bodies in the liquid, tested as physics, for both solvers:

- Archimedes: a fixed body submerged in a tank at rest feels rho0 g V upward (2 %) and no
  sideways force (0.5 % of it); a free box of half the liquid's density floats at half its
  height (2 %, or dx/4 at coarse dx: the liquid's surface is known to a particle spacing); one
  of twice the density sinks to the floor and stays;
- momentum: liquid + body momentum changes only by gravity and the walls' forces, to round-off
  for WCSPH (pair forces, clamp and contact impulses all exchange it exactly), and within the
  solver's tolerance for DFSPH once the added-mass correction's booked defect is counted;
- a driven paddle at constant speed through liquid at rest: its reported force opposes its
  motion, grows with speed, and equals the liquid's momentum balance to 1 %;
- no liquid particle ever inside a body in the scenes;
- a free body lighter than the liquid stays stable with DFSPH because of the added-mass
  correction (without it, the same case diverges).
"""
import numpy as np
import pytest

import sph_ros.core.rigid_body as rigid_body
from sph_ros.core import BodySpec, SimConfig, Simulation, SimulationDiverged, scenes

SOLVERS = ["wcsph", "dfsph"]
RHO0, G = 1000.0, 9.81


def tank(specs, dx=0.04, solver="wcsph", width=2.0, depth=1.0, height=1.5, **cfg):
    cfg = SimConfig(dx=dx, solver=solver, reference_height=depth, **cfg)
    pos = scenes.outside_bodies(scenes.liquid_block(cfg, 0, 0, width, depth, fit_width=True),
                                specs, scenes.BODY_CLEARANCE * dx)
    return Simulation(cfg, pos, (width, height), bodies=specs)


# ---- Archimedes -------------------------------------------------------------------------
SUBMERGED = {"box": (BodySpec(name="b", size=(0.4, 0.2), position=(1.0, 0.5)), 0.08),
             "circle": (BodySpec(name="b", shape="circle", size=(0.2,), position=(1.0, 0.5)),
                        np.pi * 0.2 ** 2)}


def sloshing_period(width, depth):
    """The first sloshing mode's period of a tank: omega^2 = g k tanh(k depth), k = pi / W."""
    k = np.pi / width
    return 2.0 * np.pi / np.sqrt(G * k * np.tanh(k * depth))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("shape", sorted(SUBMERGED))
def test_a_submerged_fixed_body_feels_its_buoyancy(solver, shape):
    spec, area = SUBMERGED[shape]
    sim = tank([spec], solver=solver)
    # the liquid settles around the body; body_wrench is the mean over the second call, which
    # spans two periods of the tank's first sloshing mode (the start leaves it ringing, WCSPH
    # more: its rows, pre-compressed for hydrostatic pressure, sit up to 0.05 dx off the
    # body's, and the liquid closes the gap it left around the body)
    sim.advance(1.5)
    sim.advance(2.0 * sloshing_period(2.0, 1.0))
    fx, fy, _ = sim.body_wrench("b")
    buoyancy = RHO0 * G * area
    assert fy == pytest.approx(buoyancy, rel=0.02)
    assert abs(fx) < 0.005 * buoyancy


def volume_draft(sim, height, width=2.0):
    """The box's draft below the surface that the liquid's rest area and the box's submerged
    part fill (the SPH free surface itself is known only to a spacing)."""
    b = sim.fluid.bodies.items[0]
    area = sim.n * sim.config.dx ** 2
    bottom = b.position[1] - 0.5 * height
    box_width = b.spec.size[0]
    return (area - width * bottom) / (width - box_width)


@pytest.mark.parametrize("solver, dx", [("wcsph", 0.04), ("dfsph", 0.04), ("dfsph", 0.02)])
def test_a_box_of_half_the_density_floats_at_half_its_height(solver, dx):
    sim = Simulation.from_scene("floating_box", dx=dx, solver=solver, density_ratio=0.5)
    h = sim.body_spec("box").size[1]
    sim.advance(1.0)
    drafts = []
    for _ in range(40):                     # the heave's mean over 2 s
        sim.advance(0.05)
        drafts.append(volume_draft(sim, h))
    tolerance = max(0.02 * 0.5 * h, dx / 4)
    assert np.mean(drafts) == pytest.approx(0.5 * h, abs=tolerance)
    assert abs(sim.body_state("box").angle) < 0.05


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_box_of_twice_the_density_sinks_to_the_floor_and_stays(solver):
    sim = Simulation.from_scene("floating_box", dx=0.04, solver=solver, density_ratio=2.0)
    h = sim.body_spec("box").size[1]
    gap = rigid_body.CONTACT_GAP * 0.04
    sim.advance(1.5)
    for _ in range(10):
        sim.advance(0.1)
        st = sim.body_state("box")
        assert st.position[1] - 0.5 * h == pytest.approx(gap, abs=1e-3)
        assert np.hypot(*st.velocity) < 0.02 and abs(st.angle) < 0.01


# ---- momentum ------------------------------------------------------------------------------
def blob_with(spec, solver, dx=0.04, sound_speed=30.0):
    """Liquid at rest in zero gravity, far from every wall, around a body."""
    cfg = SimConfig(dx=dx, solver=solver, gravity=0.0, reference_height=1.0,
                    sound_speed=sound_speed)
    pos = scenes.outside_bodies(scenes.liquid_block(cfg, 0.6, 0.9, 2.0, 1.2, precompress=False),
                                [spec], scenes.BODY_CLEARANCE * dx)
    return Simulation(cfg, pos, (3.5, 3.0), bodies=[spec])


def momentum(sim):
    b = sim.fluid.bodies.items[0]
    p = sim.config.mass * sim.particles.vel.sum(axis=0)
    return p + (b.mass * b.velocity if b.kind == "free" else 0.0)


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_free_body_and_the_liquid_keep_their_momentum(solver):
    spec = BodySpec(name="b", kind="free", size=(0.3, 0.2), density=500.0, position=(1.6, 1.5),
                    velocity=(0.5, 0.2), angular_velocity=1.0)
    sim = blob_with(spec, solver)
    b = sim.fluid.bodies.items[0]
    p0 = momentum(sim)
    start = b.mass * np.hypot(*b.velocity)
    sim.advance(0.4)
    assert sim.ghosts.n == 0                            # no wall reached
    exchanged = b.mass * np.hypot(*(b.velocity - spec.velocity))
    assert exchanged > 0.3 * start                      # the liquid slowed the body down
    dp = momentum(sim) - p0
    if solver == "wcsph":
        assert np.abs(dp).max() < 1e-12 * start
    else:
        # the added-mass correction's defect is booked; the rest is the solves' bookkeeping
        defect = sim.fluid.bodies.defect[0, :2]
        assert np.abs(dp - defect).max() < sim.config.density_tolerance * exchanged
        assert np.abs(defect).max() < 0.05 * exchanged


def test_in_a_tank_momentum_changes_by_gravity_and_the_walls_alone():
    # WCSPH (kick-drift-kick): the walls' impulse over a step is the trapezoid of the images'
    # pair forces (wall_wrench) at its ends; nothing else acts on liquid + body
    spec = BodySpec(name="b", kind="free", size=(0.3, 0.2), density=600.0, position=(1.0, 0.95))
    sim = tank([spec], depth=1.0, height=1.5)
    b = sim.fluid.bodies.items[0]
    sim.advance(0.05)
    p0 = momentum(sim)
    weight = (sim.n * sim.config.mass + b.mass) * G
    walls = metered = np.zeros(2)
    f0 = -np.array(sim.fluid.wall_forces().sum(axis=0))   # the walls' force on the liquid
    elapsed = 0.0
    clamps = sim.diagnostics()["wall_corrections"]
    for _ in range(300):
        dt = sim.step()
        f1 = -np.array(sim.fluid.wall_forces().sum(axis=0))
        walls = walls + 0.5 * dt * (f0 + f1)
        f0 = f1
        elapsed += dt
        metered = metered + dt * np.array(sim.mean_wall_wrench[:2])   # the liquid's on them
    assert sim.diagnostics()["wall_corrections"] == clamps and not sim.fluid.bodies.contact.any()
    expect = walls + np.array([0.0, -weight * elapsed])
    dp = momentum(sim) - p0
    assert np.abs(expect).max() > 100.0 * elapsed       # the floor holds up tonnes
    np.testing.assert_allclose(dp, expect, rtol=0, atol=1e-9 * weight * elapsed)
    # the container's wall wrench (the liquid's momentum balance, less what went to the body)
    # is the images' pair forces
    np.testing.assert_allclose(metered, -walls, rtol=0, atol=1e-9 * weight * elapsed)


# ---- a driven paddle -------------------------------------------------------------------
def paddle_force(sim, speed, duration=0.3):
    """Mean reported force on the paddle, and the liquid's mean momentum change, over
    `duration` at constant speed (after the ramp)."""
    sim.advance(0.05)
    sim.set_body_motion("p", (speed, 0.0), 0.0)
    sim.advance(0.1)
    m = sim.config.mass
    p0 = m * sim.particles.vel.sum(axis=0)
    sim.advance(duration)
    assert sim.body_state("p").velocity == (speed, 0.0)
    return np.array(sim.body_wrench("p")[:2]), (m * sim.particles.vel.sum(axis=0) - p0) / duration


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_paddle_feels_the_drag_the_liquid_takes_from_it(solver):
    forces = []
    for speed in (0.25, 0.5, 1.0):
        spec = BodySpec(name="p", kind="driven", size=(0.08, 0.5), position=(1.0, 1.5),
                        max_acceleration=50.0)
        force, liquid = paddle_force(blob_with(spec, solver), speed)
        assert force[0] < 0.0                               # against the motion
        assert force[0] == pytest.approx(-liquid[0], rel=0.01)
        forces.append(-force[0])
    assert forces[0] < forces[1] < forces[2]


def test_a_paddle_in_a_tank_balances_the_liquid_with_the_walls():
    spec = BodySpec(name="p", kind="driven", size=(0.08, 0.6), position=(1.0, 0.4),
                    max_acceleration=50.0)
    sim = tank([spec], width=4.0, depth=0.5, height=1.0)
    sim.advance(0.05)
    sim.set_body_motion("p", (0.5, 0.0), 0.0)
    sim.advance(0.1)
    m = sim.config.mass
    p0 = m * sim.particles.vel.sum(axis=0)
    paddle = walls = np.zeros(2)
    f0 = -np.array(sim.fluid.wall_forces().sum(axis=0))
    for _ in range(300):
        dt = sim.step()
        f1 = -np.array(sim.fluid.wall_forces().sum(axis=0))
        walls = walls + 0.5 * dt * (f0 + f1)
        f0 = f1
        paddle = paddle + dt * np.array(sim.body_wrench("p")[:2])
    dp = m * sim.particles.vel.sum(axis=0) - p0
    # horizontally the liquid gained what the walls and the paddle gave it
    assert paddle[0] < 0.0
    assert -paddle[0] == pytest.approx(dp[0] - walls[0], rel=0.01)


# ---- no particle inside a body ---------------------------------------------------------
def box_distance(points, body):
    """Signed distance of points from a box body (its own frame: |x| <= w/2, |y| <= h/2)."""
    w, h = body.spec.size
    q = np.abs(body.to_body(points)) - (0.5 * w, 0.5 * h)
    outside = np.hypot(np.maximum(q[:, 0], 0.0), np.maximum(q[:, 1], 0.0))
    return outside + np.minimum(np.maximum(q[:, 0], q[:, 1]), 0.0)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("scene, duration", [("floating_box", 0.5), ("paddle", 1.0),
                                             ("dam_break_obstacle", 1.0)])
def test_no_particle_is_ever_inside_a_body(solver, scene, duration):
    sim = Simulation.from_scene(scene, dx=0.04, solver=solver)
    body = sim.fluid.bodies.items[0]
    inset = 0.25 * sim.config.dx
    closest = np.inf
    while sim.time < duration:
        sim.step()
        closest = min(closest, float(box_distance(sim.particles.pos, body).min()))
        assert closest >= inset * (1.0 - 1e-9)
    assert closest < sim.config.dx           # the liquid did reach the body


# ---- added mass -----------------------------------------------------------------------
def pushed_down(density, factor, monkeypatch):
    """A light box released 0.55 m under the surface of a tank (DFSPH)."""
    monkeypatch.setattr(rigid_body, "ADDED_MASS_FACTOR", factor)
    spec = BodySpec(name="b", kind="free", size=(0.3, 0.2), density=density, position=(1.0, 0.45))
    return tank([spec], solver="dfsph")


def test_a_light_body_rises_stably_with_the_added_mass_correction(monkeypatch):
    sim = pushed_down(200.0, rigid_body.ADDED_MASS_FACTOR, monkeypatch)
    speeds = []
    for _ in range(6):
        sim.advance(0.1)
        speeds.append(np.hypot(*sim.body_state("b").velocity))
    assert sim.body_state("b").position[1] > 0.7 and max(speeds) < 1.5
    assert sim.diagnostics()["max_speed"] < 2.0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")     # the solves fail to converge first
def test_without_the_correction_the_same_body_diverges(monkeypatch):
    # the explicit update multiplies an error in the body's increment by -m_a / M each step:
    # for this box of 0.2 rho0, m_a / M is about 5 (rigid_body.py)
    sim = pushed_down(200.0, 0.0, monkeypatch)
    with pytest.raises(SimulationDiverged):
        sim.advance(0.6)
