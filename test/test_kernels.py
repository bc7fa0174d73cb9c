"""Every kernel: normalised in 2-D, non-negative, compact, and its derivative matches finite
differences."""
import math

import numpy as np
import pytest

from sph_ros.core.kernels import (KERNEL_IDS, kernel_dw_array, kernel_w_array, lattice_sum)

KERNELS = sorted(KERNEL_IDS.items())


@pytest.mark.parametrize("name,kid", KERNELS)
@pytest.mark.parametrize("R", [0.06, 1.0, 3.0])
def test_kernel_integrates_to_one(name, kid, R):
    # Gauss-Legendre in r of 2 pi r W(r) on [0, R]: the integrands are polynomials of degree
    # <= 9 in r, so 20 nodes integrate them exactly up to round-off.
    x, w = np.polynomial.legendre.leggauss(20)
    r = 0.5 * R * (x + 1.0)
    total = np.sum(0.5 * R * w * 2.0 * math.pi * r * kernel_w_array(kid, r, R))
    assert total == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name,kid", KERNELS)
def test_kernel_is_non_negative_compact_and_decreasing(name, kid):
    R = 0.06
    r = np.linspace(0.0, 1.5 * R, 2001)
    w = kernel_w_array(kid, r, R)
    assert np.all(w >= 0.0)
    assert np.all(w[r >= R] == 0.0)
    assert np.all(np.diff(w) <= 1e-12 * w.max())
    assert np.all(kernel_dw_array(kid, r, R) <= 0.0)


@pytest.mark.parametrize("name,kid", KERNELS)
def test_derivative_matches_finite_differences(name, kid):
    R = 0.06
    r = np.linspace(0.02 * R, 0.98 * R, 97)
    eps = 1e-7 * R
    fd = (kernel_w_array(kid, r + eps, R) - kernel_w_array(kid, r - eps, R)) / (2 * eps)
    dw = kernel_dw_array(kid, r, R)
    # central differences are accurate to O(eps^2 W''') ~ 1e-14 relative, round-off to ~1e-8
    np.testing.assert_allclose(dw, fd, rtol=1e-6, atol=1e-6 * np.abs(dw).max())


@pytest.mark.parametrize("name,kid", KERNELS)
def test_gradient_sums_vanish_on_a_lattice(name, kid):
    # sum_j grad W(x_i - x_j) over a lattice around x_i is zero by symmetry: checks sign/axis use
    R = 3.0
    i = np.arange(-4, 5, dtype=float)
    X, Y = np.meshgrid(i, i)
    d = np.column_stack([X.ravel(), Y.ravel()])
    r = np.linalg.norm(d, axis=1)
    m = r > 0
    g = (kernel_dw_array(kid, r[m], R) / r[m])[:, None] * d[m]
    np.testing.assert_allclose(g.sum(axis=0), 0.0, atol=1e-14)


def test_lattice_sums_are_close_to_one():
    # the discrete lattice sum differs from the integral by the lattice error; the density
    # pass divides by it, so a liquid at rest reads exactly rho0
    for kid in KERNEL_IDS.values():
        assert abs(lattice_sum(kid, 3.0) - 1.0) < 0.2
    assert lattice_sum(KERNEL_IDS["poly6"], 3.0) == pytest.approx(1.0, abs=0.005)
    assert lattice_sum(KERNEL_IDS["wendland_c2"], 3.0) == pytest.approx(1.0, abs=0.01)
