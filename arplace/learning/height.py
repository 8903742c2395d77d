"""Learning the height term of an action from its height trials (scikit-learn).

A logistic regression on the standardized hat-function features of the table's height
(`arplace.online.height.features`), its regularization strength chosen by cross-validation
(`arplace.learning.tolerance.fit_logistic`).
The report gives the trials, their success rate, the held-out (5-fold) Brier score and log-loss
against the base rate's, and the observed and predicted success per band of heights.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from arplace.learning.tolerance import FOLDS, fit_logistic, tolerance_report
from arplace.online.height import HeightTerm, features

if TYPE_CHECKING:
    from arplace.acquisition.heights import HeightData

KNOT_STEP = 0.1
"""Spacing (m) of the hat functions' knots over the trials' span of heights."""

BAND = 0.1
"""Width (m) of the height bands in the report."""


def knots_of(span: tuple[float, float], step: float = KNOT_STEP) -> np.ndarray:
    """Knots (m) over `span`, `step` apart or a little closer, both ends included."""
    lo, hi = span
    n = max(1, int(np.ceil((hi - lo) / step - 1e-9)))
    return np.linspace(lo, hi, n + 1)


def learn_height(data: "HeightData", seed: int = 0) -> HeightTerm:
    """The HeightTerm of an action from its height trials."""
    y = np.asarray(data.success, dtype=bool)
    if len(y) < 2 * FOLDS or y.all() or not y.any():
        raise ValueError(f"{data.action}: height trials need successes and failures "
                         f"({int(y.sum())} of {len(y)} succeeded)")
    knots = knots_of(data.span)
    fit = fit_logistic(features(data.heights, data.dx_obj, data.dpsi_obj, knots), y, seed,
                       strengths=6)
    report = tolerance_report(y, fit.held_out)
    report.update(C=fit.C, stands=data.stands, kept=data.kept, bands=height_bands(data, fit.held_out))
    return HeightTerm(data.action, data.learned, knots, fit.intercept, fit.weights, fit.offset,
                      fit.scale, report)


def height_bands(data: "HeightData", predicted: np.ndarray) -> list[dict]:
    """Per band of heights: trials, observed and (held-out) predicted success."""
    lo, hi = data.span
    edges = np.append(np.arange(lo, hi, BAND), hi + 1e-9)
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (data.heights >= a) & (data.heights < b)
        if m.any():
            out.append({"band": [float(a), float(min(b, hi))], "count": int(m.sum()),
                        "observed": float(data.success[m].mean()),
                        "predicted": float(predicted[m].mean())})
    return out


def report_lines(term: HeightTerm) -> list[str]:
    """The learning report of a height term as text lines."""
    r = term.report
    lo, hi = term.span
    lines = [f"{term.action} height term: {r['trials']} trials at tables {lo:.2f}-{hi:.2f} m from "
             f"{r.get('kept', '?')} of {r.get('stands', '?')} stands that succeeded at "
             f"{term.learned:.2f} m; {r['success_rate']:.2f} succeeded",
             f"  held-out Brier {r['brier']:.3f} (base rate {r['brier_base']:.3f}), log-loss "
             f"{r['log_loss']:.3f} (base rate {r['log_loss_base']:.3f})"]
    for b in r.get("bands", []):
        lines.append(f"  tables {b['band'][0]:.2f}-{b['band'][1]:.2f} m: {b['count']} trials, "
                     f"observed {b['observed']:.2f}, predicted {b['predicted']:.2f}")
    return lines
