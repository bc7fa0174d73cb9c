"""Body shapes: mass properties against their formulas, the distance field against brute
force, and the boundary particles: inside the body, in layers one spacing thick, each standing
for the area dx^2 of a liquid particle (a box on the lattice is the lattice itself)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sph_ros.core import body_shapes as bs

DX = 0.02


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def convex_polygon(seed, n=7):
    """The convex hull of random points (counter-clockwise), as vertices."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.3, 0.3, (40, 2)) * [1.0, rng.uniform(0.4, 1.0)]
    hull = []       # monotone chain
    for p in sorted(map(tuple, pts)) + sorted(map(tuple, pts))[::-1]:
        while len(hull) >= 2 and cross(np.subtract(hull[-1], hull[-2]),
                                       np.subtract(p, hull[-2])) <= 0:
            hull.pop()
        hull.append(p)
    v = np.array(hull[:-1])
    return v[:bs.MAX_VERTICES] if len(v) > bs.MAX_VERTICES else v


def test_mass_properties_match_their_formulas():
    c = bs.circle(0.3)
    assert c.area == pytest.approx(math.pi * 0.09) and c.polar_moment == pytest.approx(
        0.5 * math.pi * 0.3 ** 4)
    b = bs.box(0.4, 0.1)
    assert b.area == pytest.approx(0.04)
    assert b.polar_moment == pytest.approx(0.04 * (0.16 + 0.01) / 12.0)
    assert b.inradius == pytest.approx(0.05, rel=1e-9) and b.half_extents == (0.2, 0.05)
    # a right triangle with legs a, b: area ab/2, polar moment about the centroid
    # ab (a^2 + b^2) / 36; given clockwise, from any origin
    t = bs.polygon([(1.0, 1.0), (1.0, 1.3), (1.6, 1.0)])
    assert t.area == pytest.approx(0.09) and t.polar_moment == pytest.approx(
        0.18 * (0.36 + 0.09) / 36.0)
    np.testing.assert_allclose(t.vertices.mean(axis=0), 0.0, atol=1e-12)   # centroid at 0


@pytest.mark.parametrize("vertices", [[(0, 0), (1, 0)], [(0, 0), (1, 0), (2, 0)],
                                      [(0, 0), (1, 0), (0.2, 0.2), (0, 1)],
                                      [(0, 0), (1, 0), (1, 0), (0, 1)],
                                      [(0, 0), (1, 0), (np.nan, 1)]])
def test_bad_polygons_are_refused(vertices):
    with pytest.raises(ValueError, match="polygon"):
        bs.polygon(vertices)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10 ** 6), x=st.floats(-0.5, 0.5), y=st.floats(-0.5, 0.5))
def test_signed_distance_matches_brute_force(seed, x, y):
    v = convex_polygon(seed)
    shape = bs.polygon(v)
    loop = shape.outline()
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    dense = np.vstack([a + t * (b - a) for a, b in zip(loop[:-1], loop[1:])])
    dist = np.hypot(*(dense - (x, y)).T).min()
    inside = all(cross(b - a, np.subtract((x, y), a)) > 0 for a, b in zip(loop[:-1], loop[1:]))
    d = shape.signed_distance([(x, y)])[0]
    assert d == pytest.approx(-dist if inside else dist, abs=2e-4)


@pytest.mark.parametrize("shape", [bs.circle(0.2), bs.circle(0.05), bs.box(0.4, 0.2),
                                   bs.box(0.05, 0.5), bs.box(0.33, 0.17),
                                   bs.polygon(convex_polygon(3))], ids=str)
def test_boundary_particles_lie_inside_in_layers_of_area_dx2(shape):
    depth = 4 * DX
    p = shape.boundary_particles(DX, depth)
    d = shape.signed_distance(p)
    assert np.all(d < 0.0)
    # the outermost layer is half a spacing deep, and no particle is deeper than the layers
    assert np.min(-d) == pytest.approx(0.5 * DX, abs=1e-9)
    # each particle stands for dx^2 of the band it samples: the band down to the layers'
    # depth (all of the body if it is thinner), to within half a particle per layer
    band = shape.area
    inner = shape.inradius - depth
    if inner > 0:
        if shape.kind == bs.CIRCLE:
            band -= math.pi * (shape.radius - depth) ** 2
        else:
            band -= abs(bs._polygon_moments(bs._offset_polygon(shape.vertices, depth))[0])
    layers = min(4, math.ceil(shape.inradius / DX))
    assert abs(len(p) * DX * DX - band) <= 0.5 * (layers + 1) * DX * DX


def test_a_box_on_the_lattice_is_sampled_as_the_lattice():
    p = bs.box(0.4, 0.2).boundary_particles(DX, 1.0)
    q = (p + (0.2, 0.1)) / DX - 0.5
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)
    assert len(np.unique(np.round(q), axis=0)) == len(p) == 200
