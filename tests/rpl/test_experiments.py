"""The experiments of `rpl.evaluation`: seeding, decisions, statistics, reduced runs, one
result shape.

Physical trials are few (a handful per run) on the shipped model; the full experiments are
`rpl evaluate ...` commands, not tests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arplace.acquisition.cells import TrialConditions
from arplace.acquisition.executors import ExecutorChoice
from arplace.online.modelfile import load_model
from projection.geometry import relative
from rpl.evaluation import stats
from rpl.evaluation.accuracy_curve import CurvePoint, curve, levels_off
from rpl.evaluation.calibration import (calibration_poses, grid_distance, plot_reliability,
                                        run_calibration)
from rpl.evaluation.decisions import (GRASP_BELIEFS, DecisionTrial, Uncertainty, physical_trial,
                                      sample_decision)
from rpl.evaluation.physical_trials import trial_rng
from rpl.evaluation.results import plain, write_outputs
from rpl.evaluation.robustness import panel_conditions, run_robustness
from rpl.evaluation.strategies import (best_fixed_offset, choose_arm, decide, mirrored,
                                       training_success_map)

EDGE = TrialConditions().edge()


@pytest.fixture(scope="module")
def shipped():
    return load_model()


TINY = 2
"""Trials per bar of the reduced robustness run."""


@pytest.fixture(scope="module")
def tiny_robustness(shipped):
    """One σ per panel, 2 trials per bar, on one worker and on two."""
    runs = {w: run_robustness(shipped, TINY, sigmas=(0.10,), seed=7, choice=ExecutorChoice(w),
                              progress=False) for w in (1, 2)}
    return runs


# -- seeding and decisions -----------------------------------------------------------------


def test_trial_rng_is_a_function_of_its_key():
    a = trial_rng(3, "robustness", "obj=0.1,rob=0.05", 5).random(4)
    assert np.array_equal(a, trial_rng(3, "robustness", "obj=0.1,rob=0.05", 5).random(4))
    for other in [(4, "robustness", "obj=0.1,rob=0.05", 5), (3, "calibration", "obj=0.1,rob=0.05", 5),
                  (3, "robustness", "obj=0.15,rob=0.05", 5), (3, "robustness", "obj=0.1,rob=0.05", 6)]:
        assert not np.array_equal(a, trial_rng(*other).random(4))
    with pytest.raises(ValueError, match="seed"):
        trial_rng(-1, "x", "y", 0)


def test_perception_and_arrival_errors_have_the_belief_spread():
    u = Uncertainty((0.1, 0.02, 0.3), 0.05)
    rng = np.random.default_rng(0)
    draws = [sample_decision(rng, (0.2, 0.0, 0.5), u) for _ in range(4000)]
    err = np.array([np.subtract(d.perceived, d.truth) for d in draws])
    arrive = np.array([d.arrival_error for d in draws])
    assert np.allclose(err.std(axis=0), u.obj_sigma, rtol=0.06)
    assert np.allclose(arrive.std(axis=0), 0.05, rtol=0.06)
    assert abs(err.mean(axis=0)).max() < 0.02
    none = sample_decision(rng, (0.2, 0.1, 0.5), Uncertainty())
    assert none.perceived == none.truth and none.arrival_error == (0.0, 0.0)


@pytest.mark.parametrize("belief", GRASP_BELIEFS)
def test_grasp_beliefs(belief):
    d = DecisionTrial((0.25, 0.1, 0.4), (0.3, 0.05, 0.2), (0.04, -0.03), 0)
    t = physical_trial(d, "right", (-0.5, 0.3), EDGE, belief)
    assert t.base_pose[:2] == pytest.approx((-0.46, 0.27))            # commanded + arrival error
    assert t.object_pose[:2] == pytest.approx((0.25, 0.1))
    if belief == "reperceived":      # exact relative pose, expressed from the believed base
        assert t.believed_base[:2] == pytest.approx((-0.5, 0.3))
        assert relative(t.believed_base, t.believed_object) == pytest.approx(
            relative(t.base_pose, t.object_pose))
    elif belief == "true":
        assert t.believed_base == t.base_pose and t.believed_object == t.object_pose
    else:
        assert t.believed_base[:2] == pytest.approx((-0.5, 0.3))
        assert t.believed_object[:2] == pytest.approx((0.3, 0.05))
    with pytest.raises(ValueError, match="grasp belief"):
        physical_trial(d, "right", (-0.5, 0.3), EDGE, "psychic")


def test_arm_follows_the_handle_and_both_strategies_decide(shipped):
    assert choose_arm(0.3) == "right" and choose_arm(-0.3) == "left" and choose_arm(0.0) == "right"
    assert choose_arm(2 * math.pi - 0.2) == "left"
    spec = TrialConditions().spec()
    u = Uncertainty((0.05, 0.05, 0.05), 0.05)
    got = decide(shipped, (0.25, 0.2, 0.5), u, "right", 1, spec, EDGE, best_offset=(-0.5, 0.1))
    assert set(got) == {"arplace", "fixed", "fixed-best"}
    assert got["fixed"].base == pytest.approx((-0.45, 0.65))          # the offset from the foot
    assert got["fixed-best"].base == pytest.approx((-0.5, 0.3))
    left = decide(shipped, (0.25, 0.2, -0.5), u, "left", 1, spec, EDGE, best_offset=(-0.5, 0.1))
    assert left["fixed-best"].base == pytest.approx((-0.5, 0.1))     # mirrored: 0.2 - 0.1
    assert got["arplace"].predicted >= got["fixed"].predicted        # the best cell is best
    assert got["arplace"].base[0] < 0                                # in front of the table
    again = decide(shipped, (0.25, 0.2, 0.5), u, "right", 1, spec, EDGE, best_offset=(-0.5, 0.1))
    assert again == got


def test_fixed_best_stands_where_the_most_training_poses_succeed(shipped):
    xs, ys, share = training_success_map(shipped, 0.02)
    dx, dy = best_fixed_offset(shipped, 0.02)
    i, j = int(np.argmin(abs(xs - dx))), int(np.argmin(abs(ys - dy)))
    assert share[i, j] == share.max() >= 0.9
    paper = share[int(np.argmin(abs(xs + 0.45))), int(np.argmin(abs(ys - 0.45)))]
    assert share[i, j] > paper                                       # better than FIXED's offset
    assert mirrored((dx, dy), "left") == (dx, -dy) and mirrored((dx, dy), "right") == (dx, dy)


def test_uncertainty_is_checked():
    with pytest.raises(ValueError, match="obj_sigma"):
        Uncertainty((0.1, -0.1, 0.0), 0.0)
    with pytest.raises(ValueError, match="rob_sigma"):
        Uncertainty((0.1, 0.1, 0.0), float("nan"))


# -- statistics ----------------------------------------------------------------------------


def test_chi2_p_is_scipys_and_identical_outcomes_give_one():
    from scipy.stats import chi2_contingency

    assert stats.chi2_p(90, 100, 70, 100) == pytest.approx(
        chi2_contingency([[90, 10], [70, 30]]).pvalue)
    assert stats.chi2_p(90, 100, 70, 100) < 0.01 < stats.chi2_p(80, 100, 75, 100)
    assert stats.chi2_p(100, 100, 100, 100) == 1.0 and stats.chi2_p(0, 50, 0, 50) == 1.0
    with pytest.raises(ValueError):
        stats.chi2_p(11, 10, 5, 10)


def test_reliability_of_a_predictor_whose_truth_is_known():
    rng = np.random.default_rng(1)
    truth = rng.choice([0.3, 0.6, 0.85, 0.97], 4000)
    outcomes = rng.random(4000) < truth
    honest = stats.reliability_table(truth, outcomes, (0, 0.5, 0.8, 0.9, 1.0))
    assert [b.count for b in honest] == [int(np.sum(truth == p)) for p in (0.3, 0.6, 0.85, 0.97)]
    assert all(b.inside for b in honest) and [b.groups for b in honest] == [1, 1, 1, 1]
    for b in honest:
        assert b.ci_low <= b.observed <= b.ci_high and b.low <= b.mean_predicted < b.high + 1e-12
    assert stats.brier(truth, outcomes) == pytest.approx(np.mean(truth * (1 - truth)), abs=0.01)
    # A model that promises 0.9 and delivers 0.6 is caught.
    boast = np.full(500, 0.9)
    delivered = rng.random(500) < 0.6
    (b,) = stats.reliability_table(boast, delivered, (0, 0.5, 0.8, 0.9, 1.0))
    assert b.label == "[0.90, 1.00]" and not b.inside and b.ci_high < 0.9
    assert stats.brier(boast, delivered) > stats.brier(np.full(500, 0.6), delivered)


def test_reliability_input_is_checked():
    with pytest.raises(ValueError, match="bins"):
        stats.reliability_table([0.5], [True], (0.2, 1.0))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        stats.reliability_table([1.5], [True], (0, 1))
    with pytest.raises(ValueError, match="one length"):
        stats.brier([0.5, 0.2], [True])
    assert stats.binomial_interval(0, 10)[0] == 0.0 and stats.binomial_interval(10, 10)[1] == 1.0


# -- the learning curve --------------------------------------------------------------------


def test_learning_curve_on_a_known_region():
    rng = np.random.default_rng(2)
    bases = rng.uniform(-1, 1, (600, 2))
    success = np.hypot(*bases.T) < 0.5
    test, pool = np.arange(450, 600), np.arange(450)
    blocked = np.hypot(*bases[test].T) > 0.8             # a filter that is never wrong
    without = curve(bases, success, pool, bases[test], success[test], np.zeros(150, bool),
                    (10, 50, 450), 4, 0, "without")
    assert without[0].mean < without[-1].mean and without[-1].mean > 0.95
    assert without[-1].std == 0.0 and without[0].repeats == 4
    passed = pool[np.hypot(*bases[pool].T) <= 0.8]
    with_ = curve(bases, success, passed, bases[test], success[test], blocked,
                  (10, 50, 450), 4, 0, "with")
    assert with_[0].mean >= without[0].mean and with_[-1].mean is None   # pool too small for 450
    assert without[-1].executed_mean == without[-1].mean              # nothing blocked
    scored = curve(bases, success, pool, bases[test], success[test], np.zeros(150, bool),
                   (50,), 4, 0, "without", test_executed=~blocked)[0]
    assert scored.mean == without[1].mean and scored.executed_mean < scored.mean
    # The blocked test positions are easy (always failures): fewer right among the rest.
    ran = ~blocked
    assert with_[1].executed_mean < with_[1].mean and with_[1].executed_std is not None
    assert with_[1].mean == pytest.approx((ran.sum() * with_[1].executed_mean + (~ran).sum()) / 150)
    again = curve(bases, success, pool, bases[test], success[test], np.zeros(150, bool),
                  (10, 50, 450), 4, 0, "without")
    assert again == without


def test_levels_off_needs_the_curve_to_stay_up():
    pts = [CurvePoint(s, m, 0.0, 1) for s, m in ((10, 0.80), (20, 0.95), (40, 0.90), (80, 0.95),
                                                  (160, 0.955), (300, None))]
    assert levels_off(pts, 0.955) == 80
    assert levels_off(pts, 0.99) is None


# -- reduced runs with physics -------------------------------------------------------------


def test_robustness_rows_and_determinism_across_workers(tiny_robustness, tmp_path):
    one, two = tiny_robustness[1], tiny_robustness[2]
    assert [r.vary for r in one.rows] == ["object", "robot", "both"]
    assert [(r.obj_sigma, r.rob_sigma) for r in one.rows] == [(0.1, 0.05), (0.05, 0.1), (0.1, 0.1)]
    for r in one.rows:
        assert 0.0 <= r.arplace <= 1.0 and 0.0 <= r.fixed <= 1.0 and 0.0 <= r.p_value <= 1.0
        assert r.arplace == r.arplace_successes / TINY and r.trials == TINY
        assert r.p_value == stats.chi2_p(r.arplace_successes, TINY, r.fixed_successes, TINY)
        assert r.p_best == stats.chi2_p(r.arplace_successes, TINY, r.fixed_best_successes, TINY)
        assert r.against_best == "tie"                               # 2 trials prove nothing
        assert sum(r.arplace_failures.values()) == TINY - r.arplace_successes
    assert one.rows == two.rows                                   # 1 worker or 2: the same
    assert one.info.trials == 3 * TINY * 3 and one.info.executor == "processes:1"
    data = plain(one.as_dict())
    assert {"vary", "sigma", "arplace", "fixed", "p_value", "fixed_best", "p_best",
            "against_best"} <= set(data["rows"][0])
    assert data["fixed_best_offset"] == list(one.best_offset)
    assert {"command", "model", "seed", "wall_s", "physical_trials"} <= set(data) and data["trials"] == TINY
    written = write_outputs(one, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "robustness-fragment.md", "robustness.json", "robustness.md", "robustness.png"]
    assert len(written) == 4 and (tmp_path / "robustness.png").read_bytes()[:4] == b"\x89PNG"
    fragment = (tmp_path / "robustness-fragment.md").read_text()
    assert "![figure 19](robustness.png)" in fragment and "Paper" in fragment
    assert "FIXED-BEST" in fragment and "tie" in fragment
    assert all(h[:16] in fragment for h in one.info.model["data_hash"].values())


def test_panels_share_the_condition_they_have_in_common():
    bars = panel_conditions((0.0, 0.05), 0.05)
    assert len(bars) == 6 and len({(o, r) for _, _, o, r in bars}) == 4


def test_calibration_reduced(shipped, tmp_path):
    result = run_calibration(shipped, poses=2, trials_per_pose=3, seed=1,
                             choice=ExecutorChoice(1), progress=False)
    assert len(result.poses) == 2 and sum(b.count for b in result.bins) == 6
    assert result.info.trials == 2 * (3 + 1)                     # plus one control per pose
    for p in result.poses:
        assert 0.0 <= p.predicted <= 1.0 and 0 <= p.successes <= p.trials == 3
        assert p.arm == choose_arm(p.dpsi)
    v = result.model_verdicts
    assert v["inside"] + v["outside"] == 6
    assert 0.0 <= result.brier <= 1.0 and result.table().startswith("| predicted P |")
    data = plain(result.as_dict())
    assert {"bins", "brier", "poses", "observed", "mean_predicted", "command", "model"} <= set(data)
    assert {"bin", "count", "mean_predicted", "observed", "ci_low", "ci_high"} <= set(data["bins"][0])
    plot_reliability(result, tmp_path / "r.png")
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"
    assert list(result.pictures()) == ["calibration.png"] and result.rows == result.bins


def test_every_experiment_returns_the_one_result_shape():
    from rpl.evaluation.accuracy_curve import AccuracyResult
    from rpl.evaluation.calibration import CalibrationResult
    from rpl.evaluation.least_commitment import LeastCommitmentResult
    from rpl.evaluation.plan_ab import PlanABResult
    from rpl.evaluation.results import Result
    from rpl.evaluation.robustness import RobustnessResult

    members = [m for m in vars(Result) if not m.startswith("_")] + list(Result.__annotations__)
    assert set(members) == {"name", "info", "rows", "as_dict", "table", "fragment", "pictures"}
    for cls in (AccuracyResult, CalibrationResult, LeastCommitmentResult, PlanABResult, RobustnessResult):
        fields = set(getattr(cls, "__dataclass_fields__", {}))
        assert all(m in fields or hasattr(cls, m) for m in members), cls


def test_calibration_poses_are_off_the_grid_and_in_range(shipped):
    poses = calibration_poses(shipped, 30, 0)
    assert poses.shape == (30, 2) and np.array_equal(poses, calibration_poses(shipped, 30, 0))
    (xlo, xhi), (plo, phi) = shipped.arm("right").object_range
    assert poses[:, 0].min() >= xlo and poses[:, 0].max() <= xhi
    assert poses[:, 1].min() >= plo and poses[:, 1].max() <= phi
    assert grid_distance(shipped, poses) > 0.005


def test_depth_is_the_signed_distance_from_the_model_boundary(shipped):
    from rpl.evaluation.calibration import model_verdict

    poly = shipped.arm("right").boundary(0.25, 0.5)
    centre = poly.mean(axis=0)
    in_range, inside, depth = model_verdict(shipped, "right", (0.25, 0.1, 0.5),
                                            (centre[0], centre[1] + 0.1))
    assert in_range and inside and depth > 0.05
    far = model_verdict(shipped, "right", (0.25, 0.0, 3.1), (-3.0, 0.0))  # handle straight away
    assert not far[0] and not far[1] and far[2] < -1.0


def test_plan_ab_reports_on_seeds_the_planner_did_not_decide_on():
    from rpl.evaluation.plan_ab import held_out_seeds, run_plan_ab, seed_text

    assert held_out_seeds(0, 3, 10) == range(100, 110) and held_out_seeds(5, 3, 2) == range(105, 107)
    assert held_out_seeds(0, 150, 2) == range(150, 152)          # past the planner's seeds
    assert seed_text([0, 1, 2]) == "0-2" and seed_text([4]) == "4" and seed_text([1, 3]) == "1, 3"
    with pytest.raises(ValueError, match="also the planner's"):
        run_plan_ab(None, "plan.rpl", [0.4], "apart", range(3), ExecutorChoice(1), held_out=[2, 3])


def test_run_trials_turns_its_progress_bar_off_when_asked(monkeypatch):
    from rpl.evaluation import physical_trials

    class Stop(Exception):
        pass

    seen = {}

    def bar(total, desc, unit="trial", enabled=None):
        seen.update(unit=unit, enabled=enabled)
        raise Stop

    monkeypatch.setattr(physical_trials, "progress_bar", bar)
    trial = physical_trials.PhysicalTrial("left", (0.0, 0.0, 0.0), (-0.5, 0.0, 0.0), (0.0, 0.0, 0.0), (-0.5, 0.0, 0.0))
    with pytest.raises(Stop):
        physical_trials.run_trials([trial], progress=False)
    assert seen == {"unit": "trial", "enabled": False}
