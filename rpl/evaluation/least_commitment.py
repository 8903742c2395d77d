"""The least-commitment experiment (the paper's section 1.1 and figure 2): where the robot
decided to stand, each time it decided, and what it knew then.

The plan (examples/least-commitment.rpl) is projected; every `(location-resolved ...)` event
of the trace is a decision. For each, the location's ARPlace is computed again from the
beliefs the robot had at that moment (the last `object-perceived` event of each object up to
then) and drawn, so that a sequence of pictures shows the place sharpening as the robot sees
the cups better; `(location-redirected ...)` events say when the navigation changed course.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

from projection.belief import Belief
from rpl.evaluation.results import RunInfo, model_info
from rpl.sexp import List, Symbol, to_text

if TYPE_CHECKING:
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
                  resolvers=location_strategy("arplace", model_path)) as done:
        trace, error = done.trace, done.result.error
    if error is not None:
        raise ValueError(f"the plan does not run: {error}")
    found = decisions(trace)
    if out is not None:
        os.makedirs(out, exist_ok=True)
        trace.save(os.path.join(out, TRACE_FILE))
        found = [draw(trace, spec, d, os.path.join(out, picture_file(k)), model_path)
                 for k, d in enumerate(found, start=1)]
    return found, trace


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


def run_least_commitment(model: "Model", plan_file: str, seed: int = 0, out: str | None = None,
                         model_path: str | None = None, command: str = "") -> "LeastCommitmentResult":
    """The experiment: the decisions of one projection (drawn into `out`), whether the plan
    succeeded, and how it was made (`model` is the one at `model_path`, for its provenance)."""
    import time

    started = time.perf_counter()
    found, trace = run(plan_file, seed, out, model_path)
    success = all(t.statuses[-1][0] == "done" for t in trace.tasks.values() if t.parent is None)
    info = RunInfo(command, model_info(model), seed, "this process", time.perf_counter() - started, 0)
    files = [] if out is None else [os.path.join(out, TRACE_FILE)] + [d.picture for d in found if d.picture]
    return LeastCommitmentResult(found, info, success, os.path.basename(plan_file), files)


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

    @property
    def rows(self) -> list[Decision]:
        """The decisions, in time order."""
        return self.decisions

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """None to draw afterwards: each decision's picture is drawn by the run."""
        return {}

    def as_dict(self) -> dict:
        """Plain data."""
        return {**self.info.as_dict(), "success": self.success,
                "decisions": [{"time": d.time, "task": d.task, "pose": list(d.pose),
                               "probability": d.probability, "redirected": d.redirected,
                               "picture": os.path.basename(d.picture) if d.picture else None}
                              for d in self.decisions]}

    def table(self) -> str:
        """The decisions as markdown."""
        return markdown(self.decisions)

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
