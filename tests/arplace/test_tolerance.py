"""The grasp's tolerance of estimate errors: the on-line term, its learning, its trials, its file."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arplace.errors import ModelFileError
from arplace.online.tolerance import (GraspTolerance, Perception, apply, camera_distance, features,
                                      tolerance_map)


def bump(width_pos: float = 0.02, width_yaw: float = 0.2, top: float = 4.0) -> GraspTolerance:
    """A tolerance whose log-odds fall with the squared error: success near 0, failure far out."""
    w = np.zeros(9)
    w[3] = w[4] = -1.0 / width_pos ** 2
    w[5] = -1.0 / width_yaw ** 2
    return GraspTolerance("right", top, w, np.zeros(9), np.ones(9), (0.05, 0.7))


def test_features_are_the_second_order_terms():
    f = features(np.array([[1.0, 2.0, 3.0]]))
    assert f.tolist() == [[1, 2, 3, 1, 4, 9, 2, 3, 6]]


def test_an_exact_estimate_gets_the_top_and_a_wide_error_little():
    t = bump()
    assert t.success(np.zeros((1, 3)))[0] == pytest.approx(1 / (1 + math.exp(-4.0)))
    assert t.success(np.array([[0.1, 0.0, 0.0]]))[0] < 1e-6
    e = t.expected([0.0, 0.01, 0.03], [0.0, 0.1, 0.3])
    assert e[0] == pytest.approx(t.success(np.zeros((1, 3)))[0])
    assert e[0] > e[1] > e[2]


def test_the_map_falls_with_the_distance_of_the_look():
    from arplace.online.place import ARPlace

    xs = np.arange(-40, 0) * 0.025 + 0.0125
    ys = np.arange(-20, 20) * 0.025 + 0.0125
    place = ARPlace(np.ones((len(xs), len(ys))), xs, ys, "right", 0.025)
    look = Perception(0.005, 0.01, 0.03, 0.1)
    m = tolerance_map(bump(), look, place, (0.2, 0.0), 0.75)
    near = m[np.argmin(abs(xs + 0.3)), 20]
    far = m[0, 0]
    assert 0.0 < far < near < 1.0
    scaled = apply(place, bump(), look, (0.2, 0.0), 0.75)
    assert np.allclose(scaled.probabilities, m)
    assert apply(place, bump(), Perception(0, 0, 0, 0), (0.2, 0.0), 0.75).probabilities.min() == 1.0


def test_the_camera_distance_counts_the_height_of_the_head():
    assert camera_distance(0.0, 0.75) == pytest.approx(1.4 - 0.8)
    assert camera_distance(0.6, 0.75) == pytest.approx(math.hypot(0.6, 0.6))


def test_a_tolerance_with_bad_numbers_is_refused():
    with pytest.raises(ValueError):
        GraspTolerance("right", float("nan"), np.zeros(9), np.zeros(9), np.ones(9), (0.05, 0.7))
    with pytest.raises(ValueError):
        GraspTolerance("right", 0.0, np.zeros(8), np.zeros(9), np.ones(9), (0.05, 0.7))


def test_learning_recovers_a_known_tolerance():
    from arplace.learning.tolerance import learn_tolerance

    rng = np.random.default_rng(0)
    truth = bump()
    errors = rng.normal(0, 1, (1500, 3)) * rng.uniform(0, 1, (1500, 1)) * (0.05, 0.05, 0.6)
    success = rng.uniform(size=1500) < truth.success(errors)
    learned = learn_tolerance("right", errors, success, (0.05, 0.6))
    for pos, yaw in ((0.0, 0.0), (0.01, 0.1), (0.02, 0.3)):
        assert learned.expected(pos, yaw) == pytest.approx(truth.expected(pos, yaw), abs=0.07)
    r = learned.report
    assert r["trials"] == 1500 and r["brier"] < r["brier_base"]
    assert sum(b["count"] for b in r["reliability"]) == 1500


def test_learning_needs_successes_and_failures():
    from arplace.learning.tolerance import learn_tolerance

    with pytest.raises(ValueError, match="successes and failures"):
        learn_tolerance("left", np.zeros((20, 3)), np.ones(20, bool), (0.05, 0.6))


def test_a_model_keeps_its_tolerances_in_its_file(tmp_path, model):
    from arplace.online.model import Model
    from arplace.online.modelfile import load_model, save_model

    with_t = Model(model.arms, model.metadata, {"right": bump()})
    save_model(with_t, tmp_path / "m.npz")
    back = load_model(tmp_path / "m.npz")
    assert set(back.tolerances) == {"right"}
    assert back.tolerances["right"].expected(0.01, 0.1) == pytest.approx(bump().expected(0.01, 0.1))
    look = Perception(0.005, 0.005, 0.03, 0.05)
    plain = back.arplace((0.2, 0.0, 0.0), arm="right", seed=0)
    grounded = back.arplace((0.2, 0.0, 0.0), arm="right", seed=0, perception=look)
    assert grounded.probabilities.max() < plain.probabilities.max()
    assert np.all(grounded.probabilities <= plain.probabilities + 1e-12)


def test_a_tolerance_full_of_nan_is_a_model_file_error(tmp_path, model):
    from arplace.online.model import Model
    from arplace.online.modelfile import load_model, save_model

    save_model(Model(model.arms, model.metadata, {"right": bump()}), tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz") as npz:
        arrays = dict(npz)
    arrays["right/tolerance"] = np.full(28, np.nan)
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ModelFileError, match="grasp tolerance"):
        load_model(tmp_path / "bad.npz")


def test_a_model_without_a_tolerance_says_so(model):
    from arplace.errors import ExtrapolationWarning

    with pytest.warns(ExtrapolationWarning, match="no grasp tolerance"):
        model.arplace((0.2, 0.0, 0.0), arm="left", seed=0, perception=Perception(0.01, 0, 0.1, 0))


def test_tolerance_trials_are_repeatable_and_record_object_frame_errors(model):
    from arplace.acquisition.cells import TrialConditions
    from arplace.acquisition.tolerance import draw_configurations, run_configurations

    configs = draw_configurations(model, "right", 2, 2, seed=3)
    assert configs == draw_configurations(model, "right", 2, 2, seed=3)
    out = run_configurations(TrialConditions(), "right", configs)
    assert len(out) == 2
    for (ok, trials), c in zip(out, configs):
        assert len(trials) == (2 if ok else 0)
        for (err, _), (ex, ey, eyaw) in zip(trials, c.errors):
            assert math.hypot(err[0], err[1]) == pytest.approx(math.hypot(ex, ey))
            assert err[2] == eyaw


def reach_bump() -> GraspTolerance:
    """A tolerance that narrows with the object's distance from the edge Δx_obj."""
    w = np.zeros(13)
    w[5] = -1.0 / 0.3 ** 2          # e_ψ² alone
    w[12] = -20.0 / 0.3 ** 2        # Δx_obj · e_ψ²: at 0.6 m, 13 times as steep
    return GraspTolerance("right", 4.0, w, np.zeros(13), np.ones(13), (0.05, 0.7))


def test_a_tolerance_with_pose_terms_is_stricter_far_from_the_edge(tmp_path, model):
    from arplace.online.model import Model
    from arplace.online.modelfile import load_model, save_model
    from arplace.online.tolerance import expected_table

    assert features(np.array([[1.0, 2.0, 3.0]]), 0.5).tolist() == [[1, 2, 3, 1, 4, 9, 2, 3, 6, 0.5, 0.5, 2, 4.5]]
    t = reach_bump()
    assert t.pose_terms and not bump().pose_terms
    with pytest.raises(ValueError, match="dx_obj"):
        t.success(np.zeros((1, 3)))
    near, far = t.expected(0.0, 0.2, dx_obj=0.1), t.expected(0.0, 0.2, dx_obj=0.6)
    assert near > far + 0.2
    look = Perception(0.0, 0.0, 0.2, 0.0)
    # Between the tabulated distances from the edge the table interpolates.
    mid = expected_table(t, look, 0.75, 0.125)[0]
    lo, hi = expected_table(t, look, 0.75, 0.1)[0], expected_table(t, look, 0.75, 0.15)[0]
    assert mid == pytest.approx((lo + hi) / 2) and lo > hi
    save_model(Model(model.arms, model.metadata, {"right": t}), tmp_path / "m.npz")
    back = load_model(tmp_path / "m.npz").tolerances["right"]
    assert back.pose_terms and back.expected(0.0, 0.2, dx_obj=0.3) == pytest.approx(t.expected(0.0, 0.2, dx_obj=0.3))


def test_learning_with_the_object_distance_recovers_it():
    from arplace.learning.tolerance import learn_tolerance

    rng = np.random.default_rng(1)
    truth = reach_bump()
    errors = rng.normal(0, 1, (2000, 3)) * rng.uniform(0, 1, (2000, 1)) * (0.05, 0.05, 0.6)
    dx = rng.uniform(0.1, 0.6, 2000)
    success = rng.uniform(size=2000) < truth.success(errors, dx)
    learned = learn_tolerance("right", errors, success, (0.05, 0.6), dx_obj=dx)
    assert learned.pose_terms
    for x in (0.15, 0.5):
        assert learned.expected(0.0, 0.2, dx_obj=x) == pytest.approx(truth.expected(0.0, 0.2, dx_obj=x), abs=0.08)
    with pytest.raises(ValueError, match="Δx_obj values"):
        learn_tolerance("right", errors, success, (0.05, 0.6), dx_obj=dx[:5])


def test_tolerance_trials_are_kept_and_found_by_their_key(tmp_path):
    from arplace.acquisition.tolerance import ToleranceData, load_tolerance, save_tolerance

    data = ToleranceData("left", np.ones((3, 3)), np.array([True, False, True]), 2, 1, (0.05, 0.7),
                         np.array([0.1, 0.2, 0.3]))
    path = str(tmp_path / "acq.sqlite.tolerance-left.npz")
    assert load_tolerance(path, "k") is None
    save_tolerance(data, path, "k")
    back = load_tolerance(path, "k")
    assert back is not None and back.success.tolist() == [True, False, True] and back.dx_obj.tolist() == [0.1, 0.2, 0.3]
    assert (back.configurations, back.kept, back.max_std) == (2, 1, (0.05, 0.7))
    assert load_tolerance(path, "other") is None


def test_the_expected_tolerance_does_not_depend_on_what_was_asked_before():
    from arplace.online.tolerance import expected_table

    look = Perception(0.005, 0.01, 0.03, 0.1)
    first = bump()
    expected_table(first, look, 0.83376, 0.2)                  # a height that rounds alike
    after = expected_table(first, look, 0.83379, 0.2)
    assert np.array_equal(after, expected_table(bump(), look, 0.83379, 0.2))


def test_a_kept_stand_s_exact_grasp_is_a_trial_without_error(model, monkeypatch):
    import contextlib
    from concurrent.futures import ThreadPoolExecutor

    from arplace.acquisition import tolerance
    from arplace.acquisition.executors import ExecutorChoice

    def fake(conditions, arm, configs):  # every other stand kept; its erring grasps all fail
        return [(k % 2 == 0, [(e, False) for e in c.errors] if k % 2 == 0 else [])
                for k, c in enumerate(configs)]

    @contextlib.contextmanager
    def threads(self):
        with ThreadPoolExecutor(1) as ex:
            yield ex

    monkeypatch.setattr(tolerance, "run_configurations", fake)
    monkeypatch.setattr(ExecutorChoice, "open", threads)
    data = tolerance.acquire_tolerance(model, "right", configurations=6, errors=3, progress=False)
    exact = np.all(data.errors == 0.0, axis=1)
    assert data.kept == 3 and len(data.success) == 3 * (1 + 3)
    assert exact.sum() == 3 and data.success[exact].all() and not data.success[~exact].any()
