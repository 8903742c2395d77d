"""Tolerance trials: grasps from a good base pose with an estimate of the object that is off.

Each configuration is a place the robot would stand at: an object pose drawn over the model's
learned range, the best cell of its ARPlace under a drawn belief and robot uncertainty, and an
arrival error drawn from that robot uncertainty. A configuration counts only if the grasp with
an exact estimate succeeds there (the GSM's part of the promise); then `errors` grasps follow
from the same stand, each with the object believed at its true pose plus an error drawn from a
Gaussian whose standard deviations are themselves drawn up to `max_pos_std` and `max_yaw_std`.
The position error is recorded in the object's frame (along and across the handle), the yaw
error as it is; a kept configuration's exact grasp is among the trials, with no error (without
it, a fit would not know that a grasp from such a stand succeeds when the estimate is right).
Every draw comes from one seed: the same seed gives the same trials, whatever the number of
workers.
"""

from __future__ import annotations

import math
from concurrent.futures import as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from arplace.acquisition.cells import TrialConditions, worker_world
from arplace.acquisition.executors import ExecutorChoice, progress_bar

if TYPE_CHECKING:
    from arplace.online.model import Model

MAX_POS_STD = 0.05
"""The largest position std (m) of the injected errors."""

MAX_YAW_STD = 0.7
"""The largest yaw std (rad) of the injected errors."""

BATCH = 8
"""Configurations per job sent to a worker."""


@dataclass(frozen=True)
class ToleranceData:
    """The tolerance trials of one arm: errors (n, 3) = (e_u, e_v, e_ψ), success (n,) and the
    object's distance from the edge Δx_obj (n,) of each (the kept configurations' exact grasps
    among them, with zero error), and how many configurations were drawn and kept (exact grasp
    succeeded)."""

    arm: str
    errors: np.ndarray
    success: np.ndarray
    configurations: int
    kept: int
    max_std: tuple[float, float]
    dx_obj: np.ndarray


@dataclass(frozen=True)
class _Config:
    obj: tuple[float, float]
    base: tuple[float, float]
    errors: tuple[tuple[float, float, float], ...]  # world-frame (x, y, yaw) errors


def draw_configurations(model: "Model", arm: str, n: int, errors: int, seed: int,
                        max_pos_std: float = MAX_POS_STD,
                        max_yaw_std: float = MAX_YAW_STD) -> list[_Config]:
    """n configurations of an arm, each with `errors` world-frame estimate errors."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0 if arm == "right" else 1]))
    out = []
    for _ in range(n):
        obj, base = draw_stand(model, arm, rng)
        draws = []
        for _ in range(errors):
            s_pos, s_yaw = rng.uniform(0.0, max_pos_std), rng.uniform(0.0, max_yaw_std)
            draws.append(tuple(float(v) for v in rng.normal(0.0, 1.0, 3) * (s_pos, s_pos, s_yaw)))
        out.append(_Config(obj, base, tuple(draws)))
    return out


def draw_stand(model: "Model", arm: str, rng: np.random.Generator, action: str = "pick-up",
               other_hand: str = "free") -> tuple[tuple[float, float], tuple[float, float]]:
    """A place the robot would stand at, ((Δx_obj, Δψ_obj), (Δx_rob, Δy_rob)): an object pose
    drawn over the arm's learned range, the best cell of its ARPlace under a drawn belief and
    robot uncertainty, and an arrival error drawn from that uncertainty."""
    (xlo, xhi), (plo, phi) = model.action_model(arm, action, other_hand).object_range
    dx, dpsi = rng.uniform(xlo, xhi), rng.uniform(plo, phi)
    obj_std = rng.uniform(0.0, 1.0) * np.array([0.05, 0.05, 0.4])
    rob_std = rng.uniform(0.0, 0.1)
    place = model.arplace((dx, 0.0, dpsi), np.diag(obj_std ** 2), np.eye(2) * rob_std ** 2,
                          samples=50, seed=int(rng.integers(2 ** 32)), arm=arm, action=action,
                          other_hand=other_hand)
    bx, by, _ = place.best()
    base = (bx + rng.normal(0.0, rob_std), by + rng.normal(0.0, rob_std))
    return (float(dx), float(dpsi)), (float(base[0]), float(base[1]))


def run_configurations(conditions: TrialConditions, arm: str,
                       configs: list[_Config]) -> list[tuple[bool, list[tuple[tuple[float, float, float], bool]]]]:
    """Run each configuration's exact grasp and, if it succeeded, its erring grasps (a worker job):
    per configuration (exact success, [(object-frame error, success), ...])."""
    from projection.locations import base_pose_from_features, object_pose_from_features
    from projection.pickup_trials import run_trial

    world, _ = worker_world(conditions)
    edge = conditions.edge()
    out = []
    for c in configs:
        obj = object_pose_from_features(edge, *c.obj)
        base = base_pose_from_features(edge, *c.base)
        if not run_trial(world, base, obj, arm, conditions.grasp).success:
            out.append((False, []))
            continue
        cos, sin = math.cos(obj[2]), math.sin(obj[2])
        trials = []
        for ex, ey, eyaw in c.errors:
            believed = (obj[0] + ex, obj[1] + ey, obj[2] + eyaw)
            ok = run_trial(world, base, obj, arm, conditions.grasp, believed_object_pose=believed).success
            trials.append(((cos * ex + sin * ey, -sin * ex + cos * ey, eyaw), ok))
        out.append((True, trials))
    return out


def acquire_tolerance(model: "Model", arm: str, configurations: int = 300, errors: int = 4,
                      seed: int = 0, executor: ExecutorChoice = ExecutorChoice(),
                      conditions: TrialConditions = TrialConditions(),
                      progress: bool | None = None, max_pos_std: float = MAX_POS_STD,
                      max_yaw_std: float = MAX_YAW_STD) -> ToleranceData:
    """Run an arm's tolerance trials (see the module docstring) on local processes or dask."""
    configs = draw_configurations(model, arm, configurations, errors, seed, max_pos_std, max_yaw_std)
    batches = [configs[i:i + BATCH] for i in range(0, len(configs), BATCH)]
    bar = progress_bar(len(configs), f"tolerance {arm}", "config", progress)
    results: list = [None] * len(batches)
    with executor.open() as ex:
        futures = {ex.submit(run_configurations, conditions, arm, b): i for i, b in enumerate(batches)}
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if bar is not None:
                bar.update(len(batches[futures[fut]]))
    if bar is not None:
        bar.close()
    flat = [r for batch in results for r in batch]
    exact = ((0.0, 0.0, 0.0), True)  # a kept stand's exact grasp: a trial with no error
    pairs = [(c.obj[0], t) for c, (ok, trials) in zip(configs, flat) if ok for t in (exact, *trials)]
    errs = np.array([e for _, (e, _) in pairs], dtype=float).reshape(-1, 3)
    success = np.array([s for _, (_, s) in pairs], dtype=bool)
    dx = np.array([x for x, _ in pairs], dtype=float)
    return ToleranceData(arm, errs, success, len(configs), sum(ok for ok, _ in flat),
                         (max_pos_std, max_yaw_std), dx)


def save_tolerance(data: ToleranceData, path: str, key: str) -> None:
    """Keep an arm's tolerance trials in `path` (an .npz written atomically), under `key` (what
    decided them), so that a later run with the same key need not repeat them."""
    from arplace.files import keep_arrays

    keep_arrays(path, key, arm=np.array(data.arm), errors=data.errors, success=data.success,
                dx_obj=data.dx_obj, counts=np.array([data.configurations, data.kept]),
                max_std=np.array(data.max_std))


def load_tolerance(path: str, key: str) -> ToleranceData | None:
    """The tolerance trials kept in `path` under `key`; None if there are none, or others."""
    from arplace.files import kept_arrays

    f = kept_arrays(path, key)
    try:
        return None if f is None else ToleranceData(
            str(f["arm"]), f["errors"], f["success"].astype(bool), int(f["counts"][0]),
            int(f["counts"][1]), tuple(float(v) for v in f["max_std"]), f["dx_obj"])
    except (KeyError, IndexError, ValueError):
        return None
