"""The compiled one-level solve (solvers/dfsph/one_level.py) is ConstraintSolve's Python loop
to the last bit: the same iterations, velocities and pressures, in a flow (restarts, releases,
the compression cap, the best accepted iterate) and with bodies (their rigid rows)."""
import numba
import numpy as np
import pytest

from sph_ros.core import Simulation
from sph_ros.core.solvers.dfsph.cg import ConstraintSolve


def _run(monkeypatch, compiled, scene, dx, steps):
    monkeypatch.setattr(ConstraintSolve, "compiled", compiled)
    sim = Simulation.from_scene(scene, dx=dx, solver="dfsph")
    iterations = []
    for _ in range(steps):
        sim.step()
        d = sim.diagnostics()
        iterations.append((d["density_iterations"], d["divergence_iterations"]))
    return sim, iterations


@pytest.mark.parametrize("scene, dx, steps", [("dam_break", 0.04, 60),
                                              ("floating_box", 0.04, 30)])
def test_compiled_solve_is_the_python_solve(monkeypatch, scene, dx, steps):
    threads = numba.get_num_threads()
    numba.set_num_threads(1)     # the comparison is of the two loops, not of thread schedules
    try:
        ref, it_ref = _run(monkeypatch, False, scene, dx, steps)
        new, it_new = _run(monkeypatch, True, scene, dx, steps)
    finally:
        numba.set_num_threads(threads)
    assert it_new == it_ref
    assert sum(a + b for a, b in it_ref) > steps       # the solves iterated
    for name in ("positions", "velocities", "pressures", "densities"):
        assert np.array_equal(getattr(new, name), getattr(ref, name)), name
    for name in ref.bodies:
        assert ref.body_state(name) == new.body_state(name)


def test_an_unconverged_divergence_solve_restarts_once_many_pressures_went_negative(monkeypatch):
    """Around the drop's impact (the Python loop, instrumented): a divergence solve iteration
    that leaves more than NEG_RESTART of the active set negative, over the acceptance level,
    is followed at once by the projection and a restart; and that does happen there."""
    from sph_ros.core.solvers.dfsph import cg
    sim = Simulation.from_scene("drop", dx=0.025, solver="dfsph")
    while sim.time < 0.39:
        sim.step()
    monkeypatch.setattr(ConstraintSolve, "compiled", False)
    last = {}
    update = cg.cg_update

    def stashed(*args):
        out = update(*args)
        last["res"], last["neg"] = out[1] + out[2], out[4]
        return out
    monkeypatch.setattr(cg, "cg_update", stashed)
    iterate = ConstraintSolve._iterate
    seen = {"over": 0, "left": 0}

    def checked(self, p, dp=None):
        n_active, held = self.n_active, self.held
        last.clear()
        b = iterate(self, p, dp)
        if (last and not self.density and last["neg"] > cg.NEG_RESTART * n_active
                and last["res"] + held > self.accept):
            seen["over"] += 1
            seen["left"] += self.neg != 0 or b != 0.0      # 0.0: it restarted
        return b
    monkeypatch.setattr(ConstraintSolve, "_iterate", checked)
    while sim.time < 0.45:
        sim.step()
    assert seen["over"] > 0 and seen["left"] == 0
