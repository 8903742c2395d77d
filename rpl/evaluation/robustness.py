"""Robustness of ARPLACE against FIXED and FIXED-BEST under state-estimation uncertainty (section
6.2, figure 19).

Each trial draws a true object pose uniformly from the model's learned range of (Δx_obj, Δψ_obj)
(the intersection over its arms) and y uniformly in Y_RANGE along the edge, then a
perceived pose and an arrival error (`rpl.evaluation.decisions`). The strategies
(`rpl.evaluation.strategies`: ARPLACE, the paper's FIXED, and FIXED-BEST at the best constant
offset read off the training data) decide on the same perceived pose with the same arm and meet
the same arrival error (common random numbers); the physics decides each outcome.

Uncertainty levels: σ applies to every axis of the object belief, σ_Δx = σ_y = σ (m) and
σ_Δψ = σ (rad), as the paper varies σ_ΔxΔx and σ_ΔψΔψ together (it names no unit change between
them); y is included because an object's place along the edge is perceived as badly as its
distance from it, and it is the only perceived value that moves FIXED. The robot's σ applies to
both axes, σ_Δx_rob = σ_Δy_rob. Three panels: σ_obj over SIGMAS with σ_rob = 0.05; σ_rob over
SIGMAS with σ_obj = 0.05; both together. A (σ_obj, σ_rob) pair that appears in several panels
(0.05, 0.05) is run once and reported in each.

Rows {vary, sigma, arplace, fixed, p_value, fixed_best, p_best}: success ratios and the p-values
of the χ² test on the 2x2 table of successes and failures (scipy `chi2_contingency`), as the
paper's figure: ARPLACE against FIXED (`p_value`) and against FIXED-BEST (`p_best`). A
difference with p >= ALPHA is a tie.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from arplace.acquisition.cells import TrialConditions
from arplace.acquisition.executors import ExecutorChoice
from arplace.online.model import Model
from arplace.plots import new_figure, save_figure
from rpl.evaluation import stats
from rpl.evaluation.decisions import Uncertainty, physical_trial, sample_decision
from rpl.evaluation.physical_trials import run_trials, trial_rng
from rpl.evaluation.results import RunInfo, markdown_table, merged, model_info, number, p_text
from rpl.evaluation.strategies import SAMPLES, STRATEGIES, best_fixed_offset, choose_arm, decide

EXPERIMENT = "robustness"
"""The experiment's name in seeds and file names."""

PANELS = ("object", "robot", "both")
"""What each panel varies: σ_obj, σ_rob, or both together."""

SIGMAS = (0.0, 0.05, 0.10, 0.15, 0.20)
"""The paper's uncertainty levels (m for positions, rad for Δψ)."""

OTHER_SIGMA = 0.05
"""The fixed σ of the uncertainty a panel does not vary."""

Y_RANGE = (-0.25, 0.25)
"""Where the true object stands along the edge (m); the table is 3 m long."""

DONE_WHEN_SIGMA = 0.10
"""The goal: ARPLACE at least as good as FIXED wherever σ_obj is at least this."""

ALPHA = 0.05
"""The significance level: a difference with a larger p-value is a tie."""

PAPER = {"object": "ARPLACE > FIXED, significant at every σ_obj",
         "robot": "ARPLACE > FIXED; not significant for σ_rob > 0.10",
         "both": "ARPLACE > FIXED, significant for σ < 0.15; both < 0.5 for σ > 0.15"}
"""The paper's findings per panel (section 6.2; figure 19 gives no numbers in the text)."""


def condition_key(obj_sigma: float, rob_sigma: float) -> str:
    """The name of an uncertainty condition in the trial seeds."""
    return f"obj={obj_sigma:.6g},rob={rob_sigma:.6g}"


def panel_conditions(sigmas: Sequence[float] = SIGMAS,
                     other: float = OTHER_SIGMA) -> list[tuple[str, float, float, float]]:
    """(vary, sigma, σ_obj, σ_rob) of every bar pair, panel by panel."""
    out = []
    for vary in PANELS:
        for s in sigmas:
            s = float(s)
            obj, rob = {"object": (s, other), "robot": (other, s), "both": (s, s)}[vary]
            out.append((vary, s, obj, rob))
    return out


def learned_range(model: Model) -> tuple[tuple[float, float], tuple[float, float]]:
    """The object poses ((Δx lo, hi), (Δψ lo, hi)) inside every arm's learned range."""
    ranges = [m.object_range for m in model.arms.values()]
    (xlo, xhi) = (max(r[0][0] for r in ranges), min(r[0][1] for r in ranges))
    (plo, phi) = (max(r[1][0] for r in ranges), min(r[1][1] for r in ranges))
    if xlo > xhi or plo > phi:
        raise ValueError("the model's arms have no object poses in common")
    return (xlo, xhi), (plo, phi)


@dataclass(frozen=True)
class RobustnessRow:
    """One group of bars: success ratios, the χ² p-values of ARPLACE against FIXED (`p_value`)
    and against FIXED-BEST (`p_best`), counts, the model's mean predicted success at the cells
    each strategy chose, the share of ARPlace samples held at the edge of the learned range
    (`clamped`), and the failure reasons per strategy."""

    vary: str
    sigma: float
    arplace: float
    fixed: float
    p_value: float
    trials: int
    arplace_successes: int
    fixed_successes: int
    arplace_predicted: float
    fixed_predicted: float
    obj_sigma: float
    rob_sigma: float
    clamped: float
    arplace_failures: dict
    fixed_failures: dict
    fixed_best: float
    p_best: float
    fixed_best_successes: int
    fixed_best_predicted: float
    fixed_best_failures: dict

    @property
    def against_best(self) -> str:
        """ARPLACE against FIXED-BEST: "ARPLACE" or "FIXED-BEST" (the better, significant at
        ALPHA), else "tie"."""
        if self.p_best >= ALPHA or self.arplace == self.fixed_best:
            return "tie"
        return "ARPLACE" if self.arplace > self.fixed_best else "FIXED-BEST"


@dataclass(frozen=True)
class RobustnessResult:
    """The rows of the three panels and how they were made."""

    rows: tuple[RobustnessRow, ...]
    trials: int
    grasp_belief: str
    info: RunInfo
    best_offset: tuple[float, float] = (0.0, 0.0)
    name: str = EXPERIMENT

    def shortfalls(self) -> list[RobustnessRow]:
        """Rows with σ_obj >= 0.10 where ARPLACE did worse than FIXED (the goal DONE_WHEN_SIGMA names)."""
        return [r for r in self.rows if r.obj_sigma >= DONE_WHEN_SIGMA - 1e-12
                and r.arplace < r.fixed]

    def beaten_by_best(self) -> list[RobustnessRow]:
        """Rows where FIXED-BEST did significantly better than ARPLACE."""
        return [r for r in self.rows if r.against_best == "FIXED-BEST"]

    def as_dict(self) -> dict:
        """Plain data: the rows and the run."""
        rows = [{**asdict(r), "against_best": r.against_best} for r in self.rows]
        return merged({"experiment": self.name, "trials": self.trials,
                       "grasp_belief": self.grasp_belief, "rows": rows},
                      self.info.as_dict())

    def table(self) -> str:
        """The rows as a markdown table."""
        return markdown_table(
            ["vary", "σ", "ARPLACE", "FIXED", "p vs FIXED", "FIXED-BEST", "p vs FIXED-BEST",
             "ARPLACE vs FIXED-BEST", "P model: ARPLACE", "FIXED", "FIXED-BEST"],
            [[r.vary, number(r.sigma), number(r.arplace), number(r.fixed), p_text(r.p_value),
              number(r.fixed_best), p_text(r.p_best), r.against_best, number(r.arplace_predicted),
              number(r.fixed_predicted), number(r.fixed_best_predicted)] for r in self.rows])

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The section of DIR/report.md: table, pictures, the paper's findings, the verdict."""
        bx, by = self.best_offset
        lines = ["## Robustness: ARPLACE against FIXED and FIXED-BEST (section 6.2, figure 19)", "",
                 f"{self.trials} trials per bar; σ_obj applies to Δx_obj, y (m) and Δψ_obj (rad), "
                 f"σ_rob to both base axes; the other uncertainty is {OTHER_SIGMA}. Grasp belief: "
                 f"{self.grasp_belief}. FIXED stands at the paper's offset (Δx_rob, Δy_rob) = "
                 f"(-0.45, ±0.45) m from the object's foot on the edge; FIXED-BEST at "
                 f"({bx:.2f}, ±{abs(by):.2f}) m, the offset inside the success regions of the most "
                 "training poses (the SVM boundaries of the model's training trials, both arms, "
                 "mirrored), where its 5 cm neighbourhood succeeds most. p: χ² test of ARPLACE against each; "
                 f"\"tie\" where p >= {ALPHA}. \"P model\": the model's mean success probability "
                 "at the cells each strategy chose.", "", self.table(), ""]
        lines += [f"![figure 19]({p})" for p in pictures] + ([""] if pictures else [])
        lines += ["Paper (section 6.2; figure 19 gives its bars without numbers in the text):", ""]
        lines += [f"- {panel}: {text}" for panel, text in PAPER.items()]
        short = self.shortfalls()
        lines += ["", "Goal (ARPLACE at least as good as FIXED wherever σ_obj >= 0.10): "
                  + ("met." if not short else "not met at " + ", ".join(
                      f"{r.vary} σ {r.sigma:.2f} ({r.arplace:.2f} vs {r.fixed:.2f}, "
                      f"p {p_text(r.p_value)})" for r in short) + ".")]
        beaten = self.beaten_by_best()
        ties = [r for r in self.rows if r.against_best == "tie"]
        lines += ["", "ARPLACE at least as successful as FIXED-BEST in every condition: "
                  + ("yes" if not beaten else "no, FIXED-BEST is better at " + ", ".join(
                      f"{r.vary} σ {r.sigma:.2f} ({r.arplace:.2f} vs {r.fixed_best:.2f}, "
                      f"p {p_text(r.p_best)})" for r in beaten))
                  + (f"; a tie (not significant) at {len(ties)} of {len(self.rows)} bars: "
                     + ", ".join(f"{r.vary} σ {r.sigma:.2f}" for r in ties) if ties else "") + "."]
        lines += [""] + self.info.lines()
        return "\n".join(lines)

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """Figure 19."""
        return {"robustness.png": lambda path: plot_robustness(self, path)}


COLOURS = {"arplace": "#2e7d32", "fixed": "#9e9e9e", "fixed-best": "#1565c0"}
TITLES = {"object": "object uncertainty σ_obj (σ_rob 0.05)",
          "robot": "robot uncertainty σ_rob (σ_obj 0.05)", "both": "both: σ_obj = σ_rob"}


def plot_robustness(result: RobustnessResult, path: str | os.PathLike) -> None:
    """Success ratios of ARPLACE, FIXED and FIXED-BEST per σ in three panels, the χ² p-values
    of ARPLACE against FIXED and against FIXED-BEST above (figure 19)."""
    panels = list(dict.fromkeys(r.vary for r in result.rows))
    fig = new_figure(len(panels), 1, (4.2, 3.6))
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        rows = [r for r in result.rows if r.vary == panel]
        x = np.arange(len(rows))
        for dx, key, label in ((-0.27, "arplace", "ARPLACE"), (0.0, "fixed", "FIXED"),
                               (0.27, "fixed_best", "FIXED-BEST")):
            ax.bar(x + dx, [getattr(r, key) for r in rows], 0.27,
                   color=COLOURS[key.replace("_", "-")], label=label)
        for xi, r in zip(x, rows):
            label = f"{_p_label(r.p_value)} / {_p_label(r.p_best)}"
            ax.text(xi, max(r.arplace, r.fixed, r.fixed_best) + 0.02, label, ha="center",
                    va="bottom", fontsize=6, rotation=90)
        ax.set_xticks(x, [f"{r.sigma:.2f}" for r in rows])
        ax.set_ylim(0.0, 1.35)
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_xlabel("σ")
        ax.set_title(TITLES.get(panel, panel), fontsize=9)
        if k == 0:
            ax.set_ylabel(f"success ratio ({result.trials} trials per bar)\n"
                          "p: vs FIXED / vs FIXED-BEST")
            handles, labels = ax.get_legend_handles_labels()
        ax.grid(axis="y", alpha=0.3)
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=3, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, path)


def _p_label(p: float) -> str:
    return "p<0.001" if p < 0.001 else f"p={p_text(p)}"


def _failures(results, strategy_index: int) -> dict:
    counts: dict[str, int] = {}
    for r in results[strategy_index::len(STRATEGIES)]:
        if not r.success:
            counts[r.reason] = counts.get(r.reason, 0) + 1
    return dict(sorted(counts.items()))


def _plan(model: Model, pairs: list[tuple[float, float]], trials: int, seed: int, samples: int,
          grasp_belief: str, conditions: TrialConditions,
          best_offset: tuple[float, float]) -> tuple[list, list, dict]:
    """The physical trials of every (σ_obj, σ_rob) pair, pair by pair, trial by trial, one per
    strategy; the model's predictions at the chosen cells; clamped samples per pair."""
    spec, edge = conditions.spec(), conditions.edge()
    (xlo, xhi), (plo, phi) = learned_range(model)
    physical, predicted, clamped = [], [], {}
    for obj, rob in pairs:
        uncertainty = Uncertainty((obj, obj, obj), rob)
        key = condition_key(obj, rob)
        clamped[(obj, rob)] = 0
        for i in range(trials):
            rng = trial_rng(seed, EXPERIMENT, key, i)
            truth = (rng.uniform(xlo, xhi), rng.uniform(*Y_RANGE), rng.uniform(plo, phi))
            decision = sample_decision(rng, truth, uncertainty)
            arm = choose_arm(decision.perceived[2])
            chosen = decide(model, decision.perceived, uncertainty, arm, decision.seed, spec, edge,
                            samples, best_offset)
            clamped[(obj, rob)] += chosen["arplace"].clamped
            for s in STRATEGIES:
                physical.append(physical_trial(decision, arm, chosen[s].base, edge, grasp_belief))
                predicted.append(chosen[s].predicted)
    return physical, predicted, clamped


def run_robustness(model: Model, trials: int = 100, *, sigmas: Sequence[float] = SIGMAS,
                   other_sigma: float = OTHER_SIGMA, seed: int = 0,
                   choice: ExecutorChoice = ExecutorChoice(), progress: bool | None = None,
                   grasp_belief: str = "reperceived", samples: int = SAMPLES,
                   command: str = "") -> RobustnessResult:
    """Run the three panels: `trials` decision trials per uncertainty condition and strategy."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be a positive integer, got {trials!r}")
    if len(sigmas) == 0:
        raise ValueError("no uncertainty level (sigmas) to run")
    start = time.perf_counter()
    conditions = TrialConditions()
    bars = panel_conditions(sigmas, other_sigma)
    pairs = list(dict.fromkeys((obj, rob) for _, _, obj, rob in bars))
    best_offset = best_fixed_offset(model)
    physical, predicted, clamped = _plan(model, pairs, trials, seed, samples, grasp_belief,
                                         conditions, best_offset)
    results = run_trials(physical, choice, conditions=conditions, progress=progress,
                         desc=EXPERIMENT)
    n = len(STRATEGIES)
    by_pair = {}
    for k, pair in enumerate(pairs):
        res = results[k * trials * n:(k + 1) * trials * n]
        pred = np.array(predicted[k * trials * n:(k + 1) * trials * n]).reshape(trials, n)
        by_pair[pair] = ([sum(r.success for r in res[j::n]) for j in range(n)], pred.mean(axis=0),
                         [_failures(res, j) for j in range(n)])
    rows = []
    for vary, sigma, obj, rob in bars:
        (a, f, b), pred, (fa, ff, fb) = by_pair[(obj, rob)]
        rows.append(RobustnessRow(vary, sigma, a / trials, f / trials,
                                  stats.chi2_p(a, trials, f, trials), trials, a, f,
                                  float(pred[0]), float(pred[1]), obj, rob,
                                  clamped[(obj, rob)] / (trials * samples), fa, ff,
                                  b / trials, stats.chi2_p(a, trials, b, trials), b,
                                  float(pred[2]), fb))
    (xlo, xhi), (plo, phi) = learned_range(model)
    info = RunInfo(command, model_info(model), seed, choice.describe(),
                   time.perf_counter() - start, len(physical),
                   {"sigmas": [float(s) for s in sigmas], "other_sigma": float(other_sigma),
                    "samples": samples, "y_range": list(Y_RANGE),
                    "object_range": [[xlo, xhi], [plo, phi]],
                    "fixed_best_offset": list(best_offset)})
    return RobustnessResult(tuple(rows), trials, grasp_belief, info, best_offset)
