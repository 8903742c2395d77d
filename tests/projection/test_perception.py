"""Perception with the head camera: field of view, occlusion, one look at many objects, the
belief store by name."""

import math

import pytest

from projection import camera
from projection.perception import PERCEIVE_TIME, perceive
from projection.pickup_trials import place_object
from projection.specs import NoiseSpec, ObjectSpec, RobotSpec, TableSpec, WallSpec, WorldSpec
from projection.world import World
from projection.worlds import two_cups
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.sexp import Symbol
from rpl.world_modules import WorldProcessModules


def _cups_in_front(walls=()) -> WorldSpec:
    """Two mugs 0.4 m apart, 1.55 m in front of the robot: both fit into one view."""
    table = TableSpec("table-1", 1.1, 0.0, 0.0, (1.0, 2.4), 0.75)
    cups = (ObjectSpec("cup-1", "table-1", 0.75, 0.2, math.pi / 2),
            ObjectSpec("cup-2", "table-1", 0.75, -0.2, math.pi / 2))
    return WorldSpec("front", (table,), cups, RobotSpec(-0.8, 0.0, 0.0), NoiseSpec(), tuple(walls))


def _named(name: str) -> Designator:
    return Designator(Symbol("object"), ((Symbol("name"), (Symbol(name),)),))


def test_a_wall_hides_a_mug():
    screen = WallSpec("screen", -0.3, -0.8, -0.3, 1.0, 0.1, 2.0)
    spec = two_cups()
    spec = WorldSpec("screened", spec.tables, spec.objects, spec.robot, spec.noise, (screen,))
    with World(spec, seed=0) as w:
        out = perceive(w, "cup-1")
        assert not out.success and out.reason == "occluded" and out.belief is None
        assert w.beliefs == {} and not any(r.kind == "object-perceived" for r in w.log)
        with pytest.raises(PlanFailure) as failure:
            WorldProcessModules(w).perceive(_named("cup-2"))
        assert failure.value.kind == "object-not-found" and "occluded" in failure.value.message


def test_one_look_perceives_both_mugs_each_with_its_own_noise():
    with World(_cups_in_front(), seed=3) as w:
        out = perceive(w, "cup-1")
        assert out.success and out.details["seen"] == ("cup-1", "cup-2")
        perceived = [r for r in w.log if r.kind == "object-perceived"]
        assert [r.data["object"] for r in perceived] == ["cup-1", "cup-2"]
        assert perceived[0].time == perceived[1].time
        errors = [math.dist(w.beliefs[n].mean[:2], w.object_pose(n)[:2]) for n in ("cup-1", "cup-2")]
        assert all(0 < e < 0.1 for e in errors) and errors[0] != errors[1]


def test_the_belief_store_is_keyed_by_name_and_designators_read_it():
    with World(_cups_in_front(), seed=1) as w:
        pms = WorldProcessModules(w)
        first = pms.perceive(_named("cup-1"))
        assert first.name == "cup-1" and set(pms.beliefs) == {"cup-1", "cup-2"}
        assert pms.belief_of(_named("cup-2")) == w.beliefs["cup-2"]   # seen, never asked for
        before = w.beliefs["cup-2"].cov_matrix
        again = pms.perceive(_named("cup-2"))                         # same stand: fused
        assert again.name == "cup-2" and again.cov_matrix[0, 0] < before[0, 0]
        assert set(w.beliefs) == {"cup-1", "cup-2"}
        assert all(b.name == n for n, b in w.beliefs.items())


def test_an_object_moved_out_of_the_expected_view_is_not_found():
    with World(_cups_in_front(), seed=0) as w:
        place_object(w, "cup-1", (0.75, 1.15, math.pi / 2))    # 0.95 m from where the map has it
        w.step(6)
        out = perceive(w, "cup-1")                                 # the head turns to the map's pose
        assert not out.success and out.reason == "not-in-view"
        assert "cup-1" not in w.beliefs and "cup-2" in w.beliefs  # what was in view is perceived


def test_turning_the_head_takes_time():
    with World(_cups_in_front(), seed=0) as w:
        start = w.head
        first = perceive(w, "cup-1")                               # from the rest pose
        assert first.duration == pytest.approx(PERCEIVE_TIME + camera.turn_time(start, w.head))
        again = perceive(w, "cup-1")                               # a small correction only
        other = perceive(w, "cup-2")                               # 0.26 rad to the right
        assert PERCEIVE_TIME < again.duration < PERCEIVE_TIME + 0.02 < other.duration


def test_out_of_range_fails_cleanly():
    spec = two_cups(noise=NoiseSpec(max_range=1.0))
    with World(spec, seed=0) as w:
        out = perceive(w, "cup-1")
        assert not out.success and out.reason == "out-of-range" and "cup-1" not in w.beliefs


def _mahalanobis(belief, truth) -> float:
    import numpy as np

    err = np.array(belief.mean) - np.array(truth)
    err[2] = math.remainder(err[2], 2 * math.pi)
    return float(err @ np.linalg.solve(belief.cov_matrix, err))


def test_a_belief_is_as_wide_as_its_error_from_the_start_and_after_a_drive():
    """The robot knows its start pose: a look from there carries the measurement's noise alone,
    not the localization error Σ_rob, which only an arrival brings (the beliefs of a look from
    the start were several times too wide in position at a large Σ_rob, and ARPlace's P too
    low). Over many seeds the error's squared Mahalanobis distance averages about 3 (x, y, yaw)
    both ways."""
    import numpy as np

    from projection.navigation import navigate

    spec = _cups_in_front()
    spec = WorldSpec(spec.name, spec.tables, spec.objects, spec.robot,
                     NoiseSpec((0.1, 0.1, 0.05), 0.01, 0.005, 0.05, 0.02, 6.0))
    start, driven = [], []
    with World(spec, seed=0) as w:
        for seed in range(40):
            w.reset(seed)
            assert np.allclose(w.beliefs.robot_cov, 0.0)
            assert perceive(w, "cup-1").success
            start.append(_mahalanobis(w.beliefs["cup-1"], spec.object("cup-1").pose))
            assert navigate(w, (-0.3, 0.1, 0.0)).success
            assert np.allclose(np.diag(w.beliefs.robot_cov), np.square(spec.noise.loc_std))
            assert perceive(w, "cup-1").success
            driven.append(_mahalanobis(w.beliefs["cup-1"], spec.object("cup-1").pose))
    assert 2.0 < np.mean(start) < 4.2 and 2.0 < np.mean(driven) < 4.2, (np.mean(start), np.mean(driven))
