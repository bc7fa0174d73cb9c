"""Property-based tests of every input path (hypothesis): Simulation.resize, SimConfig,
Simulation.update_config, the container_size message check and the node's parameter
validation get arbitrary values (NaN, +-inf, subnormals, huge, negative, bools, wrong types).
Valid input is accepted; invalid input raises ValueError (or is refused) naming the field, and
a refusal changes nothing. Each oracle below is written from the documented rule, not from
the code under test."""
import dataclasses
import math
import sys
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

from sph_ros.core import ContainerClampWarning, SimConfig, Simulation
from sph_ros.core.simulation import REBUILD_FIELDS

FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])

SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -5e-324,
                           sys.float_info.min, sys.float_info.max, -sys.float_info.max, 1e-300,
                           1e300])
FLOATS = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
NUMBERS = st.one_of(FLOATS, SPECIAL, st.integers(min_value=-10 ** 30, max_value=10 ** 30),
                    st.floats(min_value=-10.0, max_value=200.0))
WRONG_TYPES = st.one_of(st.booleans(), st.none(), st.text(max_size=8),
                        st.lists(st.floats(), max_size=2), st.just(b"1.0"))
ANY = st.one_of(NUMBERS, WRONG_TYPES)


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# ---- SimConfig ---------------------------------------------------------------------------------
FIELDS = {f.name: f for f in dataclasses.fields(SimConfig)}
NUMERIC = sorted(n for n, f in FIELDS.items() if "range" in f.metadata)
CHOICE = sorted(n for n, f in FIELDS.items() if "choices" in f.metadata)
FLAGS = sorted(n for n, f in FIELDS.items() if f.metadata.get("bool"))


def allowed_number(name, v) -> bool:
    md = FIELDS[name].metadata
    if not is_number(v):
        return False
    lo, hi = md["range"]
    if md.get("integer") and (not math.isfinite(v) or int(v) != v):
        return False
    v = float(v) if abs(v) < 1e308 else math.inf
    if not math.isfinite(v) or v > hi or v < lo:
        return False
    return not (md.get("lo_open") and v <= lo)


@pytest.mark.parametrize("name", NUMERIC)
@settings(max_examples=40, deadline=None)
@given(value=ANY)
def test_simconfig_numbers_accept_exactly_their_range(name, value):
    lo, hi = FIELDS[name].metadata["range"]
    values = [value, lo, hi, 0.5 * (lo + hi)]
    for v in values:
        if allowed_number(name, v):
            assert getattr(SimConfig(**{name: v}), name) == v
        else:
            with pytest.raises(ValueError, match=rf"SimConfig\.{name} = "):
                SimConfig(**{name: v})


@pytest.mark.parametrize("name", CHOICE + FLAGS)
@settings(max_examples=25, deadline=None)
@given(value=st.one_of(ANY, st.sampled_from(["wcsph", "dfsph", "tait", "linear", "kdk",
                                             "euler", "wendland_c2", "poly6_spiky", "WCSPH",
                                             "tait ", True, False, 1, 0])))
def test_simconfig_choices_and_flags_accept_exactly_their_values(name, value):
    md = FIELDS[name].metadata
    ok = (value in md["choices"] and isinstance(value, str)) if "choices" in md else \
        isinstance(value, bool)
    if ok:
        assert getattr(SimConfig(**{name: value}), name) == value
    else:
        with pytest.raises(ValueError, match=rf"SimConfig\.{name} = "):
            SimConfig(**{name: value})


# ---- Simulation.resize and update_config ------------------------------------------------------
@pytest.fixture(scope="module")
def sim():
    return Simulation.from_scene("tank", dx=0.1)


SIDES = st.one_of(NUMBERS, WRONG_TYPES, st.floats(min_value=0.05, max_value=120.0))


@FAST
@given(width=SIDES, height=SIDES)
def test_resize_accepts_valid_sizes_and_refuses_the_rest_unchanged(sim, width, height):
    sim.resize(2.0, 1.5)
    before = sim.container_target
    max_side = sim.config.max_container_size
    valid = all(is_number(v) and math.isfinite(v) and 0 < v <= max_side
                for v in (width, height))
    if valid:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = sim.resize(width, height)
        assert sim.container_target == (r.width, r.height)
        # clamped only up (to hold the liquid, and to the minimum side), and it says so
        if r.clamped is None:
            assert (r.width, r.height) == (float(width), float(height))
            assert not caught
        else:
            assert any(issubclass(w.category, ContainerClampWarning) for w in caught)
            assert r.width * r.height >= sim.config.min_fill_ratio * sim.n * sim.dx ** 2 * (
                1 - 1e-12)
            assert min(r.width, r.height) >= sim.min_side * (1 - 1e-12)
        assert r.width <= max_side and r.height <= max_side
    else:
        bad = "width" if not (is_number(width) and math.isfinite(width)
                              and 0 < width <= max_side) else "height"
        with pytest.raises(ValueError, match=f"container {bad}"):
            sim.resize(width, height)
        assert sim.container_target == before



@pytest.fixture(scope="module")
def capped():
    return Simulation.from_scene("tank", dx=0.1, max_container_size=2.5)


@FAST
@given(width=st.floats(min_value=1e-6, max_value=2.5), height=st.floats(min_value=1e-6,
                                                                         max_value=2.5))
def test_a_size_clamped_under_a_low_max_side_still_holds_the_liquid(capped, width, height):
    # the area clamp scales both sides; a side it takes over max_container_size comes back
    # to it, and the other side must grow to keep the area
    r = capped.resize(width, height)
    assert r.width * r.height >= capped.config.min_fill_ratio * capped.n * capped.dx ** 2 * (
        1 - 1e-12)
    for side in (r.width, r.height):
        assert capped.min_side * (1 - 1e-12) <= side <= 2.5


SIZES = st.floats(min_value=0.3, max_value=10.0)


@FAST
@given(start=st.tuples(SIZES, SIZES), target=st.tuples(SIZES, SIZES),
       speed=st.floats(min_value=1e-3, max_value=50.0))
@example(start=(2.0, 1.5), target=(7.333, 0.3), speed=2.0)
def test_walls_on_their_way_never_hold_less_area_than_both_ends(start, target, speed):
    # one wall out, the other in: each at wall_speed on its own, 4 x 3 m to 7.33 x 0.3 m
    # went through 3.2 x 0.3 m, half the area of either end
    from sph_ros.core.walls import Container
    box = Container(*start, wall_speed=speed)
    box.target = target
    least = min(start[0] * start[1], target[0] * target[1])
    dt = 0.05 * max(abs(target[0] - start[0]), abs(target[1] - start[1]), 1e-3) / speed
    for _ in range(40):
        box.advance(dt)
        W, H = box.size
        assert W * H >= least * (1 - 1e-9)
        assert max(abs(v) for v in box.velocity) <= speed * (1 + 1e-9)
    assert box.size == target

@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_a_vanishing_speed_of_sound_leaves_every_alpha_finite(solver):
    # sound_speed = 5e-324 is a valid value; the viscosity switch divides by a fraction of c0,
    # which underflows to zero there: alpha must come out at alpha_max, not NaN or an exception
    sim = Simulation.from_scene("dam_break", dx=0.1, solver=solver)
    sim.advance(0.02)
    sim.update_config(sound_speed=5e-324)
    # a compressed particle: DFSPH's switch reads only compression beyond its solve's noise
    div = np.zeros(sim.n)
    div[0] = -1.0
    sim.fluid.set_divergence(div)
    assert np.all(np.isfinite(sim.fluid.alpha))
    assert sim.fluid.alpha[0] == pytest.approx(sim.config.artificial_viscosity_max)
    assert sim.fluid.alpha_peak == pytest.approx(sim.config.artificial_viscosity_max)
    assert 0.0 < sim.solver.max_dt() <= sim.config.dt_max


LIVE = sorted(n for n in NUMERIC if n not in REBUILD_FIELDS)


@pytest.mark.parametrize("name", LIVE)
@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=ANY)
def test_update_config_applies_valid_values_and_refuses_the_rest_unchanged(sim, name, value):
    before = sim.config
    if allowed_number(name, value):
        sim.update_config(**{name: value})
        assert getattr(sim.config, name) == value
        assert dataclasses.replace(sim.config, **{name: getattr(before, name)}) == before
        sim.update_config(**{name: getattr(before, name)})
    else:
        with pytest.raises(ValueError, match=rf"SimConfig\.{name} = "):
            sim.update_config(**{name: value})
        assert sim.config is before


@pytest.mark.parametrize("name", sorted(REBUILD_FIELDS))
def test_update_config_refuses_rebuild_fields_unchanged(sim, name):
    before = sim.config
    with pytest.raises(ValueError, match=name):
        sim.update_config(**{name: getattr(before, name)})
    assert sim.config is before


# ---- the node's input checks (bridge) -------------------------------------------------------------
rclpy = pytest.importorskip("rclpy")   # the ros extra; CI installs it
from geometry_msgs.msg import Vector3  # noqa: E402

from sph_ros.bridge.container import check_size_message  # noqa: E402
from sph_ros.bridge.parameters import SPECS  # noqa: E402

MSG_FLOATS = st.one_of(FLOATS, SPECIAL, st.floats(min_value=-1.0, max_value=150.0))


@pytest.mark.ros
@settings(max_examples=150, deadline=None)
@given(x=MSG_FLOATS, y=MSG_FLOATS, z=MSG_FLOATS)
def test_container_size_message_check(x, y, z):
    max_side = 100.0
    msg = Vector3(x=x, y=y, z=z)
    ok = [math.isfinite(v) and 0.0 < v <= max_side for v in (x, y)]
    if all(ok):
        assert check_size_message(msg, max_side) == (x, y)     # z is ignored
    else:
        with pytest.raises(ValueError, match="width" if not ok[0] else "height"):
            check_size_message(msg, max_side)


NODE_NUMERIC = sorted(n for n, s in SPECS.items()
                      if s.range is not None and not isinstance(s.default, bool))


@pytest.mark.ros
@pytest.mark.parametrize("name", NODE_NUMERIC)
@settings(max_examples=25, deadline=None)
@given(value=st.one_of(MSG_FLOATS, st.integers(min_value=-10 ** 6, max_value=10 ** 6)))
def test_parameter_validation_accepts_exactly_the_declared_range(name, value):
    # the callback's rule (rclpy has already checked the type): a number in the declared
    # range, the open bound excluded, integers for integer parameters
    spec = SPECS[name]
    if spec.integer:
        value = int(value) if isinstance(value, int) else value
        if not isinstance(value, int):
            return          # rclpy refuses a double for an integer parameter before the callback
    lo, hi = spec.range
    v = float(value)
    ok = math.isfinite(v) and lo <= v <= hi and not (spec.lo_open and v <= lo)
    reason = spec.check(value)
    if ok:
        assert reason is None
    else:
        assert reason is not None and name in reason


@pytest.mark.ros
def test_node_parameter_callback_accepts_valid_and_refuses_the_rest_unchanged(ros_domain_id):
    # the real path: rclpy's descriptor checks (type, read-only, closed range), then the node's
    # callback (open bounds, choices, the core's rules); a refusal leaves the parameter and the
    # simulation as they were
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions
    from sph_ros.node import SphSim

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    node = SphSim(context=context, parameter_overrides=[Parameter("scene", value="tank"),
                                                        Parameter("dx", value=0.1)])
    try:
        names = ["gravity", "cfl_number", "real_time_factor", "max_iterations", "solver",
                 "divergence_horizon"]

        @settings(max_examples=40, deadline=None)
        @given(name=st.sampled_from(names), value=st.one_of(
            MSG_FLOATS, st.integers(min_value=-10 ** 4, max_value=10 ** 4), st.booleans(),
            st.sampled_from(["wcsph", "dfsph", "bogus", ""])))
        def check(name, value):
            spec = SPECS[name]
            before, config = node.get_parameter(name).value, node.sim.config
            (result,) = node.set_parameters([Parameter(name, value=value)])
            if spec.choices is not None:
                ok = isinstance(value, str) and value in spec.choices
            elif isinstance(spec.default, bool):
                ok = isinstance(value, bool)
            elif spec.integer:
                ok = isinstance(value, int) and not isinstance(value, bool) and \
                    spec.range[0] <= value <= spec.range[1]
            else:
                lo, hi = spec.range
                ok = isinstance(value, float) and math.isfinite(value) and lo <= value <= hi \
                    and not (spec.lo_open and value <= lo)
            assert result.successful == ok, (name, value, result.reason)
            if ok:
                assert node.get_parameter(name).value == value
                node.set_parameters([Parameter(name, value=before)])
            else:
                assert result.reason
                assert node.get_parameter(name).value == before
                assert node.sim.config is config

        check()
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
