"""What learning found, per object pose and per arm, as data and as the text `rpl learn` prints."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class PoseReport:
    """One object pose: its trials, its classifier and boundary, and the accuracies there.

    Accuracies are shares of this pose's trials predicted right: `svm_cv_accuracy` on held-out
    folds (None when a class has fewer than 2 trials), `svm_accuracy` on the training trials,
    `polygon_accuracy` by the polygon of its 20 landmarks, `gsm_accuracy` by the boundary the
    model reconstructs from (Δx_obj, Δψ_obj) through regression and PDM, `lopo_accuracy` by a
    model learned without this pose (None with too few poses).
    """

    dx: float
    dpsi: float
    trials: int
    successes: int
    prefiltered: int
    svm_cv_accuracy: float | None
    svm_accuracy: float
    support_vectors: int
    area: float
    lobes: int
    dropped_area: float
    holes: int
    clipped: bool
    polygon_accuracy: float
    gsm_accuracy: float
    lopo_accuracy: float | None


@dataclass(frozen=True)
class ArmReport:
    """One arm: counts, accuracies (all trials, and executed trials only), PDM and regression.

    "All trials" counts the cells that the capability map and the robot-radius pre-filter
    labelled failures without a physics trial (`prefiltered`): a classifier gets them right
    easily, so `svm_cv_accuracy` is the flattering number and `svm_cv_accuracy_executed`, on the
    trials that ran, the honest one. `gsm_accuracy` and `gsm_accuracy_executed` likewise.

    `energy` is the share of each PDM mode, `d` the modes kept, `r2` the regression's R² per kept
    mode, `landmarks` the landmark search's outcome, `excluded` the object poses left out
    because their region was empty.
    """

    arm: str
    trials: int
    successes: int
    executed: int
    prefiltered: int
    poses: list[PoseReport]
    excluded: list[tuple[float, float]]
    svm_cv_accuracy: float
    svm_cv_accuracy_executed: float
    polygon_accuracy: float
    gsm_accuracy: float
    gsm_accuracy_executed: float
    lopo_accuracy: float | None
    energy: list[float]
    d: int
    r2: list[float]
    landmarks: dict = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict:
        """A JSON-able dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "ArmReport":
        """The report of `to_dict`."""
        data = dict(data)
        data["poses"] = [PoseReport(**p) for p in data["poses"]]
        data["excluded"] = [tuple(e) for e in data["excluded"]]
        return cls(**data)

    def text(self, title: str | None = None) -> str:
        """The report as lines of text; `title` names the model (default "arm <arm>")."""
        pct = lambda v: "  n/a" if v is None or (isinstance(v, float) and math.isnan(v)) \
            else f"{100 * v:5.1f}"  # noqa: E731
        cum = 0.0
        modes = []
        for i, e in enumerate(self.energy[:6]):
            cum += e
            modes.append(f"  mode {i + 1}: energy {100 * e:5.1f} % (cumulative {100 * cum:5.1f} %)"
                         + (f", R² {self.r2[i]:.3f}" if i < len(self.r2) else ""))
        lm = self.landmarks
        lines = [
            f"{title or 'arm ' + self.arm}: {self.trials} trials, {self.successes} successes, "
            f"{self.executed} executed, {self.prefiltered} pre-filtered; {len(self.poses)} object "
            f"poses" + (f", {len(self.excluded)} excluded (empty region): "
                        + ", ".join(f"({dx:.3f}, {p:.3f})" for dx, p in self.excluded)
                        if self.excluded else ""),
            f"  SVM held-out accuracy (%): {pct(self.svm_cv_accuracy)} counting the capability "
            f"map's pre-labelled cells, {pct(self.svm_cv_accuracy_executed)} on executed trials "
            "only",
            f"  model accuracy (%): {pct(self.gsm_accuracy)} counting pre-labelled cells, "
            f"{pct(self.gsm_accuracy_executed)} on executed trials only; landmark polygons "
            f"{pct(self.polygon_accuracy)}, model without the pose {pct(self.lopo_accuracy)}",
            f"  PDM: {self.d} modes keep {100 * sum(self.energy[:self.d]):.1f} % of the energy",
            *modes,
        ]
        if lm:
            lines.append(f"  landmarks: {lm.get('landmarks')} per boundary, cost (2-e)l² "
                         f"{lm.get('initial_cost', 0):.3g} -> {lm.get('cost', 0):.3g}, mean "
                         f"reconstruction distance {100 * lm.get('mean_distance', 0):.1f} cm, "
                         f"polygon area >= {100 * lm.get('area_ratio', 0):.1f} % of the boundary's")
        lines.append("    Δx_obj  Δψ_obj  trials succ  pre  SVM-cv  poly  model  lopo  lobes"
                     "  area m²")
        for p in self.poses:
            lines.append(f"    {p.dx:6.3f} {p.dpsi:7.3f} {p.trials:6d} {p.successes:4d} "
                         f"{p.prefiltered:4d}  {pct(p.svm_cv_accuracy)}  {pct(p.polygon_accuracy)}"
                         f"  {pct(p.gsm_accuracy)} {pct(p.lopo_accuracy)}  {p.lobes:5d}  "
                         f"{p.area:6.3f}" + ("  clipped" if p.clipped else ""))
        return "\n".join(lines)


@dataclass(frozen=True)
class LearnReport:
    """The reports of all arm models of a model: pick-ups by arm, put-downs by (arm, other hand)."""

    arms: dict[str, ArmReport]
    put_downs: dict[tuple[str, str], ArmReport] = field(default_factory=dict)

    def __str__(self) -> str:
        return "\n".join([r.text() for r in self.arms.values()]
                         + [r.text(put_down_title(arm, other))
                            for (arm, other), r in self.put_downs.items()])


def put_down_title(arm: str, other_hand: str) -> str:
    """How a report names a put-down model."""
    return f"put-down, arm {arm}, other hand {other_hand}"
