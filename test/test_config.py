"""A wrong configuration names the field and its allowed range."""
import math

import numpy as np
import pytest

from sph_ros.core import SimConfig, Simulation
from sph_ros.core.config import describe_range, field_spec


@pytest.mark.parametrize("field,value,fragment", [
    ("dx", -0.01, "SimConfig.dx = -0.01 is not allowed: must be a number in [0.001, 0.5] m"),
    ("dx", math.nan, "SimConfig.dx"),
    ("gravity", 1e6, "[0, 1000] m/s^2"),
    ("solver", "sph", "one of 'wcsph', 'dfsph'"),
    ("kernel", "gauss", "'poly6_spiky', 'wendland_c2'"),
    ("cfl_number", 0.0, "[1e-06, 2]"),
    ("max_container_speed", 0.0, "(0, 1000] m/s"),
    ("max_iterations", 2.5, "an integer"),
    ("clamp_negative_pressure", 1, "true or false"),
    ("viscosity", "0.1", "SimConfig.viscosity"),
])
def test_bad_value_names_field_and_range(field, value, fragment):
    with pytest.raises(ValueError) as err:
        SimConfig(**{field: value})
    assert fragment in str(err.value)


def test_every_field_documents_its_range():
    import dataclasses
    for f in dataclasses.fields(SimConfig):
        assert f.metadata["doc"]
        assert describe_range(f)


def test_unknown_names_are_errors():
    with pytest.raises(ValueError, match="unknown parameter.*colum_width.*column_width"):
        Simulation.from_scene("dam_break", colum_width=1.0)
    with pytest.raises(ValueError, match="unknown scene 'dambreak'"):
        Simulation.from_scene("dambreak")
    with pytest.raises(ValueError, match="unknown SimConfig field"):
        SimConfig().replace(dxx=1)
    with pytest.raises(ValueError, match="scene 'tank' parameter depth = -1"):
        Simulation.from_scene("tank", depth=-1)


def test_live_changes_are_validated_and_rebuild_fields_refused():
    sim = Simulation.from_scene("tank", dx=0.05)
    cfg = sim.config
    with pytest.raises(ValueError, match="viscosity"):
        sim.update_config(viscosity=-1.0)
    with pytest.raises(ValueError, match="rebuild"):
        sim.update_config(dx=0.01)
    assert sim.config is cfg
    sim.update_config(viscosity=1e-3, wall_speed=0.5)
    assert sim.config.viscosity == 1e-3 and sim.walls.wall_speed == 0.5


def test_derived_constants():
    cfg = SimConfig(dx=0.02, reference_height=2.0)
    assert cfg.h == pytest.approx(0.03) and cfg.support == pytest.approx(0.06)
    assert cfg.mass == pytest.approx(0.4)
    assert cfg.c0 == pytest.approx(10 * math.sqrt(2 * 9.81 * 2.0))
    assert field_spec("dx").metadata["unit"] == "m"


def test_one_finite_number_check_for_every_input_path():
    from sph_ros.core.validation import is_finite_number
    assert all(is_finite_number(v) for v in (0, -3, 2.5, np.float64(1.0), np.int32(4)))
    assert not any(is_finite_number(v) for v in (True, np.bool_(False), math.nan, math.inf,
                                                 -math.inf, "1", None, [1.0]))
    # the same rule where it is used: a bool is not a duration, a size or a scene length
    sim = Simulation.from_scene("tank", dx=0.1)
    for call in (lambda: sim.advance(True), lambda: sim.resize(True, 1.0),
                 lambda: Simulation.from_scene("tank", dx=0.1, depth=True)):
        with pytest.raises(ValueError):
            call()


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_a_container_too_narrow_for_its_walls_or_too_large_is_refused(solver):
    # under two neighbour-list radii a particle near both walls of one axis gets an image
    # across one of them only: a tank 0.15 m wide at dx = 0.05 m ran into its right wall
    with pytest.raises(ValueError, match=r"container 0\.15 x 1\.5 m is not allowed: each side"):
        Simulation.from_scene("tank", dx=0.05, width=0.15, solver=solver)
    with pytest.raises(ValueError, match="max_container_size"):
        Simulation.from_scene("dam_break", dx=0.05, max_container_size=3.5, solver=solver)
    sim = Simulation.from_scene("tank", dx=0.05, width=0.35, solver=solver)
    assert sim.container[0] == 0.35 >= sim.min_side


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
@pytest.mark.parametrize("field", ["cfl_number", "force_number", "viscous_number"])
def test_a_step_factor_at_its_lowest_allowed_value_still_steps(solver, field):
    # a subnormal factor made dt 0: a division by zero (WCSPH) or 'non-finite velocities'
    lo, _ = field_spec(field).metadata["range"]
    sim = Simulation.from_scene("tank", dx=0.1, solver=solver, viscosity=0.1, **{field: lo})
    sim.step()
    assert 0.0 < sim.diagnostics()["dt"] < math.inf
    with pytest.raises(ValueError, match=f"SimConfig.{field}"):
        SimConfig(**{field: 5e-324})
