"""Containment checks shared by the solver tests."""
import numpy as np


def inside(sim, tol=0.0):
    """Every particle within the current container (closed, widened by tol)."""
    x, y = sim.positions.T
    W, H = sim.container
    return bool(np.all((x >= -tol) & (x <= W + tol) & (y >= -tol) & (y <= H + tol)))


def shrink_and_hold(sim, target, max_steps, settle_steps):
    """Step until the walls reach `target` (W, H), then `settle_steps` more, asserting after
    every step that no particle is outside the container; asserts the walls got there."""
    for _ in range(max_steps):
        sim.step()
        assert inside(sim)
        if sim.container == target:
            break
    assert sim.container == target
    for _ in range(settle_steps):      # and the squeezed liquid stays in
        sim.step()
        assert inside(sim)
