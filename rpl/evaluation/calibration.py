"""Calibration: does the ARPlace's promised success probability come true?

For object poses off the training grid (a scrambled Halton sequence over the learned range), the
robot's belief is N(mean, Σ_obj) and its position uncertainty Σ_rob (by default the paper's
example: σ 0.03 m, 0.03 m, 0.30 rad; σ_rob 0.05 m). It goes to the best cell of the belief's
ARPlace, which promises a probability P. Each trial then draws a true object pose from the
belief and an arrival error from Σ_rob, and the physics decides. Observed rates are compared with
P in a reliability table (bins of P; Wilson intervals) and by the Brier score.

True poses the world would reject (a mug hanging over the edge) are drawn again: a real mug
stands on its table, so the truth follows the belief restricted to valid poses; their number is
reported, and poses start at Δx_obj = DX_MIN so that it stays small.

Diagnostics, to find the cause of a miscalibration:
- `predicted_check`: P at the chosen cell from an ARPlace of CHECK_SAMPLES samples (no Monte
  Carlo noise, no winner's curse of picking the maximum of a noisy map);
- `clamped`: the share of belief samples outside the learned range (held at its edge);
- `control`: one trial per pose without any error (object at the mean, base where commanded);
- the model's own verdict on each trial's true poses (`inside`: the true base lies inside the
  boundary the model predicts for the true object pose), against the physics.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from arplace.acquisition.cells import TrialConditions
from arplace.acquisition.executors import ExecutorChoice
from arplace.acquisition.grid import object_pose_problem
from arplace.errors import ExtrapolationWarning
from arplace.online.model import Model
from arplace.plots import new_figure, save_figure
from projection.locations import object_pose_from_features
from rpl.evaluation import stats
from rpl.evaluation.decisions import DecisionTrial, Uncertainty, physical_trial
from rpl.evaluation.physical_trials import run_trials, trial_rng
from rpl.evaluation.results import RunInfo, markdown_table, merged, model_info, number
from rpl.evaluation.robustness import learned_range
from rpl.evaluation.strategies import SAMPLES, choose_arm

EXPERIMENT = "calibration"
"""The experiment's name in seeds and file names."""

PAPER_UNCERTAINTY = Uncertainty((0.03, 0.03, 0.30), 0.05)
"""The paper's example belief (figure 1): σ 0.03 m, 0.03 m, 0.30 rad; σ_rob 0.05 m."""

BINS = (0.0, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0)
"""Edges of the bins of predicted probability."""

CHECK_SAMPLES = 4000
"""Monte Carlo samples of the ARPlace that re-evaluates the chosen cell."""

DEPTHS = (0.0, 0.05, 0.10, 0.20)
"""Bands of depth inside the model's boundary (m) for the failure-by-depth diagnostic."""

DX_MIN = 0.15
"""Smallest mean Δx_obj (m) of a test pose: 2σ from the poses the world rejects (about 0.09 m)."""

MAX_REDRAWS = 1000
"""How often a true pose is drawn again before the belief counts as impossible."""


@dataclass(frozen=True)
class PoseOutcome:
    """One test pose: the belief mean, the arm and cell chosen, the probabilities, the trials."""

    dx: float
    dpsi: float
    arm: str
    base: tuple[float, float]
    predicted: float
    predicted_check: float
    clamped: float
    trials: int
    successes: int
    control: bool
    failures: dict
    redrawn: int


@dataclass(frozen=True)
class TrialRecord:
    """One trial: its pose's index, the true object pose (Δx_obj, y, Δψ_obj), the arrival error,
    whether the true pose lies in the learned range, the model's verdict on the true poses
    (`inside`: the true base lies inside the boundary predicted for the true object pose;
    `depth`: its distance from that boundary in m, negative outside), and the outcome."""

    pose: int
    truth: tuple[float, float, float]
    arrival_error: tuple[float, float]
    in_range: bool
    inside: bool
    depth: float
    success: bool
    reason: str


@dataclass(frozen=True)
class CalibrationResult:
    """The reliability table, the Brier scores, the poses, and the diagnostics."""

    poses: tuple[PoseOutcome, ...]
    bins: tuple[stats.ReliabilityBin, ...]
    bins_check: tuple[stats.ReliabilityBin, ...]
    brier: float
    brier_check: float
    brier_reference: float
    uncertainty: Uncertainty
    trials_per_pose: int
    grasp_belief: str
    records: tuple[TrialRecord, ...]
    min_grid_distance: float
    info: RunInfo
    name: str = EXPERIMENT

    @property
    def observed(self) -> float:
        """The success rate over all trials."""
        return sum(p.successes for p in self.poses) / sum(p.trials for p in self.poses)

    @property
    def mean_predicted(self) -> float:
        """The mean predicted probability over all trials."""
        return float(np.average([p.predicted for p in self.poses],
                                weights=[p.trials for p in self.poses]))

    @property
    def model_verdicts(self) -> dict:
        """Trials by the model's verdict on their true poses and by the learned range: counts
        and successes."""
        out = {}
        for name, pick in (("inside", lambda r: r.inside), ("outside", lambda r: not r.inside),
                           ("in_range", lambda r: r.in_range),
                           ("out_of_range", lambda r: not r.in_range)):
            sel = [r for r in self.records if pick(r)]
            out[name] = len(sel)
            out[f"{name}_success"] = sum(r.success for r in sel)
        return out

    def failures_by_depth(self) -> list[tuple[str, int, int]]:
        """(band, trials, failures) of the trials inside the model's boundary with a true pose in
        the learned range, by depth of the true base inside the boundary (DEPTHS): failures near
        the boundary mean a misplaced boundary, failures deep inside mean holes in the region."""
        out = []
        edges = list(DEPTHS) + [math.inf]
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = [r for r in self.records if r.in_range and r.inside and lo <= r.depth < hi]
            band = f"{lo * 100:.0f}-{hi * 100:.0f} cm" if hi < math.inf else f">= {lo * 100:.0f} cm"
            out.append((band, len(sel), sum(not r.success for r in sel)))
        return out

    def miscalibrated(self) -> list[stats.ReliabilityBin]:
        """Bins whose mean prediction lies outside the observed rate's interval."""
        return [b for b in self.bins if not b.inside]

    def as_dict(self) -> dict:
        """Plain data: the tables, scores, poses and diagnostics."""
        return merged({"experiment": self.name, "trials_per_pose": self.trials_per_pose,
                "obj_sigma": list(self.uncertainty.obj_sigma),
                "rob_sigma": self.uncertainty.rob_sigma, "grasp_belief": self.grasp_belief,
                "bins": [b.as_dict() for b in self.bins],
                "bins_check": [b.as_dict() for b in self.bins_check],
                "brier": self.brier, "brier_check": self.brier_check,
                "brier_reference": self.brier_reference, "observed": self.observed,
                "mean_predicted": self.mean_predicted, "model_verdicts": self.model_verdicts,
                "failures_by_depth": [{"band": b, "trials": n, "failures": k}
                                      for b, n, k in self.failures_by_depth()],
                "min_grid_distance": self.min_grid_distance,
                "poses": [asdict(p) for p in self.poses],
                "records": [asdict(r) for r in self.records]}, self.info.as_dict())

    def table(self) -> str:
        """The reliability table (bins of the predicted P) as markdown."""
        return markdown_table(
            ["predicted P", "trials", "poses", "mean predicted", "observed", "95 % CI", "inside"],
            [[b.label, b.count, b.groups, number(b.mean_predicted, 3), number(b.observed, 3),
              f"{b.ci_low:.3f}-{b.ci_high:.3f}", "yes" if b.inside else "NO"] for b in self.bins])

    def pose_table(self) -> str:
        """One row per test pose, as markdown."""
        return markdown_table(
            ["Δx_obj", "Δψ_obj", "arm", "cell", "P", "P check", "clamped", "observed", "control",
             "failures"],
            [[number(p.dx, 3), number(p.dpsi, 2), p.arm, f"({p.base[0]:+.3f}, {p.base[1]:+.3f})",
              number(p.predicted, 3), number(p.predicted_check, 3), number(p.clamped, 2),
              f"{p.successes}/{p.trials}", "ok" if p.control else "FAILED",
              ", ".join(f"{k} {v}" for k, v in p.failures.items()) or "—"] for p in self.poses])

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The section of DIR/report.md: tables, scores, diagnostics, the verdict."""
        u = self.uncertainty
        v = self.model_verdicts
        bad = self.miscalibrated()
        controls = sum(not p.control for p in self.poses)
        lines = ["## Calibration of ARPlace probabilities", "",
                 f"{len(self.poses)} object poses off the training grid (nearest training pose "
                 f"{self.min_grid_distance:.3f} away in range-normalised units), "
                 f"{self.trials_per_pose} trials each from the best cell; belief σ "
                 f"{u.obj_sigma[0]} m, {u.obj_sigma[1]} m, {u.obj_sigma[2]} rad, σ_rob "
                 f"{u.rob_sigma} m; grasp belief {self.grasp_belief}.", "",
                 self.table(), "",
                 f"Overall: predicted {self.mean_predicted:.3f}, observed {self.observed:.3f}; "
                 f"Brier score {self.brier:.4f} (with P re-evaluated from {CHECK_SAMPLES} samples: "
                 f"{self.brier_check:.4f}; a constant prediction of the observed rate: "
                 f"{self.brier_reference:.4f}).", ""]
        lines += [f"![reliability]({p})" for p in pictures] + ([""] if pictures else [])
        lines += ["Diagnostics:", "",
                  f"- the model's verdict on each trial's true poses: inside its boundary "
                  f"{v['inside']} trials, {v['inside_success']} succeeded "
                  f"({_rate(v['inside_success'], v['inside'])}); outside {v['outside']}, "
                  f"{v['outside_success']} succeeded ({_rate(v['outside_success'], v['outside'])});",
                  f"- true object poses inside the learned range: {v['in_range']} trials, "
                  f"success {_rate(v['in_range_success'], v['in_range'])}; outside it (the model "
                  f"holds them at its edge): {v['out_of_range']}, success "
                  f"{_rate(v['out_of_range_success'], v['out_of_range'])};",
                  "- failures by depth of the true base inside the model's boundary (true poses "
                  "in range): " + "; ".join(f"{b}: {k} of {n} ({_rate(k, n)})"
                                            for b, n, k in self.failures_by_depth()) + ";",
                  f"- controls without any error failed at {controls} of {len(self.poses)} poses;",
                  f"- mean share of belief samples outside the learned range (clamped): "
                  f"{np.mean([p.clamped for p in self.poses]):.3f};",
                  f"- true poses drawn again (off the table): "
                  f"{sum(p.redrawn for p in self.poses)}.", "",
                  "Verdict: " + ("calibrated within the 95 % intervals in every bin." if not bad else
                                 "miscalibrated in " + ", ".join(
                                     f"{b.label} (promised {b.mean_predicted:.2f}, delivered "
                                     f"{b.observed:.2f})" for b in bad) + "."),
                  "", "Per pose:", "", self.pose_table(), ""]
        lines += self.info.lines()
        return "\n".join(lines)

    @property
    def rows(self) -> tuple[stats.ReliabilityBin, ...]:
        """The reliability table's bins."""
        return self.bins

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """The reliability diagram."""
        return {"calibration.png": lambda path: plot_reliability(self, path)}


def plot_reliability(result: CalibrationResult, path: str | os.PathLike) -> None:
    """Observed success rate against mean predicted probability per bin, with intervals."""
    fig = new_figure(1, 1, (4.6, 4.4))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1], color="black", lw=0.8, ls=":")
    bins = result.bins
    if bins:
        m = np.array([b.mean_predicted for b in bins])
        o = np.array([b.observed for b in bins])
        err = np.array([[b.observed - b.ci_low for b in bins], [b.ci_high - b.observed for b in bins]])
        ax.errorbar(m, o, yerr=err, fmt="o", color="#1565c0", capsize=3, label="bins (95 % CI)")
        for b in bins:
            ax.annotate(str(b.count), (b.mean_predicted, b.observed), textcoords="offset points",
                        xytext=(5, -10), fontsize=7)
    pred = np.array([p.predicted for p in result.poses])
    obs = np.array([p.successes / p.trials for p in result.poses])
    ax.scatter(pred, obs, s=10, color="#9e9e9e", alpha=0.7, label="object poses", zorder=1)
    lo = min(0.5, float(pred.min()) - 0.05, float(obs.min()) - 0.05) if len(pred) else 0.0
    ax.set_xlim(max(lo, 0.0), 1.01)
    ax.set_ylim(max(lo, 0.0) - 0.02, 1.02)
    ax.set_xlabel("predicted P (best cell of the ARPlace)")
    ax.set_ylabel("observed success rate")
    ax.set_title(f"calibration: {len(result.poses)} poses, Brier {result.brier:.3f}", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)


def _rate(k: int, n: int) -> str:
    return f"{k / n:.3f}" if n else "—"


def calibration_poses(model: Model, n: int, seed: int,
               dx_min: float = DX_MIN) -> np.ndarray:
    """n object poses (Δx_obj, Δψ_obj) off the training grid: a scrambled Halton sequence over
    the learned range (Δx_obj from `dx_min`)."""
    from scipy.stats import qmc

    (xlo, xhi), (plo, phi) = learned_range(model)
    xlo = min(max(xlo, dx_min), xhi)
    halton = qmc.Halton(d=2, scramble=True, seed=trial_rng(seed, EXPERIMENT, "poses", 0))
    unit = halton.random(n)
    return np.column_stack([xlo + unit[:, 0] * (xhi - xlo), plo + unit[:, 1] * (phi - plo)])


def grid_distance(model: Model, poses: np.ndarray) -> float:
    """The smallest distance of the poses to a training pose, each axis scaled to its range."""
    (xlo, xhi), (plo, phi) = learned_range(model)
    scale = np.array([max(xhi - xlo, 1e-9), max(phi - plo, 1e-9)])
    train = np.vstack([m.object_poses for m in model.arms.values()])
    d = (poses[:, None, :] - train[None, :, :]) / scale
    return float(np.sqrt((d ** 2).sum(axis=2)).min())


def sample_truth(rng: np.random.Generator, mean: tuple[float, float, float],
                 uncertainty: Uncertainty, conditions: TrialConditions) -> tuple[tuple, int]:
    """A true object pose from N(mean, Σ_obj) that the world accepts (on the table, its place
    along the edge too), and how many were redrawn."""
    sigma = np.array(uncertainty.obj_sigma)
    table, edge = conditions.spec().tables[0], conditions.edge()
    for redrawn in range(MAX_REDRAWS):
        dx, y, dpsi = (float(v) for v in np.asarray(mean) + rng.standard_normal(3) * sigma)
        on_table = table.contains(*object_pose_from_features(edge, dx, dpsi, y)[:2])
        if on_table and not object_pose_problem(conditions, dx, math.remainder(dpsi, 2 * math.pi)):
            return (dx, y, dpsi), redrawn
    raise ValueError(f"no valid object pose drawn from N({list(mean)}, σ {list(sigma)}) in "
                     f"{MAX_REDRAWS} tries")


def model_verdict(model: Model, arm: str, truth: tuple,
                  base: tuple[float, float]) -> tuple[bool, bool, float]:
    """The model's verdict on one trial's true poses: (is the true object pose in the learned
    range, is the true base inside the boundary predicted for it (held at the range's edge as
    the ARPlace's samples are), the base's distance from that boundary, negative outside)."""
    m = model.arm(arm)
    (xlo, xhi), (plo, phi) = m.object_range
    psi = math.remainder(truth[2], 2 * math.pi)
    in_range = xlo <= truth[0] <= xhi and plo <= psi <= phi
    dx, dpsi = min(max(truth[0], xlo), xhi), min(max(psi, plo), phi)
    rel = np.array([base[0], base[1] - truth[1]])
    inside = bool(m.contains(dx, dpsi, rel[None])[0])
    depth = _distance(m.boundary(dx, dpsi), rel)
    return in_range, inside, depth if inside else -depth


def _distance(polygon: np.ndarray, point: np.ndarray) -> float:
    """The distance of a point from a closed polygon's edges."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-18),
                0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * d - point).T)))


def run_calibration(model: Model, poses: int = 30, trials_per_pose: int = 20, *,
                    uncertainty: Uncertainty = PAPER_UNCERTAINTY, seed: int = 0,
                    choice: ExecutorChoice = ExecutorChoice(), progress: bool | None = None,
                    grasp_belief: str = "reperceived", samples: int = SAMPLES,
                    bins: Sequence[float] = BINS, command: str = "") -> CalibrationResult:
    """Run the calibration test: `poses` test poses, `trials_per_pose` trials from each best cell."""
    for name, v in (("poses", poses), ("trials_per_pose", trials_per_pose)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    start = time.perf_counter()
    conditions = TrialConditions()
    edge = conditions.edge()
    means = calibration_poses(model, poses, seed)
    physical, plans, draws = [], [], []
    for j, (dx, dpsi) in enumerate(means):
        key = f"pose={j}"
        mean = (float(dx), 0.0, float(dpsi))
        arm = choose_arm(dpsi)
        rng = trial_rng(seed, EXPERIMENT, f"{key}/decision", 0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExtrapolationWarning)
            place = model.arplace(mean, uncertainty.obj_cov, uncertainty.rob_cov, samples=samples,
                                  seed=int(rng.integers(2 ** 63 - 1)), arm=arm)
            check = model.arplace(mean, uncertainty.obj_cov, uncertainty.rob_cov,
                                  samples=CHECK_SAMPLES, seed=int(rng.integers(2 ** 63 - 1)),
                                  arm=arm)
        x, y, p = place.best()
        redrawn = 0
        for k in range(trials_per_pose):
            t_rng = trial_rng(seed, EXPERIMENT, key, k)
            truth, r = sample_truth(t_rng, mean, uncertainty, conditions)
            redrawn += r
            error = t_rng.standard_normal(2) * uncertainty.rob_sigma
            decision = DecisionTrial(truth, mean, (float(error[0]), float(error[1])), 0)
            physical.append(physical_trial(decision, arm, (x, y), edge, grasp_belief))
            draws.append((j, truth, (float(error[0]), float(error[1])),
                          *model_verdict(model, arm, truth, (x + error[0], y + error[1]))))
        physical.append(physical_trial(DecisionTrial(mean, mean, (0.0, 0.0), 0), arm, (x, y), edge,
                                       grasp_belief))
        plans.append((float(dx), float(dpsi), arm, (x, y), p, check.at(x, y),
                      check.outside / CHECK_SAMPLES, redrawn))
    results = run_trials(physical, choice, conditions=conditions, progress=progress,
                         desc=EXPERIMENT)
    outcomes, predictions, checks, pose_rows = [], [], [], []
    per = trials_per_pose + 1
    for j, (dx, dpsi, arm, base, p, pc, clamped, redrawn) in enumerate(plans):
        res = results[j * per:(j + 1) * per]
        trial_res, control = res[:-1], res[-1]
        failures: dict[str, int] = {}
        for r in trial_res:
            if not r.success:
                failures[r.reason] = failures.get(r.reason, 0) + 1
        wins = sum(r.success for r in trial_res)
        pose_rows.append(PoseOutcome(dx, dpsi, arm, base, p, pc, clamped, trials_per_pose, wins,
                                     control.success, dict(sorted(failures.items())), redrawn))
        outcomes += [r.success for r in trial_res]
        predictions += [p] * trials_per_pose
        checks += [pc] * trials_per_pose
    outcomes_a = np.array(outcomes, dtype=bool)
    trial_results = [r for j in range(len(plans)) for r in results[j * per:(j + 1) * per - 1]]
    records = tuple(TrialRecord(*d, r.success, r.reason) for d, r in zip(draws, trial_results))
    base_rate = np.full(len(outcomes_a), outcomes_a.mean())
    info = RunInfo(command, model_info(model), seed, choice.describe(), time.perf_counter() - start,
                   len(physical), {"samples": samples, "bin_edges": list(bins)})
    return CalibrationResult(
        tuple(pose_rows), tuple(stats.reliability_table(predictions, outcomes, bins)),
        tuple(stats.reliability_table(checks, outcomes, bins)), stats.brier(predictions, outcomes),
        stats.brier(checks, outcomes), stats.brier(base_rate, outcomes), uncertainty,
        trials_per_pose, grasp_belief, records, grid_distance(model, means), info)
