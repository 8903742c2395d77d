"""The least-commitment experiment (the paper's section 1.1 and figure 2): where the robot
decided to stand, each time it decided, and what it knew then.

The plan (examples/least-commitment.rpl) is projected; every `(location-resolved ...)` event
of the trace is a decision. For each, the location's ARPlace is computed again from the
beliefs the robot had at that moment (the last `object-perceived` event of each object up to
then) and drawn, so that a sequence of pictures shows the place sharpening as the robot sees
the cups better; `(location-redirected ...)` events say when the navigation changed course.

The promise (`promise`): the plan projected on seeds 0 to N-1, the P of each at-location's last
resolution against whether every pick-up under it succeeded: the mean P its places promised
against the observed success, with the observed rate's 95 % interval.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

from projection.belief import Belief
from rpl.evaluation.results import RunInfo, model_info
from rpl.sexp import List, Symbol, to_text

if TYPE_CHECKING:
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.online.model import Model
    from reasoning.trace import Trace

S = Symbol


@dataclass(frozen=True)
class Decision:
    """One resolution of a location: when, for which task, the pose chosen, its probability,
    and whether it redirected the navigation."""

    time: float
    task: int
    pose: tuple[float, float, float]
    probability: float | None
    redirected: bool
    picture: str | None = None


def beliefs_at(trace: "Trace", time: float) -> dict[str, Belief]:
    """Each object's last perceived belief up to `time`."""
    out: dict[str, Belief] = {}
    for event in trace.events:
        if event.time > time:
            break
        term = event.term
        if term[0] is S("object-perceived"):
            _, name, pose, cov = term
            out[name.name] = Belief(name.name, tuple(float(v) for v in pose[1:4]),
                                    tuple(tuple(float(v) for v in row) for row in cov))
    return out


def decisions(trace: "Trace") -> list[Decision]:
    """The location resolutions of a trace, in time order."""
    redirected = {(e.term[1], e.time) for e in trace.events if e.term[0] is S("location-redirected")}
    out = []
    for e in trace.events:
        if e.term[0] is S("location-resolved"):
            _, task, pose, p, _strategy = e.term
            out.append(Decision(e.time, task, tuple(float(v) for v in pose[1:4]),
                                p if isinstance(p, (int, float)) else None, (task, e.time) in redirected))
    return out


NAME = "least-commitment"
"""The experiment's name: its files in --out are NAME-trace.jsonl and NAME-K.png."""

TRACE_FILE = f"{NAME}-trace.jsonl"
"""The trace's file name in --out."""


def picture_file(k: int) -> str:
    """The file name in --out of the picture of decision `k` (from 1)."""
    return f"{NAME}-{k}.png"


def run(plan_file: str, seed: int = 0, out: str | None = None, model_path: str | None = None) -> tuple[list[Decision], "Trace"]:
    """Project the plan and, with `out`, draw the ARPlace of every decision there
    (`least-commitment-1.png`, ...) and save the trace (`least-commitment-trace.jsonl`). A plan
    that does not run (a mistake found while it ran) is a ValueError."""
    from rpl.runs import load_plan_in_world, location_strategy, run_plan

    loaded = load_plan_in_world(plan_file)
    program, spec = loaded.program, loaded.spec
    with run_plan(program, spec, seed, meta=loaded.meta,
                  resolvers=location_strategy("arplace", model_path, loaded.spec.robot.model)) as done:
        trace, error = done.trace, done.result.error
    if error is not None:
        raise ValueError(f"the plan does not run: {error}")
    found = decisions(trace)
    if out is not None:
        os.makedirs(out, exist_ok=True)
        trace.save(os.path.join(out, TRACE_FILE))
        names_only(os.path.join(out, TRACE_FILE))
        found = [draw(trace, spec, d, os.path.join(out, picture_file(k)), model_path)
                 for k, d in enumerate(found, start=1)]
    return found, trace


def names_only(path: str) -> None:
    """Rewrite a saved trace so that it names its plan and world files without their folders:
    a report's trace travels, and the folders are those of the machine it was made on (the
    world's text is in the trace, so queries and pages need no file)."""
    import json

    from reasoning.files import atomic_path

    with open(path, encoding="utf-8") as f:
        records = [json.loads(line) for line in f]
    for record in records:
        meta = record.get("meta") or {}
        for key in ("plan_file", "world_file"):
            if meta.get(key):
                meta[key] = os.path.basename(meta[key])
        spans = record.get("spans")
        if isinstance(spans, dict) and isinstance(spans.get("files"), list):
            spans["files"] = [os.path.basename(f) for f in spans["files"]]
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.writelines(json.dumps(r) + "\n" for r in records)


def draw(trace: "Trace", spec, decision: Decision, path: str, model_path: str | None) -> Decision:
    """The ARPlace of the decision's location with the beliefs of its time, as a picture."""
    import dataclasses

    from arplace.online.modelfile import load_model
    from arplace.plots import plot_arplace
    from rpl.arplace_locations import PickUp, merged_place

    location = trace.tasks[decision.task].goal[1][0]
    items = list(location)
    objects = [i for i in items[2:] if isinstance(i, List) and len(i) >= 2 and i[1] is S("object")]
    arms = [i[1].name for i in items[2:] if isinstance(i, List) and len(i) == 2 and i[0] is S("arm")]
    beliefs = beliefs_at(trace, decision.time)
    grasps = []
    for obj, arm in zip(objects, arms):
        name = next((p[1].name for p in obj if isinstance(p, List) and len(p) == 2 and p[0] is S("name")), None)
        if name in beliefs:
            grasps.append(PickUp(name, beliefs[name], arm))
    found = merged_place(load_model(model_path), spec, grasps, seed=0) if grasps else None
    if found is None:
        return decision
    p = "?" if decision.probability is None else f"{decision.probability:.2f}"
    title = (f"t = {decision.time:.1f} s: best P {p}"
             f"{' (redirected)' if decision.redirected else ''}")
    plot_arplace(found[0], path, title=title)
    return dataclasses.replace(decision, picture=path)


def markdown(found: list[Decision]) -> str:
    """The decisions as a table."""
    lines = ["| t (s) | task | pose | P | redirected | picture |", "|---|---|---|---|---|---|"]
    for d in found:
        p = "-" if d.probability is None else f"{d.probability:.2f}"
        pose = to_text(List((S("pose"), *(round(v, 3) for v in d.pose))))
        lines.append(f"| {d.time:.1f} | {d.task} | {pose} | {p} | {'yes' if d.redirected else 'no'} | "
                     f"{os.path.basename(d.picture) if d.picture else '-'} |")
    return "\n".join(lines)


PROMISE_TOLERANCE = 0.10
"""How far the observed success may lie from the mean promised P."""


@dataclass(frozen=True)
class Promise:
    """What the plan's places promised over seeds 0 to `seeds`-1 against what came true: places
    with a P, their mean P, the share whose pick-ups all succeeded, its 95 % interval."""

    seeds: int
    places: int
    mean_p: float | None
    observed: float | None
    interval: tuple[float, float] | None

    @property
    def kept(self) -> bool | None:
        """Whether the observed success lies within PROMISE_TOLERANCE of the mean P."""
        if self.mean_p is None or self.observed is None:
            return None
        return abs(self.mean_p - self.observed) <= PROMISE_TOLERANCE

    def line(self) -> str:
        """One sentence for the report."""
        if not self.places:
            return f"Over seeds 0-{self.seeds - 1} no place carried a P."
        lo, hi = self.interval or (0.0, 1.0)
        return (f"Over seeds 0-{self.seeds - 1}: {self.places} places with a P, mean P "
                f"{self.mean_p:.3f} against observed success {self.observed:.3f} [{lo:.2f}, {hi:.2f}]; "
                f"within {PROMISE_TOLERANCE:.2f}: {'yes' if self.kept else 'NO'}.")


def promised(plan_file: str, seed: int, model_path: str | None) -> list[tuple[float, bool]]:
    """(P, every pick-up under it succeeded) of each at-location of one projection whose last
    resolution carried a P (a worker job)."""
    from rpl.evaluation.pipeline import is_pick_up_task
    from rpl.runs import load_plan_in_world, location_strategy, run_plan

    loaded = load_plan_in_world(plan_file)
    with run_plan(loaded.program, loaded.spec, seed,
                  resolvers=location_strategy("arplace", model_path, loaded.spec.robot.model)) as done:
        trace = done.trace
    last: dict[int, float] = {}
    for e in trace.events:
        if e.term[0] is S("location-resolved"):
            p = e.term[3]
            if isinstance(p, (int, float)) and not isinstance(p, bool):
                last[e.term[1]] = float(p)
            else:
                last.pop(e.term[1], None)
    out = []
    for task, p in last.items():
        picks = [t for t in trace.tasks.values() if _under(trace, t, task) and is_pick_up_task(t.goal)]
        if picks:
            out.append((p, all(t.statuses[-1][0] == "done" for t in picks)))
    return out


def _under(trace: "Trace", task, ancestor: int) -> bool:
    while task.parent is not None:
        if task.parent == ancestor:
            return True
        task = trace.tasks[task.parent]
    return False


def promise(plan_file: str, seeds: int, model_path: str | None = None,
            choice: "ExecutorChoice | None" = None) -> Promise:
    """The plan's promise over seeds 0 to `seeds`-1 (projected on `choice`'s workers)."""
    from arplace.acquisition.executors import ExecutorChoice
    from rpl.evaluation.stats import binomial_interval

    choice = choice or ExecutorChoice(1)
    with choice.open() as ex:
        futures = [ex.submit(promised, plan_file, k, model_path) for k in range(seeds)]
        pairs = [pair for f in futures for pair in f.result()]
    if not pairs:
        return Promise(seeds, 0, None, None, None)
    wins = sum(ok for _, ok in pairs)
    return Promise(seeds, len(pairs), sum(p for p, _ in pairs) / len(pairs), wins / len(pairs),
                   binomial_interval(wins, len(pairs)))


def run_least_commitment(model: "Model", plan_file: str, seed: int = 0, out: str | None = None,
                         model_path: str | None = None, command: str = "", seeds: int = 40,
                         choice: "ExecutorChoice | None" = None) -> "LeastCommitmentResult":
    """The experiment: the decisions of one projection (drawn into `out`), whether the plan
    succeeded, its promise over `seeds` seeds (0: none), and how it was made (`model` is the
    one at `model_path`, for its provenance)."""
    import time

    started = time.perf_counter()
    found, trace = run(plan_file, seed, out, model_path)
    success = all(t.statuses[-1][0] == "done" for t in trace.tasks.values() if t.parent is None)
    kept = promise(plan_file, seeds, model_path, choice) if seeds else None
    executor = "this process" if choice is None or not seeds else choice.describe()
    info = RunInfo(command, model_info(model), seed, executor, time.perf_counter() - started, 0)
    files = [] if out is None else [os.path.join(out, TRACE_FILE)] + [d.picture for d in found if d.picture]
    return LeastCommitmentResult(found, info, success, os.path.basename(plan_file), files, promise=kept)


@dataclass
class LeastCommitmentResult:
    """The least-commitment experiment as `rpl evaluate` reports it (a
    `rpl.evaluation.results.Result`; its pictures are drawn while it runs, into --out)."""

    decisions: list[Decision]
    info: RunInfo
    success: bool
    plan: str = "least-commitment.rpl"
    """The plan file's name (without its folder: no machine path goes into a report)."""
    files: list[str] = field(default_factory=list)
    """The files the run wrote into --out: the trace and the pictures."""
    name: str = NAME
    promise: Promise | None = None
    """What its places promised over seeds against what came true (None: not measured)."""

    @property
    def rows(self) -> list[Decision]:
        """The decisions, in time order."""
        return self.decisions

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """None to draw afterwards: each decision's picture is drawn by the run."""
        return {}

    def as_dict(self) -> dict:
        """Plain data."""
        kept = None if self.promise is None else {**dataclasses.asdict(self.promise), "kept": self.promise.kept}
        return {**self.info.as_dict(), "success": self.success, "promise": kept,
                "decisions": [{"time": d.time, "task": d.task, "pose": list(d.pose),
                               "probability": d.probability, "redirected": d.redirected,
                               "picture": os.path.basename(d.picture) if d.picture else None}
                              for d in self.decisions]}

    def table(self) -> str:
        """The decisions as markdown, and the promise over seeds."""
        return markdown(self.decisions) + ("" if self.promise is None else "\n\n" + self.promise.line())

    def fragment(self, pictures=()) -> str:
        """The report section, with the ARPlace picture of every decision."""
        lines = ["## Least commitment (section 1.1, figure 2)", "",
                 f"Where the robot decided to stand in {self.plan}, and the ARPlace "
                 "of what it knew then. The paper: a wide belief from afar, the place sharpening as "
                 "the robot sees the cup better on its way.", "", self.table(), ""]
        lines += [f"![{os.path.basename(d.picture)}]({os.path.basename(d.picture)})"
                  for d in self.decisions if d.picture]
        lines += ["", *self.info.lines()]
        return "\n".join(lines)
