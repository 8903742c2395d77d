"""Robot files: `(def-robot NAME :key value...)` in s-expressions, read into a `Robot`.

    (def-robot two-panda
      :base (:drive holonomic :height 0.5)
      :radius 0.3
      :arm (left :urdf (pybullet-data "franka_panda/panda.urdf")
                 :mount (0.12 0.2 0.5)
                 :chain (panda_link0 panda_link7)
                 :gripper (:joints (panda_finger_joint1 panda_finger_joint2) :open 0.04)
                 :tool-frame panda_grasptarget
                 :idle (0.0 -1.76 0.0 -3.0 0.0 1.4 0.785)
                 :carry (0.30 0.28 1.05))
      :camera (:position (0.0 0.0 1.4) :fov (58 45)))

`:arm` repeats, once per arm. A `:urdf` is a string (relative to the robot file) or
`(pybullet-data "PATH")`; links and joints are named as in the URDF, by symbols (which the reader
folds to lower case) or strings. The values and errors follow world files
(`projection.worldfile`): one line `file:line:col: message` naming the clause; `load_robot`
also checks the names against the URDFs in pybullet. docs/robots.md describes every key.
"""

from __future__ import annotations

import functools
import os
from typing import Any, Callable, Sequence

from projection.robots import (DEFAULT_ROBOT, PYBULLET_DATA, ROBOTS_DIR, Arm, Base, Camera, Gripper,
                               Robot, RobotError, check_robot, pybullet_data_path, shipped_names)
from projection.clauses import name as _name, number as _number, numbers as _numbers
from rpl.sexp import NIL, InputError, Keyword, List, Span, Symbol, Term, read_file, to_text

DEF_ROBOT, USE_ROBOT = Symbol("def-robot"), Symbol("use-robot")
TOP_LEVEL_FORMS = {"def-robot": "robot", "use-robot": "robot reference"}
"""The top-level forms robot files hold, and the reference a world file makes to one."""

DRIVES = ("holonomic",)
"""The base drives the projection moves (kinematically, to any planar pose)."""


def _link(v: Term) -> str | None:
    if isinstance(v, Symbol):
        return v.name
    return v if isinstance(v, str) and v else None


def _links(v: Term) -> tuple[str, ...] | None:
    if not (isinstance(v, List) and v.is_proper and v is not NIL):
        return None
    names = tuple(_link(x) for x in v)
    return None if None in names else names


def _pair(v: Term) -> tuple[str, str] | None:
    names = _links(v)
    return names if names is not None and len(names) == 2 else None


def _arm_link(v: Term) -> tuple[str, str] | None:
    return _pair(v)


def _urdf(v: Term) -> tuple[str, str] | None:
    if isinstance(v, str) and v:
        return ("file", v)
    if (isinstance(v, List) and v.is_proper and len(v) == 2 and v[0] == Symbol(PYBULLET_DATA)
            and isinstance(v[1], str) and v[1]):
        return (PYBULLET_DATA, v[1])
    return None


def _joints(v: Term) -> tuple[float, ...] | None:
    if isinstance(v, List) and v.is_proper and v is not NIL and all(_number(x) is not None for x in v):
        return tuple(float(x) for x in v)
    return None


_link.__doc__, _links.__doc__, _pair.__doc__ = ("a link or joint name", "a list of names",
                                                "a list of two link names (BASE-LINK TIP-LINK)")
_arm_link.__doc__ = "a list of an arm's name and a link of its URDF (ARM LINK)"
_urdf.__doc__ = 'a path string or (pybullet-data "PATH")'
_joints.__doc__ = "a list of joint values"

Parsers = dict[str, Callable[[Term], Any]]

GRIPPER: Parsers = {"joints": _links, "open": _number, "friction": _number}
BASE: Parsers = {"drive": _name, "height": _number}
CAMERA: Parsers = {"position": _numbers(3), "fov": _numbers(2), "pan": _numbers(2),
                   "tilt": _numbers(2), "speed": _number, "link": _arm_link}
ARM: Parsers = {"urdf": _urdf, "mount": _numbers(3), "chain": _pair, "gripper": lambda v: v,
                "tool-frame": _link, "idle": _joints, "carry": _numbers(3), "ready": _joints}
ROBOT: Parsers = {"base": lambda v: v, "radius": _number, "arm": lambda v: v, "camera": lambda v: v}
REQUIRED = {"robot": ("base", "radius", "arm", "camera"), "base": ("height",),
            "arm": tuple(k for k in ARM if k != "ready"), "gripper": ("joints", "open"), "camera": ("fov",)}
"""The keys each clause must have (a robot's :arm at least once)."""


def keywords(form: List, start: int, label: str, parsers: Parsers, repeated: tuple[str, ...] = (),
             span: Span | None = None) -> tuple[dict[str, Any], dict[str, Span | None]]:
    """The `:key value` pairs of `form` from item `start` on, each checked by its parser (keys in
    `repeated` may repeat and collect lists), with where each value was written."""
    values: dict[str, Any] = {}
    spans: dict[str, Span | None] = {}
    items = list(range(start, len(form)))
    if len(items) % 2:
        raise InputError(f"{label}: every :key needs a value", form.span_at(items[-1]))
    for i in items[::2]:
        key, value, at = form[i], form[i + 1], form.span_at(i + 1)
        if not isinstance(key, Keyword):
            raise InputError(f"{label}: expected a :key, found {to_text(key)}", form.span_at(i))
        if key.name not in parsers:
            raise InputError(f"unknown key :{key.name} for {label} "
                             f"(keys: {', '.join(':' + k for k in parsers)})", form.span_at(i))
        parsed = parsers[key.name](value)
        if parsed is None:
            raise InputError(f"{label}: :{key.name} must be {parsers[key.name].__doc__}, "
                             f"not {to_text(value)}", at)
        if key.name in repeated:
            values.setdefault(key.name, []).append((parsed, at))
        elif key.name in values:
            raise InputError(f"{label}: :{key.name} is given twice", form.span_at(i))
        else:
            values[key.name], spans[key.name] = parsed, at
    missing = [k for k in REQUIRED.get(label.split()[0], ()) if k not in values]
    if missing:
        raise InputError(f"{label} needs :{missing[0]}", span or form.span)
    return values, spans


def _sub(value: Term, at: Span | None, label: str, parsers: Parsers):
    if not (isinstance(value, List) and value.is_proper):
        raise InputError(f"{label} must be a list (:key value...), not {to_text(value)}", at)
    return keywords(value, 0, label, parsers, span=at)


def parse_robot(form: List, directory: str = ".") -> tuple[Robot, dict[str, Span | None]]:
    """The Robot of a `(def-robot NAME :key value...)` form (URDF paths relative to
    `directory`), and where each clause (`arm left :chain`, `camera`, ...) was written."""
    if len(form) < 2 or not isinstance(form[1], Symbol):
        raise InputError("def-robot needs a name: (def-robot NAME :key value...)", form.span_at(1))
    name = form[1].name
    v, spans = keywords(form, 2, f"robot {name}", ROBOT, repeated=("arm",), span=form.span)
    base_v, _ = _sub(v["base"], spans["base"], "base", BASE)
    drive = base_v.get("drive", "holonomic")
    if drive not in DRIVES:
        raise InputError(f"base: :drive must be one of {', '.join(DRIVES)}, not {drive}", spans["base"])
    base = Base(drive, base_v["height"])
    cam_v, _ = _sub(v["camera"], spans["camera"], "camera", CAMERA)
    if "position" not in cam_v and "link" not in cam_v:
        raise InputError("camera needs :position (in the base frame) or :link (ARM LINK)", spans["camera"])
    cam_v.setdefault("position", (0.0, 0.0, 0.0))
    camera = Camera(**cam_v)
    clause_spans: dict[str, Span | None] = {"base": spans["base"], "camera": spans["camera"],
                                            "radius": spans["radius"]}
    arms: list[Arm] = []
    for arm_form, at in v["arm"]:
        arm, arm_spans = _arm(arm_form, at, directory)
        if any(a.name == arm.name for a in arms):
            raise InputError(f"arm {arm.name} is given twice", at)
        arms.append(arm)
        clause_spans.update(arm_spans)
    if not 0 < v["radius"] <= 5.0:
        raise InputError(f"robot {name}: :radius {v['radius']:g} m is outside 0-5 m", spans["radius"])
    return Robot(name, base, tuple(arms), camera, v["radius"]), clause_spans


def _arm(form: Term, at: Span | None, directory: str) -> tuple[Arm, dict[str, Span | None]]:
    if not (isinstance(form, List) and form.is_proper and form is not NIL and isinstance(form[0], Symbol)):
        raise InputError(f"an :arm is (NAME :key value...), not {to_text(form)}", at)
    name = form[0].name
    label = f"arm {name}"
    v, spans = keywords(form, 1, label, ARM, span=form.span)
    gripper_v, _ = _sub(v["gripper"], spans["gripper"], f"gripper of arm {name}", GRIPPER)
    source, path = v["urdf"]
    urdf = pybullet_data_path(path) if source == PYBULLET_DATA else os.path.join(directory, path)
    arm = Arm(name, urdf, v["mount"], v["chain"], Gripper(**gripper_v), v["tool-frame"], v["idle"],
              v["carry"], v.get("ready", ()))
    return arm, {f"{label} :{k}": s for k, s in spans.items()} | {label: form.span}


def robot_forms(forms: List) -> list[int]:
    """Indexes of the def-robot forms among `forms`."""
    return [i for i, f in enumerate(forms) if isinstance(f, List) and f is not NIL and f[0] is DEF_ROBOT]


def load_robot(path: str | os.PathLike, check: bool = True) -> Robot:
    """The Robot of the one def-robot in the file at `path`; with `check`, its names are checked
    against its URDFs in pybullet (a mismatch is an InputError at the clause)."""
    forms = read_file(path)
    found = robot_forms(forms)
    if len(found) != 1:
        raise InputError(f"{os.fspath(path)}: expected one def-robot, found {len(found)}")
    return robot_from_form(forms[found[0]], check)


def robot_from_form(form: List, check: bool = True) -> Robot:
    """The Robot of one def-robot form (URDF paths relative to the file it is in), checked
    against its URDFs with `check`."""
    directory = os.path.dirname(form.span.file) if form.span else "."
    robot, spans = parse_robot(form, directory)
    if check:
        try:
            check_robot(robot)
        except RobotError as e:
            raise InputError(str(e), spans.get(e.clause) or spans.get(e.clause.rsplit(" :", 1)[0])
                             or form.span) from None
    return robot


def used_robot(form: List, span: Span | None) -> Robot:
    """The robot of the file a `(use-robot "PATH")` form names (relative to the file it is in),
    checked against its URDFs."""
    if len(form) != 2 or not isinstance(form[1], str):
        raise InputError('use-robot takes the path of a robot file: (use-robot "robots/my-robot.rpl")', span)
    path = os.path.join(os.path.dirname(form.span.file) if form.span else ".", form[1])
    if not os.path.isfile(path):
        why = "is a directory" if os.path.isdir(path) else "not found"
        raise InputError(f"robot file {form[1]} {why} (looked for {path})", form.span_at(1))
    return load_robot(path)


def robot_forms_of(forms: List) -> list[int]:
    """Indexes of the def-robot and use-robot forms among `forms`."""
    return [i for i, f in enumerate(forms)
            if isinstance(f, List) and f is not NIL and f[0] in (DEF_ROBOT, USE_ROBOT)]


def _robot_of(forms: List, i: int) -> Robot:
    form = forms[i]
    return robot_from_form(form) if form[0] is DEF_ROBOT else used_robot(form, forms.span_at(i))


def file_robots(forms: List, worlds: bool = True) -> dict[str, Robot]:
    """The robots a file defines (def-robot) or uses (use-robot), by name, checked against their
    URDFs; a name that two of them share is an error, and so is, in a world file (`worlds`), a
    shipped robot's name."""
    robots: dict[str, Robot] = {}
    for i in robot_forms_of(forms):
        robot = _robot_of(forms, i)
        why = name_problem(robot.name, robots, worlds)
        if why:
            raise InputError(why, forms[i].span_at(1))
        robots[robot.name] = robot
    return robots


def name_problem(name: str, robots: Sequence[str], worlds: bool = True) -> str:
    """Why a robot called `name` cannot join `robots` (the names a file already has) in a
    world file (`worlds`) or any file; "" if it can."""
    if worlds and name in shipped_names():
        return f"def-robot {name}: a shipped robot has this name; give yours another"
    if name in robots:
        return f"robot {name} is defined twice"
    return ""


def check_files(files: Sequence[List]) -> list[InputError]:
    """Errors in the def-robot and use-robot forms of `files` (each the forms of one file),
    names checked against the URDFs, and a name given twice in one file."""
    errors: list[InputError] = []
    for forms in files:
        names: list[str] = []
        for i in robot_forms_of(forms):
            try:
                robot = _robot_of(forms, i)
                why = name_problem(robot.name, names, worlds=False)
                if why:
                    raise InputError(why, forms[i].span_at(1))
                names.append(robot.name)
            except InputError as e:
                errors.append(e if e.span else InputError(e.message, forms.span_at(i)))
    return errors


@functools.cache
def shipped_robot(name: str = DEFAULT_ROBOT) -> Robot:
    """The shipped description called `name` (read once per process; tests check them against
    their URDFs)."""
    if name not in shipped_names():
        raise InputError(f"unknown robot {name} (known: {', '.join(shipped_names())})")
    return load_robot(os.path.join(ROBOTS_DIR, f"{name}.rpl"), check=False)
