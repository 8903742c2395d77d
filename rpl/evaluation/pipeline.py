"""The whole-pipeline calibration: does a place that ARPlace promised with P succeed about P of
the time in the full projection?

Situations are sampled: a world of one of LAYOUTS (a free-standing table; a walled kitchen whose
deep counter has its back to a wall, the mug often towards that far edge; a table in a walled
room close to one wall), a table height of 0.55-1.10 m (a low coffee table to a high bar
counter), the mug anywhere on the table, near an edge or near a corner with its handle turned at
random, the robot 2-4 m away, and one of NOISE_LEVELS. In each, the fetch plan PLAN is projected
with ARPlace: perceive the mug from afar, go to the pick-up place (resolved again on the way
from a closer look), pick the mug up. The P of the place the robot went to (the last
`(location-resolved TASK POSE P STRATEGY)` of the pick-up's at-location task) is compared with whether the
pick-up succeeded: a reliability table, the Brier score against the base rate's, the mean P
against the observed success, per noise level, per layout and per band of table heights.

A run falls back when its place was resolved by FIXED although the strategy was ARPlace, or its
trace has an `(arplace-unavailable TASK OBJECT REASON)` event; fallbacks are counted, and those
without a P stay out of the table. Runs where no place was resolved at all (an empty ARPlace,
a mug not seen) and runs that raised are counted apart. To tell the causes apart, the summary
also gives the mean P and observed success of the runs that began the pick-up (got to their
place and saw the mug), and counts the places that lie beyond the room's walls.

Each situation comes from its own generator, a function of the experiment's seed and the
situation's index (`physical_trials.trial_rng`), and is projected on a worker process: the same
seed gives the same table whatever the number of workers.
"""

from __future__ import annotations

import functools
import math
import os
import time
from collections import Counter
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from projection.geometry import compose
from projection.specs import (ROBOT_RADIUS, NoiseSpec, ObjectSpec, RobotSpec, SpecError, TableSpec,
                              WallSpec, WorldSpec)
from rpl.evaluation import stats
from rpl.evaluation.physical_trials import ExperimentError, trial_rng
from rpl.evaluation.results import RunInfo, markdown_table, model_info, number
from rpl.sexp import List, Symbol, read_all, to_text

if TYPE_CHECKING:
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.online.model import Model
    from reasoning.trace import Trace

S = Symbol

EXPERIMENT = "pipeline"
"""The experiment's name in seeds and file names."""

PLAN = """
(def-plan fetch-mug (?arm)
  (with-designators ((?mug (an object (type cup) (name mug))))
    (achieve (entity-picked-up ?mug ?arm))))

(def-goal (achieve (entity-picked-up ?obj ?arm))
  (perceive ?obj)
  (at-location ((a location (to pick-up) (the object ?obj) (arm ?arm)))
    (perform (an action (type pick-up) (object ?obj) (arm ?arm)))))
"""
"""The fetch plan projected in every situation (examples/two-cups.rpl's goal, one mug)."""

LAYOUTS = ("table", "deep-counter", "room")
"""The kinds of world situations are drawn from (see `sample_situation`)."""

NOISE_LEVELS = {
    "low": NoiseSpec((0.01, 0.01, 0.01), 0.005, 0.005, 0.03, 0.05, 6.0),
    "medium": NoiseSpec((0.05, 0.05, 0.03), 0.02, 0.005, 0.15, 0.05, 6.0),
    "high": NoiseSpec((0.10, 0.10, 0.05), 0.04, 0.005, 0.30, 0.05, 6.0),
    "very-high": NoiseSpec((0.15, 0.15, 0.08), 0.06, 0.005, 0.50, 0.05, 6.0),
}
"""Localization and perception noise, growing together; the camera's growth with distance is the
default one's, its range 6 m so that the mug is seen from the start."""

BINS = (0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 1.0)
"""Edges of the bins of promised probability."""

HEIGHTS = (0.55, 1.10)
"""Range of the table heights (m)."""

COUNTER_DEPTHS = (0.60, 0.75)
"""Range of the depths of layout `deep-counter`'s counter (m): a kitchen counter's 0.60 m to
a deep one's 0.75 m, so that the mugs at its far edge lie up to 0.66 m in. Deeper counters
(`--counter-depths`) put mugs beyond the arm's reach from every free base: 0.85-1.0 m left 5.9 %
of the runs without an ARPlace answer, every one a mug that no exact-pose trial could grasp."""

HEIGHT_BANDS = (("0.55-0.70 m", 0.55), ("0.70-0.80 m", 0.70), ("0.80-0.95 m", 0.80),
                ("0.95-1.10 m", 0.95))
"""The bands of table heights the report groups runs by: (name, lowest height)."""

START_DISTANCES = (2.0, 4.0)
"""Range of the robot's start distance from the mug (m)."""

EDGE_MARGIN = 0.09
"""Least distance (m) of the mug's centre from a table edge: its handle stays on the table."""

NEAR = 0.20
"""A mug 'near' an edge or corner has its centre within this (m) of it."""

START_CLEARANCE = ROBOT_RADIUS + 0.10
"""Least clearance (m) of the robot's start from every table and wall."""

ROOM = (-3.0, -2.5, 3.0, 2.5)
"""The walled room of layout `room`: x0, y0, x1, y1 of the walls' centre lines (m)."""

MAX_DRAWS = 1000
"""How often a start pose is drawn again before the situation counts as impossible."""

DEFAULT_RUNS = 900
"""Projected fetches of the experiment by default. At 300 (the fewest the criterion allows) a
model whose every P comes true meets "every bin of at least 20 runs within 0.10" in only about
half of the replays of its outcomes, as the bins' counts are small; at 900 in about 85 %
(`PipelineResult.chance` reports the share for each run)."""

QUICK_RUNS = 2 * len(LAYOUTS) * len(NOISE_LEVELS)
"""Runs of `--quick`: two per layout and noise level."""

# Criteria of the "done when", checked and shown with the table.
BIN_TOLERANCE, BIN_MIN_RUNS = 0.10, 20
MEAN_TOLERANCE = 0.05
FALLBACK_LIMIT = 0.05


# -- situations --------------------------------------------------------------------------


@dataclass(frozen=True)
class Situation:
    """One projected fetch: the world, the noise level's name, the arm, the projection's seed."""

    index: int
    layout: str
    level: str
    spec: WorldSpec
    arm: str
    seed: int
    mode: str
    """Where on the table the mug was put: anywhere, near an edge, near a corner, towards the far edge."""


@dataclass(frozen=True)
class Ranges:
    """What situations are drawn from: the tables' heights and the deep counter's depths (m)."""

    heights: tuple[float, float] = HEIGHTS
    counter_depths: tuple[float, float] = COUNTER_DEPTHS

    def text(self) -> str:
        """The ranges as the report names them."""
        return (f"tables {self.heights[0]:.2f}-{self.heights[1]:.2f} m high, the deep counter "
                f"{self.counter_depths[0]:.2f}-{self.counter_depths[1]:.2f} m deep")


def situations(seed: int, runs: int, ranges: Ranges = Ranges()) -> list[Situation]:
    """The situations of an experiment: layouts and noise levels in turn, each drawn from its
    own generator (so situation k is the same whatever `runs` is)."""
    return [sample_situation(seed, k, ranges) for k in range(runs)]


def sample_situation(seed: int, index: int, ranges: Ranges = Ranges()) -> Situation:
    """Situation `index` of the experiment seeded `seed`: layout `index mod 3`, noise level
    `(index div 3) mod 4`, and everything else drawn at random within `ranges`."""
    layout = LAYOUTS[index % len(LAYOUTS)]
    level = list(NOISE_LEVELS)[(index // len(LAYOUTS)) % len(NOISE_LEVELS)]
    rng = trial_rng(seed, EXPERIMENT, layout, index)
    height = float(rng.uniform(*ranges.heights))
    tables, walls, room, mode, mug = LAYOUT_MAKERS[layout](rng, height, ranges)
    robot = start_pose(rng, mug, tables + tuple(w.box() for w in walls), room)
    spec = WorldSpec(f"{layout}-{index}", tables, (mug,), robot, NOISE_LEVELS[level], walls)
    spec.validate()
    arm = "left" if rng.random() < 0.5 else "right"
    return Situation(index, layout, level, spec, arm, int(rng.integers(2**31)), mode)


def mug_on(rng: np.random.Generator, table: TableSpec) -> tuple[str, ObjectSpec]:
    """A mug on a rectangular table, anywhere, near an edge or near a corner (which one: the
    first of the pair), its handle turned at random."""
    mode = str(rng.choice(["anywhere", "edge", "corner"]))
    hx, hy = table.size[0] / 2 - EDGE_MARGIN, table.size[1] / 2 - EDGE_MARGIN
    near = lambda h: h - rng.uniform(0.0, NEAR - EDGE_MARGIN)  # noqa: E731
    u, v = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
    if mode == "edge":
        side = int(rng.integers(4))
        if side < 2:
            u = (1 if side == 0 else -1) * near(hx)
        else:
            v = (1 if side == 2 else -1) * near(hy)
    elif mode == "corner":
        u, v = rng.choice([-1, 1]) * near(hx), rng.choice([-1, 1]) * near(hy)
    x, y, _ = compose(table.pose, (float(u), float(v), 0.0))
    return mode, ObjectSpec("mug", table.name, x, y, float(rng.uniform(-math.pi, math.pi)))


def free_table(rng: np.random.Generator, height: float, ranges: Ranges):
    """Layout `table`: one table in open floor, turned at random; every edge can be reached."""
    table = TableSpec("table", 0.0, 0.0, float(rng.uniform(-math.pi, math.pi)),
                      (float(rng.uniform(0.7, 1.0)), float(rng.uniform(1.0, 1.6))), height)
    mode, mug = mug_on(rng, table)
    return (table,), (), None, mode, mug


def deep_counter(rng: np.random.Generator, height: float, ranges: Ranges):
    """Layout `deep-counter`: a kitchen whose counter (`ranges.counter_depths` deep) has its back
    to the east wall; half of the mugs stand within 0.3 m of the far (back) edge, the others
    anywhere on it."""
    depth = float(rng.uniform(*ranges.counter_depths))
    counter = TableSpec("counter", depth / 2, 0.0, 0.0, (depth, 2.4), height)
    room = (-4.2, -3.0, depth + 0.05, 3.0)
    if rng.random() < 0.5:
        mode, dx = "far-edge", float(rng.uniform(depth - 0.3, depth - EDGE_MARGIN))
        y = float(rng.uniform(-1.2 + EDGE_MARGIN, 1.2 - EDGE_MARGIN))
        mug = ObjectSpec("mug", "counter", dx, y, float(rng.uniform(-math.pi, math.pi)))
    else:
        mode, mug = mug_on(rng, counter)
    return (counter,), room_walls(room), room, mode, mug


def room_table(rng: np.random.Generator, height: float, ranges: Ranges):
    """Layout `room`: a table in a walled room, one end 0.2-0.5 m from the east wall (too narrow
    a gap for the robot)."""
    x0, y0, x1, y1 = ROOM
    length, depth = float(rng.uniform(1.0, 1.6)), float(rng.uniform(0.7, 0.9))
    gap = float(rng.uniform(0.2, 0.5))
    table = TableSpec("table", x1 - 0.05 - gap - length / 2, float(rng.uniform(-1.0, 1.0)), 0.0,
                      (length, depth), height)
    mode, mug = mug_on(rng, table)
    return (table,), room_walls(ROOM), ROOM, mode, mug


def room_walls(room: tuple[float, float, float, float]) -> tuple[WallSpec, ...]:
    """The four walls of a room (x0, y0, x1, y1: the walls' centre lines)."""
    x0, y0, x1, y1 = room
    return (WallSpec("wall-n", x0, y1, x1, y1), WallSpec("wall-s", x0, y0, x1, y0),
            WallSpec("wall-e", x1, y0, x1, y1), WallSpec("wall-w", x0, y0, x0, y1))


LAYOUT_MAKERS: dict[str, Callable] = {"table": free_table, "deep-counter": deep_counter,
                                      "room": room_table}
"""Each layout's maker: (rng, height, ranges) -> (tables, walls, the room or None, where the mug is,
the mug)."""


def start_pose(rng: np.random.Generator, mug: ObjectSpec, obstacles: Sequence[TableSpec],
               room: tuple[float, float, float, float] | None) -> RobotSpec:
    """The robot 2-4 m from the mug, clear of every obstacle (inside `room`), facing the mug
    within ±0.5 rad."""
    for _ in range(MAX_DRAWS):
        d, a = rng.uniform(*START_DISTANCES), rng.uniform(-math.pi, math.pi)
        x, y = mug.x + d * math.cos(a), mug.y + d * math.sin(a)
        if room is not None and not (room[0] + START_CLEARANCE <= x <= room[2] - START_CLEARANCE
                                     and room[1] + START_CLEARANCE <= y <= room[3] - START_CLEARANCE):
            continue
        if all(o.distance(x, y) >= START_CLEARANCE for o in obstacles):
            yaw = math.atan2(mug.y - y, mug.x - x) + rng.uniform(-0.5, 0.5)
            return RobotSpec(float(x), float(y), float(math.remainder(yaw, 2 * math.pi)))
    raise SpecError(f"no start pose {START_DISTANCES[0]:g}-{START_DISTANCES[1]:g} m from the mug "
                    f"in {MAX_DRAWS} draws", "robot")


# -- one projection ----------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What one projected fetch promised and delivered.

    `place` is the base pose the robot went to (the last resolved; `beyond_walls`: outside the
    room its walls enclose), `probability` its P (None: FIXED, or no place resolved);
    `fallback` says the run fell back (`fallback_why`: FIXED's resolution, or the reason of an
    `arplace-unavailable` event); `attempted` that the pick-up began (the robot got to its place
    and saw the mug), `failure` why the fetch did not succeed ("" if it did).
    """

    index: int
    layout: str
    level: str
    arm: str
    mode: str
    height: float
    start_distance: float
    strategy: str | None = None
    place: tuple[float, float, float] | None = None
    beyond_walls: bool = False
    probability: float | None = None
    resolutions: int = 0
    fallback: bool = False
    fallback_why: str = ""
    attempted: bool = False
    success: bool = False
    failure: str = ""
    duration: float = 0.0

    @property
    def calibrated(self) -> bool:
        """True if the run has a promised P to compare with its outcome."""
        return self.probability is not None

    @property
    def band(self) -> str:
        """The name of the band of table heights the mug's table lies in (`HEIGHT_BANDS`)."""
        return [name for name, low in HEIGHT_BANDS if self.height >= low - 1e-9][-1]


def fetch_program():
    """The program of PLAN."""
    from rpl.program import program_from_forms

    return program_from_forms(read_all(PLAN, "<pipeline plan>"))


def project(situation: Situation, model_path: str | None = None) -> Outcome:
    """Project the fetch plan in the situation with ARPlace (the model at `model_path`, default
    the shipped one) and read its outcome from the trace; a run that raises is an outcome too
    (failure `error: ...`)."""
    from rpl.runs import location_strategy, run_plan

    try:
        with run_plan(fetch_program(), situation.spec, situation.seed, args=(S(situation.arm),),
                      resolvers=location_strategy("arplace", model_path),
                      meta={"strategy": "arplace", "experiment": EXPERIMENT}) as run:
            return outcome_of(situation, run.trace)
    except Exception as e:  # noqa: BLE001 - one broken projection must not end the others
        return Outcome(**_described(situation), failure=f"error: {type(e).__name__}: {e}")


def outcome_of(situation: Situation, trace: "Trace") -> Outcome:
    """The outcome of a fetch from its trace."""
    at_ids = {t.id for t in trace.tasks.values() if _head(t.goal) == "at-location"}
    resolved = [e.term for e in trace.events
                if _head(e.term) == "location-resolved" and e.term[1] in at_ids]
    found: dict = {"resolutions": len(resolved)}
    if resolved:
        _, _, pose, p, how = resolved[-1]
        place = tuple(round(float(v), 4) for v in pose[1:4])
        found.update(strategy=how.name if isinstance(how, Symbol) else to_text(how), place=place,
                     beyond_walls=beyond_walls(situation.spec, place),
                     probability=float(p) if isinstance(p, (int, float)) and not isinstance(p, bool) else None)
    unavailable = [e.term for e in trace.events if _head(e.term) == "arplace-unavailable"]
    if unavailable:
        reasons = (to_text(t[3]) if len(t) > 3 else "no reason" for t in unavailable)
        found["fallback_why"] = "; ".join(dict.fromkeys(reasons))  # each reason once, in order
    elif found.get("strategy") == "fixed":
        found["fallback_why"] = "resolved by FIXED"
    pick = [t for t in trace.tasks.values() if is_pick_up_task(t.goal)]
    success = bool(pick) and pick[-1].statuses[-1][0] == "done"
    return Outcome(**_described(situation), **found, fallback=bool(found.get("fallback_why")),
                   attempted=bool(pick), success=success, failure="" if success else failure_of(trace),
                   duration=round(trace.end_time or 0.0, 3))


def _described(s: Situation) -> dict:
    """The fields of an outcome that describe its situation."""
    mug = s.spec.objects[0]
    return {"index": s.index, "layout": s.layout, "level": s.level, "arm": s.arm, "mode": s.mode,
            "height": s.spec.table(mug.table).height,
            "start_distance": round(math.hypot(mug.x - s.spec.robot.x, mug.y - s.spec.robot.y), 3)}


def beyond_walls(spec: WorldSpec, place: Sequence[float]) -> bool:
    """True if a world has walls and the place lies outside the box they span."""
    if not spec.walls:
        return False
    xs = [v for w in spec.walls for v in (w.x0, w.x1)]
    ys = [v for w in spec.walls for v in (w.y0, w.y1)]
    return not (min(xs) < place[0] < max(xs) and min(ys) < place[1] < max(ys))


def failure_of(trace: "Trace") -> str:
    """Why a fetch failed: the error of the deepest failed task, its type and detail, e.g.
    `grasp-failed: missed`."""
    failed = [t for t in trace.tasks.values() if t.statuses and t.statuses[-1][0] == "failed"]
    if not failed:
        return "not finished"
    deepest = max(failed, key=lambda t: (_depth(trace, t.id), t.id))
    error = deepest.error
    if isinstance(error, List) and error:
        detail = error[-1] if len(error) > 2 and isinstance(error[-1], Symbol) else None
        return to_text(error[0]) + (f": {detail.name}" if detail is not None else "")
    return to_text(error) if error is not None else "failed"


def _depth(trace: "Trace", id: int) -> int:
    depth = 0
    while trace.tasks[id].parent is not None:
        id, depth = trace.tasks[id].parent, depth + 1
    return depth


def _head(term) -> str | None:
    return term[0].name if isinstance(term, List) and term and isinstance(term[0], Symbol) else None


def is_pick_up_task(goal) -> bool:
    """Whether a task's goal is `(perform (an action (type pick-up) ...))`."""
    if _head(goal) != "perform" or len(goal) < 2 or not isinstance(goal[1], List):
        return False
    return any(isinstance(p, List) and len(p) == 2 and _head(p) == "type" and p[1] is S("pick-up")
               for p in goal[1])


# -- many projections --------------------------------------------------------------------


def evaluate(cases: Sequence[Situation], model_path: str | None = None,
             choice: "ExecutorChoice | None" = None, progress: bool | None = None) -> list[Outcome]:
    """The outcomes of the situations, in their order: on `choice`'s workers, or in this process
    when `choice` is None."""
    from arplace.acquisition.executors import progress_bar

    bar = progress_bar(len(cases), EXPERIMENT, "run", progress)
    out: dict[int, Outcome] = {}
    try:
        if choice is None:
            for k, case in enumerate(cases):
                out[k] = project(case, model_path)
                if bar is not None:
                    bar.update()
        else:
            _on_workers(cases, model_path, choice, out, bar)
    finally:
        if bar is not None:
            bar.close()
    return [out[k] for k in range(len(cases))]


def _on_workers(cases, model_path, choice, out, bar) -> None:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    with choice.open() as ex:
        futures = {ex.submit(project, case, model_path): k for k, case in enumerate(cases)}
        for future in as_completed(futures):
            try:
                out[futures[future]] = future.result()
            except BrokenProcessPool:
                raise ExperimentError("the worker processes died (see their errors above)") from None
            if bar is not None:
                bar.update()


# -- the summary -------------------------------------------------------------------------


@dataclass(frozen=True)
class Group:
    """The runs of one noise level or layout: how many, with a P, their mean P and observed
    success, the fallbacks, and the success of all its runs."""

    name: str
    runs: int
    with_p: int
    mean_p: float | None
    observed: float | None
    fallbacks: int
    success_all: float


def group(name: str, outcomes: Sequence[Outcome]) -> Group:
    """The summary of some runs."""
    rated = [o for o in outcomes if o.calibrated]
    mean = float(np.mean([o.probability for o in rated])) if rated else None
    observed = float(np.mean([o.success for o in rated])) if rated else None
    return Group(name, len(outcomes), len(rated), mean, observed, sum(o.fallback for o in outcomes),
                 float(np.mean([o.success for o in outcomes])) if outcomes else math.nan)


def summary(outcomes: Sequence[Outcome]) -> dict:
    """The headline numbers: Brier (and the base rate's), mean P against observed success, the
    fallbacks, the runs without a place, and the issue's criteria."""
    rated = [o for o in outcomes if o.calibrated]
    n = len(outcomes)
    fallbacks = [o for o in outcomes if o.fallback]
    out = {"runs": n, "with_p": len(rated), "fallbacks": len(fallbacks),
           "fallback_share": len(fallbacks) / n if n else math.nan,
           "fallback_success": float(np.mean([o.success for o in fallbacks])) if fallbacks else None,
           "fallback_reasons": dict(Counter(o.fallback_why for o in fallbacks).most_common()),
           "unresolved": sum(o.strategy is None and not o.failure.startswith("error") for o in outcomes),
           "errors": sum(o.failure.startswith("error") for o in outcomes),
           "success_all": float(np.mean([o.success for o in outcomes])) if n else math.nan,
           "failures": dict(Counter(o.failure for o in outcomes if not o.success).most_common()),
           "beyond_walls": dict(Counter(o.strategy for o in outcomes if o.beyond_walls))}
    if rated:
        p = [o.probability for o in rated]
        y = [o.success for o in rated]
        base = float(np.mean(y))
        out.update(mean_p=float(np.mean(p)), observed=base, brier=stats.brier(p, y),
                   brier_base_rate=base * (1 - base))
    tried = [o for o in rated if o.attempted]
    out["attempted"] = len(tried)
    if tried:
        out.update(attempted_mean_p=float(np.mean([o.probability for o in tried])),
                   attempted_observed=float(np.mean([o.success for o in tried])))
    return out


def criteria(bins: Sequence[stats.ReliabilityBin], head: dict) -> dict[str, bool]:
    """The issue's "done when": every bin of at least 20 runs within 0.10 of its observed rate,
    the mean P within 0.05 of the observed success, at most 5 % fallbacks."""
    big = [b for b in bins if b.count >= BIN_MIN_RUNS]
    mean_ok = "mean_p" in head and abs(head["mean_p"] - head["observed"]) <= MEAN_TOLERANCE
    return {"bins_within_0.10": bool(big) and all(abs(b.mean_predicted - b.observed) <= BIN_TOLERANCE
                                                  for b in big),
            "mean_within_0.05": bool(mean_ok),
            "fallbacks_at_most_5pct": head["fallback_share"] <= FALLBACK_LIMIT}


# -- the experiment ----------------------------------------------------------------------


def run_pipeline(model: "Model", runs: int = DEFAULT_RUNS, seed: int = 0, choice: "ExecutorChoice | None" = None,
                 model_path: str | None = None, command: str = "",
                 progress: bool | None = None,
                 ranges: Ranges = Ranges()) -> "PipelineResult":
    """The experiment: `runs` sampled fetches projected (on `choice`'s workers; None: in this
    process), their reliability table and summary (`model` is the one at `model_path`, for its
    provenance); the situations are drawn within `ranges`."""
    if runs < 1:
        raise ValueError(f"--runs must be at least 1, not {runs}")
    started = time.perf_counter()
    outcomes = evaluate(situations(seed, runs, ranges), model_path, choice, progress)
    executor = "this process" if choice is None else choice.describe()
    info = RunInfo(command, model_info(model), seed, executor, time.perf_counter() - started,
                   len(outcomes))
    return PipelineResult(outcomes, info, ranges=ranges)


@dataclass
class PipelineResult:
    """The whole-pipeline calibration as `rpl evaluate` reports it (a
    `rpl.evaluation.results.Result`)."""

    outcomes: list[Outcome]
    info: RunInfo
    name: str = EXPERIMENT
    ranges: Ranges = Ranges()

    @property
    def rated(self) -> list[Outcome]:
        """The runs with a promised P."""
        return [o for o in self.outcomes if o.calibrated]

    @property
    def bins(self) -> list[stats.ReliabilityBin]:
        """The reliability table of the runs with a P."""
        rated = self.rated
        if not rated:
            return []
        return stats.reliability_table([o.probability for o in rated], [o.success for o in rated], BINS)

    @property
    def rows(self) -> list[stats.ReliabilityBin]:
        """The bins of the reliability table."""
        return self.bins

    def groups(self, key: str) -> list[Group]:
        """The runs by noise level (`level`), layout (`layout`) or band of table heights (`band`),
        in the experiment's order."""
        order = {"level": list(NOISE_LEVELS), "layout": list(LAYOUTS),
                 "band": [name for name, _ in HEIGHT_BANDS]}[key]
        return [group(name, [o for o in self.outcomes if getattr(o, key) == name]) for name in order
                if any(getattr(o, key) == name for o in self.outcomes)]

    def summary(self) -> dict:
        """The headline numbers and the issue's criteria, with how often a perfectly calibrated
        model would meet the bins' criterion on these runs (`calibrated_pass_rate`)."""
        head = summary(self.outcomes)
        chance = self.chance
        return {**head, "criteria": criteria(self.bins, head),
                "calibrated_pass_rate": chance[0], "bin_p_values": chance[1]}

    @functools.cached_property
    def chance(self) -> tuple[float | None, dict[str, float]]:
        """What chance alone does to the table: the share of replays in which a model whose
        every P comes true (`stats.calibrated_replays`) has every bin of at least BIN_MIN_RUNS
        runs within BIN_TOLERANCE, and per bin the share in which it is off by at least as
        much as measured (a p-value of the bin's calibration)."""
        bins = self.bins
        if not bins:
            return None, {}
        replays = stats.calibrated_replays([o.probability for o in self.rated], BINS)
        index = {float(lo): k for k, lo in enumerate(BINS[:-1])}
        cols = [index[b.low] for b in bins]
        big = [c for c, b in zip(cols, bins) if b.count >= BIN_MIN_RUNS]
        passed = float(np.mean(np.all(replays[:, big] <= BIN_TOLERANCE, axis=1))) if big else None
        measured = {b.label: abs(b.mean_predicted - b.observed) for b in bins}
        return passed, {b.label: float(np.mean(replays[:, c] >= measured[b.label] - 1e-12))
                        for c, b in zip(cols, bins)}

    def as_dict(self) -> dict:
        """Plain data."""
        return {"experiment": EXPERIMENT, **self.info.as_dict(), "summary": self.summary(),
                "bins": [b.as_dict() for b in self.bins],
                "noise_levels": {name: _noise_dict(spec) for name, spec in NOISE_LEVELS.items()},
                "ranges": asdict(self.ranges),
                "by_noise": [asdict(g) for g in self.groups("level")],
                "by_layout": [asdict(g) for g in self.groups("layout")],
                "by_height": [asdict(g) for g in self.groups("band")],
                "outcomes": [asdict(o) for o in self.outcomes]}

    def table(self) -> str:
        """The reliability table, the summary, and the rows per noise level and layout."""
        chance = self.chance[1]
        bins = [(b.label, b.count, number(b.mean_predicted, 3), number(b.observed, 3),
                 f"[{b.ci_low:.2f}, {b.ci_high:.2f}]", number(b.mean_predicted - b.observed, 3),
                 number(chance[b.label], 3))
                for b in self.bins]
        lines = [markdown_table(("P", "runs", "mean P", "observed", "95 % interval", "P - observed",
                                 "p if calibrated"), bins)
                 if bins else "No run has a promised P.", ""]
        lines += self.summary_lines()
        lines += ["", "Per noise level:", "", _groups_table(self.groups("level"), "noise"),
                  "", "Per layout:", "", _groups_table(self.groups("layout"), "layout"),
                  "", "Per table height:", "", _groups_table(self.groups("band"), "table")]
        return "\n".join(lines)

    def summary_lines(self) -> list[str]:
        """The headline numbers as markdown lines."""
        h = self.summary()
        lines = [f"{h['runs']} projected fetches, {h['with_p']} with a promised P."]
        if "mean_p" in h:
            lines.append(f"Mean P {h['mean_p']:.3f} against observed success {h['observed']:.3f}; "
                         f"Brier {h['brier']:.3f} (the base rate's {h['brier_base_rate']:.3f}).")
        share = f"{h['fallback_share'] * 100:.1f} %" if h["runs"] else "—"
        rate = "" if h["fallback_success"] is None else f", of which {h['fallback_success']:.2f} succeeded"
        lines.append(f"Fallbacks: {h['fallbacks']} ({share}){rate}"
                     + (": " + ", ".join(f"{why} {k}" for why, k in h["fallback_reasons"].items())
                        if h["fallback_reasons"] else "") + ".")
        if h["unresolved"] or h["errors"]:
            lines.append(f"No place resolved: {h['unresolved']}; projections that raised: {h['errors']}.")
        if "attempted_mean_p" in h:
            lines.append(f"Of the runs with a P, {h['attempted']} got to their place and began the "
                         f"pick-up: mean P {h['attempted_mean_p']:.3f} against observed "
                         f"{h['attempted_observed']:.3f}.")
        if h["beyond_walls"]:
            lines.append("Places beyond the room's walls (unreachable): "
                         + ", ".join(f"{how} {k}" for how, k in h["beyond_walls"].items()) + ".")
        if h["failures"]:
            lines.append("Failures: " + ", ".join(f"{why} {k}" for why, k in h["failures"].items()) + ".")
        c = h["criteria"]
        lines.append(f"Done when: bins of ≥ {BIN_MIN_RUNS} runs within {BIN_TOLERANCE} "
                     f"{_yes(c['bins_within_0.10'])}; mean P within {MEAN_TOLERANCE} "
                     f"{_yes(c['mean_within_0.05'])}; fallbacks ≤ {FALLBACK_LIMIT * 100:.0f} % "
                     f"{_yes(c['fallbacks_at_most_5pct'])}.")
        if h["calibrated_pass_rate"] is not None:
            lines.append(f"By chance alone: a model whose every P came true would meet the bins' "
                         f"criterion on these runs in {h['calibrated_pass_rate'] * 100:.0f} % of "
                         f"{stats.REPLAYS} replays (outcomes drawn from the promised Ps); a bin's "
                         "\"p if calibrated\" is the share of replays in which it is off by as much "
                         "as measured or more.")
        small = [b for b in self.bins if 0 < b.count < BIN_MIN_RUNS
                 and abs(b.mean_predicted - b.observed) > BIN_TOLERANCE]
        if small:
            lines.append(f"Not counted, fewer than {BIN_MIN_RUNS} runs, off by more than {BIN_TOLERANCE}: "
                         + "; ".join(f"[{b.low:.2f}, {b.high:.2f}) {b.count} runs, "
                                     f"{b.mean_predicted - b.observed:+.3f}" for b in small) + ".")
        return lines

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The report section."""
        levels = "; ".join(f"{name}: {_noise_text(spec)}" for name, spec in NOISE_LEVELS.items())
        lines = ["## The whole pipeline: does a promised P come true?", "",
                 "Sampled situations (a free-standing table, a deep counter with its back to a "
                 f"kitchen's wall, a table in a walled room; {self.ranges.text()}; "
                 "the mug anywhere, near an edge or a "
                 "corner, its handle turned at random; the robot 2-4 m away) at four noise levels "
                 f"({levels}). In each, the fetch plan is projected with ARPlace: perceive the mug, "
                 "go to the pick-up place (resolved again from a closer look), pick it up. The P of "
                 "the place the robot went to is compared with whether the pick-up succeeded.", "",
                 self.table(), ""]
        lines += [f"![{p}]({p})" for p in pictures]
        lines += ["", *self.info.lines()]
        return "\n".join(lines)

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """The reliability picture."""
        return {f"{EXPERIMENT}.png": lambda path: plot(self, path)}


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def _noise_dict(spec: NoiseSpec) -> dict:
    return {"loc_std": list(spec.loc_std), "pos_std": spec.pos_std, "pos_std_per_m": spec.pos_std_per_m,
            "yaw_std": spec.yaw_std, "yaw_std_per_m": spec.yaw_std_per_m, "max_range": spec.max_range}


def _noise_text(spec: NoiseSpec) -> str:
    loc = "/".join(f"{v:g}" for v in spec.loc_std)
    return f"loc-std {loc}, pos-std {spec.pos_std:g}, yaw-std {spec.yaw_std:g}"


def _groups_table(groups: Sequence[Group], what: str) -> str:
    rows = [(g.name, g.runs, g.with_p, number(g.mean_p, 3), number(g.observed, 3), g.fallbacks,
             number(g.success_all, 3)) for g in groups]
    return markdown_table((what, "runs", "with P", "mean P", "observed", "fallbacks",
                           "success (all runs)"), rows)


def plot(result: PipelineResult, path: str | os.PathLike) -> None:
    """Observed success against mean promised P per bin (95 % intervals), each noise level's
    mean P and observed success, and the runs' P by outcome."""
    from arplace.plots import new_figure, save_figure

    fig = new_figure(2, 1, (4.6, 4.4))
    ax, hist = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    ax.plot([0, 1], [0, 1], color="black", lw=0.8, ls=":")
    bins = result.bins
    if bins:
        m = np.array([b.mean_predicted for b in bins])
        o = np.array([b.observed for b in bins])
        err = np.array([o - [b.ci_low for b in bins], [b.ci_high for b in bins] - o])
        ax.errorbar(m, o, yerr=err, fmt="o", color="#1565c0", capsize=3, label="bins (95 % CI)")
        for b in bins:
            ax.annotate(str(b.count), (b.mean_predicted, b.observed), textcoords="offset points",
                        xytext=(5, -10), fontsize=7)
    for g, marker in zip(result.groups("level"), "s^vD"):
        if g.mean_p is not None:
            ax.scatter([g.mean_p], [g.observed], marker=marker, s=30, color="#ef6c00", alpha=0.8,
                       label=f"noise {g.name}")
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("promised P (the place the robot went to)")
    ax.set_ylabel("observed success")
    h = result.summary()
    brier = f", Brier {h['brier']:.3f}" if "brier" in h else ""
    ax.set_title(f"{h['with_p']} of {h['runs']} runs{brier}, {h['fallbacks']} fallbacks", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    rated = result.rated
    edges = np.linspace(0.0, 1.0, 21)
    hist.hist([[o.probability for o in rated if o.success], [o.probability for o in rated if not o.success]],
              bins=edges, stacked=True, color=["#2e7d32", "#c62828"], label=["succeeded", "failed"])
    hist.set_xlabel("promised P")
    hist.set_ylabel("runs")
    hist.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)
