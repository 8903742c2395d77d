"""Physical trials of the experiments, run on worker processes, and the seeds of every random choice.

A `PhysicalTrial` says where the object and the robot's base really are and where the robot
believes them to be; `projection.pickup_trials.run_trial` then runs navigate-reach-grasp-lift in the
trial world of acquisition (`arplace.acquisition.cells.TrialConditions`: one long table whose
near edge is the world's y axis, so that edge-frame features are world coordinates) and the
physics decides.

Trials run in batches on an `arplace.acquisition.executors.ExecutorChoice` (local processes or a
dask cluster). Each worker builds its World once (`arplace.acquisition.cells.worker_world`) and
`run_trial` resets it before every trial, so an outcome depends on its trial's inputs only: the same trials give
the same results whatever the number of workers or the order they finish in.

Every random choice of an experiment comes from `trial_rng(seed, experiment, condition, index)`,
a generator seeded from those four values alone, never from a worker's state.
"""

from __future__ import annotations

import itertools
import logging
import time
import zlib
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from arplace.acquisition.cells import TrialConditions, worker_world
from arplace.acquisition.executors import ExecutorChoice, progress_bar
from projection.geometry import Pose2D

log = logging.getLogger(__name__)

BATCH = 4
"""Trials per executor task: a trial costs 2-250 ms, a task a few ms of overhead."""

IN_FLIGHT = 512
"""Tasks submitted and not yet finished, at most: twice the most local workers, so that every
worker stays busy, while the executor's bookkeeping (a future and its arguments per task, or a
dask task each) stays a few megabytes however many trials a run has."""


class ExperimentError(RuntimeError):
    """An experiment that could not finish (a trial raised, the worker processes died)."""


def trial_rng(seed: int, experiment: str, condition: str, index: int) -> np.random.Generator:
    """The random generator of one trial: a function of its seed, experiment, condition and index."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    key = [int(seed), zlib.crc32(experiment.encode()), zlib.crc32(condition.encode()), int(index)]
    return np.random.default_rng(np.random.SeedSequence(key))


@dataclass(frozen=True)
class PhysicalTrial:
    """One navigate-reach-grasp-lift trial: true and believed world poses of object and base."""

    arm: str
    object_pose: Pose2D
    base_pose: Pose2D
    believed_object: Pose2D
    believed_base: Pose2D


@dataclass(frozen=True)
class TrialResult:
    """What the physics said: success, the failure reason ("" on success), simulated seconds,
    and the worker's CPU seconds for the trial."""

    success: bool
    reason: str
    duration: float
    cpu: float


def run_batch(trials: Sequence[PhysicalTrial], conditions: TrialConditions) -> list[TrialResult]:
    """Run trials one after another in this worker's world: one task of an executor."""
    from projection.pickup_trials import run_trial

    world, _ = worker_world(conditions)
    out = []
    for t in trials:
        cpu0 = time.thread_time()
        o = run_trial(world, t.base_pose, t.object_pose, t.arm, conditions.grasp,
                      believed_base_pose=t.believed_base, believed_object_pose=t.believed_object)
        out.append(TrialResult(bool(o.success), o.reason, float(o.duration),
                               time.thread_time() - cpu0))
    return out


def run_trials(trials: Sequence[PhysicalTrial], choice: ExecutorChoice = ExecutorChoice(), *,
               conditions: TrialConditions = TrialConditions(), progress: bool | None = None,
               desc: str = "trials", batch: int = BATCH) -> list[TrialResult]:
    """The results of the trials, in their order, from the executor's workers (at most
    IN_FLIGHT tasks of `batch` trials submitted at a time)."""
    from concurrent.futures.process import BrokenProcessPool

    trials = list(trials)
    results: list[TrialResult | None] = [None] * len(trials)
    if not trials:
        return []
    bar = progress_bar(len(trials), desc, enabled=progress)
    try:
        with choice.open() as ex:
            starts = iter(range(0, len(trials), batch))
            futures = {ex.submit(run_batch, trials[i:i + batch], conditions): i
                       for i in itertools.islice(starts, IN_FLIGHT)}
            while futures:
                for fut in wait(futures, return_when=FIRST_COMPLETED).done:
                    start = futures.pop(fut)
                    for i in itertools.islice(starts, 1):
                        futures[ex.submit(run_batch, trials[i:i + batch], conditions)] = i
                    try:
                        batch_results = fut.result()
                    except BrokenProcessPool:
                        raise ExperimentError("the worker processes died (see their errors above; a "
                                              "script read from standard input cannot start worker "
                                              "processes)") from None
                    except Exception as e:
                        raise ExperimentError(f"trial {start} or one of the {batch - 1} after it "
                                              f"failed ({type(e).__name__}: {e})") from e
                    results[start:start + len(batch_results)] = batch_results
                    if bar is not None:
                        bar.update(len(batch_results))
    finally:
        if bar is not None:
            bar.close()
    return results  # type: ignore[return-value]
