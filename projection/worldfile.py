"""World files: `(def-world NAME CLAUSE...)` in s-expressions, read into a `WorldSpec`.

    (def-world kitchen
      (table table-1 :x 0.0 :y 0.0 :size (1.2 0.8) :height 0.75)
      (table counter :shape l :x 3.0 :y -2.0 :length-x 2.0 :length-y 1.6 :depth 0.7)
      (wall north :from (-3.0 2.5) :to (4.0 2.5) :thickness 0.1 :height 2.0)
      (object cup-1 :type cup :on table-1 :x -0.45 :y 0.1 :yaw 0.0 :mass 0.25)
      (robot :model two-panda :x -1.6 :y 0.0 :yaw 0.0)
      (noise :loc-std (0.01 0.01 0.01) :pos-std 0.005 :yaw-std 0.03))

Poses are in the world frame (metres, radians). A plan file names its default world with
`(use-world "PATH")`, relative to the plan file. Overrides `NAME.KEY=VALUE` (e.g.
`cup-2.y=0.35`, `robot.yaw=1.57`, `robot.model=two-panda`, `noise.pos-std=0`) change a clause before the world is built.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

from projection.clauses import name as _name, number as _number, numbers as _numbers
from projection.robotfile import file_robots
from projection.robots import shipped_names
from rpl.sexp import NIL, InputError, Keyword, List, Span, Symbol, Term, read, read_all, read_file, to_text

if TYPE_CHECKING:
    from projection.robots import Robot

DEF_WORLD, USE_WORLD = Symbol("def-world"), Symbol("use-world")
TOP_LEVEL_FORMS = {"def-world": "world", "use-world": "world reference"}
"""The top-level forms world files (and plan files naming their world) hold."""


def _rects(v: Term):
    if not isinstance(v, List) or not v.is_proper:
        return None
    rects = [_numbers(4)(r) for r in v]
    return None if any(r is None for r in rects) else tuple(rects)


def _model(v: Term) -> str | None:
    return v.name if isinstance(v, Symbol) else None


_rects.__doc__ = "a list of (cx cy sx sy)"
_model.__doc__ = "the name of a robot"

KEYS: dict[str, dict[str, Callable[[Term], Any]]] = {
    "table": {"x": _number, "y": _number, "yaw": _number, "size": _numbers(2), "height": _number,
              "shape": _name, "length-x": _number, "length-y": _number, "depth": _number,
              "extra-rects": _rects},
    "wall": {"from": _numbers(2), "to": _numbers(2), "thickness": _number, "height": _number},
    "object": {"type": _name, "on": _name, "x": _number, "y": _number, "yaw": _number,
               "mass": _number},
    "robot": {"x": _number, "y": _number, "yaw": _number, "model": _model},
    "noise": {"loc-std": _numbers(3), "pos-std": _number, "pos-std-per-m": _number,
              "yaw-std": _number, "yaw-std-per-m": _number, "max-range": _number},
}
NAMED = ("table", "wall", "object")
REQUIRED = {"table": ("x", "y"), "wall": ("from", "to"), "object": ("on", "x", "y")}


@dataclass
class Clause:
    """One clause of a def-world: its kind, name, keyword values and where each was written."""

    kind: str
    name: str
    values: dict[str, Any]
    spans: dict[str, Span | None]
    span: Span | None

    @property
    def label(self) -> str:
        """How messages name the clause: `object cup-1`, `robot`."""
        return self.kind if self.name == self.kind else f"{self.kind} {self.name}"


def parse_world(form: List) -> tuple[str, list[Clause]]:
    """The name and clauses of a `(def-world NAME CLAUSE...)` form."""
    if len(form) < 2 or not isinstance(form[1], Symbol):
        raise InputError("def-world needs a name: (def-world NAME CLAUSE...)", form.span_at(1))
    clauses = [parse_clause(form[i], form.span_at(i)) for i in range(2, len(form))]
    seen: dict[str, Clause] = {}
    for c in clauses:
        if c.name in seen:
            raise InputError(f"{c.name} is already defined at {seen[c.name].span}", c.span)
        seen[c.name] = c
    if not any(c.kind == "table" for c in clauses):
        raise InputError(f"world {form[1].name} has no table", form.span)
    return form[1].name, clauses


def parse_clause(form: Term, span: Span | None) -> Clause:
    """A `(table NAME :key value...)`, `(object ...)`, `(robot ...)` or `(noise ...)` clause."""
    if not (isinstance(form, List) and form is not NIL and isinstance(form[0], Symbol)
            and form[0].name in KEYS):
        raise InputError("expected a world clause (table, wall, object, robot or noise), "
                         f"found {to_text(form)}", span)
    kind, start = form[0].name, 1
    name = kind
    if kind in NAMED:
        if len(form) < 2 or not isinstance(form[1], Symbol):
            raise InputError(f"{kind} needs a name: ({kind} NAME :key value...)", form.span)
        name, start = form[1].name, 2
    clause = Clause(kind, name, {}, {}, form.span)
    items = list(range(start, len(form)))
    if len(items) % 2:
        raise InputError(f"{clause.label}: every :key needs a value", form.span_at(items[-1]))
    for i in items[::2]:
        key = form[i]
        if not isinstance(key, Keyword):
            raise InputError(f"{clause.label}: expected a :key, found {to_text(key)}", form.span_at(i))
        set_value(clause, key.name, form[i + 1], form.span_at(i + 1), form.span_at(i))
    return clause


def set_value(clause: Clause, key: str, value: Term, span: Span | None,
              key_span: Span | None = None) -> None:
    """Set `key` of `clause` to `value`, checking that the key exists and the value fits it."""
    parsers = KEYS[clause.kind]
    if key not in parsers:
        raise InputError(f"unknown key :{key} for {clause.label} "
                         f"(keys: {', '.join(':' + k for k in parsers)})", key_span or span)
    parsed = parsers[key](value)
    if parsed is None:
        raise InputError(f"{clause.label}: :{key} must be {parsers[key].__doc__}, "
                         f"not {to_text(value)}", span)
    clause.values[key], clause.spans[key] = parsed, span


def apply_override(clauses: list[Clause], text: str) -> None:
    """Apply one `NAME.KEY=VALUE` override to the clauses."""
    m = re.fullmatch(r"\s*([^.=\s]+)\.([^=\s]+)\s*=(.*)", text, re.S)
    if not m:
        raise InputError(f"--set {text}: expected NAME.KEY=VALUE, such as cup-2.y=0.35")
    name, key, value_text = m.group(1).lower(), m.group(2).lower(), m.group(3)
    target = next((c for c in clauses if c.name == name), None)
    if target is None and name in ("robot", "noise"):
        target = Clause(name, name, {}, {}, None)
        clauses.append(target)
    if target is None:
        known = ", ".join(c.name for c in clauses if c.kind in NAMED)
        raise InputError(f"--set {text}: no table, wall or object named {name} (known: {known}, robot, noise)")
    try:
        value = read(value_text, "--set")
    except InputError as e:
        raise InputError(f"--set {text}: bad value: {e.message}") from None
    try:
        set_value(target, key, value, None)
    except InputError as e:
        raise InputError(f"--set {text}: {e.message}") from None


def build_spec(name: str, clauses: list[Clause], span: Span | None = None,
               robots: Mapping[str, "Robot"] | None = None):
    """The validated WorldSpec of parsed clauses, its robot a shipped one or one of `robots`
    (those its file defines or uses, by name); a failed check points at the clause."""
    from projection.specs import NoiseSpec, ObjectSpec, RobotSpec, SpecError, TableSpec, WallSpec, WorldSpec

    tables, walls, objects, robot, noise = [], [], [], RobotSpec(), NoiseSpec()
    for c in clauses:
        missing = [k for k in REQUIRED.get(c.kind, ()) if k not in c.values]
        if missing:
            raise InputError(f"{c.label} needs :{missing[0]}", c.span)
        v = {k.replace("-", "_"): val for k, val in c.values.items()}
        if c.kind == "table":
            tables.append(_table(TableSpec, c, v))
        elif c.kind == "wall":
            (x0, y0), (x1, y1) = v.pop("from"), v.pop("to")
            walls.append(WallSpec(c.name, x0, y0, x1, y1, **v))
        elif c.kind == "object":
            objects.append(ObjectSpec(c.name, v.pop("on"), **v))
        elif c.kind == "robot":
            robot = RobotSpec(**v, description=_described_robot(c, robots or {}))
        else:
            noise = NoiseSpec(**{**NoiseSpec().__dict__, **v})
    spec = WorldSpec(name, tuple(tables), tuple(objects), robot, noise, tuple(walls))
    try:
        spec.validate()
    except SpecError as e:
        subject = next((c.span for c in clauses if c.name == e.subject), None)
        raise InputError(str(e), subject or span) from None
    return spec


def _described_robot(c: Clause, robots: Mapping[str, "Robot"]) -> "Robot | None":
    """The description a robot clause's :model names if its file defines or uses it (None: a
    shipped robot)."""
    model = c.values.get("model")
    if model is None or model in shipped_names() and model not in robots:
        return None
    if model not in robots:
        known = ", ".join([*shipped_names(), *robots])
        at = c.spans.get("model")
        where = "" if at is not None else f"--set robot.model={model}: "  # an override has no span
        raise InputError(f"{where}robot: :model {model} is neither a shipped robot nor one this file "
                         f"defines or uses (known: {known})", at)
    return robots[model]


def _table(TableSpec, c: Clause, v: dict):
    shape = v.pop("shape", "rect")
    if shape == "l":
        if "size" in v or "extra_rects" in v:
            raise InputError(f"table {c.name}: an L-shaped table takes :length-x :length-y :depth, "
                             "not :size or :extra-rects", c.span)
        return TableSpec.l_shaped(c.name, **v)
    if shape != "rect":
        raise InputError(f"table {c.name}: :shape must be rect or l, not {shape}", c.spans.get("shape"))
    stray = [k for k in ("length_x", "length_y", "depth") if k in v]
    if stray:
        raise InputError(f"table {c.name}: :{stray[0].replace('_', '-')} needs :shape l", c.span)
    v["extra_rects"] = v.pop("extra_rects", ())
    return TableSpec(c.name, **v)


def world_forms(forms: List) -> list[int]:
    """Indexes of the def-world forms among `forms`."""
    return [i for i, f in enumerate(forms) if isinstance(f, List) and f is not NIL and f[0] is DEF_WORLD]


def load_world(path: str | os.PathLike, overrides: Sequence[str] = ()):
    """The WorldSpec of the one def-world in the file at `path`, with overrides applied."""
    return _one_world(read_file(path), os.fspath(path), overrides)


def world_from_source(text: str, file: str, overrides: Sequence[str] = ()):
    """The WorldSpec of the one def-world in `text`, the source of the world file `file` (as a
    trace keeps it; messages point into `file`), with overrides applied."""
    return _one_world(read_all(text, file), file, overrides)


def _one_world(forms: List, file: str, overrides: Sequence[str]):
    found = world_forms(forms)
    if len(found) != 1:
        raise InputError(f"{file}: expected one def-world, found {len(found)}")
    return world_from_form(forms[found[0]], overrides, file_robots(forms))


def world_from_form(form: List, overrides: Sequence[str] = (),
                    robots: Mapping[str, "Robot"] | None = None):
    """The WorldSpec of one def-world form, with overrides applied; its robot may be one of
    `robots` (those its file defines or uses, by name)."""
    name, clauses = parse_world(form)
    for text in overrides:
        apply_override(clauses, text)
    return build_spec(name, clauses, form.span, robots)


def used_world(forms: List) -> str | None:
    """The path a plan file's `(use-world "PATH")` names, relative to that file, if any."""
    for i, f in enumerate(forms):
        if isinstance(f, List) and f is not NIL and f[0] is USE_WORLD:
            check_use_world(f, forms.span_at(i))
            return world_file_path(f)
    return None


def world_file_path(form: List) -> str:
    """The file a checked `(use-world "PATH")` names, relative to the file the form is in."""
    return os.path.join(os.path.dirname(form.span.file) if form.span else ".", form[1])


def check_use_world(form: List, span: Span | None) -> None:
    """Raise unless `form` is `(use-world "PATH")`."""
    if len(form) != 2 or not isinstance(form[1], str):
        raise InputError('use-world takes the path of a world file: (use-world "worlds/kitchen.rpl")', span)


def _checked_robots(forms: List) -> dict[str, "Robot"] | None:
    """The file's robots for checking its world; None if one of them is wrong in itself or two
    share a name (`robotfile.check_files` reports those, and the world is not checked against
    them). A shipped robot's name is the world file's error, raised here."""
    try:
        file_robots(forms, worlds=False)
    except InputError:
        return None
    return file_robots(forms)


def check_files(files: Sequence[List]) -> list[InputError]:
    """Errors in the def-world and use-world forms of `files` (each the forms of one file)."""
    errors: list[InputError] = []
    for forms in files:
        worlds = 0
        for i, form in enumerate(forms):
            if not isinstance(form, List) or form is NIL or form[0] not in (DEF_WORLD, USE_WORLD):
                continue
            try:
                if form[0] is DEF_WORLD:
                    worlds += 1
                    if worlds == 2:  # load_world reads a file of one world
                        raise InputError("a world file holds one def-world; this is the second",
                                         forms.span_at(i))
                    robots = _checked_robots(forms)
                    if robots is not None:
                        world_from_form(form, robots=robots)
                else:
                    check_use_world(form, forms.span_at(i))
                    path = world_file_path(form)
                    if not os.path.isfile(path):
                        why = "is a directory" if os.path.isdir(path) else "not found"
                        raise InputError(f"world file {form[1]} {why} (looked for {path})",
                                         form.span_at(1))
            except InputError as e:
                errors.append(e if e.span else InputError(e.message, forms.span_at(i)))
    return errors
