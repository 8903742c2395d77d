"""Data acquisition for ARPlace (the paper's section 3.1): labelled trials on a grid, per arm.

For each arm, N object poses (Δx_obj, Δψ_obj) times M base positions (Δx_rob, Δy_rob) in the
table-edge frame of `projection.locations`. Object poses the world would reject are skipped.
Each cell is pre-filtered (`arplace.prefilter`: too close to the table, or unreachable by the
capability map) and otherwise run as a navigate-reach-grasp-lift trial
(`projection.trials.run_trial`) on a `concurrent.futures` executor (`arplace.executors`).
Results go to an SQLite store (`arplace.store`) as they finish, so a re-run resumes.

    report = acquire(TrialGrid.from_sizes("4x4", "11x17"), ("right", "left"), db="data.sqlite")
    print("\\n".join(report.lines()))
    dataset = load_dataset("data.sqlite", "right", config=report.config)
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import resource
import sys
import time
from collections import Counter
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from arplace import prefilter
from arplace.cells import Cell, CellResult, TrialConditions, evaluate_cells
from arplace.dataset import Dataset
from arplace.executors import ExecutorChoice
from arplace.store import TrialStore, key_value
from projection.locations import nearest_edge, object_features
from rpl.sexp import InputError

log = logging.getLogger(__name__)

ARMS = ("right", "left")

DESCRIPTION_VERSION = 1

DASK_BATCH = 8
"""Cells per task on a dask cluster, where a task costs milliseconds of overhead (on local
processes each cell is its own task). A killed run loses the finished cells of its tasks in
flight: with batches, up to this many per worker."""

MAX_POOL_RESTARTS = 3
"""How often a local pool whose worker died is rebuilt before the acquisition gives up."""

PAPER_TRIALS = (666, 2992)
"""Trials the paper ran against the grid's total after its pre-filters (section 5.1)."""


class AcquisitionError(RuntimeError):
    """An acquisition that could not finish (a trial raised, workers kept dying)."""


# -- the grid ------------------------------------------------------------------------------


def parse_size(text: str | Sequence[int], what: str = "size") -> tuple[int, int]:
    """'4x4' (or a pair) as (4, 4); InputError naming the value otherwise."""
    if isinstance(text, str):
        parts = text.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise InputError(f"{what} {text!r} is not of the form NxM (e.g. 4x4)")
        pair = (int(parts[0]), int(parts[1]))
    else:
        pair = tuple(text)
        if len(pair) != 2 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                                     for v in pair):
            raise InputError(f"{what} {text!r} is not a pair of integers")
        pair = (int(pair[0]), int(pair[1]))
    if min(pair) < 1:
        raise InputError(f"{what} {pair[0]}x{pair[1]} needs at least one value on each axis")
    return pair


@dataclass(frozen=True)
class TrialGrid:
    """The object poses and base positions of an acquisition, as sizes and ranges.

    `poses` = (number of Δx_obj values, number of Δψ_obj values), `bases` = (number of Δx_rob
    values, number of Δy_rob values), each spread evenly over its range (a single value is the
    range's start). `dy_rob` is the right arm's range; the left arm's is its mirror image.
    """

    poses: tuple[int, int] = (4, 4)
    bases: tuple[int, int] = (11, 17)
    dx_obj: tuple[float, float] = (0.10, 0.40)
    dpsi_obj: tuple[float, float] = (-1.5, 1.5)
    dx_rob: tuple[float, float] = (-1.15, -0.25)
    dy_rob: tuple[float, float] = (-0.75, 1.25)

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", parse_size(self.poses, "object poses"))
        object.__setattr__(self, "bases", parse_size(self.bases, "base grid"))
        counts = {"dx_obj": self.poses[0], "dpsi_obj": self.poses[1], "dx_rob": self.bases[0],
                  "dy_rob": self.bases[1]}
        for name, n in counts.items():
            lo, hi = _pair(getattr(self, name), name)
            if lo == hi and n > 1:
                raise InputError(f"{name} range ({lo}, {hi}) is one value but {n} were asked for")
            object.__setattr__(self, name, (lo, hi))

    @classmethod
    def from_sizes(cls, poses: str | Sequence[int] = "4x4",
                   bases: str | Sequence[int] = "11x17") -> "TrialGrid":
        """The default ranges with the given sizes ('4x4', '11x17' as on the command line)."""
        return cls(parse_size(poses, "object poses"), parse_size(bases, "base grid"))

    def object_poses(self) -> np.ndarray:
        """(N, 2) object poses (Δx_obj, Δψ_obj), Δx_obj the slow axis."""
        xs = np.linspace(*self.dx_obj, self.poses[0])
        psis = np.linspace(*self.dpsi_obj, self.poses[1])
        return np.array([(x, p) for x in xs for p in psis])

    def base_positions(self, arm: str) -> np.ndarray:
        """(M, 2) base positions (Δx_rob, Δy_rob) of an arm, Δx_rob the slow axis."""
        xs = np.linspace(*self.dx_rob, self.bases[0])
        ys = np.linspace(*self.dy_rob, self.bases[1])
        if arm == "left":
            ys = -ys[::-1]
        return np.array([(x, y) for x in xs for y in ys])

    def describe(self) -> dict[str, object]:
        """Plain data for the configuration hash."""
        return {k: list(v) for k, v in asdict(self).items()}


def _pair(value: Sequence[float], name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{name} range {value!r} is not a pair of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise InputError(f"{name} range {value!r} must be two finite numbers, low to high")
    return lo, hi


@dataclass(frozen=True)
class SkippedPose:
    """An object pose of the grid that the world would reject, and why."""

    dx_obj: float
    dpsi_obj: float
    reason: str


def object_pose_problem(conditions: TrialConditions, dx_obj: float, dpsi_obj: float) -> str:
    """Why the world would reject an object pose ('' if it accepts it)."""
    spec = conditions.spec(dx_obj, dpsi_obj)
    try:
        spec.validate()
    except ValueError as e:
        return str(e)
    obj = spec.objects[0]
    edge = nearest_edge(spec.table(obj.table), obj.x, obj.y)
    ref = conditions.edge()
    if max(abs(a - b) for a, b in zip(edge.frame, ref.frame)) > 1e-9:
        return f"the object at {dx_obj:.3f} m is nearer to another edge of {obj.table}"
    got = object_features(edge, obj.pose)
    if abs(got[0] - dx_obj) > 1e-9 or abs(math.remainder(got[1] - dpsi_obj, 2 * math.pi)) > 1e-9:
        return f"features do not round-trip: ({dx_obj}, {dpsi_obj}) became {got}"
    return ""


def plan_cells(grid: TrialGrid, arms: Sequence[str],
               conditions: TrialConditions = TrialConditions()) -> tuple[list[Cell], list[SkippedPose]]:
    """All cells of the grid for the arms (grid order), and the object poses skipped."""
    poses = grid.object_poses()
    skipped, valid = [], []
    for i, (dx, dpsi) in enumerate(poses):
        problem = object_pose_problem(conditions, float(dx), float(dpsi))
        if problem:
            skipped.append(SkippedPose(float(dx), float(dpsi), problem))
        else:
            valid.append(i)
    cells = []
    for arm in arms:
        bases = grid.base_positions(arm)
        for i in valid:
            obj = (key_value(poses[i][0]), key_value(poses[i][1]))
            for j, (bx, by) in enumerate(bases):
                cells.append(Cell(arm, i, j, obj, (key_value(bx), key_value(by))))
    if len({c.key for c in cells}) != len(cells):
        raise InputError("the grid has cells closer than 1e-9 to each other: use fewer values")
    return cells, skipped


def check_arms(arms: str | Iterable[str]) -> tuple[str, ...]:
    """Arms as a tuple ('both' for both); InputError for an unknown arm."""
    if isinstance(arms, str):
        arms = ARMS if arms == "both" else (arms,)
    arms = tuple(dict.fromkeys(arms))
    for arm in arms:
        if arm not in ARMS:
            raise InputError(f"unknown arm {arm!r} (arms: {', '.join(ARMS)}, both)")
    if not arms:
        raise InputError("no arm to acquire")
    return arms


# -- the configuration ---------------------------------------------------------------------


def code_fingerprint() -> str:
    """A hash of the code and data that decide trial outcomes (projection, the pre-filters)."""
    import arplace.cells
    import projection

    h = hashlib.sha256()
    roots = [os.path.dirname(projection.__file__)]
    files = [arplace.cells.__file__, prefilter.__file__]
    for root in roots:
        for dirpath, dirnames, names in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
            files += [os.path.join(dirpath, n) for n in sorted(names)
                      if n.endswith((".py", ".urdf", ".obj", ".json"))]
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
    return grid, TrialConditions(c["grasp"], c["solver_iterations"])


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
        out = [f"acquisition {self.config} in {self.db} (session {self.session}, {self.executor}): "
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


def _progress(total: int, enabled: bool | None):  # -> tqdm | None
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or total == 0:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        log.warning("no progress bar: tqdm is not installed")
        return None
    return tqdm(total=total, unit="cell", desc="acquisition", file=sys.stderr, smoothing=0.05,
                dynamic_ncols=True)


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


def acquire(grid: TrialGrid = TrialGrid(), arms: str | Iterable[str] = ARMS, *,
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
    arms = check_arms(arms)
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
        bar = _progress(len(todo), progress)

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
                             cpu_processes, status)


# -- checking the pre-filters --------------------------------------------------------------


@dataclass(frozen=True)
class PrefilterCheck:
    """Physics trials run on pre-filtered cells: how many, their outcomes, the false negatives.

    A false negative is a pre-filtered cell whose trial succeeds. `outcomes` maps
    (pre-filter reason, trial outcome) to counts.
    """

    checked: int
    outcomes: dict[tuple[str, str], int]
    false_negatives: tuple[Cell, ...]
    wall: float

    def lines(self) -> list[str]:
        """The check as text lines."""
        out = [f"pre-filter check: {self.checked} pre-filtered cells run in the physics, "
               f"{len(self.false_negatives)} false negatives (successes), {self.wall:.1f} s"]
        out += [f"  pre-filtered {pre}: trial {got} x{n}" for (pre, got), n in sorted(self.outcomes.items())]
        out += [f"  false negative: {c.arm} object {c.obj} base {c.base}" for c in self.false_negatives]
        return out


def check_prefilter(db: str | os.PathLike[str], arms: str | Iterable[str] = ARMS, *,
                    config: str | None = None, sample: int | None = None, seed: int = 0,
                    workers: int | None = None, scheduler: str | None = None,
                    progress: bool | None = None, batch: int | None = None) -> PrefilterCheck:
    """Run the physics trial on pre-filtered cells of an acquisition (all, or a seeded sample).

    Nothing is written to `db`; the cells are rebuilt from its stored configuration.
    """
    arms = check_arms(arms)
    choice = ExecutorChoice(workers, scheduler)
    batch = _batch_size(batch, choice)
    with _open_existing(db) as store:
        config = config or _only_config(store, arms[0])
        description = store.config(config)
        rows = [r for arm in arms for r in store.rows(config, arm) if r.prefiltered]
    if description.get("code") != code_fingerprint():
        log.warning("configuration %s was acquired with other projection code: the check "
                    "compares its pre-filters with today's trials", config)
    grid, conditions = _from_description(description)
    cells = [Cell(r.arm, r.pose_index, r.base_index, (r.dx_obj, r.dpsi_obj), (r.dx_rob, r.dy_rob))
             for r in rows]
    if sample is not None and sample < len(cells):
        pick = np.random.default_rng(seed).choice(len(cells), size=sample, replace=False)
        cells = [cells[i] for i in sorted(pick)]
    outcomes: Counter = Counter()
    negatives: list[Cell] = []
    bar = _progress(len(cells), progress)
    start = time.perf_counter()

    def record(result: CellResult) -> None:
        outcomes[(str(result.details.get("prefilter", "")), result.reason or "success")] += 1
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
    return PrefilterCheck(len(cells), dict(outcomes), tuple(negatives), time.perf_counter() - start)


# -- reading datasets ----------------------------------------------------------------------


def _open_existing(db: str | os.PathLike[str]) -> TrialStore:
    if not os.path.exists(db):
        raise InputError(f"no such acquisition database: {os.fspath(db)}")
    return TrialStore(db)


def _only_config(store: TrialStore, arm: str) -> str:
    configs = store.configs(arm)
    if not configs:
        raise InputError(f"{store.path} holds no trials of the {arm} arm")
    if len(configs) > 1:
        raise InputError(f"{store.path} holds {len(configs)} acquisitions of the {arm} arm "
                         f"({', '.join(configs)}): name one")
    return configs[0]


def load_dataset(db: str | os.PathLike[str], arm: str, config: str | None = None) -> Dataset:
    """The stored trials of one arm as a Dataset, in grid order (object pose, then base).

    `config` names the acquisition when the database holds several. An acquisition that is
    not complete yet is returned as it is, with a warning.
    """
    if arm not in ARMS:
        raise InputError(f"unknown arm {arm!r} (arms: {', '.join(ARMS)})")
    with _open_existing(db) as store:
        config = config or _only_config(store, arm)
        description = store.config(config)
        rows = list(store.rows(config, arm))
    grid, conditions = _from_description(description)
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
                   np.array([r.prefiltered for r in rows], dtype=bool))
