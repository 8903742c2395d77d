"""The scan-line rasteriser counts exactly what matplotlib's point-in-polygon test counts."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from arplace.online.raster import centres, lattice, rasterise


def reference(polygons, xs, ys, weights=None):
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    w = np.ones(len(polygons)) if weights is None else weights
    return sum(wi * Path(p).contains_points(pts) for p, wi in zip(polygons, w)).reshape(gx.shape)


def star_polygons(rng, n, m=20):
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    r = 0.3 + 0.15 * rng.random((n, m))
    return np.stack([-0.7 + 0.9 * r * np.cos(t) + 0.05 * rng.standard_normal((n, 1)),
                     0.25 + 1.5 * r * np.sin(t) + 0.05 * rng.standard_normal((n, 1))], axis=-1)


def test_equals_point_in_polygon_on_star_shapes():
    rng = np.random.default_rng(1)
    polys = star_polygons(rng, 60)
    xs, ys = centres(-46, 38, 0.025), centres(-30, 70, 0.025)
    assert np.array_equal(rasterise(polys, xs, ys), reference(polys, xs, ys))


def test_self_intersecting_and_partly_outside_polygons_follow_even_odd():
    rng = np.random.default_rng(2)
    polys = rng.random((30, 9, 2)) * [1.6, 2.6] + [-1.5, -1.1]    # random, self-intersecting
    xs, ys = centres(-40, 30, 0.025), centres(-20, 50, 0.025)
    assert np.array_equal(rasterise(polys, xs, ys), reference(polys, xs, ys))


def test_weights_and_empty_inputs():
    rng = np.random.default_rng(3)
    polys = star_polygons(rng, 10)
    w = rng.random(10)
    xs, ys = centres(-46, 38, 0.025), centres(-30, 70, 0.025)
    assert np.allclose(rasterise(polys, xs, ys, w), reference(polys, xs, ys, w))
    assert rasterise(polys[:0], xs, ys).shape == (38, 70)
    assert not rasterise(polys[:0], xs, ys).any()


def test_a_square_covers_exactly_its_cells():
    square = np.array([[[0.0, 0.0], [0.1, 0.0], [0.1, 0.05], [0.0, 0.05]]])
    xs, ys = centres(-2, 10, 0.025), centres(-2, 10, 0.025)
    counts = rasterise(square, xs, ys)
    assert counts.sum() == 4 * 2
    assert counts[2:6, 2:4].all()


def test_lattice_covers_the_interval():
    i0, i1 = lattice(-0.31, 0.26, 0.025)
    c = centres(i0, i1 - i0, 0.025)
    assert c[0] - 0.0125 <= -0.31 and c[-1] + 0.0125 >= 0.26


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31 - 1), st.integers(3, 12), st.integers(1, 8))
def test_matches_reference_on_random_polygons(seed, m, n):
    rng = np.random.default_rng(seed)
    polys = rng.random((n, m, 2)) * 0.8 - 0.4
    xs, ys = centres(-20, 33, 0.025), centres(-17, 29, 0.025)
    assert np.array_equal(rasterise(polys, xs, ys), reference(polys, xs, ys))


@pytest.mark.parametrize("nx,ny", [(1, 5), (5, 1), (1, 1)])
def test_single_row_or_column_grids(nx, ny):
    polys = np.array([[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]])
    xs, ys = centres(0, nx, 0.025), centres(0, ny, 0.025)
    assert rasterise(polys, xs, ys).sum() == nx * ny
