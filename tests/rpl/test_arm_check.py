"""A place is checked where the model cannot vouch for it: the look before a grasp must see the
object from the cell, and near a wall or another table the grasp's arm motion is planned from
its best cells before one is taken."""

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
        assert checked_pose(found, grasp(), pm, seed=0) == (best, p, found.best[1], "")
    # True: the mean and CHECK_SAMPLES - 1 draws of the belief were planned, from the best cell.
    pm = Planner(spec, lambda base, believed: True)
    checked_pose(found, grasp(), pm, seed=0)
    assert len(pm.asked) == CHECK_SAMPLES and pm.asked[0] == (best, MUG)
    assert {b for b, _ in pm.asked} == {best} and len({o for _, o in pm.asked}) == CHECK_SAMPLES


def test_a_blocked_cell_is_passed_over_for_the_next_best_that_plans():
    spec, found = found_near_wall()
    best, p = found.best[0].best_pose()
    pm = Planner(spec, lambda base, believed: math.dist(base[:2], best[:2]) > 1e-6)
    pose, q, _, why = checked_pose(found, grasp(), pm, seed=0)
    assert why == "" and pose != best and q <= p and math.dist(pose[:2], best[:2]) >= CHECK_SPACING - 1e-9
    # The same seed, the same choice.
    assert checked_pose(found, grasp(), Planner(spec, pm.rule), seed=0)[:2] == (pose, q)


def test_where_no_cell_plans_every_pose_p_is_the_model_times_the_share_that_plans():
    spec, found = found_near_wall()
    best, p = found.best[0].best_pose()
    nowhere = Planner(spec, lambda base, believed: False)
    pose, q, _, why = checked_pose(found, grasp(), nowhere, seed=0)
    assert why == "arm-blocked" and q == 0.0 and pose == best
    # Only the belief's mean plans, from every cell: a checked cell at a fifth of its P.
    mean_only = Planner(spec, lambda base, believed: believed == MUG)
    pose, q, _, why = checked_pose(found, grasp(), mean_only, seed=0)
    top = max(c[0].probabilities.max() for c in found.candidates)
    assert why == "arm-blocked" and p / CHECK_SAMPLES - 1e-12 <= q <= top / CHECK_SAMPLES + 1e-12
    assert pose in {b for b, _ in mean_only.asked}


def test_nothing_is_checked_with_no_wall_or_other_table_near():
    spec = kitchen(4.0)
    spec = dataclasses.replace(spec, walls=())
    found = search_place(shared_model(), spec, grasp(), seed=0, start=START)
    pm = Planner(spec, lambda base, believed: False)
    best, p = found.best[0].best_pose()
    assert checked_pose(found, grasp(), pm, seed=0) == (best, p, found.best[1], "") and pm.asked == []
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


SIDE_STAND = (1.9846, 0.4141, -1.5708)
SIDE_MUG = (2.3976, -0.0804, 2.4925)
"""A low table (0.76 m), the mug 0.41 m to the left of a stand before it: the idle left arm hides
it from the head camera (a stand the pipeline's ARPlace once chose with P 0.97)."""


def side_world() -> WorldSpec:
    from projection.specs import NoiseSpec

    return WorldSpec("side", (TableSpec("table", 1.794, -0.336, 0.0, (1.516, 0.725), 0.761),),
                     (ObjectSpec("mug", "table", *SIDE_MUG),), RobotSpec(0.94, -1.87, 0.93),
                     NoiseSpec.noiseless())


def test_the_view_check_sees_what_the_look_sees_and_moves_nothing():
    from projection import can_see_from, navigation, perceive

    world = World(side_world(), seed=0)
    before = (world.robot_pose(), {a: q.copy() for a, q in world.commanded.items()}, world.head,
              world.perception_rng.bit_generator.state, len(world.log), world.clock.now())
    assert not can_see_from(world, "mug", SIDE_STAND, SIDE_MUG)          # the left arm is in the way
    assert can_see_from(world, "mug", (2.25, 0.4141, -1.5708), SIDE_MUG)  # 27 cm to its right it is not
    after = (world.robot_pose(), world.commanded, world.head, world.perception_rng.bit_generator.state,
             len(world.log), world.clock.now())
    assert before[0] == after[0] and before[2:] == after[2:]
    assert all(np.array_equal(before[1][a], after[1][a]) for a in before[1])
    for stand, seen in ((SIDE_STAND, False), ((2.25, 0.4141, -1.5708), True)):
        navigation.teleport(world, stand)
        world.beliefs.arrive(stand)
        assert perceive(world, "mug").success is seen
    with pytest.raises(ValueError, match="unknown object"):
        can_see_from(world, "cup-9", SIDE_STAND, SIDE_MUG)
    world.close()


class Looker(InMemoryProcessModules):
    """Process modules whose look is a rule of the base pose."""

    def __init__(self, spec: WorldSpec, rule):
        super().__init__({"mug": {}}, spec=spec)
        self.rule, self.asked = rule, []

    def can_see_from(self, name, base, believed):
        self.asked.append((tuple(base), tuple(believed)))
        return self.rule(base, believed)


def test_a_cell_the_look_cannot_see_from_is_passed_over_with_or_without_a_wall():
    spec = dataclasses.replace(kitchen(4.0), walls=())
    found = search_place(shared_model(), spec, grasp(), seed=0, start=START)
    best, p = found.best[0].best_pose()
    hidden = Looker(spec, lambda base, believed: math.dist(base[:2], best[:2]) > 1e-6)
    pose, q, _, why = checked_pose(found, grasp(), hidden, seed=0)
    assert why == "" and pose != best and q <= p and math.dist(pose[:2], best[:2]) >= CHECK_SPACING - 1e-9
    assert hidden.asked[0] == (best, MUG) and all(b != best for b, _ in hidden.asked[1:])
    assert (pose, MUG) in hidden.asked   # the cell taken was seen for its mean and its draws
    # Seen from nowhere: P 0 and the note says why.
    nowhere = Looker(spec, lambda base, believed: False)
    assert checked_pose(found, grasp(), nowhere, seed=0) == (best, 0.0, found.best[1], "view-blocked")
    note = blocked_notes(grasp(), "view-blocked")[0]
    assert note.reason == "view-blocked" and "the look before the grasp sees" in note.text


def test_the_resolver_moves_off_a_stand_where_the_robots_own_arm_hides_the_mug():
    from rpl.world_modules import WorldProcessModules

    spec = side_world()
    mug = Designator(S("object"), ((S("type"), (S("cup"),)), (S("name"), (S("mug"),))),
                     belief=Belief("mug", SIDE_MUG, COV))
    location = Designator(S("location"), ((S("to"), (S("pick-up"),)), (S("object"), (mug,)),
                                          (S("arm"), (S("left"),))))
    world = World(spec, seed=0)
    try:
        pm = WorldProcessModules(world)
        resolution = ARPlaceLocation(shared_model()).resolve(location, pm)
        assert resolution.strategy == "arplace" and resolution.probability > 0.5
        assert pm.can_see_from("mug", resolution.pose, SIDE_MUG)
        assert WorldProcessModules(world, reperceive=False).can_see_from("mug", SIDE_STAND, SIDE_MUG) is None
    finally:
        world.close()
