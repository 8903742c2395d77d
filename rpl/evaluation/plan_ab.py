"""The paper's section 6.3: Plan A against Plan B over the distance between two cups.

Two cups stand along the near edge of a table long enough, at each distance; the planner
projects Plan A (examples/two-cups.rpl: one base place per cup), finds the unoptimized-locations
flaw and projects Plan B (one place for both) on the same seeds: the planner's seeds, on which it
decides. Plan A and the plan the planner chose are then projected on held-out seeds, disjoint
from the planner's (`held_out_seeds`), and the success rates and durations reported are those
of the held-out seeds, so that a verdict is not graded on the runs that made it. A row per
distance says whether the plan was transformed, the merged ARPlace's best probability, the mean
durations and success rates before and after (held out, and on the planner's seeds in the
JSON), and why a candidate was rejected. The paper: Plan A 48 s,
Plan B 32 s, no transformation above 45 cm (its robot's arms reach less far than ours).
"""

from __future__ import annotations

import math
import os
import statistics
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Callable, Sequence

from projection.specs import NoiseSpec, ObjectSpec, RobotSpec, TableSpec, WorldSpec
from rpl.evaluation.results import RunInfo, model_info

if TYPE_CHECKING:
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.online.model import Model

HANDLES = ("facing", "apart", "random")

HELD_OUT = 10
"""Held-out seeds per distance, by default."""

HELD_OUT_START = 100
"""The held-out seeds start this far above the first of the planner's seeds."""
PAPER = {"plan_a_s": 48.0, "plan_b_s": 32.0, "largest_merged_m": 0.45}
EDGE_X, DX_OBJ = 0.6, 0.15


@dataclass(frozen=True)
class Row:
    """One distance: what the planner did and the projected numbers (means over the seeds the
    numbers are `reported_on`: the held-out ones, or the planner's own without any); the
    planner's seeds (`decided_on`) and its numbers on them (`planner_*`)."""

    distance_m: float
    handles: str
    transformed: bool
    merged_p: float | None
    before_s: float
    after_s: float
    success_before: float
    success_after: float
    rejected_why: str
    before_runs: tuple[float, ...] = ()
    after_runs: tuple[float, ...] = ()
    decided_on: tuple[int, ...] = ()
    reported_on: tuple[int, ...] = ()
    planner_before_s: float = math.nan
    planner_after_s: float = math.nan
    planner_success_before: float = math.nan
    planner_success_after: float = math.nan


def handle_turns(handles: str, seed: int) -> tuple[float, float]:
    """Δψ of cup-1 and cup-2: 0 (handles facing the robot), turned apart, or random in ±1 rad."""
    if handles == "facing":
        return (0.0, 0.0)
    if handles == "apart":
        return (-0.5, 0.5)
    if handles == "random":
        import numpy as np

        rng = np.random.default_rng(seed)
        return tuple(float(v) for v in rng.uniform(-1.0, 1.0, 2))  # type: ignore[return-value]
    raise ValueError(f"handles are {', '.join(HANDLES)}, not {handles!r}")


def world(distance: float, handles: str = "apart", seed: int = 0, noise: NoiseSpec | None = None) -> WorldSpec:
    """Two cups `distance` m apart along the near edge (x = 0.6) of a table long enough for them,
    15 cm in from the edge, the robot in front of the table, facing it."""
    length = max(2.4, distance + 1.2)
    turn_1, turn_2 = handle_turns(handles, seed)
    table = TableSpec("table-1", EDGE_X + 0.5, 0.0, 0.0, (1.0, length), 0.75)
    cups = (ObjectSpec("cup-1", "table-1", EDGE_X + DX_OBJ, distance / 2, math.pi / 2 + turn_1),
            ObjectSpec("cup-2", "table-1", EDGE_X + DX_OBJ, -distance / 2, math.pi / 2 + turn_2))
    return WorldSpec(f"two-cups-{distance:.2f}m", (table,), cups, RobotSpec(-0.9, 0.0, 0.0),
                     noise if noise is not None else NoiseSpec())


def distances(text: str | None) -> list[float]:
    """`FROM:TO:STEP` (metres) as a list; default 0.1 to 2.0 in 0.1 steps."""
    lo, hi, step = (0.1, 2.0, 0.1) if text is None else _three(text)
    if not (0 < lo <= hi and step > 0) or (hi - lo) / step > 1000:
        raise ValueError(f"distances FROM:TO:STEP need 0 < FROM <= TO and a positive STEP, not {text!r}")
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    return [round(lo + i * step, 6) for i in range(n)]


def _three(text: str) -> tuple[float, float, float]:
    try:
        lo, hi, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise ValueError(f"distances are FROM:TO:STEP in metres, not {text!r}") from None
    return lo, hi, step


def held_out_seeds(first: int, decided: int, count: int = HELD_OUT) -> range:
    """`count` seeds disjoint from the planner's `decided` seeds from `first`: from
    first + HELD_OUT_START (or just above the planner's, if they reach that far)."""
    start = first + max(HELD_OUT_START, decided)
    return range(start, start + count)


def run_distance(plan_file: str, distance: float, handles: str, seeds: Sequence[int],
                 model_path: str | None = None, threshold: float = 0.85,
                 held_out: Sequence[int] = ()) -> Row:
    """Plan A and, if the planner transforms it, Plan B at one distance: decided on `seeds`,
    then both projected on the `held_out` seeds (none: reported on `seeds`)."""
    from rpl.program import load_program
    from rules.loading import load_rules
    from rules.planner import Planner, WorldRunner

    program = load_program([plan_file])
    spec = world(distance, handles, seeds[0])
    with WorldRunner(program, spec, None, "arplace", model_path, threshold) as runner:
        result = Planner(program, load_rules(), runner, seeds, max_iterations=2).run()
        before, after = result.before, result.after
        if held_out:
            check = Planner(program, load_rules(), runner, held_out)
            before = check.run_seeds(dict(program.replacements))
            after = check.run_seeds(result.replacements) if result.applied else before
    merged = [e.probability for e in result.evaluations if e.probability is not None]
    rejected = "; ".join(dict.fromkeys(s.why for s in result.steps
                                       if not s.accepted and (s.outcome is not None or s.match.why_not)))
    if not result.applied and not rejected:
        rejected = "; ".join(e.describe().split(": ", 1)[1] for e in result.evaluations) or "no flaw"
    return Row(distance, handles, bool(result.applied), max(merged) if merged else None,
               before.duration, after.duration, before.success, after.success, rejected,
               before.durations, after.durations, tuple(seeds), tuple(held_out or seeds),
               result.before.duration, result.after.duration, result.before.success,
               result.after.success)


def paired_test(rows: Sequence[Row]) -> dict:
    """Paired t-test of Plan A's against Plan B's durations, seed by seed (the reported seeds),
    over the distances where the plan was transformed (scipy.stats.ttest_rel)."""
    from scipy import stats

    before = [d for r in rows if r.transformed for d in r.before_runs]
    after = [d for r in rows if r.transformed for d in r.after_runs]
    if len(before) < 2:
        return {"pairs": len(before), "t": None, "p_value": None}
    t, p = stats.ttest_rel(before, after)
    return {"pairs": len(before), "t": float(t), "p_value": float(p),
            "mean_a_s": statistics.fmean(before), "mean_b_s": statistics.fmean(after)}


def largest_merged(rows: Sequence[Row]) -> float | None:
    """The largest distance at which the plan was transformed."""
    merged = [r.distance_m for r in rows if r.transformed]
    return max(merged) if merged else None


def plot(rows: Sequence[Row], path: str | os.PathLike) -> None:
    """Durations of Plan A and Plan B against distance, the largest merged distance marked, and
    the merged probability on a second axis (written atomically as PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from arplace.files import atomic_path

    fig, ax = plt.subplots(figsize=(7, 4))
    xs = [r.distance_m for r in rows]
    ax.plot(xs, [r.before_s for r in rows], "o-", color="tab:red", label="Plan A")
    ax.plot(xs, [r.after_s if r.transformed else math.nan for r in rows], "s-", color="tab:green",
            label="Plan B")
    edge = largest_merged(rows)
    if edge is not None:
        ax.axvline(edge, color="grey", linestyle="--", label=f"largest merged {edge:.2f} m")
    ax.set_xlabel("distance between the cups (m)")
    ax.set_ylabel("simulated duration (s)")
    twin = ax.twinx()
    twin.plot(xs, [r.merged_p if r.merged_p is not None else math.nan for r in rows], ":", color="tab:blue",
              label="merged ARPlace best P")
    twin.set_ylim(0, 1.05)
    twin.set_ylabel("merged best probability")
    lines = ax.get_legend_handles_labels()
    more = twin.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="lower right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def as_dict(row: Row) -> dict:
    """A row as plain data (durations rounded)."""
    d = asdict(row)
    for k in ("before_s", "after_s", "merged_p", "planner_before_s", "planner_after_s"):
        if d[k] is not None:
            d[k] = round(d[k], 4)
    d["before_runs"] = [round(v, 3) for v in row.before_runs]
    d["after_runs"] = [round(v, 3) for v in row.after_runs]
    return d


def evaluate(plan_file: str, distance_list: Sequence[float], handles: str, seeds: Sequence[int],
             workers: int | None = None, model_path: str | None = None, threshold: float = 0.85,
             progress: bool | None = None, held_out: Sequence[int] = ()) -> list[Row]:
    """A row per distance, the distances on `workers` local processes (the same rows whatever
    their number: each distance depends only on its seeds)."""
    import sys
    from concurrent.futures import as_completed

    from arplace.acquisition.executors import ExecutorChoice

    rows: dict[float, Row] = {}
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=len(distance_list), desc="plan-ab", unit="distance", file=sys.stderr)
    with ExecutorChoice(workers=workers).open() as ex:
        futures = {ex.submit(run_distance, os.path.abspath(plan_file), d, handles, tuple(seeds),
                             model_path, threshold, tuple(held_out)): d for d in distance_list}
        for future in as_completed(futures):
            rows[futures[future]] = future.result()
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    return [rows[d] for d in distance_list]


def seed_text(seeds: Sequence[int]) -> str:
    """Seeds as `0-2` when consecutive, else listed."""
    seeds = list(seeds)
    if not seeds:
        return "none"
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 1:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def seeds_line(rows: Sequence[Row]) -> str:
    """Which seeds the planner decided on and which the numbers are reported on."""
    if not rows:
        return ""
    decided, reported = rows[0].decided_on, rows[0].reported_on
    if tuple(decided) == tuple(reported):
        return (f"The planner decided on seeds {seed_text(decided)}, and the numbers are on the same "
                "seeds (no held-out seeds).")
    return (f"The planner decided on seeds {seed_text(decided)}; success and durations are on the "
            f"held-out seeds {seed_text(reported)} (Plan A, and the plan the planner chose).")


def markdown(rows: Sequence[Row], test: dict) -> str:
    """The table and the summary, with the paper's numbers next to ours."""
    lines = [seeds_line(rows), "",
             "| distance (m) | transformed | merged P | Plan A (s) | Plan B (s) | success A | success B | why not |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = f"{r.merged_p:.2f}" if r.merged_p is not None else "-"
        after = f"{r.after_s:.1f}" if r.transformed else "-"
        lines.append(f"| {r.distance_m:.2f} | {'yes' if r.transformed else 'no'} | {p} | {r.before_s:.1f} | "
                     f"{after} | {r.success_before:.2f} | "
                     f"{f'{r.success_after:.2f}' if r.transformed else '-'} | {r.rejected_why} |")
    edge = largest_merged(rows)
    merged = [r for r in rows if r.transformed]
    if merged:
        a = statistics.fmean(r.before_s for r in merged)
        b = statistics.fmean(r.after_s for r in merged)
        lines += ["", f"Where transformed: Plan A {a:.1f} s, Plan B {b:.1f} s on average ({(b - a) / a * 100:+.1f} %); "
                      f"paper: {PAPER['plan_a_s']:.0f} s and {PAPER['plan_b_s']:.0f} s."]
    lines.append(f"Largest distance transformed: {edge if edge is not None else 'none'} m; paper: "
                 f"{PAPER['largest_merged_m']} m (its robot's reach).")
    if test.get("p_value") is not None:
        lines.append(f"Paired t-test over {test['pairs']} seed pairs: t = {test['t']:.2f}, p = {test['p_value']:.2g}.")
    return "\n".join(lines)


def run_plan_ab(model: "Model", plan_file: str, distance_list: Sequence[float], handles: str,
                seeds: Sequence[int], choice: "ExecutorChoice", model_path: str | None = None,
                threshold: float = 0.85, command: str = "",
                held_out: Sequence[int] = ()) -> "PlanABResult":
    """The experiment: a row per distance (on `choice`'s local workers), decided on `seeds` and
    reported on `held_out` (disjoint from them; none: on `seeds`), the paired test, and how it
    was made (`model` is the one at `model_path`, for its provenance)."""
    import time

    if set(seeds) & set(held_out):
        raise ValueError(f"held-out seeds {seed_text(sorted(set(seeds) & set(held_out)))} are "
                         "also the planner's")
    started = time.perf_counter()
    rows = evaluate(plan_file, distance_list, handles, seeds, workers=choice.workers,
                    model_path=model_path, threshold=threshold, held_out=held_out)
    info = RunInfo(command, model_info(model), seeds[0], choice.describe(),
                   time.perf_counter() - started, 2 * (len(seeds) + len(held_out)) * len(rows),
                   {"decided_on": list(seeds), "reported_on": list(held_out or seeds)})
    return PlanABResult(rows, paired_test(rows), info)


@dataclass
class PlanABResult:
    """The Plan A/B experiment as `rpl evaluate` reports it (a `rpl.evaluation.results.Result`)."""

    rows: list[Row]
    test: dict
    info: RunInfo
    name: str = "plan-ab"

    def as_dict(self) -> dict:
        """Plain data."""
        return {**self.info.as_dict(), "rows": [as_dict(r) for r in self.rows], "t_test": self.test,
                "largest_merged_m": largest_merged(self.rows), "paper": PAPER}

    def table(self) -> str:
        """The rows as markdown."""
        return markdown(self.rows, self.test)

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The report section."""
        lines = ["## Plan A against Plan B (section 6.3)", "", self.table(), ""]
        lines += [f"![{p}]({p})" for p in pictures]
        lines += ["", *self.info.lines()]
        return "\n".join(lines)

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """Durations against distance, the merged probability on a second axis."""
        return {"plan-ab.png": lambda path: plot(self.rows, path)}
