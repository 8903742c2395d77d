"""The pages: a run (`run_page`) and a transformation (`transform_page`), each one HTML file
with every script and style inline (plotly's bundle, the page's glue), so it opens with no
network; `write_page` writes one atomically.

A trace with more than MAX_TREE_TASKS tasks is thinned, and the page says how: the tree and
the timeline show the first MAX_TREE_TASKS tasks in tree order.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from reasoning.trace import Trace
from rpl.sexp import InputError, Span
from rpl.view.figures import map_figure, place_figure, timeline_figure
from rpl.view.places import places
from rpl.view.scene import scene
from rpl.view.timeline import STATUSES_SHOWN, TaskRow, event_marks, task_rows

if TYPE_CHECKING:
    from arplace.online.model import Model
    from projection.specs import WorldSpec
    from rules.planner import Result

MAX_TREE_TASKS = 2000
"""Tasks shown at most in a page's tree and timeline (the page says so when it shows fewer)."""


@dataclass
class RunView:
    """What the template of one run needs: its tasks, events, figures and notes."""

    key: str
    title: str
    facts: list[tuple[str, str]]
    tree: str
    """The task tree as HTML (nested lists, each task's item with `data-task-id`)."""
    data: dict[str, Any]
    figures: dict[str, Any]
    places: list[str]
    """A caption per ARPlace, in the order of `data["places"]` and `figures["places"]`."""
    notes: list[str] = field(default_factory=list)


def run_view(trace: Trace, spec: "WorldSpec | None", model: "Model | None", key: str = "run",
             title: str = "run", trace_file: str | None = None) -> RunView:
    """The view of one trace in its world (`spec`, `model`: None leaves the map's tables, or
    the ARPlace heat maps, out, with a note); `trace_file` is the file it was loaded from."""
    all_rows = task_rows(trace, trace_file)
    rows = all_rows[:MAX_TREE_TASKS]
    end = trace.end_time if trace.end_time is not None else max(trace.last_time, 0.0)
    shown = {r.id for r in rows}
    marks = [m for m in event_marks(trace, all_rows) if m.task in shown]
    the_scene = scene(trace, spec)
    found = places(trace, spec, model)
    data = {"tasks": {r.id: r.as_json() for r in rows}, "code": {r.id: r.code for r in rows},
            "events": [m.as_json() for m in marks],
            "robot": {"t": the_scene.robot.t, "x": the_scene.robot.x, "y": the_scene.robot.y},
            "places": [{"task": p.task, "time": p.time} for p in found.maps]}
    figures = {"map": map_figure(the_scene, found.maps),
               "timeline": timeline_figure(rows, marks, end),
               "places": [place_figure(p, the_scene) for p in found.maps]}
    captions = [place_caption(p) for p in found.maps]
    notes = view_notes(trace, spec, len(all_rows), len(rows)) + [f"no ARPlace for {why}" for why in found.skipped]
    return RunView(key, title, run_facts(trace, all_rows, end), tree_html(rows), data, figures, captions, notes)


def view_notes(trace: Trace, spec: "WorldSpec | None", tasks: int, shown: int) -> list[str]:
    """What a page says about what it leaves out."""
    notes = []
    if shown < tasks:
        notes.append(f"thinned: the trace has {tasks:,} tasks; the tree and the timeline show the "
                     f"first {shown:,} in tree order (the map shows the whole run)")
    if trace.end_time is None:
        notes.append("the trace has no end record: the run may have been cut short")
    if spec is None:
        notes.append("the trace's world file could not be read: the map has no tables or walls, "
                     "and no ARPlace is computed")
    return notes


def run_facts(trace: Trace, rows: list[TaskRow], end: float) -> list[tuple[str, str]]:
    """The header line of a run: its meta (seed, world, plan file...; files by name, not
    folder), duration, task counts."""
    facts = [(k, os.path.basename(v) if k.endswith("_file") else str(v)) for k, v in trace.meta.items()
             if isinstance(v, (str, int, float)) and k not in ("overrides", "world_source")]
    statuses = {s: sum(r.status == s for r in rows) for s in STATUSES_SHOWN}
    return facts + [("duration", f"{end:.1f} s simulated"),
                    ("tasks", ", ".join(f"{n} {s}" for s, n in statuses.items() if n)),
                    ("events", str(len(trace.events)))]


def tree_html(rows: list[TaskRow]):
    """The task tree as nested HTML lists, from rows in tree order (iteratively: a deep tree is
    no deeper a recursion)."""
    from markupsafe import Markup, escape

    out = ['<ul class="tree">']
    depth = 0
    for k, r in enumerate(rows):
        while depth > r.depth:
            out.append("</ul></li>")
            depth -= 1
        has_children = k + 1 < len(rows) and rows[k + 1].depth > r.depth
        fold = '<button class="fold">▾</button>' if has_children else '<span class="leaf"></span>'
        out.append(f'<li class="task status-{escape(r.status)}" data-task-id="{r.id}"><div class="task-row">{fold}'
                   f'<span class="badge">{escape(r.status)}</span>'
                   + (f'<span class="label" title="{escape(r.goal)}">' if r.label != r.goal else '<span class="label">')
                   + f'{escape(r.label)}</span>'
                   f'<span class="dur">{r.duration:.1f} s</span>'
                   + (f'<span class="src">{escape(r.source)}</span>' if r.source else "")
                   + '<button class="code" title="show the code this task ran">code</button></div>'
                   + (f'<div class="error">{escape(r.error)}</div>' if r.error else ""))
        if has_children:
            out.append('<ul class="children">')
            depth += 1
        else:
            out.append("</li>")
    out.append("</ul></li>" * depth + "</ul>")
    return Markup("".join(out))


def place_caption(p) -> str:
    """One line under an ARPlace: what it is for, the run's choice and what was found again."""
    grasps = " and ".join(f"{name} ({arm} arm)" for name, arm in p.grasps)
    chosen = "?" if p.chosen_p is None else f"{p.chosen_p:.2f}"
    moved = ((p.best[0] - p.chosen[0]) ** 2 + (p.best[1] - p.chosen[1]) ** 2) ** 0.5
    again = "the same cell" if moved < 1e-3 else f"{moved * 100:.1f} cm away (P {p.best_p:.2f})"
    return (f"task {p.task} at {p.time:.1f} s: {grasps}; chosen ({p.chosen[0]:.3f}, {p.chosen[1]:.3f}) "
            f"with P {chosen}; computed again, the best cell is {again}")


def run_page(trace: Trace, spec: "WorldSpec | None", model: "Model | None", title: str,
             trace_file: str | None = None) -> str:
    """The HTML page of one run (`trace_file`: the file the trace was loaded from, if it was)."""
    view = run_view(trace, spec, model, "run", title, trace_file)
    return _render("run.html.j2", title=title, views=[view])


def transform_page(result: "Result", spec: "WorldSpec", model: "Model | None", title: str,
                   explanation: str, diff: str) -> str:
    """The HTML report of a transformation (`result`: the planner's): Plan A and Plan B side by
    side (each on its first seed), the flaws' bindings, the rules and verdicts, the merged
    ARPlaces the planner weighed, the explanation and the diff."""
    from rpl.sexp import to_text
    from rpl.view.places import merged_map

    before, after = result.before.traces[0], result.after.traces[0]
    views = [run_view(before, spec, model, "plan-a", f"Plan A (before), seed {result.before.seeds[0]}"),
             run_view(after, spec, model, "plan-b", f"Plan B (after), seed {result.after.seeds[0]}")]
    steps = [{"verdict": "kept" if s.accepted else "rejected", "rule": s.match.rule.name.name,
              "flaw": s.match.instance.flaw.name.name, "why": s.why,
              "bindings": [(k, to_text(v)) for k, v in s.match.instance.bindings.items()]}
             for s in result.steps]
    merged = []
    the_scene = scene(before, spec)
    for evaluation in result.evaluations:
        found = merged_map(before, spec, model, evaluation.objects, evaluation.arms) \
            if model and evaluation.pick_ups_only else None
        if found is not None:
            merged.append({"caption": evaluation.describe(), "figure": place_figure(found, the_scene)})
    facts = [("seeds", ", ".join(map(str, result.before.seeds))), ("before", result.before.summary()),
             ("after", result.after.summary()), ("rules kept", str(len(result.applied))),
             ("planner", f"{result.wall_time:.1f} s wall")]
    return _render("transform.html.j2", title=title, views=views, steps=steps, explanation=explanation,
                   diff=diff, merged=merged, facts=facts)


def _render(template: str, **context) -> str:
    import jinja2
    import plotly.offline

    env = jinja2.Environment(loader=jinja2.PackageLoader("rpl.view", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]),
                             trim_blocks=True, lstrip_blocks=True)
    env.filters["json"] = script_json
    here = os.path.join(os.path.dirname(__file__), "templates")
    with open(os.path.join(here, "view.js"), encoding="utf-8") as f:
        glue = f.read()
    with open(os.path.join(here, "view.css"), encoding="utf-8") as f:
        style = f.read()
    return env.get_template(template).render(plotly_js=plotly.offline.get_plotlyjs(), glue=glue,
                                             style=style, **context)


def script_json(value: Any):
    """JSON that can stand inside a <script> element."""
    import markupsafe

    text = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return markupsafe.Markup(text.replace("</", "<\\/").replace("<!--", "<\\!--"))


def write_page(path: str | os.PathLike, html: str) -> None:
    """Write a page to `path` all at once (`reasoning.files`); a path that cannot be written is
    an InputError."""
    from reasoning.files import atomic_write

    try:
        with atomic_write(path) as f:
            f.write(html)
    except OSError as e:
        raise InputError(f"cannot write the page: {e.strerror or e}", Span(os.fspath(path), 1, 1)) from None


def world_of(trace: Trace, trace_path: str | os.PathLike | None = None) -> "WorldSpec | None":
    """The world a trace was run in (`rpl.runs.recorded_world`: the trace keeps its source and
    overrides); None if the trace names none or it cannot be read."""
    from rpl.runs import recorded_world

    try:
        return recorded_world(trace.meta, trace_path)
    except (InputError, ValueError):
        return None
