"""Acquisition of put-down trials on a tiny grid: conditions, pre-filter, store, dataset, learning."""

import pytest

from arplace.acquisition.acquire import acquire, check_prefilter, config_hash, describe, load_dataset
from arplace.acquisition.cells import Cell, TrialConditions, evaluate_cell
from arplace.acquisition.grid import TrialGrid
from arplace.acquisition.prefilter import prefilter_reason

PUT = TrialConditions(action="put-down")
HOLDING = TrialConditions(action="put-down", other_hand="holding")
GRID = TrialGrid(poses=(1, 2), bases=(3, 3), dx_obj=(0.3, 0.3), dpsi_obj=(0.0, 0.5),
                 dx_rob=(-1.1, -0.5), dy_rob=(0.0, 0.3))


@pytest.fixture(scope="module")
def acquired(tmp_path_factory):
    db = str(tmp_path_factory.mktemp("pd") / "pd.sqlite")
    return db, acquire(GRID, ("right",), db=db, workers=1, progress=False, conditions=HOLDING)


def test_conditions_name_the_action_and_keep_the_pick_up_description():
    assert "action" not in TrialConditions().describe()
    assert PUT.describe()["action"] == "put-down" and HOLDING.describe()["other_hand"] == "holding"
    hashes = {config_hash(describe(GRID, c)) for c in (TrialConditions(), PUT, HOLDING)}
    assert len(hashes) == 3
    assert HOLDING.name == "put-down, other hand holding" and TrialConditions().name == "pick-up"
    with pytest.raises(ValueError, match="unknown action"):
        TrialConditions(action="throw")
    with pytest.raises(ValueError, match="pick-up model is learned with the other hand free"):
        TrialConditions(other_hand="holding")


def test_the_capability_map_of_a_put_down_is_the_release_pose_s_ik():
    spec = PUT.spec()
    near = Cell("right", 0, 0, (0.3, 0.5), (-0.5, 0.3))
    far = Cell("right", 0, 1, (0.6, 1.5), (-1.1, 0.0))
    close = Cell("right", 0, 2, (0.3, 0.0), (-0.2, 0.3))
    verdicts = [prefilter_reason(spec, c.arm, *c.poses(PUT), PUT.held("right"))
                for c in (near, far, close)]
    assert verdicts == ["", "unreachable", "too-close"]


def test_a_put_down_cell_runs_the_put_down_trial():
    result = evaluate_cell(Cell("right", 0, 0, (0.3, 0.5), (-0.5, 0.3)), PUT)
    assert result.success and not result.prefiltered and result.sim_duration > 1.0
    assert len(result.details["placed"]) == 4


def test_acquiring_put_downs_stores_a_dataset_of_the_action(acquired):
    db, report = acquired
    assert report.status == "done" and report.action == "put-down, other hand holding"
    assert report.lines()[0].startswith("acquisition (put-down, other hand holding) ")
    data = load_dataset(db, "right", config=report.config)
    assert (data.action, data.other_hand) == ("put-down", "holding") and len(data) == 18
    assert data.success.any() and (~data.success).any()
    again = acquire(GRID, ("right",), db=db, workers=1, progress=False, conditions=HOLDING)
    assert again.evaluated == 0 and again.resumed == 18 and again.config == report.config


def test_the_put_down_pre_filter_can_be_checked_against_trials(acquired):
    db, report = acquired
    check = check_prefilter(db, ("right",), config=report.config, workers=1, progress=False)
    assert check.checked == report.arm("right").cells - report.arm("right").trials
    assert check.false_negatives == ()
