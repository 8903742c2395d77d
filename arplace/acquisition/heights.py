"""Height trials: the same stand at the learned table height and at other heights.

Each stand is drawn as the tolerance trials draw theirs (`arplace.acquisition.tolerance.draw_stand`:
an object pose over the arm's learned range, the best cell of its ARPlace, an arrival error). The
action (the conditions' pick-up or put-down) first runs at the trial table's own height; a stand
counts only if it succeeds there (the GSM's part of the promise). Then it runs `per_stand` more
times from that stand with the table raised or lowered to heights drawn from `heights` (on a
`STEP` grid, so that a worker builds one world per height). Both arms' stands are pooled into
one term per action: the arms are mirror images, and height acts on both alike. Every draw comes
from one seed: the same seed gives the same trials, whatever the number of workers.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import as_completed
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Sequence

import numpy as np

from arplace.acquisition.cells import TrialConditions, run_cell_trial
from arplace.acquisition.executors import ExecutorChoice, progress_bar
from arplace.acquisition.tolerance import draw_stand

if TYPE_CHECKING:
    from arplace.online.model import Model
    from projection.world import World

HEIGHTS = (0.3, 1.2)
"""The heights (m) the trials draw from by default: every height a world file allows."""

STEP = 0.025
"""Spacing (m) of the heights the trials draw."""

BATCH = 8
"""Stands per job sent to a worker."""


@dataclass(frozen=True)
class HeightData:
    """The height trials of one action: per trial the table height (m), the object's Δx_obj and
    Δψ_obj, the arm and the outcome; with how many stands were drawn and kept (the action
    succeeded at the learned height). The kept stands' trials at the learned height are among
    the trials."""

    action: str
    learned: float
    heights: np.ndarray
    dx_obj: np.ndarray
    dpsi_obj: np.ndarray
    arms: np.ndarray
    success: np.ndarray
    stands: int
    kept: int
    span: tuple[float, float]


@dataclass(frozen=True)
class _Stand:
    arm: str
    obj: tuple[float, float]
    base: tuple[float, float]
    heights: tuple[float, ...]


def grid_heights(span: tuple[float, float]) -> np.ndarray:
    """The heights (m) of `span` on the `STEP` grid, both ends included."""
    lo, hi = span
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"height trials need 0 < lowest < highest table, got {lo}..{hi} m")
    n = int(round((hi - lo) / STEP))
    return np.round(np.linspace(lo, lo + n * STEP, n + 1), 4)


def draw_stands(model: "Model", arms: Sequence[str], n: int, per_stand: int, seed: int,
                span: tuple[float, float] = HEIGHTS, action: str = "pick-up",
                other_hand: str = "free") -> list[_Stand]:
    """n stands per arm (alternating arms), each with `per_stand` heights drawn from `span`."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 7]))
    grid = grid_heights(span)
    out = []
    for _ in range(n):
        for arm in arms:
            obj, base = draw_stand(model, arm, rng, action, other_hand)
            hs = tuple(float(h) for h in rng.choice(grid, per_stand))
            out.append(_Stand(arm, obj, base, hs))
    return out


_local = threading.local()


def world_at(conditions: TrialConditions, height: float) -> "World":
    """This thread's trial world of the conditions with the trial table `height` m high."""
    from projection.world import World

    worlds = getattr(_local, "worlds", None)
    if worlds is None:
        worlds = _local.worlds = {}
    key = (conditions, height)
    if key not in worlds:
        spec = conditions.spec()
        tables = (replace(spec.tables[0], height=height), *spec.tables[1:])
        worlds[key] = World(replace(spec, tables=tables), seed=0,
                            solver_iterations=conditions.solver_iterations)
    return worlds[key]


def learned_height(conditions: TrialConditions) -> float:
    """The height (m) of the trial table the conditions' models are learned at."""
    return float(conditions.spec().tables[0].height)


def run_stands(conditions: TrialConditions, stands: list[_Stand]) -> list[tuple[bool, list[bool]]]:
    """Run each stand at the learned height and, if it succeeded, at its heights (a worker job):
    per stand (success at the learned height, [success at each height])."""
    from projection.locations import base_pose_from_features, object_pose_from_features

    edge = conditions.edge()
    out = []
    for s in stands:
        obj = object_pose_from_features(edge, *s.obj)
        base = base_pose_from_features(edge, *s.base)

        def ok(height: float) -> bool:
            world = world_at(conditions, height)
            return run_cell_trial(world, conditions, s.arm, obj, base).success

        if not ok(learned_height(conditions)):
            out.append((False, []))
            continue
        out.append((True, [ok(h) for h in s.heights]))
    return out


def acquire_heights(model: "Model", conditions: TrialConditions, stands: int = 150,
                    per_stand: int = 4, seed: int = 0, span: tuple[float, float] = HEIGHTS,
                    executor: ExecutorChoice = ExecutorChoice(),
                    progress: bool | None = None) -> HeightData:
    """Run the height trials of the conditions' action (see the module docstring), `stands` per
    arm of the model, on local processes or dask."""
    arms = sorted(model.arms) if conditions.action == "pick-up" else \
        sorted({a for a, o in model.put_downs if o == conditions.other_hand})
    drawn = draw_stands(model, arms, stands, per_stand, seed, span, conditions.action,
                        conditions.other_hand)
    batches = [drawn[i:i + BATCH] for i in range(0, len(drawn), BATCH)]
    bar = progress_bar(len(drawn), f"heights {conditions.name}", "stand", progress)
    results: list = [None] * len(batches)
    with executor.open() as ex:
        futures = {ex.submit(run_stands, conditions, b): i for i, b in enumerate(batches)}
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if bar is not None:
                bar.update(len(batches[futures[fut]]))
    if bar is not None:
        bar.close()
    learned = learned_height(conditions)
    rows = []
    for s, (ok, outcomes) in zip(drawn, [r for batch in results for r in batch]):
        if ok:
            rows += [(learned, s, True)] + [(h, s, o) for h, o in zip(s.heights, outcomes)]
    return HeightData(conditions.action, learned,
                      np.array([h for h, _, _ in rows], dtype=float),
                      np.array([s.obj[0] for _, s, _ in rows], dtype=float),
                      np.array([s.obj[1] for _, s, _ in rows], dtype=float),
                      np.array([s.arm for _, s, _ in rows], dtype=str),
                      np.array([o for _, _, o in rows], dtype=bool),
                      len(drawn), sum(1 for r in results for ok, _ in r if ok),
                      (float(span[0]), float(span[1])))


def save_heights(data: HeightData, path: str, key: str) -> None:
    """Keep an action's height trials in `path` (an .npz written atomically) under `key` (what
    decided them), so that a later run with the same key need not repeat them."""
    from arplace.files import keep_arrays

    keep_arrays(path, key, action=np.array(data.action), learned=np.array(data.learned),
                heights=data.heights, dx_obj=data.dx_obj, dpsi_obj=data.dpsi_obj, arms=data.arms,
                success=data.success, counts=np.array([data.stands, data.kept]),
                span=np.array(data.span))


def load_heights(path: str, key: str) -> HeightData | None:
    """The height trials kept in `path` under `key`; None if there are none, or others."""
    from arplace.files import kept_arrays

    f = kept_arrays(path, key)
    try:
        return None if f is None else HeightData(
            str(f["action"]), float(f["learned"]), f["heights"], f["dx_obj"], f["dpsi_obj"],
            f["arms"], f["success"].astype(bool), int(f["counts"][0]), int(f["counts"][1]),
            tuple(float(v) for v in f["span"]))
    except (KeyError, IndexError, ValueError):
        return None
