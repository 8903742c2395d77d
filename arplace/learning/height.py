"""Learning the height term of an action from its height trials (scikit-learn).

A logistic regression on the standardized hat-function features of the table's height
(`arplace.online.height.features`), its regularization strength chosen by cross-validation.
The report gives the trials, their success rate, the held-out (5-fold) Brier score and log-loss
against the base rate's, and the observed and predicted success per band of heights.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from arplace.learning.tolerance import FOLDS, tolerance_report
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
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_predict
    from threadpoolctl import threadpool_limits

    y = np.asarray(data.success, dtype=bool)
    if len(y) < 2 * FOLDS or y.all() or not y.any():
        raise ValueError(f"{data.action}: height trials need successes and failures "
                         f"({int(y.sum())} of {len(y)} succeeded)")
    knots = knots_of(data.span)
    x = features(data.heights, data.dx_obj, data.dpsi_obj, knots)
    offset, scale = x.mean(axis=0), x.std(axis=0)
    scale[scale <= 0] = 1.0
    z = (x - offset) / scale
    folds = StratifiedKFold(FOLDS, shuffle=True, random_state=seed)
    search = GridSearchCV(LogisticRegression(max_iter=5000), {"C": list(np.logspace(-2, 3, 6))},
                          cv=folds, scoring="neg_log_loss")
    with threadpool_limits(1):  # many small fits: BLAS threads only contend
        fit = search.fit(z, y).best_estimator_
        held_out = cross_val_predict(search, z, y, cv=folds, method="predict_proba")[:, 1]
    report = tolerance_report(y, held_out)
    report.update(C=float(fit.C), stands=data.stands, kept=data.kept,
                  bands=height_bands(data, held_out))
    return HeightTerm(data.action, data.learned, knots, float(fit.intercept_[0]), fit.coef_[0],
                      offset, scale, report)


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
