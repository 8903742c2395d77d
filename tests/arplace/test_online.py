"""On-line ARPlaces: Monte Carlo over the object belief, conditioning on the robot's."""

import warnings

import numpy as np
import pytest
from tests.arplace.conftest import PAPER_OBJ_COV, PAPER_ROB_COV

from arplace.errors import ExtrapolationWarning
from arplace.online.conditioning import _kernel_1d, _kernel_2d, condition_on_robot, correlate
from arplace.online.model import gaussian_samples
from arplace.online.place import TIE
from arplace.online.raster import rasterise

MEAN = (0.25, 0.0, 0.5)


def test_probabilities_grid_and_determinism(model):
    p = model.arplace(MEAN, PAPER_OBJ_COV, PAPER_ROB_COV, samples=100, seed=3)
    assert p.probabilities.shape == (len(p.xs), len(p.ys))
    assert p.probabilities.min() >= 0.0 and p.probabilities.max() <= 1.0
    assert np.allclose(np.diff(p.xs), 0.025) and np.allclose(np.diff(p.ys), 0.025)
    assert p.arm == "right" and p.samples == 100
    x, y, prob = p.best()
    assert p.probabilities.max() - TIE <= prob <= p.probabilities.max() and p.at(x, y) == prob
    assert x < -0.3                                    # in front of the table
    again = model.arplace(MEAN, PAPER_OBJ_COV, PAPER_ROB_COV, samples=100, seed=3)
    assert np.array_equal(again.probabilities, p.probabilities)
    other = model.arplace(MEAN, PAPER_OBJ_COV, PAPER_ROB_COV, samples=100, seed=4)
    assert not np.array_equal(other.probabilities, p.probabilities)


def test_without_uncertainty_the_place_is_the_boundary(model):
    p = model.arplace(MEAN, samples=5, seed=0)
    poly = model.boundary(MEAN[0], MEAN[2])
    assert set(np.unique(p.probabilities)) == {0.0, 1.0}
    assert np.array_equal(p.probabilities, rasterise(poly[None], p.xs, p.ys))


def test_more_object_uncertainty_lowers_the_best_probability(model):
    best = [model.arplace(MEAN, np.diag([s ** 2, s ** 2, (10 * s) ** 2]), PAPER_ROB_COV,
                          samples=200, seed=0).best()[2] for s in (0.01, 0.05, 0.1, 0.2)]
    assert all(a > b for a, b in zip(best, best[1:])), best


def test_more_robot_uncertainty_lowers_the_best_probability(model):
    best = [model.arplace(MEAN, PAPER_OBJ_COV, np.eye(2) * s ** 2, samples=100, seed=0).best()[2]
            for s in (0.0, 0.05, 0.1, 0.2)]
    assert all(a > b for a, b in zip(best, best[1:])), best


def test_y_shifts_the_place_along_the_edge(model):
    a = model.arplace((0.25, 0.0, 0.5), seed=0)
    b = model.arplace((0.25, 0.5, 0.5), seed=0)            # 0.5 m = 20 cells
    assert b.origin == (a.origin[0], a.origin[1] + 20)
    assert np.array_equal(a.probabilities, b.probabilities)
    assert b.best()[1] == pytest.approx(a.best()[1] + 0.5)


def test_y_uncertainty_spreads_the_place_along_the_edge_only(model):
    sharp = model.arplace(MEAN, seed=0)
    spread = model.arplace(MEAN, np.diag([0.0, 0.1 ** 2, 0.0]), seed=0, samples=400)
    def extent(p, axis):
        on = np.any(p.probabilities > 0, axis=1 - axis)
        c = p.xs if axis == 0 else p.ys
        return c[on].max() - c[on].min()
    assert extent(spread, 0) == pytest.approx(extent(sharp, 0))
    assert extent(spread, 1) > extent(sharp, 1) + 0.2


def test_particles_are_monte_carlo_samples(model):
    rng = np.random.default_rng(11)
    pts = gaussian_samples(np.array(MEAN), PAPER_OBJ_COV, 100, rng)
    a = model.arplace(MEAN, PAPER_OBJ_COV, PAPER_ROB_COV, samples=100, seed=11)
    b = model.arplace_from_particles(pts, rob_cov=PAPER_ROB_COV)
    assert np.array_equal(a.probabilities, b.probabilities)
    # Weights: a particle of weight 2 counts as two particles.
    w = np.ones(100)
    w[:10] = 2.0
    c = model.arplace_from_particles(pts, w, PAPER_ROB_COV)
    d = model.arplace_from_particles(np.vstack([pts, pts[:10]]), rob_cov=PAPER_ROB_COV)
    assert np.allclose(c.probabilities, d.probabilities)
    # A bimodal belief (two handle orientations) is not a Gaussian: both modes show.
    two = np.vstack([pts[:50], pts[50:] * [1, 1, -1]])
    assert model.arplace_from_particles(two).probabilities.max() <= 1.0


def test_extrapolation_warns_and_counts_samples_outside_as_failures(model):
    with pytest.warns(ExtrapolationWarning, match="outside the right arm's learned range.*count as failures"):
        far = model.arplace((0.8, 0.0, 0.5), PAPER_OBJ_COV, seed=0)
    assert far.outside == 100 and not far.probabilities.any()
    with pytest.warns(ExtrapolationWarning):
        model.arplace((0.25, 0.0, 2.5), seed=0)
    with pytest.warns(ExtrapolationWarning):
        model.arplace_from_particles(np.array([[0.05, 0.0, 0.0]]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.arplace((0.25, 0.0, 0.5 + 2 * np.pi), seed=0)      # the same angle: inside
        p = model.arplace((0.2, 0.0, 1.5), PAPER_OBJ_COV, seed=0)   # some samples beyond
    assert 10 < p.outside < 80
    # Just beyond the edge (within the tolerance) a sample is held at the edge, not dropped.
    (_, xhi), _ = model.arm("right").object_range
    with pytest.warns(ExtrapolationWarning):
        near = model.arplace((xhi + 0.01, 0.0, 0.5), seed=0)
    assert near.outside == 0 and near.probabilities.max() > 0.9


def test_a_belief_half_outside_the_range_promises_at_most_about_half(model):
    (xlo, xhi), _ = model.arm("right").object_range
    cov = np.diag([0.04 ** 2, 0.0, 0.0])
    inside = model.arplace(((xlo + xhi) / 2, 0.0, 0.5), cov, samples=400, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        half = model.arplace((xhi + 0.02, 0.0, 0.5), cov, samples=400, seed=3)
    assert 0.3 < half.outside / half.samples < 0.7
    assert inside.outside == 0
    assert half.probabilities.max() <= 0.55 * inside.probabilities.max() + 0.05


BAD = [
    (dict(obj_mean=(0.2, 0.0)), "obj_mean must have shape"),
    (dict(obj_mean=(0.2, np.nan, 0.0)), "obj_mean must be finite"),
    (dict(obj_mean="abc"), "obj_mean must be 3 numbers"),
    (dict(obj_cov=np.eye(2)), r"obj_cov must have shape \(3, 3\)"),
    (dict(obj_cov=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "obj_cov must be symmetric"),
    (dict(obj_cov=np.diag([0.01, -0.01, 0.1])), "obj_cov must be positive semi-definite"),
    (dict(obj_cov=np.diag([0.01, np.inf, 0.1])), "obj_cov must be finite"),
    (dict(rob_cov=np.eye(3)), r"rob_cov must have shape \(2, 2\)"),
    (dict(rob_cov=[[1, 2], [2, 1]]), "rob_cov must be positive semi-definite"),
    (dict(arm="middle"), "unknown arm 'middle'"),
    (dict(samples=0), "samples must be an integer >= 1"),
    (dict(samples=2.5), "samples must be an integer"),
    (dict(cell=-0.1), "cell must be a positive number"),
    (dict(frame=(1.0, 2.0, np.nan)), "frame must be finite"),
]


@pytest.mark.parametrize("kwargs,message", BAD)
def test_bad_input_is_a_clear_value_error(model, kwargs, message):
    args = dict(obj_mean=MEAN, obj_cov=PAPER_OBJ_COV, rob_cov=PAPER_ROB_COV, seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        model.arplace(**args)


def test_bad_particles(model):
    with pytest.raises(ValueError, match=r"shape \(S, 3\)"):
        model.arplace_from_particles(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="finite"):
        model.arplace_from_particles(np.full((4, 3), np.nan))
    with pytest.raises(ValueError, match="non-negative"):
        model.arplace_from_particles(np.zeros((2, 3)) + [0.2, 0, 0], weights=[1.0, -1.0])
    with pytest.raises(ValueError, match=r"weights must have shape \(2,\)"):
        model.arplace_from_particles(np.zeros((2, 3)) + [0.2, 0, 0], weights=[1.0])


def test_conditioning_keeps_the_mass_and_spreads_it_by_the_covariance():
    cell = 0.025
    delta = np.zeros((81, 81))
    delta[40, 40] = 1.0
    gx, gy = np.meshgrid(np.arange(-40, 41) * cell, np.arange(-40, 41) * cell, indexing="ij")
    correlated = np.array([[0.06 ** 2, 0.002], [0.002, 0.09 ** 2]])
    for cov in (np.diag([0.05 ** 2, 0.08 ** 2]), correlated):
        out = condition_on_robot(delta, cell, cov)
        assert out.sum() == pytest.approx(1.0)
        m = np.array([[(out * gx * gx).sum(), (out * gx * gy).sum()],
                      [(out * gx * gy).sum(), (out * gy * gy).sum()]])
        # Sheppard's correction: cell masses add cell²/12 to each variance.
        assert m == pytest.approx(cov + np.eye(2) * cell ** 2 / 12, rel=0.03, abs=2e-5)
    assert _kernel_1d(0.0001, cell).max() == pytest.approx(1.0)       # far below a cell: a delta
    assert _kernel_1d(0.0, cell).tolist() == [1.0]
    k = _kernel_2d(np.diag([0.05 ** 2, 0.05 ** 2]), cell)
    k1 = _kernel_1d(0.05, cell)
    assert np.allclose(k, np.outer(k1, k1), atol=2e-4)
    assert condition_on_robot(delta, cell, np.zeros((2, 2))) is delta


@pytest.mark.parametrize("image_shape, kernel_shape", [((30, 20), (5, 9)), ((4, 3), (9, 1)),
                                                         ((1, 7), (3, 3)), ((12, 12), (1, 1))])
def test_the_correlation_is_scipys_with_zeros_outside(image_shape, kernel_shape):
    from scipy import ndimage

    rng = np.random.default_rng(sum(image_shape) + sum(kernel_shape))
    image, kernel = rng.random(image_shape), rng.random(kernel_shape)
    expected = ndimage.correlate(image, kernel, mode="constant", cval=0.0)
    assert np.allclose(correlate(image, kernel), expected, rtol=1e-12, atol=1e-15)


def test_the_handle_angle_is_held_round_the_circle():
    import dataclasses
    import math

    from arplace.online.modelfile import shared_model

    arm = shared_model().arm("right")                    # angles -2.7 .. 2.7 rad in 0.9 steps
    assert arm.yaw_slack == pytest.approx((2 * math.pi - 5.4) / 2, abs=1e-6)
    held, inside = arm.held(np.array([[0.3, 2.9], [0.3, -2.9], [0.3, 3.1], [0.3, 3.0 - 2 * math.pi],
                                      [0.3, 0.1], [1.0, 0.1]]))
    assert held[:, 1].tolist() == pytest.approx([2.7, -2.7, 2.7, 2.7, 0.1, 0.1])
    assert inside.tolist() == [True, True, True, True, True, False]
    assert arm.covers(0.3, 4.71) and arm.covers(0.3, -math.pi) and not arm.covers(1.0, 0.0)
    # Angles that leave a gap wider than their step do not wrap: beyond them is unknown.
    narrow = dataclasses.replace(arm, object_poses=arm.object_poses[np.abs(arm.object_poses[:, 1]) < 1.0],
                                 empty_poses=np.zeros((0, 2)))
    assert narrow.yaw_slack == 0.05
    _, inside = narrow.held(np.array([[0.3, 0.93], [0.3, 1.2], [0.3, math.pi]]))
    assert inside.tolist() == [True, False, False]
    assert not narrow.covers(0.3, math.pi)
