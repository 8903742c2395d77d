"""Learning a grasp's tolerance of estimate errors from tolerance trials (scikit-learn).

A logistic regression on the standardized second-order polynomial features of the error (with
the object's distance from the edge and its products with the squared errors, where the trials
record it: `arplace.online.tolerance.features`), its regularization strength chosen by cross-validation.
The report gives the trials, their success rate, and the held-out (5-fold) Brier score and
log-loss against the base rate's, with a reliability table of the held-out predictions.
"""

from __future__ import annotations

import numpy as np

from arplace.online.tolerance import GraspTolerance, features

FOLDS = 5
"""Cross-validation folds for the held-out figures and the choice of regularization."""

BINS = (0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0)
"""Bins of predicted probability in the report's reliability table."""


def learn_tolerance(arm: str, errors: np.ndarray, success: np.ndarray,
                    trained: tuple[float, float], seed: int = 0,
                    dx_obj: np.ndarray | None = None) -> GraspTolerance:
    """The GraspTolerance of an arm from its trials' errors (n, 3) and outcomes (n,); with each
    trial's object distance from the edge `dx_obj` (n,), one that depends on it (`pose_terms`)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_predict

    y = np.asarray(success, dtype=bool)
    if len(y) < 2 * FOLDS or y.all() or not y.any():
        raise ValueError(f"{arm} arm: tolerance trials need successes and failures "
                         f"({int(y.sum())} of {len(y)} succeeded)")
    if dx_obj is not None and np.asarray(dx_obj).shape != y.shape:
        raise ValueError(f"{arm} arm: {len(y)} tolerance trials but {np.asarray(dx_obj).shape} Δx_obj values")
    x = features(errors, dx_obj)
    offset, scale = x.mean(axis=0), x.std(axis=0)
    scale[scale <= 0] = 1.0
    z = (x - offset) / scale
    folds = StratifiedKFold(FOLDS, shuffle=True, random_state=seed)
    search = GridSearchCV(LogisticRegression(max_iter=5000), {"C": list(np.logspace(-2, 3, 11))},
                          cv=folds, scoring="neg_log_loss")
    fit = search.fit(z, y).best_estimator_
    held_out = cross_val_predict(search, z, y, cv=folds, method="predict_proba")[:, 1]
    report = tolerance_report(y, held_out)
    report["C"] = float(fit.C)
    return GraspTolerance(arm, float(fit.intercept_[0]), fit.coef_[0], offset, scale,
                          (float(trained[0]), float(trained[1])), report)


def tolerance_report(y: np.ndarray, p: np.ndarray) -> dict:
    """Trials, success rate, held-out Brier and log-loss (and the base rate's), reliability bins."""
    base = float(y.mean())
    eps = 1e-12

    def log_loss(q: np.ndarray) -> float:
        return float(-np.mean(y * np.log(q + eps) + (~y) * np.log(1 - q + eps)))

    bins = []
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        m = (p >= lo) & ((p < hi) if hi < 1.0 else (p <= hi))
        if m.any():
            bins.append({"bin": [lo, hi], "count": int(m.sum()), "predicted": float(p[m].mean()),
                         "observed": float(y[m].mean())})
    return {"trials": int(len(y)), "success_rate": base,
            "brier": float(np.mean((p - y) ** 2)), "brier_base": float(np.mean((base - y) ** 2)),
            "log_loss": log_loss(p), "log_loss_base": log_loss(np.full(len(y), base)),
            "reliability": bins}


def report_lines(tolerance: GraspTolerance) -> list[str]:
    """The learning report of a tolerance as text lines."""
    r = tolerance.report
    lines = [f"{tolerance.arm} arm grasp tolerance: {r['trials']} trials with estimate errors up to "
             f"std {tolerance.trained[0]:.3f} m, {tolerance.trained[1]:.2f} rad; "
             f"{r['success_rate']:.2f} succeeded",
             f"  held-out Brier {r['brier']:.3f} (base rate {r['brier_base']:.3f}), log-loss "
             f"{r['log_loss']:.3f} (base rate {r['log_loss_base']:.3f})"]
    for b in r["reliability"]:
        lines.append(f"  predicted [{b['bin'][0]:.1f}, {b['bin'][1]:.1f}]: {b['count']} trials, "
                     f"mean {b['predicted']:.2f}, observed {b['observed']:.2f}")
    return lines
