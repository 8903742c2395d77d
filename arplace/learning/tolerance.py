"""Learning a grasp's tolerance of estimate errors from tolerance trials (scikit-learn).

A logistic regression on the standardized second-order polynomial features of the error (with
the object's distance from the edge and its products with the squared errors, where the trials
record it: `arplace.online.tolerance.features`), its regularization strength chosen by cross-validation.
The report gives the trials, their success rate, and the held-out (5-fold) Brier score and
log-loss against the base rate's, with a reliability table of the held-out predictions.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    y = np.asarray(success, dtype=bool)
    if len(y) < 2 * FOLDS or y.all() or not y.any():
        raise ValueError(f"{arm} arm: tolerance trials need successes and failures "
                         f"({int(y.sum())} of {len(y)} succeeded)")
    if dx_obj is not None and np.asarray(dx_obj).shape != y.shape:
        raise ValueError(f"{arm} arm: {len(y)} tolerance trials but {np.asarray(dx_obj).shape} Δx_obj values")
    fit = fit_logistic(features(errors, dx_obj), y, seed)
    report = tolerance_report(y, fit.held_out)
    report["C"] = fit.C
    return GraspTolerance(arm, fit.intercept, fit.weights, fit.offset, fit.scale,
                          (float(trained[0]), float(trained[1])), report)


@dataclass(frozen=True)
class LogisticFit:
    """A logistic regression on standardized features: the weights and intercept, the features'
    offset and scale, the chosen regularization strength C, the held-out predictions."""

    intercept: float
    weights: np.ndarray
    offset: np.ndarray
    scale: np.ndarray
    C: float
    held_out: np.ndarray


def fit_logistic(x: np.ndarray, y: np.ndarray, seed: int = 0, strengths: int = 11,
                 one_thread: bool = True) -> LogisticFit:
    """Fit p(y | x) on the standardized features x (n, k), C chosen by `FOLDS`-fold
    cross-validation among `strengths` values from 0.01 to 1000, with held-out predictions of a
    nested cross-validation; `one_thread` keeps BLAS to one thread (many small fits: its threads only
    contend, and the fit is the same)."""
    import contextlib

    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_predict
    from threadpoolctl import threadpool_limits

    offset, scale = x.mean(axis=0), x.std(axis=0)
    scale[scale <= 0] = 1.0
    z = (x - offset) / scale
    folds = StratifiedKFold(FOLDS, shuffle=True, random_state=seed)
    search = GridSearchCV(LogisticRegression(max_iter=5000), {"C": list(np.logspace(-2, 3, strengths))},
                          cv=folds, scoring="neg_log_loss")
    with threadpool_limits(1) if one_thread else contextlib.nullcontext():
        fit = search.fit(z, y).best_estimator_
        held_out = cross_val_predict(search, z, y, cv=folds, method="predict_proba")[:, 1]
    return LogisticFit(float(fit.intercept_[0]), fit.coef_[0], offset, scale, float(fit.C), held_out)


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
