"""The base's radius is the described robot's: world checks, FIXED and ARPlace's free cells use it."""

from __future__ import annotations

import dataclasses

import pytest

from projection import robotfile
from projection.belief import Belief
from projection.locations import EDGE_MARGIN, fixed_base_pose
from projection.specs import ROBOT_RADIUS, RobotSpec, SpecError, TableSpec, WorldSpec

TABLE = TableSpec("table", 0.5, 0.0, 0.0, (1.0, 1.6), 0.75)
WIDE = 0.45


@pytest.fixture
def wide_robot(monkeypatch):
    """two-panda described with a base of radius WIDE."""
    real = robotfile.shipped_robot
    wide = dataclasses.replace(real("two-panda"), radius=WIDE)
    monkeypatch.setattr(robotfile, "shipped_robot", lambda name="two-panda": wide if name == "two-panda" else real(name))


def world(x: float) -> WorldSpec:
    return WorldSpec("w", (TABLE,), robot=RobotSpec(x, 0.0, 0.0))


def test_the_default_robots_radius_is_the_constant():
    assert world(-1.0).robot_radius == ROBOT_RADIUS == robotfile.shipped_robot().radius


def test_a_wider_base_is_too_close_where_the_default_one_is_clear(wide_robot):
    spec = world(-0.4)                     # 0.4 m from the table
    assert spec.robot_radius == WIDE
    with pytest.raises(SpecError, match="radius 0.45 m"):
        spec.validate()
    world(-0.5).validate()


def test_fixed_and_arplace_keep_the_wider_base_clear_of_the_tables(wide_robot):
    from arplace.online.modelfile import shared_model
    from rpl.arplace_locations import PickUp, search_place

    spec = world(-1.5)
    x, y, _ = fixed_base_pose(spec, (0.2, 0.0, 0.0), "right")
    assert TABLE.distance(x, y) >= WIDE + EDGE_MARGIN - 1e-9
    cov = ((1e-4, 0.0, 0.0), (0.0, 1e-4, 0.0), (0.0, 0.0, 1e-3))
    grasp = [PickUp("mug", Belief("mug", (0.15, 0.0, 1.5), cov), "right")]
    place, edge = search_place(shared_model(), spec, grasp, seed=0).best
    assert edge.frame == (0.0, 0.0, 0.0)          # the near edge: x is minus the gap to the table
    (bx, by, _), p = place.best_pose()
    assert p > 0 and TABLE.distance(bx, by) >= WIDE
    front = place.probabilities[place.xs > -(WIDE + 0.02)][:, abs(place.ys) < TABLE.size[1] / 2]
    assert front.size and not front.any()


def test_the_default_base_may_stand_closer():
    from arplace.online.modelfile import shared_model
    from rpl.arplace_locations import PickUp, search_place

    cov = ((1e-4, 0.0, 0.0), (0.0, 1e-4, 0.0), (0.0, 0.0, 1e-3))
    grasp = [PickUp("mug", Belief("mug", (0.15, 0.0, 1.5), cov), "right")]
    place, _ = search_place(shared_model(), world(-1.5), grasp, seed=0).best
    assert place.probabilities[place.xs > -(WIDE + 0.02)][:, abs(place.ys) < TABLE.size[1] / 2].any()
