"""The bodies' input paths: BodySpec refuses any field out of its range with a ValueError naming
the field (hypothesis), a body that does not fit the simulation is refused with the reason,
and a twist command that is malformed, not finite or out of bounds is refused and changes
nothing; a valid one is followed at the bounded acceleration it asks for. Each oracle is
written from the documented rule."""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sph_ros.core import BodySpec, SimConfig, Simulation, TwistProgram, scenes
from sph_ros.core.body_spec import spec_fields

ANY = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 30, 10 ** 30),
                st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e300]),
                st.booleans(), st.none(), st.text(max_size=6))
NUMERIC = [f for f in spec_fields() if "range" in f.metadata]


def allowed(meta, v) -> bool:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    if not math.isfinite(v):
        return False
    lo, hi = meta["range"]
    return lo <= v <= hi and not (meta.get("lo_open") and v <= lo)


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
@settings(max_examples=40, deadline=None)
@given(value=ANY)
def test_numeric_fields_accept_exactly_their_range(f, value):
    kw = {"kind": "free", "velocity": (0.0, 0.0)}
    if f.name in ("max_speed", "max_angular_speed"):
        kw["kind"] = "driven"
    if allowed(f.metadata, value):
        spec = BodySpec(**kw, **{f.name: value})
        assert getattr(spec, f.name) == float(value)
    else:
        with pytest.raises(ValueError, match=f.name):
            BodySpec(**kw, **{f.name: value})


@settings(max_examples=60, deadline=None)
@given(value=st.one_of(ANY, st.lists(ANY, max_size=3), st.tuples(ANY, ANY)))
def test_pairs_and_sizes_take_finite_numbers_only(value):
    def ok_pair(v):
        return (isinstance(v, (tuple, list)) and len(v) == 2
                and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                        and math.isfinite(x) for x in v))
    for name in ("position", "velocity"):
        if ok_pair(value):
            assert getattr(BodySpec(kind="free", **{name: value}), name) == tuple(map(float,
                                                                                     value))
        else:
            with pytest.raises(ValueError, match=name):
                BodySpec(kind="free", **{name: value})
    box_ok = ok_pair(value) and all(0 < x <= 1e4 for x in value)
    if box_ok:
        BodySpec(shape="box", size=value)
    else:
        with pytest.raises(ValueError, match="size"):
            BodySpec(shape="box", size=value)


@pytest.mark.parametrize("changes, field", [
    (dict(name="1abc"), "name"), (dict(name="a b"), "name"), (dict(name=""), "name"),
    (dict(name=3), "name"), (dict(shape="star"), "shape"), (dict(kind="floating"), "kind"),
    (dict(shape="circle", size=(0.1, 0.2)), "size"), (dict(shape="circle", size=-1), "size"),
    (dict(shape="polygon", vertices=[(0, 0), (1, 0)]), "vertices"),
    (dict(shape="polygon", vertices=[(0, 0), (1, 0), (0.2, 0.2), (0, 1)]), "vertices"),
    (dict(kind="driven", velocity=(6.0, 0.0)), "velocity"),
    (dict(kind="driven", angular_velocity=11.0), "angular_velocity")])
def test_bad_descriptions_name_the_field(changes, field):
    with pytest.raises(ValueError, match=field):
        BodySpec(**changes)


def test_from_dict_reads_a_parameters_mapping():
    spec = BodySpec.from_dict({"name": "paddle", "shape": "polygon", "kind": "driven",
                               "vertices": [0, 0, 0.1, 0, 0.1, 0.5, 0, 0.5],
                               "position": [1.0, 0.5]})
    assert spec.vertices == ((0.0, 0.0), (0.1, 0.0), (0.1, 0.5), (0.0, 0.5))
    with pytest.raises(ValueError, match="unknown body field.*colour"):
        BodySpec.from_dict({"name": "b", "colour": "red"})


# ---- a body in a simulation ----------------------------------------------------------------
def tank_with(*specs, dx=0.05, solver="wcsph", depth=0.5):
    cfg = SimConfig(dx=dx, solver=solver, reference_height=depth)
    pos = scenes.outside_bodies(scenes.liquid_block(cfg, 0, 0, 2.0, depth, fit_width=True),
                                specs, scenes.BODY_CLEARANCE * dx)
    return Simulation(cfg, pos, (2.0, 1.2), bodies=specs)


@pytest.mark.parametrize("spec, message", [
    (BodySpec(name="b", size=(0.05, 0.4), position=(1.0, 0.6)), "thick"),
    (BodySpec(name="b", size=(0.3, 0.3), position=(1.9, 0.6)), "outside the container"),
    (BodySpec(name="b", shape="circle", size=(0.2,), position=(1.0, 1.1)),
     "outside the container")])
def test_a_body_that_does_not_fit_is_refused(spec, message):
    with pytest.raises(ValueError, match=message):
        tank_with(spec)


def test_overlaps_duplicates_and_liquid_inside_are_refused():
    a = BodySpec(name="a", size=(0.3, 0.3), position=(0.8, 0.6))
    with pytest.raises(ValueError, match="overlap"):
        tank_with(a, BodySpec(name="b", shape="circle", size=(0.2,), position=(1.1, 0.6)))
    with pytest.raises(ValueError, match="distinct"):
        tank_with(a, BodySpec(name="a", size=(0.2, 0.2), position=(1.5, 0.6)))
    cfg = SimConfig(dx=0.05, reference_height=0.5)
    pos = scenes.liquid_block(cfg, 0, 0, 2.0, 0.5, fit_width=True)
    with pytest.raises(ValueError, match="inside body 'a'"):
        Simulation(cfg, pos, (2.0, 1.2), bodies=[a])


def test_unknown_bodies_and_kinds_that_take_no_twist_are_refused():
    sim = tank_with(BodySpec(name="rock", kind="fixed", size=(0.3, 0.2), position=(1.0, 0.2)))
    with pytest.raises(ValueError, match="unknown body 'x'.*rock"):
        sim.body_state("x")
    with pytest.raises(ValueError, match="fixed: only a driven body"):
        sim.set_body_motion("rock", (0.1, 0.0), 0.0)


BAD_TWISTS = st.one_of(
    st.tuples(st.sampled_from([math.nan, math.inf, -math.inf, "1", None, True]), st.just(0.0),
              st.just(0.0)),
    st.tuples(st.floats(5.01, 1e6), st.just(0.0), st.just(0.0)),             # too fast
    st.tuples(st.just(0.1), st.sampled_from([math.nan, 10.5, -1e3, "x"]), st.just(0.0)),
    st.tuples(st.just(0.1), st.just(0.0), st.sampled_from([0.0, -1.0, 21.0, math.nan])))


@settings(max_examples=40, deadline=None)
@given(bad=BAD_TWISTS)
def test_a_bad_twist_is_refused_and_changes_nothing(bad):
    sim = tank_with(BodySpec(name="p", kind="driven", size=(0.12, 0.5), position=(1.0, 0.5)))
    sim.set_body_motion("p", (0.2, 0.0), 0.5)
    body = sim.fluid.bodies.items[0]
    before = body.motion.snapshot()
    vx, w, acc = bad
    with pytest.raises(ValueError, match="body 'p'"):
        sim.set_body_motion("p", (vx, 0.0), w, acceleration=acc)
    assert body.motion.snapshot() == before
    with pytest.raises(ValueError, match="body 'p'"):
        sim.set_body_motion("p", (0.1, 0.2, 0.3), 0.0)


def test_a_driven_body_follows_its_twist_at_the_bounded_acceleration():
    sim = tank_with(BodySpec(name="p", kind="driven", size=(0.12, 0.5), position=(0.6, 0.5)))
    sim.set_body_motion("p", (0.5, 0.0), 0.0, acceleration=2.0)
    sim.advance(0.1)
    st = sim.body_state("p")
    assert st.velocity == pytest.approx((0.2, 0.0), abs=1e-12)          # 2 m/s^2 x 0.1 s
    assert st.position[0] == pytest.approx(0.6 + 0.5 * 2.0 * 0.01, abs=1e-12)
    sim.advance(0.3)
    assert sim.body_state("p").velocity == pytest.approx((0.5, 0.0), abs=1e-12)
    # a program reverses it; a command ends the program
    sim.set_body_program("p", TwistProgram(((0.0, (-0.3, 0.0), 0.0),), period=0.0))
    sim.advance(0.5)
    assert sim.body_state("p").velocity[0] == pytest.approx(-0.3, abs=1e-12)
    sim.set_body_motion("p", (0.0, 0.0), 0.0)
    sim.advance(0.5)
    assert sim.body_state("p").velocity == (0.0, 0.0)


def test_a_driven_body_stops_at_a_wall():
    sim = tank_with(BodySpec(name="p", kind="driven", size=(0.12, 0.5), position=(1.7, 0.5)))
    sim.set_body_motion("p", (2.0, 0.0), 0.0)
    sim.advance(0.5)
    st = sim.body_state("p")
    assert st.position[0] == pytest.approx(2.0 - 0.06, abs=1e-9) and st.velocity[0] == 0.0


def test_resize_keeps_the_walls_off_the_bodies():
    sim = tank_with(BodySpec(name="rock", kind="fixed", size=(0.3, 0.2), position=(1.5, 0.2)))
    with pytest.warns(UserWarning, match="may not cut through a body"):
        result = sim.resize(1.2, 1.2)
    assert result.width == pytest.approx(1.65 + 0.05)


def test_bodies_added_to_a_scene_take_the_place_of_its_liquid():
    # the tank's liquid within half a spacing of the added body is left out, the rest kept
    # with its velocities; a name the scene's own bodies use is refused
    from sph_ros.core import scenes
    from sph_ros.core.config import SimConfig
    cfg = SimConfig(dx=0.1)
    tank = scenes.build("tank", cfg)
    tank.velocities[:] = np.arange(2 * len(tank.positions)).reshape(-1, 2)
    post = BodySpec(name="post", shape="circle", size=(0.3,), position=(1.0, 0.5))
    added = scenes.with_bodies(tank, [post])
    r = np.hypot(*(tank.positions - (1.0, 0.5)).T)
    keep = r >= 0.3 + 0.5 * 0.1 - 1e-6
    assert keep.sum() < len(keep) and np.array_equal(added.positions, tank.positions[keep])
    assert np.array_equal(added.velocities, tank.velocities[keep])
    assert added.bodies == (post,)
    sim = Simulation.from_scene("tank", dx=0.1, bodies=[post])
    assert sim.bodies == ("post",) and sim.n == keep.sum()
    box = scenes.build("floating_box", cfg)
    with pytest.raises(ValueError, match=r"\['box'\] are taken by the bodies of"):
        scenes.with_bodies(box, [BodySpec(name="box", position=(0.3, 0.3))])
    both = scenes.with_bodies(box, [BodySpec(name="post", position=(0.3, 0.3))])
    assert [b.name for b in both.bodies] == ["box", "post"]
