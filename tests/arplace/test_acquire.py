"""ARPlace data acquisition on tiny grids: cells, pre-filters, outcomes, executors, the store."""

import os
import signal
import sqlite3
import threading
import time

import numpy as np
import pytest

from arplace.acquisition.acquire import acquire, check_prefilter, load_dataset
from arplace.acquisition.cells import Cell, TrialConditions, evaluate_cell
from arplace.acquisition.dataset import Dataset
from arplace.acquisition.executors import progress_bar
from arplace.acquisition.grid import TrialGrid, check_arms, object_pose_problem, parse_size, plan_cells
from arplace.acquisition.prefilter import prefilter_reason, too_close
from arplace.acquisition.store import TrialStore
from projection.locations import base_pose_from_features, object_pose_from_features
from rpl.sexp import InputError

# Two object poses x 6 x 3 bases: far (-1.25, -1.05), middle, FIXED (-0.45, 0.45), too close (-0.25).
GRID = TrialGrid(poses=(1, 2), bases=(6, 3), dx_obj=(0.15, 0.15), dpsi_obj=(0.0, 1.0),
                 dx_rob=(-1.25, -0.25), dy_rob=(0.05, 0.85))


def _rows(db):
    with sqlite3.connect(db) as con:
        return con.execute("SELECT arm, dx_obj, dpsi_obj, dx_rob, dy_rob, success, reason, "
                           "prefiltered, sim_duration, details, session FROM trials "
                           "ORDER BY arm, pose_index, base_index").fetchall()


@pytest.fixture(scope="module")
def acquired(tmp_path_factory):
    db = str(tmp_path_factory.mktemp("acq") / "two-workers.sqlite")
    report = acquire(GRID, ("right",), db=db, workers=2, progress=False)
    return db, report


# -- grid and input ------------------------------------------------------------------------


def test_the_default_grid_is_the_issues_grid():
    grid = TrialGrid.from_sizes("4x4", "11x17")
    poses = grid.object_poses()
    assert poses.shape == (16, 2)
    assert poses[:, 0].min() == pytest.approx(0.10) and poses[:, 0].max() == pytest.approx(0.60)
    assert poses[:, 1].min() == pytest.approx(-1.5) and poses[:, 1].max() == pytest.approx(1.5)
    right, left = grid.base_positions(), grid.base_positions(mirrored=True)
    assert right.shape == left.shape == (187, 2)
    assert np.allclose(np.unique(right[:, 0]), np.linspace(-1.15, -0.25, 11))
    assert np.allclose(np.unique(right[:, 1]), np.linspace(-0.75, 1.25, 17))
    assert np.allclose(np.unique(left[:, 1]), np.linspace(-1.25, 0.75, 17))
    assert sorted(map(tuple, left)) == sorted((x, -y) for x, y in right)
    assert plan_cells(grid, ("right",))[1] == []      # every object pose stands in the trial world


def test_a_mug_at_the_far_edge_of_a_deep_counter_is_reached_from_inside_the_rectangle():
    conditions = TrialConditions()
    spec, edge = conditions.spec(0.6, 0.0), conditions.edge()
    grid = TrialGrid()
    mug = object_pose_from_features(edge, 0.6, 0.0)
    near = base_pose_from_features(edge, -0.34, 0.0)
    assert grid.dx_rob[0] < -0.34 < grid.dx_rob[1]
    assert prefilter_reason(spec, "right", mug, near) == ""
    assert prefilter_reason(spec, "right", mug, base_pose_from_features(edge, -0.7, 0.0)) == "unreachable"
    assert evaluate_cell(Cell("right", 0, 0, (0.6, 0.0), (-0.34, 0.0)), conditions).success


@pytest.mark.parametrize("text", ["4", "4x", "ax4", "4x4x4", "0x4", "-1x3", ""])
def test_bad_sizes_are_one_line_errors(text):
    with pytest.raises(InputError, match="object poses"):
        TrialGrid.from_sizes(text, "11x17")


def test_sizes_are_pairs_of_positive_integers():
    assert parse_size("11x17") == parse_size((11, 17)) == (11, 17)
    for bad in [(4,), (True, 2), (2.0, 3)]:
        with pytest.raises(InputError, match="not a pair of integers"):
            parse_size(bad)


def test_bad_ranges_arms_and_executors_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="dx_rob"):
        TrialGrid(dx_rob=(-0.25, -1.15))
    with pytest.raises(InputError, match="dy_rob"):
        TrialGrid(dy_rob=(float("nan"), 1.0))
    with pytest.raises(InputError, match="dx_rob range .* is one value but 11"):
        TrialGrid(dx_rob=(-0.5, -0.5))
    assert check_arms("both", ("right", "left")) == ("right", "left")
    with pytest.raises(InputError, match="unknown arm 'middle'"):
        check_arms(["right", "middle"], ("right", "left"))
    assert TrialConditions().on_left("left") and not TrialConditions().on_left("right")
    db = str(tmp_path / "x.sqlite")
    for kwargs, message in [({"workers": 0}, "positive integer"),
                            ({"workers": 2, "scheduler": "tcp://h:1"}, "not both"),
                            ({"scheduler": "localhost:8786"}, "tcp://HOST:PORT"),
                            ({"batch": 0}, "batch must be a positive integer")]:
        with pytest.raises(InputError, match=message):
            acquire(GRID, "right", db=db, progress=False, **kwargs)
    with pytest.raises(InputError, match="directory"):
        acquire(GRID, "right", db=str(tmp_path), progress=False)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"not a database at all" * 100)
    with pytest.raises(InputError, match="not an acquisition database"):
        acquire(GRID, "right", db=str(junk), progress=False)
    with pytest.raises(InputError, match="no such acquisition database"):
        load_dataset(str(tmp_path / "missing.sqlite"), "right")


def test_object_poses_the_world_rejects_are_skipped_not_run():
    conditions = TrialConditions()
    # 5 cm from the edge with the handle towards the robot it hangs over the edge.
    assert "not fully on table" in object_pose_problem(conditions, 0.05, 0.0)
    assert object_pose_problem(conditions, 0.05, np.pi) == ""
    assert object_pose_problem(conditions, 0.85, 0.0) == ""         # the far edge of a deep counter
    assert "nearer to another edge" in object_pose_problem(conditions, 1.05, 0.0)
    grid = TrialGrid(poses=(2, 2), bases=(2, 2), dx_obj=(0.05, 0.20), dpsi_obj=(0.0, 3.0))
    cells, skipped = plan_cells(grid, ("right", "left"), conditions)
    assert [(s.dx_obj, s.dpsi_obj) for s in skipped] == [(0.05, 0.0)]
    assert len(cells) == 2 * 3 * 4
    assert all(c.obj != (0.05, 0.0) for c in cells)


def test_too_close_is_the_robot_radius_against_the_table():
    spec = TrialConditions().spec()
    assert too_close(spec, (-0.25, 0.0, 0.0))
    assert not too_close(spec, (-0.30, 0.0, 0.0))      # zero clearance is allowed (it can succeed)
    assert not too_close(spec, (-0.31, 0.4, 0.0))


def test_the_capability_map_rules_out_far_bases_only():
    spec = TrialConditions().spec()
    mug = (0.15, 0.0, np.pi / 2)
    assert prefilter_reason(spec, "right", mug, (-1.25, 0.45, 0.0)) == "unreachable"
    assert prefilter_reason(spec, "right", mug, (-0.45, 0.45, 0.0)) == ""
    assert prefilter_reason(spec, "left", mug, (-0.45, -0.45, 0.0)) == ""


def test_no_progress_bar_when_stderr_is_not_a_terminal():
    assert progress_bar(10, "test", enabled=None) is None          # pytest captures stderr: not a terminal
    assert progress_bar(10, "test", enabled=False) is None
    bar = progress_bar(10, "test", enabled=True)
    assert bar is not None
    bar.close()


# -- outcomes ------------------------------------------------------------------------------


def test_outcomes_are_sane(acquired):
    db, report = acquired
    rows = _rows(db)
    assert len(rows) == 2 * 18 == report.arm("right").cells == report.arm("right").finished
    by_cell = {(r[2], r[3], r[4]): r for r in rows}
    assert by_cell[(0.0, -0.45, 0.45)][5] == 1, "the FIXED offset at Δψ 0 grasps the mug"
    for dpsi in (0.0, 1.0):
        for y in (0.05, 0.45, 0.85):
            far, close = by_cell[(dpsi, -1.25, y)], by_cell[(dpsi, -0.25, y)]
            assert not far[5] and far[7] and far[6] == "unreachable"
            assert not close[5] and close[7] and close[6] == "too-close"
    summary = report.arm("right")
    assert summary.successes >= 4
    assert summary.trials == sum(1 for r in rows if not r[7]) < len(rows)
    assert summary.prefiltered == {"too-close": 6, "unreachable": sum(
        1 for r in rows if r[7] and r[6] == "unreachable")}


def test_prefiltered_cells_never_ran_a_trial(acquired):
    db, _ = acquired
    for row in _rows(db):
        ran = "object_height" in row[9]
        assert ran != bool(row[7]), row
        if row[7]:
            assert row[5] == 0 and row[8] == 0.0
        else:
            assert row[8] > 0.0                  # simulated time passed


def test_load_dataset_gives_the_rows_in_grid_order(acquired):
    db, report = acquired
    data = load_dataset(db, "right")
    assert isinstance(data, Dataset) and len(data) == 36
    assert [tuple(p) for p in data.object_poses()] == [(0.15, 0.0), (0.15, 1.0)]
    assert np.array_equal(data.bases[:18], data.bases[18:])
    assert data.bases[0].tolist() == [-1.25, 0.05] and data.bases[-1].tolist() == [-0.25, 0.85]
    assert set(data.reasons[data.success]) == {""}
    assert data.success.sum() == report.arm("right").successes
    assert load_dataset(db, "right", config=report.config).success.tolist() == data.success.tolist()
    with pytest.raises(InputError, match="no trials of the left arm"):
        load_dataset(db, "left")


def test_a_rerun_resumes_and_runs_nothing(acquired):
    db, first = acquired
    before = _rows(db)
    again = acquire(GRID, "right", db=db, workers=2, progress=False)
    assert again.config == first.config and again.session == first.session + 1
    assert again.evaluated == 0 and again.resumed == 36
    assert _rows(db) == before


def test_outcomes_do_not_depend_on_the_number_of_workers_or_batches(acquired, tmp_path):
    db, _ = acquired
    one = str(tmp_path / "one-worker.sqlite")
    acquire(GRID, "right", db=one, workers=1, progress=False, batch=5)
    strip = lambda rows: [r[:9] for r in rows]  # noqa: E731 (outcome and simulated duration)
    assert strip(_rows(one)) == strip(_rows(db))
    workers = {r[0] for r in sqlite3.connect(db).execute("SELECT worker FROM trials "
                                                         "WHERE prefiltered = 0")}
    assert len(workers) == 2, "both workers ran trials"


def test_the_prefilter_check_finds_no_false_negatives(acquired):
    db, report = acquired
    check = check_prefilter(db, "right", workers=2, progress=False)
    pre = sum(report.arm("right").prefiltered.values())
    assert check.checked == pre
    assert check.false_negatives == () and check.cpu > 0
    assert sum(check.outcomes.values()) == pre
    assert check.outcomes[("too-close", "collision")] == 6
    assert all(got != "success" for (_, got) in check.outcomes)


def test_a_cell_evaluates_the_same_in_this_process():
    conditions = TrialConditions()
    cell = Cell("right", 0, 0, (0.15, 0.0), (-0.45, 0.45))
    assert evaluate_cell(cell, conditions).success
    far = evaluate_cell(Cell("right", 0, 1, (0.15, 0.0), (-1.25, 0.45)), conditions)
    assert far.prefiltered and far.reason == "unreachable" and far.sim_duration == 0.0
    forced = evaluate_cell(Cell("right", 0, 1, (0.15, 0.0), (-1.25, 0.45)), conditions,
                           force_trial=True)
    assert not forced.prefiltered and not forced.success
    assert forced.details["prefilter"] == "unreachable"


# -- executors -----------------------------------------------------------------------------


def test_a_dask_local_cluster_gives_the_same_outcomes(acquired, tmp_path):
    distributed = pytest.importorskip("distributed")
    db, _ = acquired
    grid = TrialGrid(poses=(1, 1), bases=GRID.bases, dx_obj=GRID.dx_obj, dpsi_obj=(0.0, 0.0),
                     dx_rob=GRID.dx_rob, dy_rob=GRID.dy_rob)
    out = str(tmp_path / "dask.sqlite")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        report = acquire(grid, "right", db=out, scheduler=cluster.scheduler_address, progress=False)
    assert report.executor.startswith("dask:inproc://") and report.cpu_processes is None
    dask_rows = _rows(out)
    assert len(dask_rows) == 18 and report.arm("right").trials > 0
    local = [r[:9] for r in _rows(db) if r[2] == 0.0]
    assert [r[:9] for r in dask_rows] == local


def test_a_killed_worker_process_is_replaced_and_nothing_is_lost(tmp_path):
    grid = TrialGrid(poses=(1, 1), bases=(3, 4), dx_obj=(0.15, 0.15), dpsi_obj=(0.0, 0.0),
                     dx_rob=(-0.65, -0.45), dy_rob=(0.15, 0.6))
    db = str(tmp_path / "killed-worker.sqlite")
    killed = []

    def kill_a_worker():
        import multiprocessing

        deadline = time.monotonic() + 40
        while time.monotonic() < deadline and not killed:
            if os.path.exists(db):
                try:
                    with sqlite3.connect(db, timeout=1) as con:
                        n = con.execute("SELECT count(*) FROM trials WHERE prefiltered = 0").fetchone()[0]
                except sqlite3.Error:
                    n = 0
                workers = [p for p in multiprocessing.active_children() if p.pid]
                if n >= 2 and workers:
                    os.kill(workers[0].pid, signal.SIGKILL)
                    killed.append(n)
            time.sleep(0.05)

    watcher = threading.Thread(target=kill_a_worker)
    watcher.start()
    report = acquire(grid, "right", db=db, workers=2, progress=False)
    watcher.join()
    assert killed, "the worker was not killed in time"
    assert report.status == "done" and report.evaluated == 12
    rows = _rows(db)
    assert len(rows) == 12 and len({r[1:5] for r in rows}) == 12
    with TrialStore(db) as store:
        assert [s["status"] for s in store.sessions(report.config)] == ["done"]
