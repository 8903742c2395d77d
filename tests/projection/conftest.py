"""Shared fixtures of the projection tests."""

import pytest

from projection import navigation
from projection.arm import manipulation
from projection.arm.manipulation import pick_up
from projection.specs import NoiseSpec
from projection.world import World
from projection.worlds import two_cups

BASE = (0.05, 0.1, 0.0)   # 0.55 m in front of table-1's edge, facing two mugs 0.2 m apart


@pytest.fixture(scope="module")
def holding_left():
    """The left hand holds cup-1, lifted; the right arm's straight way to cup-2 passes through it."""
    spec = two_cups(0.2, 0.0, NoiseSpec.noiseless())
    with World(spec, seed=0) as w:
        navigation.teleport(w, BASE)
        w.beliefs.arrive(BASE)
        assert pick_up(w, "cup-1", "left", spec.object("cup-1").pose).success
        manipulation._sync_planning(w, {"cup-2": spec.object("cup-2").pose})
        yield w
