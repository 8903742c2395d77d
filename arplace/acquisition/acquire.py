"""Data acquisition for ARPlace (the paper's section 3.1): labelled trials on a grid, per arm.

The trials are of the conditions' action (`TrialConditions.action`): pick-ups as below, or
put-downs of a held mug at target poses (Δx_obj, Δψ_obj), the other hand free or holding a mug
(`projection.putdown_trials`); each action and other hand is its own configuration in the store.

For each arm, N object poses (Δx_obj, Δψ_obj) times M base positions (Δx_rob, Δy_rob) in the
table-edge frame of `projection.locations`. Object poses the world would reject are skipped.
Each cell is pre-filtered (`arplace.acquisition.prefilter`: too close to the table, or
unreachable by the capability map) and otherwise run as a navigate-reach-grasp-lift trial
(`projection.pickup_trials.run_trial`) on a `concurrent.futures` executor
(`arplace.acquisition.executors`). Results go to an SQLite store (`arplace.acquisition.store`) as
they finish, so a re-run resumes. The grid and its cells are in `arplace.acquisition.grid`, a
cell's evaluation in `arplace.acquisition.cells`.

    report = acquire(TrialGrid.from_sizes("4x4", "11x17"), ("right", "left"), db="data.sqlite")
    print("\\n".join(report.lines()))
    dataset = load_dataset("data.sqlite", "right", config=report.config)
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import resource
import time
from collections import Counter
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from arplace.acquisition import prefilter
from arplace.acquisition.cells import Cell, CellResult, TrialConditions, evaluate_cells
from arplace.acquisition.dataset import Dataset
from arplace.acquisition.executors import ExecutorChoice, progress_bar
from arplace.acquisition.grid import SkippedPose, TrialGrid, check_arms, plan_cells
from arplace.acquisition.store import TrialStore
from projection.robots import DEFAULT_ROBOT, robot_from_data
from rpl.sexp import InputError

log = logging.getLogger(__name__)

DESCRIPTION_VERSION = 1

DASK_BATCH = 8
"""Cells per task on a dask cluster, where a task costs milliseconds of overhead (on local
processes each cell is its own task). A killed run loses the finished cells of its tasks in
flight: with batches, up to this many per worker."""

MAX_POOL_RESTARTS = 3
"""How often a local pool whose worker died is rebuilt before the acquisition gives up."""

PAPER_TRIALS = (666, 2992)
"""Trials the paper ran against the grid's total after its pre-filters (section 6.1)."""


class AcquisitionError(RuntimeError):
    """An acquisition that could not finish (a trial raised, workers kept dying)."""


# -- the configuration ---------------------------------------------------------------------


def code_fingerprint() -> str:
    """A hash of the code and data that decide trial outcomes (projection with its robot
    descriptions, the pre-filters)."""
    import arplace.acquisition.cells
    import projection

    h = hashlib.sha256()
    roots = [os.path.dirname(projection.__file__)]
    files = [arplace.acquisition.cells.__file__, prefilter.__file__]
    for root in roots:
        for dirpath, dirnames, names in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
            files += [os.path.join(dirpath, n) for n in sorted(names)
                      if n.endswith((".py", ".urdf", ".obj", ".json", ".rpl"))]  # .rpl: robots
    base = os.path.dirname(roots[0])
    for path in files:
        h.update(os.path.relpath(path, base).encode() + b"\0")
        with open(path, "rb") as f:
            h.update(f.read() + b"\0")
    return h.hexdigest()[:16]


def describe(grid: TrialGrid, conditions: TrialConditions) -> dict[str, object]:
    """Everything that decides the cells and their outcomes, as plain data."""
    from importlib.metadata import version

    return {"version": DESCRIPTION_VERSION, "grid": grid.describe(),
            "conditions": conditions.describe(), "prefilter": prefilter.describe(),
            "code": code_fingerprint(), "pybullet": version("pybullet"),
            "numpy": np.__version__}


def config_hash(description: dict[str, object]) -> str:
    """The short hash that keys a configuration's rows in the store."""
    return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()[:16]


def _from_description(description: dict[str, object]) -> tuple[TrialGrid, TrialConditions]:
    g = description["grid"]
    c = description["conditions"]
    grid = TrialGrid(**{k: tuple(v) for k, v in g.items()})
    described = c.get("robot_description")
    return grid, TrialConditions(c["grasp"], c["solver_iterations"], c.get("action", "pick-up"),
                                 c.get("other_hand", "free"), c.get("robot", DEFAULT_ROBOT),
                                 robot_from_data(described) if described else None)


# -- the report ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ArmSummary:
    """One arm's share of a configuration, over all its sessions so far.

    `cells` = valid poses x bases; `finished` rows stored; `trials` physics trials run (not
    pre-filtered); `outcomes` trial outcomes by reason ("success" for successes); `prefiltered`
    pre-filtered cells by reason; `evaluated_now` and `trials_now` this session's share.
    """

    arm: str
    poses: int
    bases: int
    cells: int
    finished: int
    trials: int
    outcomes: dict[str, int]
    prefiltered: dict[str, int]
    evaluated_now: int
    trials_now: int
    trial_cpu: float

    @property
    def successes(self) -> int:
        """Successful trials."""
        return self.outcomes.get("success", 0)

    def line(self) -> str:
        """One line of counts."""
        pre = ", ".join(f"{k} {v}" for k, v in sorted(self.prefiltered.items())) or "none"
        out = ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items(), key=lambda kv: -kv[1]))
        share = 100.0 * self.trials / self.cells if self.cells else 0.0
        return (f"{self.arm}: {self.trials} trials run of {self.cells} cells ({share:.1f} %; "
                f"{self.poses} poses x {self.bases} bases), {self.finished} finished; "
                f"pre-filtered: {pre}; trial outcomes: {out or 'none'}")


@dataclass(frozen=True)
class AcquisitionReport:
    """What an acquisition did: where, which configuration, counts per arm, costs.

    `wall` (s) of this session; `cpu_workers` the workers' CPU time on this session's cells
    (pre-filters and trials); `cpu_processes` this process plus its finished child processes
    (local workers: includes their start-up and world building; None with a dask scheduler).
    """

    db: str
    config: str
    session: int
    executor: str
    arms: tuple[ArmSummary, ...]
    skipped_poses: tuple[SkippedPose, ...]
    evaluated: int
    resumed: int
    wall: float
    cpu_workers: float
    cpu_processes: float | None
    status: str = "done"
    action: str = "pick-up"

    def arm(self, name: str) -> ArmSummary:
        """The summary of one arm."""
        for a in self.arms:
            if a.arm == name:
                return a
        raise KeyError(name)

    def lines(self) -> list[str]:
        """The report as text lines."""
        total_cells = sum(a.cells for a in self.arms)
        trials = sum(a.trials for a in self.arms)
        what = "" if self.action == "pick-up" else f" ({self.action})"
        out = [f"acquisition{what} {self.config} in {self.db} (session {self.session}, {self.executor}): "
               f"{self.evaluated} cells evaluated now, {self.resumed} finished before"]
        out += [a.line() for a in self.arms]
        for s in self.skipped_poses:
            out.append(f"skipped object pose ({s.dx_obj:.3f} m, {s.dpsi_obj:+.3f} rad): {s.reason}")
        cpu = f"{self.cpu_processes:.1f} s CPU of processes, " if self.cpu_processes is not None else ""
        out.append(f"{trials} trials run of {total_cells} cells (paper: {PAPER_TRIALS[0]} of "
                   f"{PAPER_TRIALS[1]:,} for one arm); wall {self.wall:.1f} s, {cpu}"
                   f"{self.cpu_workers:.1f} s CPU in workers")
        return out

    def as_dict(self) -> dict[str, object]:
        """Plain data (for --json)."""
        return asdict(self)


def _summaries(store: TrialStore, config: str, arms: Sequence[str], cells: list[Cell],
               grid: TrialGrid, now: dict[str, Counter]) -> tuple[ArmSummary, ...]:
    out = []
    for arm in arms:
        rows = list(store.rows(config, arm))
        trials = [r for r in rows if not r.prefiltered]
        n_cells = sum(1 for c in cells if c.arm == arm)
        m = grid.bases[0] * grid.bases[1]
        out.append(ArmSummary(
            arm, n_cells // m, m, n_cells, len(rows), len(trials),
            dict(Counter(r.reason or "success" for r in trials)),
            dict(Counter(r.reason for r in rows if r.prefiltered)),
            now[arm]["evaluated"], now[arm]["trials"], now[arm]["cpu"]))
    return tuple(out)


# -- running -------------------------------------------------------------------------------


def run_cells(cells: Sequence[Cell], conditions: TrialConditions, choice: ExecutorChoice,
              on_result: Callable[[CellResult], None], force_trial: bool = False,
              batch: int | None = None) -> None:
    """Evaluate cells on the executor, `batch` per task, calling `on_result` here for each.

    `batch` defaults to 1 on local processes and DASK_BATCH on dask. A local pool whose
    worker died is rebuilt (up to MAX_POOL_RESTARTS times) for the cells left; a cell whose
    evaluation raised stops the run with AcquisitionError.
    """
    from concurrent.futures.process import BrokenProcessPool

    batch = _batch_size(batch, choice)
    remaining = {c.key: c for c in cells}
    restarts = 0
    while remaining:
        left = len(remaining)
        todo = list(remaining.values())
        try:
            with choice.open() as ex:
                futures = {ex.submit(evaluate_cells, todo[i:i + batch], conditions, force_trial):
                           todo[i:i + batch] for i in range(0, len(todo), batch)}
                for fut in as_completed(futures):
                    try:
                        results = fut.result()
                    except BrokenProcessPool:
                        raise
                    except Exception as e:
                        where = ", ".join(f"object {c.obj} base {c.base}" for c in futures[fut])
                        raise AcquisitionError(f"a trial of the {futures[fut][0].arm} arm failed "
                                               f"({type(e).__name__}: {e}) in cells {where}") from e
                    for result in results:
                        on_result(result)
                        del remaining[result.cell.key]
        except BrokenProcessPool:
            restarts += 1
            if len(remaining) == left:
                raise AcquisitionError("the worker processes died before finishing any cell (see "
                                       "their errors above; a script read from standard input "
                                       "cannot start worker processes)") from None
            if restarts > MAX_POOL_RESTARTS:
                raise AcquisitionError(f"worker processes died {restarts} times; {len(remaining)} "
                                       "cells left (finished ones are saved: re-run to resume)") from None
            log.warning("a worker process died; restarting the pool for the %d cells left",
                        len(remaining))


def _batch_size(batch: int | None, choice: ExecutorChoice) -> int:
    if batch is None:
        return DASK_BATCH if choice.scheduler else 1
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise InputError(f"batch must be a positive integer, not {batch!r}")
    return batch


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def acquire(grid: TrialGrid = TrialGrid(), arms: str | Iterable[str] = "both", *,
            db: str | os.PathLike[str], workers: int | None = None, scheduler: str | None = None,
            progress: bool | None = None, conditions: TrialConditions = TrialConditions(),
            batch: int | None = None) -> AcquisitionReport:
    """Acquire (or resume acquiring) the labelled trials of a grid for the arms into `db`.

    `workers` local processes (default: the CPU count) or a dask `scheduler` address
    ("tcp://HOST:PORT"), `batch` cells per task (see `run_cells`); `progress` shows a bar on
    stderr (default: when stderr is a terminal).
    Cells already in `db` under the same configuration are not run again. A KeyboardInterrupt
    stops the run (finished cells stay saved) and is re-raised.
    """
    arms = check_arms(arms, conditions.arms)
    choice = ExecutorChoice(workers, scheduler)
    batch = _batch_size(batch, choice)
    description = describe(grid, conditions)
    config = config_hash(description)
    cells, skipped = plan_cells(grid, arms, conditions)
    for s in skipped:
        log.info("skipping object pose (%.3f, %+.3f): %s", s.dx_obj, s.dpsi_obj, s.reason)
    start, cpu0, children0 = time.perf_counter(), time.process_time(), _children_cpu()
    now = {arm: Counter() for arm in arms}
    with TrialStore(db) as store:
        store.add_config(config, description)
        done = store.finished(config)
        todo = [c for c in cells if c.key not in done]
        log.info("acquisition %s: %d cells, %d finished before, %d to evaluate on %s",
                 config, len(cells), len(cells) - len(todo), len(todo), choice.describe())
        session = store.start_session(config, arms, choice.describe())
        label = "acquisition" if conditions.action == "pick-up" else conditions.action
        bar = progress_bar(len(todo), label, "cell", progress)

        def record(result: CellResult) -> None:
            store.add(config, session, result)
            counts = now[result.cell.arm]
            counts["evaluated"] += 1
            counts["trials"] += not result.prefiltered
            counts["cpu"] += result.cpu
            if bar is not None:
                bar.update()

        status = "failed"
        try:
            run_cells(todo, conditions, choice, record, batch=batch)
            status = "done"
        except KeyboardInterrupt:
            status = "interrupted"
            raise
        finally:
            if bar is not None:
                bar.close()
            wall = time.perf_counter() - start
            cpu_workers = sum(c["cpu"] for c in now.values())
            cpu_processes = (time.process_time() - cpu0 + _children_cpu() - children0
                             if not choice.scheduler else None)
            evaluated = sum(c["evaluated"] for c in now.values())
            store.end_session(session, status, evaluated, wall,
                              cpu_processes if cpu_processes is not None else cpu_workers)
            log.info("acquisition %s session %d %s: %d cells in %.1f s", config, session, status,
                     evaluated, wall)
        summaries = _summaries(store, config, arms, cells, grid, now)
    return AcquisitionReport(os.fspath(db), config, session, choice.describe(), summaries,
                             tuple(skipped), evaluated, len(cells) - len(todo), wall, cpu_workers,
                             cpu_processes, status, conditions.name)


# -- checking the pre-filters --------------------------------------------------------------


@dataclass(frozen=True)
class PrefilterCheck:
    """Physics trials run on pre-filtered cells: how many, their outcomes, the false negatives.

    A false negative is a pre-filtered cell whose trial succeeds. `outcomes` maps
    (pre-filter reason, trial outcome) to counts; `cpu` is the workers' CPU time (s) for
    pre-filtering and running these cells.
    """

    checked: int
    outcomes: dict[tuple[str, str], int]
    false_negatives: tuple[Cell, ...]
    wall: float
    cpu: float

    def lines(self) -> list[str]:
        """The check as text lines."""
        out = [f"pre-filter check: {self.checked} pre-filtered cells run in the physics, "
               f"{len(self.false_negatives)} false negatives (successes), {self.wall:.1f} s wall, "
               f"{self.cpu:.1f} s CPU in workers"]
        out += [f"  pre-filtered {pre}: trial {got} x{n}" for (pre, got), n in sorted(self.outcomes.items())]
        out += [f"  false negative: {c.arm} object {c.obj} base {c.base}" for c in self.false_negatives]
        return out


def check_prefilter(db: str | os.PathLike[str], arms: str | Iterable[str] = "both", *,
                    config: str | None = None, sample: int | None = None, seed: int = 0,
                    workers: int | None = None, scheduler: str | None = None,
                    progress: bool | None = None, batch: int | None = None) -> PrefilterCheck:
    """Run the physics trial on pre-filtered cells of an acquisition (all, or a seeded sample).

    Nothing is written to `db`; the cells are rebuilt from its stored configuration.
    """
    choice = ExecutorChoice(workers, scheduler)
    batch = _batch_size(batch, choice)
    with _open_existing(db) as store:
        named = [] if arms == "both" else [arms] if isinstance(arms, str) else list(arms)
        config = config or _only_config(store, named[0] if named else None)
        description = store.config(config)
        grid, conditions = _from_description(description)
        arms = check_arms(arms, conditions.arms)
        rows = [r for arm in arms for r in store.rows(config, arm) if r.prefiltered]
    if description.get("code") != code_fingerprint():
        log.warning("configuration %s was acquired with other projection code: the check "
                    "compares its pre-filters with today's trials", config)
    cells = [Cell(r.arm, r.pose_index, r.base_index, (r.dx_obj, r.dpsi_obj), (r.dx_rob, r.dy_rob))
             for r in rows]
    if sample is not None and sample < len(cells):
        pick = np.random.default_rng(seed).choice(len(cells), size=sample, replace=False)
        cells = [cells[i] for i in sorted(pick)]
    outcomes: Counter = Counter()
    negatives: list[Cell] = []
    cpu = [0.0]
    bar = progress_bar(len(cells), "acquisition", "cell", progress)
    start = time.perf_counter()

    def record(result: CellResult) -> None:
        outcomes[(str(result.details.get("prefilter", "")), result.reason or "success")] += 1
        cpu[0] += result.cpu
        if result.success:
            negatives.append(result.cell)
        if bar is not None:
            bar.update()

    try:
        run_cells(cells, conditions, choice, record, force_trial=True, batch=batch)
    finally:
        if bar is not None:
            bar.close()
    negatives.sort(key=lambda c: (c.arm, c.pose_index, c.base_index))
    return PrefilterCheck(len(cells), dict(outcomes), tuple(negatives), time.perf_counter() - start,
                          cpu[0])


# -- reading datasets ----------------------------------------------------------------------


def _open_existing(db: str | os.PathLike[str]) -> TrialStore:
    if not os.path.exists(db):
        raise InputError(f"no such acquisition database: {os.fspath(db)}")
    return TrialStore(db)


def _only_config(store: TrialStore, arm: str | None) -> str:
    """The one acquisition in the store with trials of `arm` (of any arm: None)."""
    configs = store.configs(arm)
    whose = f"the {arm} arm" if arm else "any arm"
    if not configs:
        raise InputError(f"{store.path} holds no trials of {whose}")
    if len(configs) > 1:
        raise InputError(f"{store.path} holds {len(configs)} acquisitions of {whose} "
                         f"({', '.join(configs)}): name one")
    return configs[0]


def load_dataset(db: str | os.PathLike[str], arm: str, config: str | None = None) -> Dataset:
    """The stored trials of one arm as a Dataset, in grid order (object pose, then base).

    `config` names the acquisition when the database holds several. An acquisition that is
    not complete yet is returned as it is, with a warning.
    """
    with _open_existing(db) as store:
        config = config or _only_config(store, arm if store.configs(arm) else None)
        description = store.config(config)
        grid, conditions = _from_description(description)
        if arm not in conditions.arms:
            raise InputError(f"unknown arm {arm!r} (arms of {conditions.robot}: {', '.join(conditions.arms)})")
        rows = list(store.rows(config, arm))
    expected = len(plan_cells(grid, (arm,), conditions)[0])
    if len(rows) < expected:
        log.warning("acquisition %s of the %s arm is incomplete: %d of %d cells", config, arm,
                    len(rows), expected)
    if not rows:
        raise InputError(f"{os.fspath(db)}: acquisition {config} holds no trials of the {arm} arm")
    return Dataset(arm,
                   np.array([(r.dx_obj, r.dpsi_obj) for r in rows], dtype=float),
                   np.array([(r.dx_rob, r.dy_rob) for r in rows], dtype=float),
                   np.array([r.success for r in rows], dtype=bool),
                   np.array([r.reason for r in rows], dtype=str),
                   np.array([r.prefiltered for r in rows], dtype=bool),
                   conditions.action, conditions.other_hand)
