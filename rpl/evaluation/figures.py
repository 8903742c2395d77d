"""Pictures of the experiments, after the paper's figures 18 and 19; PNG files, written atomically.

matplotlib's object API on the Agg canvas, imported inside the functions (no pyplot).

- `plot_robustness`: three panels of bar pairs, ARPLACE and FIXED per σ, p-values above (figure 19).
- `plot_accuracy_curve`: held-out accuracy against training-set size, with and without the
  capability map (figure 18).
- `plot_reliability`: observed success rate against predicted probability per bin, with
  intervals and the diagonal (the calibration test).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from arplace.plots import new_figure, save_figure

if TYPE_CHECKING:
    from rpl.evaluation.accuracy_curve import AccuracyResult
    from rpl.evaluation.calibration import CalibrationResult
    from rpl.evaluation.robustness import RobustnessResult

COLOURS = {"arplace": "#2e7d32", "fixed": "#9e9e9e"}
TITLES = {"object": "object uncertainty σ_obj (σ_rob 0.05)",
          "robot": "robot uncertainty σ_rob (σ_obj 0.05)", "both": "both: σ_obj = σ_rob"}


def plot_robustness(result: RobustnessResult, path: str | os.PathLike) -> None:
    """Success ratios of ARPLACE and FIXED per σ in three panels, χ² p-values above (figure 19)."""
    from rpl.evaluation.results import p_text

    panels = list(dict.fromkeys(r.vary for r in result.rows))
    fig = new_figure(len(panels), 1, (4.2, 3.6))
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        rows = [r for r in result.rows if r.vary == panel]
        x = np.arange(len(rows))
        ax.bar(x - 0.2, [r.arplace for r in rows], 0.4, color=COLOURS["arplace"], label="ARPLACE")
        ax.bar(x + 0.2, [r.fixed for r in rows], 0.4, color=COLOURS["fixed"], label="FIXED")
        for xi, r in zip(x, rows):
            label = "p < 0.001" if r.p_value < 0.001 else f"p = {p_text(r.p_value)}"
            ax.text(xi, max(r.arplace, r.fixed) + 0.02, label, ha="center",
                    va="bottom", fontsize=7, rotation=90)
        ax.set_xticks(x, [f"{r.sigma:.2f}" for r in rows])
        ax.set_ylim(0.0, 1.35)
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_xlabel("σ")
        ax.set_title(TITLES.get(panel, panel), fontsize=9)
        if k == 0:
            ax.set_ylabel(f"success ratio ({result.trials} trials per bar)")
            handles, labels = ax.get_legend_handles_labels()
        ax.grid(axis="y", alpha=0.3)
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=2, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, path)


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
