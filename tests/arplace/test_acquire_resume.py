"""An acquisition killed or interrupted partway keeps what finished; a re-run does the rest once."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from arplace.acquisition.acquire import TrialGrid, acquire
from arplace.acquisition.store import TrialStore

# 8 cells around the FIXED offset: nearly all run (and succeed), about 0.2 s each.
GRID = TrialGrid(poses=(1, 1), bases=(4, 2), dx_obj=(0.15, 0.15), dpsi_obj=(0.0, 0.0),
                 dx_rob=(-0.65, -0.4), dy_rob=(0.15, 0.6))
CELLS = 8
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
"""The repository, whose code the acquisition script runs (not an installed copy)."""

SCRIPT = """
import sys
from arplace.acquisition.acquire import TrialGrid, acquire
grid = TrialGrid(poses=(1, 1), bases=(4, 2), dx_obj=(0.15, 0.15), dpsi_obj=(0.0, 0.0),
                 dx_rob=(-0.65, -0.4), dy_rob=(0.15, 0.6))
if __name__ == "__main__":
    acquire(grid, "right", db=sys.argv[1], workers=1)
"""


def _env():
    """The environment of a script that imports this repository's code."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")])}


def _count(db):
    if not os.path.exists(db):
        return 0
    try:
        with sqlite3.connect(db, timeout=1) as con:
            return con.execute("SELECT count(*) FROM trials WHERE prefiltered = 0").fetchone()[0]
    except sqlite3.Error:
        return 0


def _rows(db):
    with sqlite3.connect(db) as con:
        return con.execute("SELECT arm, dx_obj, dpsi_obj, dx_rob, dy_rob, success, reason, "
                           "session, finished FROM trials ORDER BY base_index").fetchall()


def _start_and_stop(tmp_path, db, sig):
    """Run the acquisition in its own process group; send `sig` to the group after 2 trials."""
    script = tmp_path / "acquire_script.py"
    script.write_text(SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), db], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True, env=_env())
    deadline = time.monotonic() + 40
    try:
        while _count(db) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no trial finished in time"
            time.sleep(0.02)
        os.killpg(proc.pid, sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err.decode()


@pytest.mark.parametrize("sig, status", [(signal.SIGKILL, "killed"), (signal.SIGINT, "interrupted")])
def test_a_stopped_run_keeps_what_finished_and_a_rerun_does_the_rest_once(tmp_path, sig, status):
    db = str(tmp_path / "stopped.sqlite")
    code, err = _start_and_stop(tmp_path, db, sig)
    assert code != 0
    assert "acquisition:" not in err, "no progress bar when stderr is piped"
    first = _rows(db)
    assert 2 <= len(first) < CELLS, "the run was stopped partway"
    assert {r[7] for r in first} == {1}

    report = acquire(GRID, "right", db=db, workers=1, progress=False)
    rows = _rows(db)
    assert len(rows) == CELLS and len({r[:5] for r in rows}) == CELLS
    assert [r for r in rows if r[7] == 1] == first, "finished rows were kept, not redone"
    assert report.resumed == len(first) and report.evaluated == CELLS - len(first)
    assert sum(r[7] == 2 for r in rows) == report.evaluated
    summary = report.arm("right")
    assert summary.trials + sum(summary.prefiltered.values()) == CELLS
    assert summary.successes >= CELLS // 2
    with TrialStore(db) as store:
        assert [s["status"] for s in store.sessions(report.config)] == [status, "done"]


def test_a_progress_bar_on_a_terminal(tmp_path):
    pexpect = pytest.importorskip("pexpect")
    script = tmp_path / "bar_script.py"
    # Every cell too close to the table: pre-filtered, so the run is short.
    script.write_text(SCRIPT.replace("bases=(4, 2)", "bases=(1, 4)").replace(
        "dx_rob=(-0.65, -0.4)", "dx_rob=(-0.25, -0.25)"))
    child = pexpect.spawn(sys.executable, [str(script), str(tmp_path / "bar.sqlite")],
                          timeout=40, encoding="utf-8", env=_env())
    child.expect(r"acquisition: 100%.*4/4")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
