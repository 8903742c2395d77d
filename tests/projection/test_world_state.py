"""The clock, the log and the robot's belief store: each owns its state and changes it by its
own methods; readers get read-only views."""

import numpy as np
import pytest

from projection.belief import Belief, BeliefStore, View
from projection.clock import Clock
from projection.log import Log


def test_the_clock_moves_forward_only_until_a_reset():
    clock = Clock()
    clock.advance(1.5)
    clock.advance_to(2.0)
    assert clock.now() == 2.0
    with pytest.raises(ValueError, match="cannot go back"):
        clock.advance_to(1.0)
    clock.reset()
    assert clock.now() == 0.0


def test_the_log_stamps_records_with_the_clock_and_logs_only_moved_objects():
    clock = Clock()
    log = Log(clock)
    log.record_moved_objects({"cup-1": (0.0, 0.0, 0.75, 0.0)})
    clock.advance(0.5)
    log.record_moved_objects({"cup-1": (0.001, 0.0, 0.75, 0.0)})       # less than 5 mm: not logged
    log.record_moved_objects({"cup-1": (0.0, 0.0, 0.75, 0.1)})         # turned 0.1 rad: logged
    assert [(r.time, r.kind) for r in log] == [(0.0, "object-pose"), (0.5, "object-pose")]
    assert log[-1].data == {"object": "cup-1", "pose": (0.0, 0.0, 0.75, 0.1)} and len(log[1:]) == 1
    log.clear()
    log.record_moved_objects({"cup-1": (0.0, 0.0, 0.75, 0.1)})         # forgotten: logged again
    assert len(log) == 1


def test_the_belief_store_is_read_only_and_keeps_views_from_looks_only():
    store = BeliefStore((0.0, 0.0, 0.0))
    view = View(0, (1.0, 0.0, 0.0), np.eye(3))
    store.update("cup-1", Belief("cup-1", (1.0, 0.0, 0.0)), view)
    assert dict(store) == {"cup-1": Belief("cup-1", (1.0, 0.0, 0.0))} and store.view("cup-1") is view
    with pytest.raises(TypeError):
        store["cup-1"] = Belief("cup-1", (2.0, 0.0, 0.0))                # type: ignore[index]
    store.update("cup-1", Belief("cup-1", (2.0, 0.0, 0.0)))             # put down: no look behind it
    assert store.view("cup-1") is None and store["cup-1"].mean == (2.0, 0.0, 0.0)
    store.arrive((0.5, 0.0, 0.0))
    assert (store.robot, store.stand) == ((0.5, 0.0, 0.0), 1)
    store.clear((0.0, 0.0, 0.0))
    assert (store.robot, store.stand, len(store)) == ((0.0, 0.0, 0.0), 0, 0)


def test_a_world_lends_its_hands_and_joints_read_only():
    from projection.world import World
    from projection.worlds import single_mug

    with World(single_mug()) as w:
        with pytest.raises(TypeError):
            w.held["left"] = None                                        # type: ignore[index]
        with pytest.raises(TypeError):
            w.commanded["left"] = np.zeros(7)                            # type: ignore[index]
        assert [r.kind for r in w.log] == ["robot-pose", "object-pose"] and w.clock.now() == 0.0
