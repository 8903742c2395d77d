"""The statistics of the experiments: χ² on 2x2 tables, binomial intervals, reliability, Brier.

- `chi2_p(a_successes, a_trials, b_successes, b_trials)`: the p-value of scipy's χ² test of
  independence (`chi2_contingency`, Yates-corrected on 2x2 tables) between two strategies'
  successes and failures, as the paper's figure 19.
- `binomial_interval(k, n)`: the Wilson score interval of a success rate (scipy `binomtest`).
- `reliability_table(predicted, outcomes, bins)`: trials binned by predicted probability: count,
  mean predicted, observed rate and its interval, and whether the prediction lies inside it.
- `brier(predicted, outcomes)`: the mean squared difference of predicted probability and outcome.
- `calibrated_replays(predicted, bins)`: the bins' deviations that a perfectly calibrated model
  shows by chance (each outcome drawn as a Bernoulli of its predicted probability), to tell a
  bin that is off from one that is unlucky.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

CONFIDENCE = 0.95
"""The confidence level of every interval."""


def chi2_p(a_successes: int, a_trials: int, b_successes: int, b_trials: int) -> float:
    """p-value of the χ² test that two strategies' outcomes come from one distribution.

    When neither strategy has a failure (or neither a success) the outcomes cannot differ and
    the p-value is 1 (scipy refuses a table with an empty column).
    """
    from scipy.stats import chi2_contingency

    for k, n in ((a_successes, a_trials), (b_successes, b_trials)):
        if not 0 <= k <= n or n < 1:
            raise ValueError(f"successes must be between 0 and the trials (>= 1), got {k} of {n}")
    table = np.array([[a_successes, a_trials - a_successes], [b_successes, b_trials - b_successes]])
    if np.any(table.sum(axis=0) == 0):
        return 1.0
    return float(chi2_contingency(table).pvalue)


def binomial_interval(successes: int, trials: int,
                      confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of the success rate of `trials` Bernoulli trials."""
    from scipy.stats import binomtest

    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"successes must be between 0 and the trials (>= 1), got {successes} "
                         f"of {trials}")
    ci = binomtest(int(successes), int(trials)).proportion_ci(confidence, method="wilson")
    return (float(ci.low), float(ci.high))


@dataclass(frozen=True)
class ReliabilityBin:
    """Trials whose predicted probability lies in [low, high) (the last bin includes 1).

    `groups` counts the distinct predictions in the bin (one per object pose in the calibration
    test); `inside` says whether `mean_predicted` lies in the observed rate's interval.
    """

    low: float
    high: float
    count: int
    groups: int
    mean_predicted: float
    observed: float
    ci_low: float
    ci_high: float
    inside: bool

    @property
    def label(self) -> str:
        """The bin as text, e.g. '[0.90, 0.95)'."""
        return f"[{self.low:.2f}, {self.high:.2f}{']' if self.high >= 1.0 else ')'}"

    def as_dict(self) -> dict:
        """Plain data (for JSON), with the label."""
        return {"bin": self.label, **asdict(self)}


def _checked(predicted: Sequence[float], outcomes: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(predicted, dtype=float)
    y = np.asarray(outcomes, dtype=bool)
    if p.ndim != 1 or p.shape != y.shape:
        raise ValueError(f"predicted {p.shape} and outcomes {y.shape} must be 1-D of one length")
    if len(p) == 0:
        raise ValueError("no trials")
    if not np.all((p >= 0.0) & (p <= 1.0)):
        raise ValueError("predicted probabilities must lie in [0, 1]")
    return p, y


def reliability_table(predicted: Sequence[float], outcomes: Sequence[bool],
                      bins: Sequence[float]) -> list[ReliabilityBin]:
    """The non-empty bins of predicted probability with their observed success rates."""
    p, y = _checked(predicted, outcomes)
    edges = np.asarray(bins, dtype=float)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0) or edges[0] > 0 \
            or edges[-1] < 1:
        raise ValueError(f"bins must be increasing edges from 0 (or below) to 1 (or above), "
                         f"got {list(bins)}")
    which = bin_of(p, edges)
    out = []
    for b in range(len(edges) - 1):
        sel = which == b
        n = int(sel.sum())
        if n == 0:
            continue
        k = int(y[sel].sum())
        lo, hi = binomial_interval(k, n)
        mean = float(p[sel].mean())
        out.append(ReliabilityBin(float(edges[b]), float(edges[b + 1]), n,
                                  len(np.unique(p[sel])), mean, k / n, lo, hi, lo <= mean <= hi))
    return out


def bin_of(predicted: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The index of each prediction's bin (the last bin includes its upper edge)."""
    return np.clip(np.searchsorted(edges, predicted, side="right") - 1, 0, len(edges) - 2)


REPLAYS = 4000
"""Replays of a perfectly calibrated model that `calibrated_replays` draws by default."""


def calibrated_replays(predicted: Sequence[float], bins: Sequence[float], replays: int = REPLAYS,
                       seed: int = 0) -> np.ndarray:
    """|mean predicted - observed| per replay and bin (replays, len(bins) - 1), NaN for an empty
    bin, when every outcome is drawn as a Bernoulli of its own predicted probability: the
    deviations of a model whose every P comes true, at these predictions and counts."""
    p, _ = _checked(predicted, np.zeros(len(predicted), dtype=bool))
    edges = np.asarray(bins, dtype=float)
    which = bin_of(p, edges)
    drawn = np.random.default_rng(seed).random((replays, len(p))) < p
    out = np.full((replays, len(edges) - 1), np.nan)
    for b in range(len(edges) - 1):
        sel = which == b
        if sel.any():
            out[:, b] = np.abs(p[sel].mean() - drawn[:, sel].mean(axis=1))
    return out


def brier(predicted: Sequence[float], outcomes: Sequence[bool]) -> float:
    """The Brier score: mean of (predicted - outcome)² (0 is perfect)."""
    p, y = _checked(predicted, outcomes)
    return float(np.mean((p - y) ** 2))
