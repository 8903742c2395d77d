"""Tracing a classifier's success region: one closed contour, lobes and holes reported."""

import numpy as np
import pytest

from arplace.errors import EmptyRegionError
from arplace.learning.boundary import centroid, signed_area, success_boundary
from arplace.learning.svm import fit_classifier

RECT = (-1.15, -0.25, -0.75, 1.25)


def disc(cx, cy, r):
    return lambda p: r - np.hypot(p[:, 0] - cx, p[:, 1] - cy)


def test_a_disc_gives_a_counter_clockwise_circle():
    b = success_boundary(disc(-0.7, 0.2, 0.3), RECT, 0.005)
    assert b.area == pytest.approx(np.pi * 0.09, rel=0.01)
    assert signed_area(b.contour) > 0 and (b.lobes, b.holes, b.clipped) == (1, 0, False)
    assert centroid(b.contour) == pytest.approx([-0.7, 0.2], abs=1e-3)


def test_two_lobes_keep_the_larger_and_report_the_other():
    two = lambda p: np.maximum(disc(-0.7, 0.6, 0.25)(p), disc(-0.7, -0.4, 0.15)(p))  # noqa: E731
    b = success_boundary(two, RECT, 0.005)
    assert b.lobes == 2
    assert b.area == pytest.approx(np.pi * 0.25 ** 2, rel=0.02)
    assert b.dropped_area == pytest.approx(np.pi * 0.15 ** 2, rel=0.03)
    assert b.contour[:, 1].min() > 0.3


def test_a_hole_is_filled_and_a_region_at_the_border_is_clipped():
    ring = lambda p: np.minimum(disc(-0.7, 0.2, 0.35)(p), -disc(-0.7, 0.2, 0.1)(p))  # noqa: E731
    b = success_boundary(ring, RECT, 0.005)
    assert b.holes == 1 and b.area == pytest.approx(np.pi * 0.35 ** 2, rel=0.02)   # filled
    edge = success_boundary(disc(-0.3, 0.2, 0.3), RECT, 0.005)
    assert edge.clipped and edge.contour[:, 0].max() == pytest.approx(-0.25)


def test_no_region_is_an_error():
    with pytest.raises(EmptyRegionError, match="no success region"):
        success_boundary(lambda p: -np.ones(len(p)), RECT)


def test_constant_classifiers_for_one_class_data():
    bases = np.random.default_rng(0).random((10, 2))
    assert fit_classifier(bases, np.zeros(10, bool)).constant is False
    full = fit_classifier(bases, np.ones(10, bool))
    assert full.constant is True and full.predict(bases).all()
    with pytest.raises(ValueError, match="no trials"):
        fit_classifier(bases[:0], np.zeros(0, bool))
