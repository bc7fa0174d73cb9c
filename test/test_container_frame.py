"""The moving container's kinematics, body force, image pressure and wall wrench against
independent references: closed-form ramps, 3-D cross products, the liquid's momentum balance."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sph_ros.core import SimConfig, Simulation
from sph_ros.core.body_force import apply_body_force, pressure_to_images
from sph_ros.core.frame import ContainerFrame
from sph_ros.core.integrate import set_gravity
from sph_ros.core.walls import pressure_to_ghosts


def test_ramp_reaches_the_velocity_at_the_acceleration_and_integrates_the_pose_exactly():
    f = ContainerFrame((0.5, 0.0))
    f.command((3.0, 4.0), 2.0, 10.0, 4.0)            # |dv| = 5 m/s at 10 m/s^2: 0.5 s
    ax, ay = f.acceleration
    assert (ax, ay) == pytest.approx((6.0, 8.0)) and f.angular_acceleration == 4.0
    for _ in range(7):                                # 0.7 s in uneven steps across both ramp ends
        f.advance(0.1)
    # x = v t^2 / (2 t_r) during the ramp, then v (t - t_r / 2)
    assert f.velocity == (3.0, 4.0) and f.angular_velocity == 2.0
    assert f.position[0] - 0.5 == pytest.approx(3.0 * (0.7 - 0.25), rel=1e-12)
    assert f.position[1] == pytest.approx(4.0 * (0.7 - 0.25), rel=1e-12)
    assert f.angle == pytest.approx(2.0 * (0.7 - 0.25), rel=1e-12)    # ramp of 0.5 s too
    assert f.acceleration == (0.0, 0.0) and f.angular_acceleration == 0.0


def _naive_body_force(frame, g, r, v):
    """R^T (g_w - A) - alpha x d - 2 omega x v - omega x (omega x d), with 3-D cross products."""
    c, s = math.cos(frame.angle), math.sin(frame.angle)
    Rt = np.array([[c, s], [-s, c]])
    A = np.array(frame.acceleration)
    w = np.array([0.0, 0.0, frame.angular_velocity])
    al = np.array([0.0, 0.0, frame.angular_acceleration])
    d = np.column_stack([r - np.array(frame.pivot), np.zeros(len(r))])
    v3 = np.column_stack([v, np.zeros(len(v))])
    fict = -np.cross(al, d) - 2.0 * np.cross(w, v3) - np.cross(w, np.cross(w, d))
    return (Rt @ (np.array([0.0, -g]) - A)) + fict[:, :2]


@pytest.mark.parametrize("angle,w,command_w,command_v", [
    (0.3, 0.0, 0.0, (1.0, 0.0)),       # tilted, accelerating: uniform field only
    (-1.2, 1.5, 1.5, (0.0, 0.0)),      # spinning at constant omega
    (2.0, -0.7, 3.0, (-2.0, 1.0)),     # every term
])
def test_body_force_matches_the_rigid_frame_formula(angle, w, command_w, command_v):
    f = ContainerFrame((0.4, 0.1))
    f.place(angle=angle, angular_velocity=w)
    f.command(command_v, command_w, 7.0, 3.0)
    rng = np.random.default_rng(1)
    r, v = rng.uniform(0, 1, (50, 2)), rng.normal(0, 1, (50, 2))
    acc = np.empty((50, 2))
    apply_body_force(f, 9.81, r, v, acc, set_gravity)
    assert np.allclose(acc, _naive_body_force(f, 9.81, r, v), rtol=1e-12, atol=1e-12)


def test_an_inertial_container_is_plain_gravity_and_bit_identical():
    """A container moving at constant velocity is an inertial frame: the liquid's motion in it
    is the one in a container at rest, to the bit (Galilean invariance; the frame pass is not
    even called)."""
    a = Simulation.from_scene("dam_break", dx=0.1)
    b = Simulation.from_scene("dam_break", dx=0.1)
    b.set_container_state(velocity=(3.0, -1.0))
    a.advance(0.1)
    b.advance(0.1)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)
    assert b.container_state.position == pytest.approx((0.5 * 4.0 + 0.3, -0.1), abs=1e-12)


def test_image_pressure_continues_a_linear_body_force_field_exactly():
    """For b = b0 + w^2 r (a spin, no Euler term) the hydrostatic field is
    p = rho0 (b0 . r + w^2 |r|^2 / 2) + p0: the images' pressure is that field at the image."""
    rng = np.random.default_rng(2)
    n, k = 40, 25
    pos = rng.uniform(0, 1, (n, 2))
    src = rng.integers(0, n, k)
    gpos = rng.uniform(-0.5, 1.5, (k, 2))
    rho0, b0, w2 = 1000.0, np.array([0.7, -9.0]), 2.3

    def field(r):
        return rho0 * (r @ b0 + 0.5 * w2 * np.einsum("ij,ij->i", r, r)) + 5e4
    out = np.zeros(n + k)
    pressure_to_images(field(pos), pos, n, src, gpos, rho0, *b0, w2, 0.0, 0.0, w2, False, out)
    assert np.allclose(out[n:], field(gpos), rtol=1e-12)
    # at rest it is walls.pressure_to_ghosts (b = (0, -g))
    ref = np.zeros(n + k)
    p = rng.uniform(0, 1e4, n)
    pressure_to_ghosts(p, pos, n, src, gpos, rho0, 9.81, False, ref)
    pressure_to_images(p, pos, n, src, gpos, rho0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.0, False, out)
    assert np.allclose(out[n:], ref[n:], rtol=1e-13, atol=1e-9)


def _moving_dam_break(solver="wcsph", **kw):
    sim = Simulation.from_scene("dam_break", dx=0.08, solver=solver, **kw)
    sim.set_container_state(angle=0.2, angular_velocity=0.5)
    sim.set_container_motion((1.0, 0.5), -0.5, acceleration=3.0, angular_acceleration=2.0)
    sim.advance(0.15)
    return sim


@pytest.mark.parametrize("extra", [{}, {"viscosity": 0.01}, {"near_pressure": 0.05,
                                                               "kernel": "poly6_spiky"}])
def test_wall_wrench_is_minus_the_liquids_momentum_balance(extra):
    """The wall pair forces are the only forces besides the body force that do not cancel in
    the sum over the liquid: wrench = -sum m (a - b), torque = -sum (r - c) x m (a - b)."""
    sim = _moving_dam_break(**extra)
    P, cfg = sim.particles, sim.config
    b = np.empty_like(P.acc)
    # Coriolis at the velocities the accelerations saw (kick-drift-kick: the half-step ones)
    apply_body_force(sim.frame, cfg.gravity, P.pos, sim.fluid.all_vel[:P.n], b, set_gravity)
    f = cfg.mass * (P.acc - b)
    d = P.pos - np.array(sim.frame.pivot)
    w = sim.wall_wrench()
    scale = cfg.mass * sim.n * cfg.gravity
    assert abs(w["wall_force_x"]) > 0.05 * scale      # the liquid does push on the walls
    assert w["wall_force_x"] == pytest.approx(-f[:, 0].sum(), abs=1e-9 * scale)
    assert w["wall_force_y"] == pytest.approx(-f[:, 1].sum(), abs=1e-9 * scale)
    torque = -(d[:, 0] * f[:, 1] - d[:, 1] * f[:, 0]).sum()
    assert w["wall_torque"] == pytest.approx(torque, abs=1e-9 * scale)
    # the per-wall normal forces: the liquid pushes the walls it touches outward
    assert w["wall_force_left"] > 0.05 * scale and w["wall_force_bottom"] > 0.5 * scale


def test_the_mean_wrench_of_a_step_is_the_impulse_of_the_pair_forces():
    """Kick-drift-kick: a step's wall impulse is dt (F_n + F_n+1) / 2 of the pair forces, which
    is what the momentum-balance meter reports for the step."""
    sim = Simulation.from_scene("dam_break", dx=0.08)
    sim.advance(0.2)
    for _ in range(5):
        f0 = sim.wall_wrench()
        sim.step()
        f1 = sim.wall_wrench()
        d = sim.diagnostics()
        assert d["wall_corrections"] == 0
        for key in ("wall_force_x", "wall_force_y", "wall_torque"):
            assert d[key] == pytest.approx(0.5 * (f0[key] + f1[key]), rel=1e-7, abs=1e-6)


# ---- input validation ---------------------------------------------------------------------------
finite = st.floats(-1e6, 1e6, allow_nan=False)
anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                     st.booleans(), st.none(), st.text(max_size=3))


def _commanded_ok(cfg, v, w, a, al):
    ok_num = all(not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)
                 for x in (*v, w))
    if not ok_num:
        return False
    if math.hypot(*v) > cfg.max_container_speed or abs(w) > cfg.max_container_angular_speed:
        return False
    for x, top in ((a, cfg.max_container_acceleration),
                   (al, cfg.max_container_angular_acceleration)):
        if x is None:
            continue
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) \
                or not 0 < x <= top:
            return False
    return True


@settings(max_examples=300, deadline=None)
@given(vx=st.one_of(finite, anything), vy=finite, w=st.one_of(finite, anything),
       a=st.one_of(st.none(), finite, anything), al=st.one_of(st.none(), finite))
def test_motion_commands_are_accepted_exactly_within_the_bounds(vx, vy, w, a, al):
    sim = _SIM
    before = sim.frame.snapshot()
    expected_ok = _commanded_ok(sim.config, (vx, vy), w, a, al)
    try:
        sim.set_container_motion((vx, vy), w, acceleration=a, angular_acceleration=al)
    except ValueError as err:
        assert not expected_ok, err
        assert sim.frame.snapshot() == before             # nothing changed
        msg = str(err)
        assert "container" in msg and ("SimConfig.max_container" in msg or "finite" in msg)
    else:
        assert expected_ok
        assert sim.frame.commanded_velocity == (float(vx), float(vy))
    sim.frame.restore(before)


_SIM = Simulation.from_scene("tank", dx=0.1, depth=0.4, width=1.0, height=1.0)


@pytest.mark.parametrize("kw,fragment", [
    ({"acceleration": 1e3}, "SimConfig.max_container_acceleration"),
    ({"angular_acceleration": 0.0}, "(0, 100] rad/s^2"),
    ({"velocity": (30.0, 0.0)}, "SimConfig.max_container_speed"),
    ({"velocity": (1.0,)}, "pair"),
    ({"angular_velocity": -25.0}, "[-20, 20] rad/s"),
])
def test_a_bad_command_names_the_bound(kw, fragment):
    with pytest.raises(ValueError) as err:
        _SIM.set_container_motion(**kw)
    assert fragment in str(err.value)


@settings(max_examples=200, deadline=None)
@given(angle=st.one_of(finite, anything), x=st.one_of(finite, anything),
       px=st.floats(-1.0, 2.0, allow_nan=False))
def test_bad_placements_change_nothing(angle, x, px):
    sim = _SIM
    before = sim.frame.snapshot()
    try:
        sim.set_container_state(position=(x, 0.0), angle=angle, pivot=(px, 0.5))
    except ValueError:
        assert sim.frame.snapshot() == before
    else:
        assert math.isfinite(sim.frame.angle) and 0.0 <= px <= 1.0
    sim.frame.restore(before)


def test_max_container_acceleration_is_validated():
    with pytest.raises(ValueError, match=r"SimConfig.max_container_acceleration = -1 .*\(0, 10000\]"):
        SimConfig(max_container_acceleration=-1)


@pytest.mark.parametrize("state", [{}, {"angle": 0.4}, {"angle": -0.2, "angular_velocity": 1.0}])
def test_the_meters_external_force_is_the_sum_of_the_body_force(state):
    """The wrench meter sums the body force in closed form where it is uniform; it must equal
    the body force pass summed particle by particle (and its torque about the pivot)."""
    from sph_ros.core.wall_wrench import force_moments, moments
    sim = Simulation.from_scene("dam_break", dx=0.1)
    sim.set_container_state(**state)
    sim.set_container_motion((1.0, 0.0), 0.0, acceleration=5.0)
    sim.advance(0.02)
    P = sim.particles
    b = np.empty_like(P.acc)
    sim.body_acceleration(b)
    cx, cy = sim.frame.pivot
    expected = force_moments(P.pos, b, cx, cy)
    got = sim.wrench_meter._external_moments(sim, moments(P.pos, P.vel, cx, cy))
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_per_wall_forces_of_a_tank_at_rest():
    """Side walls carry equal and opposite horizontal forces and, at rest, no tangential force;
    the floor carries the rest of the weight; the table adds up to the wrench's total."""
    sim = Simulation.from_scene("tank", dx=0.05, depth=0.5, width=1.0, height=0.8)
    sim.advance(0.3)
    table = sim.wall_forces()
    w = sim.wall_wrench()
    mg = sim.n * sim.config.mass * sim.config.gravity
    left, right, bottom, top = table
    assert left[0] < -0.05 * mg and right[0] == pytest.approx(-left[0], rel=1e-9)
    assert abs(left[1]) < 1e-9 * mg and abs(right[1]) < 1e-9 * mg
    assert bottom[1] < -0.9 * mg and np.all(top == 0.0)
    assert table.sum(axis=0) == pytest.approx([w["wall_force_x"], w["wall_force_y"]], abs=1e-9 * mg)
    assert w["wall_force_left"] == pytest.approx(-left[0]) and w["wall_force_bottom"] == \
        pytest.approx(-bottom[1])
