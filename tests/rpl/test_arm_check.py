"""A place is checked for the arm where the model cannot vouch for it: near a wall or another
table, the grasp's arm motion is planned from its best cells before one is taken."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from arplace.online.modelfile import shared_model
from projection.arm.manipulation import can_pick_from
from projection.belief import Belief
from projection.specs import ObjectSpec, RobotSpec, TableSpec, WallSpec, WorldSpec
from projection.world import World
from rpl.arplace_locations import (ARM_SWEEP, CHECK_SAMPLES, CHECK_SPACING, UNCALIBRATED, ARPlaceLocation,
                                   PickUp, blocked_notes, checked_pose, search_place)
from rpl.designators import Designator
from rpl.sexp import Symbol as S
from rpl.testing import InMemoryProcessModules

COV = ((0.01 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2))
START = (-2.0, 0.0, 0.0)
MUG = (0.6, 0.95, -1.5)
"""Towards the back of a counter 0.9 m deep, near its north end, the handle to the end: the
model's best stand is off that end, beside the wall the counter stands against."""


def kitchen(east_wall: float) -> WorldSpec:
    """The counter (0.9 m deep) with the mug, in a room whose east wall is at `east_wall`."""
    x0, y0, y1 = -4.0, -3.0, 3.0
    walls = (WallSpec("wall-n", x0, y1, east_wall, y1), WallSpec("wall-s", x0, y0, east_wall, y0),
             WallSpec("wall-e", east_wall, y0, east_wall, y1), WallSpec("wall-w", x0, y0, x0, y1))
    return WorldSpec("kitchen", (TableSpec("counter", 0.45, 0.0, 0.0, (0.9, 2.4), 0.85),),
                     (ObjectSpec("mug", "counter", *MUG),), RobotSpec(*START), walls=walls)


def grasp(arm: str = "left", mean=MUG) -> list[PickUp]:
    return [PickUp("mug", Belief("mug", mean, COV), arm)]


def best_stand(spec: WorldSpec) -> tuple[float, float, float]:
    found = search_place(shared_model(), spec, grasp(), seed=0, start=START)
    return found.best[0].best_pose()[0]


def test_a_wall_beside_the_stand_blocks_the_arm_and_the_check_moves_nothing():
    against, free = kitchen(0.95), kitchen(4.0)
    stand = best_stand(against)
    assert stand[1] > 1.2 and stand[0] < 0.95   # off the north end, beside the east wall
    world = World(free, seed=3)
    assert can_pick_from(world, "mug", "left", stand, MUG)
    world.close()
    world = World(against, seed=3)
    before = (world.robot_pose(), {a: q.copy() for a, q in world.commanded.items()},
              world.planning_rng.bit_generator.state, len(world.log), world.clock.now())
    assert not can_pick_from(world, "mug", "left", stand, MUG)
    after = (world.robot_pose(), world.commanded, world.planning_rng.bit_generator.state, len(world.log),
             world.clock.now())
    assert before[0] == after[0] and before[2:] == after[2:]
    assert all(np.array_equal(before[1][a], after[1][a]) for a in before[1])
    # An unknown arm is an error.
    with pytest.raises(ValueError, match="unknown arm"):
        can_pick_from(world, "mug", "middle", stand, MUG)
    world.close()


class Planner(InMemoryProcessModules):
    """Process modules whose arm planning is a rule of the base pose and the object pose."""

    def __init__(self, spec: WorldSpec, rule):
        super().__init__({"mug": {}}, spec=spec)
        self.rule, self.asked = rule, []

    def can_pick_from(self, name, arm, base, believed):
        self.asked.append((tuple(base), tuple(believed)))
        return self.rule(base, believed)


def found_near_wall():
    spec = kitchen(0.95)
    return spec, search_place(shared_model(), spec, grasp(), seed=0, start=START)


def test_where_every_pose_plans_the_best_cell_is_taken_as_the_model_rates_it():
    spec, found = found_near_wall()
    best, p = found.best[0].best_pose()
    for verdict in (True, None):
        pm = Planner(spec, lambda base, believed: verdict)
        assert checked_pose(found, grasp(), pm, seed=0) == (best, p, found.best[1], True)
    # True: the mean and CHECK_SAMPLES - 1 draws of the belief were planned, from the best cell.
    pm = Planner(spec, lambda base, believed: True)
    checked_pose(found, grasp(), pm, seed=0)
    assert len(pm.asked) == CHECK_SAMPLES and pm.asked[0] == (best, MUG)
    assert {b for b, _ in pm.asked} == {best} and len({o for _, o in pm.asked}) == CHECK_SAMPLES


def test_a_blocked_cell_is_passed_over_for_the_next_best_that_plans():
    spec, found = found_near_wall()
    best, p = found.best[0].best_pose()
    pm = Planner(spec, lambda base, believed: math.dist(base[:2], best[:2]) > 1e-6)
    pose, q, _, model_p = checked_pose(found, grasp(), pm, seed=0)
    assert model_p and pose != best and q <= p and math.dist(pose[:2], best[:2]) >= CHECK_SPACING - 1e-9
    # The same seed, the same choice.
    assert checked_pose(found, grasp(), Planner(spec, pm.rule), seed=0)[:2] == (pose, q)


def test_where_no_cell_plans_every_pose_p_is_the_model_times_the_share_that_plans():
    spec, found = found_near_wall()
    best, p = found.best[0].best_pose()
    nowhere = Planner(spec, lambda base, believed: False)
    pose, q, _, model_p = checked_pose(found, grasp(), nowhere, seed=0)
    assert not model_p and q == 0.0 and pose == best
    # Only the belief's mean plans, from every cell: a checked cell at a fifth of its P.
    mean_only = Planner(spec, lambda base, believed: believed == MUG)
    pose, q, _, model_p = checked_pose(found, grasp(), mean_only, seed=0)
    top = max(c[0].probabilities.max() for c in found.candidates)
    assert not model_p and p / CHECK_SAMPLES - 1e-12 <= q <= top / CHECK_SAMPLES + 1e-12
    assert pose in {b for b, _ in mean_only.asked}


def test_nothing_is_checked_with_no_wall_or_other_table_near():
    spec = kitchen(4.0)
    spec = dataclasses.replace(spec, walls=())
    found = search_place(shared_model(), spec, grasp(), seed=0, start=START)
    pm = Planner(spec, lambda base, believed: False)
    best, p = found.best[0].best_pose()
    assert checked_pose(found, grasp(), pm, seed=0) == (best, p, found.best[1], True) and pm.asked == []
    assert ARM_SWEEP > 1.0


def test_the_resolver_notes_a_place_whose_arm_the_check_found_blocked():
    spec = kitchen(0.95)
    mug = Designator(S("object"), ((S("type"), (S("cup"),)), (S("name"), (S("mug"),))),
                     belief=Belief("mug", MUG, COV))
    location = Designator(S("location"), ((S("to"), (S("pick-up"),)), (S("object"), (mug,)),
                                          (S("arm"), (S("left"),))))
    resolution = ARPlaceLocation(shared_model()).resolve(location, Planner(spec, lambda base, believed: False))
    assert resolution.strategy == "arplace" and resolution.probability == 0.0
    assert [(n.kind, n.obj) for n in resolution.notes if n.reason == "arm-blocked"] == [(UNCALIBRATED, "mug")]
    assert blocked_notes(grasp())[0].text.startswith("ARPlace's probability for mug is the model's times")
    # Where the arm plans, the same location is the model's best place, without the note.
    resolution = ARPlaceLocation(shared_model()).resolve(location, Planner(spec, lambda base, believed: True))
    assert resolution.probability > 0.5 and not any(n.reason == "arm-blocked" for n in resolution.notes)


SIDE_TABLE = Path(__file__).resolve().parents[2] / "examples" / "worlds" / "side-table.rpl"


def test_a_put_down_is_planned_only_by_the_arm_that_holds_the_mug_and_moves_nothing():
    from projection import pick_up
    from projection.arm.manipulation import can_put_down_from
    from projection.worldfile import load_world

    from projection import navigation

    spec = load_world(SIDE_TABLE)
    cup = spec.object("cup-1")
    found = search_place(shared_model(), spec, [PickUp("cup-1", Belief("cup-1", (cup.x, cup.y, cup.yaw), COV), "left")],
                         seed=0)
    stand = found.best[0].best_pose()[0]
    world = World(spec, seed=2)
    navigation.teleport(world, stand)   # the robot is put at its stand, as a trial does
    world.beliefs.arrive(stand)
    assert pick_up(world, "cup-1", "left", (cup.x, cup.y, cup.yaw)).success
    before = (world.robot_pose(), world.planning_rng.bit_generator.state, len(world.log), world.clock.now())
    assert can_put_down_from(world, "cup-1", "left", stand, (0.75, 0.0, 1.5708))
    assert not can_put_down_from(world, "cup-1", "right", stand, (0.75, 0.0, 1.5708))   # holds nothing
    assert not can_put_down_from(world, "cup-1", "left", stand, (0.0, 0.0, 0.0))        # on no table
    assert before == (world.robot_pose(), world.planning_rng.bit_generator.state, len(world.log),
                      world.clock.now())
    world.close()


def test_a_put_down_place_near_a_wall_is_checked_for_the_arm():
    from rpl.put_down_locations import PutDownLocation

    spec = kitchen(0.95)       # the target where the mug stands: its best stand is beside the wall
    target = Designator(S("location"), ((S("pose"), MUG),))
    location = Designator(S("location"), ((S("to"), (S("put-down"),)), (S("location"), (target,)),
                                          (S("arm"), (S("left"),))))

    class Holding(Planner):
        def can_put_down_from(self, name, arm, base, target_pose):
            self.asked.append((tuple(base), tuple(target_pose)))
            return self.rule(base, target_pose)

    free = Holding(spec, lambda base, pose: True)
    free.holding_arms = {"left": "mug"}
    kept = PutDownLocation(shared_model()).resolve(location, free)
    assert kept.strategy == "arplace" and kept.probability > 0.5 and free.asked   # the wall is near: checked
    assert not any(n.reason == "arm-blocked" for n in kept.notes)
    blocked = Holding(spec, lambda base, pose: False)
    blocked.holding_arms = {"left": "mug"}
    answer = PutDownLocation(shared_model()).resolve(location, blocked)
    assert answer.probability == 0.0 and [n.reason for n in answer.notes if n.kind == UNCALIBRATED] == ["arm-blocked"]
    note = next(n for n in answer.notes if n.reason == "arm-blocked")
    assert "put-down can be planned" in note.text and "target poses" in note.text
