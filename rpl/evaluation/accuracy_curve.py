"""SVM accuracy against training-set size, with and without the capability map (section 6.1, fig. 18).

For one object pose (by default the paper's example, Δx_obj 0.2 m, Δψ_obj 1.5 rad, right arm),
a pool of random training base positions and a separate test set of random positions (the
paper's 150) are drawn uniformly in the model's base rectangle for the arm, and labelled through
the acquisition's own machinery (`arplace.acquisition.acquire.run_cells`: the pre-filters, then
a physics trial; a pre-filtered position is a failure without a trial).

Then, for each training-set size, `repeats` random training sets:
- without the capability map: drawn from all pool positions, the SVM predicts every test position;
- with it: drawn from the positions the pre-filters let through (the size counts executed
  trials), and a test position is a failure if the pre-filters say so, else the SVM decides.

A curve "levels off" at the smallest size from which its mean accuracy stays within
LEVEL_TOLERANCE of the plateau, the mean accuracy of the largest training sets without the map.
The model's own boundary at the pose is scored on the same test set, which measures how well the
model file matches today's physics.

Two accuracies are reported side by side, named for what they count: on all test positions (the
ones the pre-filters label failures without a trial count as right whenever the prediction says
failure, which with the capability map it always does) and on the executed test positions only
(those the pre-filters let through to a physics trial), the harder and more honest number. The
model's learning report gives the same pair over all training poses (`ArmReport`).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from arplace.acquisition.cells import Cell, CellResult, TrialConditions
from arplace.acquisition.executors import ExecutorChoice
from arplace.acquisition.executors import progress_bar
from arplace.learning.svm import SVMParams, fit_classifier
from arplace.online.model import Model
from arplace.plots import new_figure, save_figure
from rpl.evaluation.physical_trials import trial_rng
from rpl.evaluation.results import RunInfo, markdown_table, merged, model_info, number

EXPERIMENT = "accuracy"
"""The experiment's name in seeds and file names."""

PAPER_POSE = (0.2, 1.5)
"""The paper's example object pose (Δx_obj m, Δψ_obj rad), for the right arm."""

TRAIN = 1000
"""Random training positions in the pool."""

TEST = 150
"""Random test positions (the paper's)."""

REPEATS = 20
"""Random training sets per size."""

SIZES = (10, 20, 30, 50, 75, 100, 150, 200, 300, 400, 500, 700, 1000)
"""Training-set sizes of the curves."""

LEVEL_TOLERANCE = 0.01
"""How close to the plateau a curve must stay to have levelled off."""
PAPER = {"test": 150, "levels_off_without": 300, "levels_off_with": 173, "accuracy": 0.94}
"""Section 6.1: 150 test samples; levels off after about 300 examples, 173 with the capability
map (on another, similar dataset); 94 % final accuracy over the 16 poses."""


@dataclass(frozen=True)
class CurvePoint:
    """Mean and standard deviation of test accuracy over the repeats of one training-set size
    (None when the pool has fewer positions than the size): on all test positions (`mean`,
    `std`) and on the executed ones only (`executed_mean`, `executed_std`; None without any)."""

    size: int
    mean: float | None
    std: float | None
    repeats: int
    executed_mean: float | None = None
    executed_std: float | None = None


@dataclass(frozen=True)
class AccuracyResult:
    """Both curves, the counts of the labelled positions, and how they were made."""

    pose: tuple[float, float]
    arm: str
    rect: tuple[float, float, float, float]
    train: int
    test: int
    train_passed: int
    train_successes: int
    test_passed: int
    test_successes: int
    without_filter: tuple[CurvePoint, ...]
    with_filter: tuple[CurvePoint, ...]
    plateau: float
    levels_off_without: int | None
    levels_off_with: int | None
    model_accuracy: float
    model_inside: int
    model_inside_failures: int
    model_report_accuracy: float | None
    info: RunInfo
    model_accuracy_executed: float | None = None
    model_report_accuracy_executed: float | None = None
    name: str = EXPERIMENT

    def as_dict(self) -> dict:
        """Plain data: the curves, counts and the run."""
        d = {k: v for k, v in asdict(self).items() if k != "info"}
        d["experiment"] = d.pop("name")
        return merged(d, self.info.as_dict())

    def table(self) -> str:
        """Accuracy per training-set size, both curves, as markdown."""
        without = {p.size: p for p in self.without_filter}
        with_ = {p.size: p for p in self.with_filter}
        rows = [[s] + [_pm(c[s], executed) if s in c else "—"
                       for c in (without, with_) for executed in (False, True)]
                for s in sorted(set(without) | set(with_))]
        return markdown_table(["training examples", "without capability map: all test positions",
                               "executed test positions", "with capability map: all test positions",
                               "executed test positions"], rows)

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The section of DIR/report.md: the curve next to the paper's numbers."""
        dx, dpsi = self.pose
        lines = ["## SVM accuracy against training-set size (section 6.1, figure 18)", "",
                 f"Object at Δx_obj {dx:.2f} m, Δψ_obj {dpsi:+.2f} rad, {self.arm} arm; "
                 f"{self.train} random training positions ({self.train_passed} pass the "
                 f"capability map and robot-radius pre-filters, {self.train_successes} succeed) "
                 f"and {self.test} test positions ({self.test_passed} pass, "
                 f"{self.test_successes} succeed) in the base rectangle "
                 f"{tuple(round(v, 3) for v in self.rect)}; mean ± std over "
                 f"{self.info.extra['repeats']} training sets per size.", "", self.table(), ""]
        lines += [f"![figure 18]({p})" for p in pictures] + ([""] if pictures else [])
        lines += [markdown_table(["", "ours", "paper"], [
            ["test positions", self.test, PAPER["test"]],
            ["levels off, without the map", _size(self.levels_off_without),
             f"about {PAPER['levels_off_without']}"],
            ["levels off, with the map", _size(self.levels_off_with), PAPER["levels_off_with"]],
            ["plateau accuracy at this pose", number(self.plateau, 3), "—"],
            ["model's boundary at this pose, all test positions", number(self.model_accuracy, 3),
             "—"],
            ["model's boundary at this pose, executed test positions only",
             number(self.model_accuracy_executed, 3), "—"],
            ["positions inside the model's boundary that fail (all labelled)",
             f"{self.model_inside_failures} of {self.model_inside}", "—"],
            ["SVM held-out accuracy over all training poses, counting the capability map's "
             "pre-labelled cells (model's learning report)",
             number(self.model_report_accuracy, 3), PAPER["accuracy"]],
            ["SVM held-out accuracy over all training poses, executed trials only (model's "
             "learning report)", number(self.model_report_accuracy_executed, 3), "—"]]), "",
            f"\"Levels off\": the smallest size from which the mean stays within "
            f"{LEVEL_TOLERANCE} of the plateau (the mean at {self.without_filter[-1].size} "
            "examples without the map). The paper's curve is from another, similar dataset "
            "(its footnote 10).", ""]
        lines += self.info.lines()
        return "\n".join(lines)

    @property
    def rows(self) -> tuple[CurvePoint, ...]:
        """The points of both curves, without the capability map first."""
        return self.without_filter + self.with_filter

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """Figure 18."""
        return {"accuracy.png": lambda path: plot_accuracy_curve(self, path)}


def plot_accuracy_curve(result: AccuracyResult, path: str | os.PathLike) -> None:
    """Held-out accuracy against training-set size, with and without the capability map."""
    fig = new_figure(1, 1, (5.5, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    for curve, label, marker in ((result.without_filter, "without the capability map", "o"),
                                 (result.with_filter, "with the capability map", "s")):
        sizes = np.array([p.size for p in curve if p.mean is not None])
        mean = np.array([p.mean for p in curve if p.mean is not None])
        std = np.array([p.std for p in curve if p.mean is not None])
        if len(sizes):
            ax.errorbar(sizes, mean, yerr=std, marker=marker, ms=3, capsize=2, label=label)
    for size, style in ((result.levels_off_without, ":"), (result.levels_off_with, "--")):
        if size is not None:
            ax.axvline(size, color="black", lw=0.8, ls=style)
    ax.set_xlabel("training examples (executed trials with the capability map)")
    ax.set_ylabel(f"accuracy on {result.test} test positions")
    lows = [p.mean for c in (result.without_filter, result.with_filter) for p in c if p.mean is not None]
    ax.set_ylim(min(0.5, min(lows, default=0.5) - 0.05), 1.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    dx, dpsi = result.pose
    ax.set_title(f"{result.arm} arm, object at Δx_obj {dx:.2f} m, Δψ_obj {dpsi:+.2f} rad", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def _pm(p: CurvePoint, executed: bool = False) -> str:
    mean, std = (p.executed_mean, p.executed_std) if executed else (p.mean, p.std)
    return "—" if mean is None else f"{mean:.3f} ± {std:.3f}"


def _size(s: int | None) -> str:
    return "not reached" if s is None else str(s)


def sample_positions(rect: tuple[float, float, float, float], n: int,
                     rng: np.random.Generator) -> np.ndarray:
    """n base positions (Δx_rob, Δy_rob) uniformly in rect (x0, x1, y0, y1)."""
    x0, x1, y0, y1 = rect
    return np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])


def label_positions(arm: str, pose: tuple[float, float], bases: np.ndarray,
                    choice: ExecutorChoice, progress: bool | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(success, prefiltered) of each base for the object pose, as acquisition labels them."""
    from arplace.acquisition.acquire import run_cells
    from arplace.acquisition.store import key_value

    obj = (key_value(pose[0]), key_value(pose[1]))
    cells = [Cell(arm, 0, j, obj, (key_value(x), key_value(y))) for j, (x, y) in enumerate(bases)]
    if len({c.key for c in cells}) != len(cells):
        raise ValueError("two random base positions coincide: use another seed")
    index = {c.key: j for j, c in enumerate(cells)}
    success = np.zeros(len(cells), dtype=bool)
    prefiltered = np.zeros(len(cells), dtype=bool)
    bar = progress_bar(len(cells), EXPERIMENT, enabled=progress)

    def record(result: CellResult) -> None:
        j = index[result.cell.key]
        success[j], prefiltered[j] = result.success, result.prefiltered
        if bar is not None:
            bar.update()

    try:
        run_cells(cells, TrialConditions(), choice, record)
    finally:
        if bar is not None:
            bar.close()
    return success, prefiltered


def levels_off(curve: Sequence[CurvePoint], plateau: float,
               tolerance: float = LEVEL_TOLERANCE) -> int | None:
    """The smallest size from which every mean is within `tolerance` of `plateau`."""
    found = None
    for p in curve:
        if p.mean is None:
            continue
        if p.mean >= plateau - tolerance:
            found = p.size if found is None else found
        else:
            found = None
    return found


def curve(bases: np.ndarray, success: np.ndarray, pool: np.ndarray, test_bases: np.ndarray,
          test_success: np.ndarray, test_blocked: np.ndarray, sizes: Sequence[int], repeats: int,
          seed: int, label: str, params: SVMParams = SVMParams(),
          test_executed: np.ndarray | None = None) -> tuple[CurvePoint, ...]:
    """Test accuracy per training-set size, training sets drawn from `pool` (indices into bases);
    test positions in `test_blocked` are predicted failures without the SVM. Accuracy on all
    test positions, and on the executed ones (`test_executed`, default: those not blocked)."""
    executed = (~np.asarray(test_blocked, dtype=bool) if test_executed is None
                else np.asarray(test_executed, dtype=bool))
    out = []
    for size in sizes:
        if size > len(pool):
            out.append(CurvePoint(int(size), None, None, 0))
            continue
        acc, acc_executed = [], []
        for r in range(repeats):
            rng = trial_rng(seed, EXPERIMENT, f"{label}/size={size}", r)
            pick = rng.choice(pool, int(size), replace=False)
            clf = fit_classifier(bases[pick], success[pick], params)
            pred = clf.predict(test_bases) & ~test_blocked
            acc.append(float(np.mean(pred == test_success)))
            if executed.any():
                acc_executed.append(float(np.mean(pred[executed] == test_success[executed])))
        ex_mean, ex_std = ((float(np.mean(acc_executed)), float(np.std(acc_executed)))
                           if acc_executed else (None, None))
        out.append(CurvePoint(int(size), float(np.mean(acc)), float(np.std(acc)), repeats,
                              ex_mean, ex_std))
    return tuple(out)


def run_accuracy(model: Model, pose: tuple[float, float] = PAPER_POSE, arm: str = "right", *,
                 train: int = TRAIN, test: int = TEST, repeats: int = REPEATS,
                 sizes: Sequence[int] | None = None, seed: int = 0,
                 choice: ExecutorChoice = ExecutorChoice(), progress: bool | None = None,
                 command: str = "") -> AccuracyResult:
    """Label the random positions, then compute both curves."""
    from arplace.acquisition.grid import object_pose_problem

    for name, v in (("train", train), ("test", test), ("repeats", repeats)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    dx, dpsi = (float(v) for v in pose)
    if not (math.isfinite(dx) and math.isfinite(dpsi)):
        raise ValueError(f"object pose must be finite, got {pose!r}")
    problem = object_pose_problem(TrialConditions(), dx, dpsi)
    if problem:
        raise ValueError(f"object pose ({dx}, {dpsi}): {problem}")
    start = time.perf_counter()
    arm_model = model.arm(arm)
    rect = tuple(float(v) for v in arm_model.rect)
    sizes = sorted({int(s) for s in (SIZES if sizes is None else sizes) if 1 <= int(s) <= train}
                   | ({train} if sizes is None else set()))
    if not sizes:
        raise ValueError(f"no training-set size between 1 and {train}")
    bases = np.vstack([sample_positions(rect, train, trial_rng(seed, EXPERIMENT, "train", 0)),
                       sample_positions(rect, test, trial_rng(seed, EXPERIMENT, "test", 0))])
    success, prefiltered = label_positions(arm, (dx, dpsi), bases, choice, progress)
    tr, te = slice(0, train), slice(train, train + test)
    everything = np.arange(train)
    passed = everything[~prefiltered[tr]]
    test_bases, test_success = bases[te], success[te]
    no_block = np.zeros(test, dtype=bool)
    ran = ~prefiltered[te]
    without = curve(bases, success, everything, test_bases, test_success, no_block, sizes,
                    repeats, seed, "without", test_executed=ran)
    # With the map, the largest training set is every position it lets through.
    sizes_with = sorted(set(sizes) | ({len(passed)} if 0 < len(passed) < max(sizes) else set()))
    with_ = curve(bases, success, passed, test_bases, test_success, prefiltered[te], sizes_with,
                  repeats, seed, "with", test_executed=ran)
    plateau = without[-1].mean
    inside = arm_model.contains(dx, dpsi, bases)
    model_acc = float(np.mean(inside[te] == test_success))
    model_acc_executed = float(np.mean(inside[te][ran] == test_success[ran])) if ran.any() else None
    report = arm_model.report
    info = RunInfo(command, model_info(model), seed, choice.describe(), time.perf_counter() - start,
                   int((~prefiltered).sum()), {"repeats": repeats, "sizes": sizes})
    return AccuracyResult((dx, dpsi), arm, rect, train, test, len(passed),
                          int(success[tr].sum()), int((~prefiltered[te]).sum()),
                          int(test_success.sum()), without, with_, plateau,
                          levels_off(without, plateau), levels_off(with_, plateau), model_acc,
                          int(inside.sum()), int((inside & ~success).sum()),
                          None if report is None else report.svm_cv_accuracy, info,
                          model_acc_executed,
                          None if report is None else report.svm_cv_accuracy_executed)
