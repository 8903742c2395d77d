"""The map a page draws: the world's tables and walls, and what the trace says about poses:
the robot's true and believed path, the objects' true poses and their perceived beliefs with
uncertainty ellipses, and the places the robot was sent to stand."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from reasoning.trace import Trace
from rpl.sexp import List, Symbol, to_text

if TYPE_CHECKING:
    from projection.specs import TableSpec, WorldSpec

ELLIPSE_SIGMAS = 2.0
"""The belief ellipses are drawn at this many standard deviations."""


@dataclass(frozen=True)
class Path:
    """Timed planar poses: times, xs, ys, yaws (parallel lists)."""

    t: list[float]
    x: list[float]
    y: list[float]
    yaw: list[float]


@dataclass(frozen=True)
class Belief:
    """One perception of an object: when, its mean (x, y, yaw) and its ellipse outline."""

    name: str
    time: float
    mean: tuple[float, float, float]
    outline: tuple[list[float], list[float]]


@dataclass(frozen=True)
class Stand:
    """A place the robot was sent to stand: the task whose location it resolves, pose, P, how."""

    task: int
    time: float
    pose: tuple[float, float, float]
    p: float | None
    strategy: str
    redirected: bool = False


@dataclass(frozen=True)
class Scene:
    """Everything the map shows."""

    outlines: list[tuple[str, str, list[float], list[float]]]
    """(kind, name, xs, ys): a closed outline per table rectangle and wall."""
    robot: Path
    believed_robot: Path
    objects: dict[str, Path]
    beliefs: list[Belief]
    stands: list[Stand]


def scene(trace: Trace, spec: "WorldSpec | None") -> Scene:
    """The map of a trace in its world (`spec` None: the trace's poses alone)."""
    outlines = []
    if spec is not None:
        outlines += [("table", t.name, *xy) for t in spec.tables for xy in table_outlines(t)]
        outlines += [("wall", w.name, *xy) for w in spec.walls for xy in table_outlines(w.box())]
    objects = {}
    for key, changes in trace.values.items():
        if len(key) == 2 and key[0] is Symbol("loc") and key[1] is not Symbol("robot"):
            objects[key[1].name] = _path(changes, yaw_index=4)
    return Scene(outlines, _path(trace.values.get(List((Symbol("loc"), Symbol("robot"))), [])),
                 _path(trace.values.get(List((Symbol("believed-loc"), Symbol("robot"))), [])),
                 objects, beliefs(trace), stands(trace))


def table_outlines(table: "TableSpec") -> list[tuple[list[float], list[float]]]:
    """The closed outline of each rectangle of a table (or a wall's box), in the world frame."""
    c, s = math.cos(table.yaw), math.sin(table.yaw)
    out = []
    for cx, cy, w, h in table.rects():
        corners = [(cx - w / 2, cy - h / 2), (cx + w / 2, cy - h / 2), (cx + w / 2, cy + h / 2),
                   (cx - w / 2, cy + h / 2), (cx - w / 2, cy - h / 2)]
        out.append(([table.x + c * x - s * y for x, y in corners], [table.y + s * x + c * y for x, y in corners]))
    return out


def _path(changes, yaw_index: int = 3) -> Path:
    t, x, y, yaw = [], [], [], []
    for time, value in changes:
        if isinstance(value, List) and len(value) > yaw_index and all(isinstance(v, (int, float)) for v in value[1:]):
            t.append(time)
            x.append(float(value[1]))
            y.append(float(value[2]))
            yaw.append(float(value[yaw_index]))
    return Path(t, x, y, yaw)


def beliefs(trace: Trace) -> list[Belief]:
    """Every `(object-perceived OBJ (pose X Y YAW) COV)` of the trace, with its ellipse."""
    out = []
    for event in trace.events:
        term = event.term
        if not (isinstance(term, List) and len(term) == 4 and term[0] is Symbol("object-perceived")):
            continue
        _, name, pose, cov = term
        mean = tuple(float(v) for v in pose[1:4])
        xy = ((float(cov[0][0]), float(cov[0][1])), (float(cov[1][0]), float(cov[1][1])))
        out.append(Belief(name.name, event.time, mean, ellipse(mean[:2], xy)))  # type: ignore[arg-type]
    return out


def ellipse(centre: tuple[float, float], cov: tuple[tuple[float, float], tuple[float, float]],
            sigmas: float = ELLIPSE_SIGMAS, points: int = 33) -> tuple[list[float], list[float]]:
    """The outline of the `sigmas` ellipse of a 2-D covariance around `centre`."""
    (a, b), (_, d) = cov
    half_trace, det = (a + d) / 2, a * d - b * b
    root = math.sqrt(max(half_trace ** 2 - det, 0.0))
    l1, l2 = max(half_trace + root, 0.0), max(half_trace - root, 0.0)
    angle = 0.5 * math.atan2(2 * b, a - d)
    r1, r2 = sigmas * math.sqrt(l1), sigmas * math.sqrt(l2)
    c, s = math.cos(angle), math.sin(angle)
    xs, ys = [], []
    for k in range(points):
        u = 2 * math.pi * k / (points - 1)
        ex, ey = r1 * math.cos(u), r2 * math.sin(u)
        xs.append(centre[0] + c * ex - s * ey)
        ys.append(centre[1] + s * ex + c * ey)
    return xs, ys


def stands(trace: Trace) -> list[Stand]:
    """The places of `(location-resolved TASK POSE P STRATEGY)` and the new places of
    `(location-redirected TASK FROM TO P)`."""
    out = []
    for event in trace.events:
        term = event.term
        if not isinstance(term, List) or not term:
            continue
        if term[0] is Symbol("location-resolved") and len(term) == 5:
            out.append(Stand(term[1], event.time, _pose(term[2]), _number(term[3]), to_name(term[4])))
        elif term[0] is Symbol("location-redirected") and len(term) == 5:
            out.append(Stand(term[1], event.time, _pose(term[3]), _number(term[4]), "redirected", True))
    return [s for s in out if s.pose is not None]


def _pose(term) -> tuple[float, float, float] | None:
    if isinstance(term, List) and len(term) == 4 and all(isinstance(v, (int, float)) for v in term[1:]):
        return (float(term[1]), float(term[2]), float(term[3]))
    return None


def _number(term) -> float | None:
    return float(term) if isinstance(term, (int, float)) and not isinstance(term, bool) else None


def to_name(term) -> str:
    """A symbol's name, else the term's text."""
    return term.name if isinstance(term, Symbol) else to_text(term)
