"""Learn the ARPlace model: acquire labelled grasp and put-down trials in the projection, learn
the Generalized Success Model from them, save it, and print the learning report.

`--actions` says which models a run learns: pick-ups (`--poses`, `--grid`, `--dx-obj`,
`--dpsi-obj`: object poses and bases) and put-downs (`--pd-poses`, `--pd-grid`, `--pd-dx-obj`,
`--pd-dpsi-obj`: target poses and bases), the latter for each arm with the other hand free and
holding a mug (`--other-hand`). One run with the defaults makes the whole model file; with
`--base-model M.npz` the models the run does not learn are taken from that file (its pick-up
models and their grasp tolerances, say, beside newly learned put-downs), each with its own data
hash and report.

The models are learned at the trial table's height; height trials (`--height-stands`,
`--height-trials`, `--heights`) run the same stands at tables of other heights, for a height
term per action that carries the places to every table a world file allows. `--world W` makes
a model for one world: its robot, tolerance trials whose errors reach its close-range look's,
height trials over its tables' heights (`for_world`).

Trials go to an SQLite file as they finish (`--db`), the grasp-tolerance and height trials beside
it (DATA.sqlite.tolerance-ARM.npz, DATA.sqlite.heights-ACTION.npz): a second run resumes and runs only what is
missing, so an interrupted acquisition loses nothing that had finished. Trials run on local
processes (`--workers`) or on a dask.distributed cluster (`--scheduler tcp://HOST:PORT`). The
report gives, per arm, the trial counts (run against pre-filtered), the SVMs' accuracy on
held-out trials (counting the cells the capability map labelled without a trial, and on the
executed trials only), the energy of each deformation mode and the R² of the regression per mode,
next to the paper's numbers (94 %, 96 % in 2 modes, R² 0.99 / 0.96).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shlex
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rpl.cli import EXIT_FAILED, EXIT_OK, RunFailed, say
from rpl.cli.arguments import (MAX_WORKERS, check_outputs, described_robot, integer, output_file,
                               robot_or_file, span)

if TYPE_CHECKING:
    from arplace.acquisition.acquire import AcquisitionReport
    from arplace.acquisition.cells import TrialConditions

DEFAULT_DB = "acquisition.sqlite"
DEFAULT_MODEL = "arplace-model.npz"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl learn`."""
    parser.add_argument("--arm", default="both", metavar="ARM",
                        help="which arm of the robot to learn (default both: every arm it has)")
    from projection.robots import DEFAULT_ROBOT

    parser.add_argument("--robot", type=robot_or_file, metavar="NAME|FILE",
                        help=f"the robot the trials run, named in the model file: a shipped one "
                             f"(default {DEFAULT_ROBOT}; `rpl robots` lists them) or a file with "
                             "one def-robot (a robot file, or a world file that defines one)")
    parser.add_argument("--world", metavar="W",
                        help="learn a model made for this world file: its robot, tolerance trials "
                             "whose estimate errors reach those of its close-range look, height "
                             "trials over its tables' heights (instead of --robot and --heights)")
    parser.add_argument("--poses", type=size(MAX_POSES, "object poses"), default="4x4", metavar="NxM",
                        help=f"object poses: Δx_obj x Δψ_obj values, each 1 to {MAX_POSES} (default 4x4)")
    parser.add_argument("--grid", type=size(MAX_GRID, "base grid"), default="11x17", metavar="NxM",
                        help=f"base positions: Δx_rob x Δy_rob values, each 1 to {MAX_GRID} (default 11x17)")
    parser.add_argument("--dx-obj", type=span, default=(0.10, 0.60), metavar="FROM:TO",
                        help="range of the objects' distance from the edge, m (default 0.1:0.6)")
    parser.add_argument("--dpsi-obj", type=span, default=(-1.5, 1.5), metavar="FROM:TO",
                        help="range of the handle directions, rad (default -1.5:1.5)")
    parser.add_argument("--actions", type=actions, default=ACTIONS, metavar="A,B",
                        help="which models to learn: pick-up, put-down or both, comma-separated "
                             "(default pick-up,put-down); none: only the height term of the "
                             "--base-model's models")
    parser.add_argument("--other-hand", choices=("free", "holding", "both"), default="both",
                        help="put-down models with the other hand free, holding a mug, or both (default)")
    parser.add_argument("--pd-poses", type=size(MAX_POSES, "target poses"), default=PD_POSES, metavar="NxM",
                        help=f"put-down target poses: Δx_obj x Δψ_obj values, each 1 to {MAX_POSES} "
                             f"(default {PD_POSES})")
    parser.add_argument("--pd-grid", type=size(MAX_GRID, "put-down base grid"), default=PD_GRID,
                        metavar="NxM", help=f"put-down base positions: Δx_rob x Δy_rob values, each 1 "
                                            f"to {MAX_GRID} (default {PD_GRID})")
    parser.add_argument("--pd-dx-obj", type=span, default=(0.10, 0.60), metavar="FROM:TO",
                        help="range of the targets' distance from the edge, m (default 0.1:0.6)")
    parser.add_argument("--pd-dpsi-obj", type=span, default=(-2.7, 2.7), metavar="FROM:TO",
                        help="range of the targets' handle directions, rad (default -2.7:2.7)")
    parser.add_argument("--base-model", metavar="M.npz",
                        help="take the models this run does not learn from this model file")
    parser.add_argument("--workers", type=integer(1, MAX_WORKERS), metavar="N",
                        help=f"local worker processes, 1 to {MAX_WORKERS} (default: the number of CPUs)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="submit trials to a dask.distributed scheduler, e.g. tcp://host:8786")
    parser.add_argument("--db", default=DEFAULT_DB, metavar="DATA.sqlite",
                        help=f"the trial store, resumed if it exists (default {DEFAULT_DB})")
    parser.add_argument("-o", "--out", type=output_file, default=DEFAULT_MODEL, metavar="MODEL.npz",
                        help=f"where to write the model (default {DEFAULT_MODEL})")
    parser.add_argument("--empty", choices=("exclude", "error"), default="exclude",
                        help="an object pose without a successful trial: kept as a pose where no base "
                             "is known to work (exclude, the default) or an error")
    parser.add_argument("--tolerance-configs", type=integer(0, MAX_TOLERANCE_CONFIGS), default=300,
                        metavar="N",
                        help=f"stands per arm for the grasp-tolerance trials, 0 to {MAX_TOLERANCE_CONFIGS} "
                             "(default 300; 0: none, and the model's places then ignore the error of "
                             "the look before a grasp)")
    parser.add_argument("--tolerance-errors", type=integer(1, MAX_TOLERANCE_ERRORS), default=4, metavar="K",
                        help=f"grasps with an erring estimate per stand, 1 to {MAX_TOLERANCE_ERRORS} (default 4)")
    parser.add_argument("--height-stands", type=integer(0, MAX_HEIGHT_STANDS), default=150, metavar="N",
                        help=f"stands per arm and action for the height trials, 0 to {MAX_HEIGHT_STANDS} "
                             "(default 150; 0: none, and the places are known at the trial table's "
                             "height only)")
    parser.add_argument("--height-trials", type=integer(1, MAX_HEIGHT_TRIALS), default=4, metavar="K",
                        help=f"tables of other heights per stand, 1 to {MAX_HEIGHT_TRIALS} (default 4)")
    parser.add_argument("--heights", type=table_heights, metavar="FROM:TO",
                        help="the table heights the height trials draw from, m (default "
                             f"{HEIGHTS[0]}:{HEIGHTS[1]}, every height a world file allows)")
    parser.add_argument("--plots", type=output_file, metavar="DIR",
                        help="also draw the data maps, deformation modes and an ARPlace there")


MAX_POSES = 10
"""Object poses along each axis of `--poses` (with MAX_GRID: 320,000 trials for both arms)."""

ACTIONS = ("pick-up", "put-down")
"""The actions `--actions` names."""

PD_POSES = "4x7"
"""The default put-down target poses (Δx_obj x Δψ_obj)."""

PD_GRID = "11x17"
"""The default put-down base grid (Δx_rob x Δy_rob)."""

MAX_GRID = 40
"""Base positions along each axis of `--grid`."""

MAX_TOLERANCE_CONFIGS = 5000
"""Stands per arm of `--tolerance-configs`."""

MAX_TOLERANCE_ERRORS = 20
"""Erring grasps per stand of `--tolerance-errors`."""

MAX_HEIGHT_STANDS = 5000
"""Stands per arm and action of `--height-stands`."""

MAX_HEIGHT_TRIALS = 20
"""Tables of other heights per stand of `--height-trials`."""

HEIGHTS = (0.3, 1.2)
"""The default span of `--heights` (m): the table heights world files allow."""


def size(most: int, what: str):
    """An option type: `NxM`, two integers from 1 to `most` (`what` names it in errors)."""
    def parse(text: str) -> str:
        parts = text.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise argparse.ArgumentTypeError(f"{what} {text!r} is not of the form NxM (e.g. 4x4)")
        if not all(1 <= int(p) <= most for p in parts):
            raise argparse.ArgumentTypeError(f"{what} {text!r}: each of N and M is from 1 to {most}")
        return text
    parse.__name__ = "size"
    return parse


def actions(text: str) -> tuple[str, ...]:
    """An option type: actions, comma-separated, each pick-up or put-down; or none."""
    if text.strip() == "none":
        return ()
    names = tuple(dict.fromkeys(a.strip() for a in text.split(",")))
    bad = [a for a in names if a not in ACTIONS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown action {(bad or [text])[0]!r} in {text!r} "
                                         f"(actions: {', '.join(ACTIONS)})")
    return names


def table_heights(text: str) -> tuple[float, float]:
    """An option type: `FROM:TO`, table heights in m with 0 < FROM < TO <= 3."""
    lo, hi = span(text)
    if not 0 < lo < hi <= 3:
        raise argparse.ArgumentTypeError(f"expected table heights FROM:TO with 0 < FROM < TO <= 3 m, "
                                         f"not {text!r}")
    return (lo, hi)


def run(args: argparse.Namespace) -> int:
    """Acquire, learn, save, report."""
    import time

    from arplace.learning.height import report_lines as height_lines
    from arplace.learning.tolerance import report_lines
    from arplace.online.modelfile import save_model
    from rpl.sexp import InputError

    from arplace.acquisition.grid import check_arms

    start = time.perf_counter()
    world = for_world(args)
    check_arms(args.arm, robot_arms(args))
    plots = plot_files(args.plots, args.arm, kinds(args), robot_arms(args)) if args.plots else {}
    check_outputs([args.db, args.base_model], {"-o": args.out, **plots}, {"-o": ".npz"})
    base = base_model(args)
    if not args.actions and (base is None or not args.height_stands or args.plots):
        raise InputError("--actions none learns only the height term of the --base-model's models: "
                         "give --base-model and --height-stands N, and no --plots")
    acquisitions = [_acquire(args, conditions) for conditions in trial_conditions(args)]
    datasets = [d for _, data in acquisitions for d in data]
    from rpl.evaluation.results import without_folders

    command = without_folders("rpl learn " + shlex.join(sys.argv[2:] if sys.argv[1:2] == ["learn"] else []))
    source = None if base is None else base.metadata.get("command") or os.path.basename(args.base_model)
    model, learned = learned_models(args, datasets, acquisitions, base, command.strip(), source)
    if world is not None:
        model = dataclasses.replace(model, metadata={**model.metadata, "world": world})
    save_model(model, args.out)
    plots = draw(learned, datasets, args.plots) if args.plots else []
    wall = time.perf_counter() - start
    if args.json:
        reports = learned.report
        say(json.dumps({"ok": True,
                        "acquisition": acquisitions[0][0].report.as_dict() if acquisitions else None,
                        "acquisitions": [a.report.as_dict() for a, _ in acquisitions],
                        "report": {a: r.to_dict() for a, r in reports.arms.items()},
                        "put_down_reports": {f"{a}/{o}": r.to_dict() for (a, o), r in reports.put_downs.items()},
                        "heights": {a: t.report for a, t in learned.heights.items()},
                        "kept": kept(learned, model), "model": args.out, "plots": plots,
                        "wall": wall}, indent=2, default=str))
    else:
        for a, _ in acquisitions:
            say("\n".join(a.report.lines()))
        say(str(learned.report))
        for t in learned.tolerances.values():
            say("\n".join(report_lines(t)))
        for t in learned.heights.values():
            say("\n".join(height_lines(t)))
        if base is not None:
            say(f"kept from {args.base_model}: {', '.join(kept(learned, model)) or 'nothing'}")
        say(f"wall {wall:.1f} s")
    return EXIT_OK if model.arms or model.put_downs else EXIT_FAILED


WORLD_TOLERANCE_MARGIN = 1.25
"""How far beyond a world's close-range look (its std at `LOOK_DISTANCE`) the estimate errors of
`--world`'s tolerance trials reach."""

WORLD_HEIGHT_MARGIN = 0.05
"""How far (m) below and above a world's table heights `--world`'s height trials reach."""


def for_world(args: argparse.Namespace) -> str | None:
    """Fill in what `--world` decides (the robot, `tolerance_std`, the heights) or the defaults;
    the world's name (None without `--world`). A world and `--robot` or `--heights` together
    are an InputError: the world decides them."""
    from arplace.acquisition.tolerance import MAX_POS_STD, MAX_YAW_STD
    from projection.robots import DEFAULT_ROBOT, shipped_names
    from rpl.sexp import InputError

    args.tolerance_std = (MAX_POS_STD, MAX_YAW_STD)
    if args.world is None:
        args.robot, args.heights = args.robot or DEFAULT_ROBOT, args.heights or HEIGHTS
        args.described = described_robot(args.robot)
        return None
    given = [flag for flag, value in (("--robot", args.robot), ("--heights", args.heights)) if value]
    if given:
        raise InputError(f"--world decides the robot and the table heights: give {' and '.join(given)} "
                         "or --world, not both")
    from projection.worldfile import load_world
    from rpl.arplace_locations import LOOK_DISTANCE, perception_of

    spec = load_world(args.world)
    robot = spec.robot_description
    args.robot = args.world if robot.name not in shipped_names() else robot.name
    args.described = (robot.name, None if robot.name in shipped_names() else robot)
    pos, yaw = (float(v) for v in perception_of(spec).std(LOOK_DISTANCE))
    args.tolerance_std = (max(MAX_POS_STD, WORLD_TOLERANCE_MARGIN * pos),
                          max(MAX_YAW_STD, WORLD_TOLERANCE_MARGIN * yaw))
    tables = [t.height for t in spec.tables]
    args.heights = (max(HEIGHTS[0], min(tables) - WORLD_HEIGHT_MARGIN),
                    min(HEIGHTS[1], max(tables) + WORLD_HEIGHT_MARGIN))
    return spec.name


def learned_models(args: argparse.Namespace, datasets: list, acquisitions: list, base,
                   command: str, source: str | None):
    """(the model file's model, what this run learned in it): the boundary models of the
    datasets with their grasp tolerances, the base's models beside them, and the height terms
    of every action the file holds; with no actions, the base's models and height terms."""
    from arplace.learning.learn import LearnParams, learn
    from arplace.online.model import Model

    if not args.actions:
        meta = {**base.metadata, "command": command, "base": source}
        model = with_heights(Model(base.arms, meta, base.tolerances, base.put_downs), args)
        return model, Model({}, model.metadata, {}, {}, model.heights)
    try:
        model = learn(*datasets, params=LearnParams(empty=args.empty), command=command,
                      conditions=acquisitions[0][0].conditions.learned())
    except ValueError as e:  # an object pose with no success region, ...
        raise RunFailed(f"learning failed: {e}") from None
    if args.tolerance_configs and model.arms:
        model = with_tolerances(model, args)
    learned = model
    if base is not None:
        model = combined(model, base, source)
    if args.height_stands:  # every action the file holds, the base's models' too
        model = with_heights(model, args)
        learned = Model(learned.arms, model.metadata, learned.tolerances, learned.put_downs,
                        model.heights)
    return model, learned


@dataclass(frozen=True)
class Acquired:
    """One acquisition of a run: its trial conditions and report."""

    conditions: "TrialConditions"
    report: "AcquisitionReport"


def trial_conditions(args: argparse.Namespace) -> list["TrialConditions"]:
    """The trial conditions of the acquisitions `--actions` and `--other-hand` ask for."""
    from arplace.acquisition.cells import TrialConditions

    robot = robot_conditions(args)
    out = [TrialConditions(**robot)] if "pick-up" in args.actions else []
    if "put-down" in args.actions:
        both = ("free", "holding") if len(TrialConditions(**robot).arms) > 1 else ("free",)
        others = both if args.other_hand == "both" else (args.other_hand,)
        out += [TrialConditions(action="put-down", other_hand=o, **robot) for o in others]
    return out


def robot_conditions(args: argparse.Namespace) -> dict:
    """The `robot` and `description` of the trial conditions `--robot` asks for."""
    from projection.robots import DEFAULT_ROBOT

    described = getattr(args, "described", None)
    name, description = described or described_robot(getattr(args, "robot", None) or DEFAULT_ROBOT)
    return {"robot": name, "description": description}


def robot_arms(args: argparse.Namespace) -> tuple[str, ...]:
    """The arms of the robot `--robot` names, in their written order."""
    from arplace.acquisition.cells import TrialConditions

    return TrialConditions(**robot_conditions(args)).described.arm_names


def kinds(args: argparse.Namespace) -> list[str]:
    """The picture names' action parts of the models a run learns ("", "put-down-free", ...)."""
    return [_kind(c.action, c.other_hand) for c in trial_conditions(args)]


def _kind(action: str, other_hand: str) -> str:
    return "" if action == "pick-up" else f"put-down-{other_hand}-"


def _acquire(args: argparse.Namespace, conditions: "TrialConditions") -> tuple[Acquired, list]:
    """Run (or resume) one acquisition of the run; (what it was, its datasets)."""
    from arplace.acquisition.acquire import AcquisitionError, acquire, load_dataset
    from arplace.acquisition.grid import TrialGrid, parse_size

    if conditions.action == "pick-up":
        grid = TrialGrid(parse_size(args.poses, "object poses"), parse_size(args.grid, "base grid"),
                         dx_obj=args.dx_obj, dpsi_obj=args.dpsi_obj)
    else:
        grid = TrialGrid(parse_size(args.pd_poses, "target poses"),
                         parse_size(args.pd_grid, "put-down base grid"),
                         dx_obj=args.pd_dx_obj, dpsi_obj=args.pd_dpsi_obj)
    try:
        report = acquire(grid, args.arm, db=args.db, workers=args.workers, scheduler=args.scheduler,
                         conditions=conditions)
    except AcquisitionError as e:
        raise RunFailed(str(e)) from None
    if report.status != "done":
        raise RunFailed(f"acquisition {report.status}")
    data = [load_dataset(args.db, a.arm, config=report.config) for a in report.arms]
    return Acquired(conditions, report), data


def base_model(args: argparse.Namespace):
    """The `--base-model` file's model (None without one), checked before any trial: it must be
    learned in the conditions this run's trials are run in."""
    if not args.base_model:
        return None
    from arplace.acquisition.cells import TrialConditions
    from arplace.online.modelfile import load_model
    from rpl.sexp import InputError

    try:
        base = load_model(args.base_model)
    except ValueError as e:
        raise InputError(f"--base-model: {e}") from None
    have, want = base.conditions, TrialConditions(**robot_conditions(args)).learned()
    if (have.robot, have.noise.get("profile"), have.table_heights) != \
            (want.robot, want.noise.get("profile"), want.table_heights):
        raise InputError(f"--base-model {args.base_model}: learned with robot {have.robot}, "
                         f"{have.noise.get('profile')} trials, tables {list(have.table_heights)} m, "
                         f"not as this run's trials ({want.robot}, {want.noise.get('profile')}, "
                         f"{list(want.table_heights)} m)")
    return base


def combined(learned, base, source: str):
    """The learned model with the arm models, put-downs and grasp tolerances of `base` that it
    does not have itself; the metadata's "base" names where they came from (`source`)."""
    from arplace.online.model import Model

    meta = dict(learned.metadata)
    meta["base"] = source
    return Model({**base.arms, **learned.arms}, meta,
                 {a: t for a, t in base.tolerances.items() if a not in learned.arms} | learned.tolerances,
                 {**base.put_downs, **learned.put_downs}, {**base.heights, **learned.heights})


def kept(learned, model) -> list[str]:
    """The models of `model` that were not learned in this run, by name."""
    out = [f"pick-up {a}" for a in model.arms if a not in learned.arms]
    return out + [f"put-down {a} (other hand {o})" for a, o in model.put_downs if (a, o) not in learned.put_downs]


def with_tolerances(model, args: argparse.Namespace):
    """The model with each arm's grasp tolerance, from tolerance trials run at its best places
    (kept beside the trial store, DATA.sqlite.tolerance-ARM.npz, and reused by a run that would
    repeat them: the same learned arm, configurations and errors)."""
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.acquisition.acquire import code_fingerprint
    from arplace.acquisition.tolerance import acquire_tolerance, load_tolerance, save_tolerance
    from arplace.learning.tolerance import learn_tolerance
    from arplace.online.model import Model

    executor = ExecutorChoice(args.workers, args.scheduler)
    tolerances = {}
    for arm in model.arms:  # pick-ups only: a put-down looks at nothing before it
        kept = f"{args.db}.tolerance-{arm}.npz"
        max_pos, max_yaw = args.tolerance_std
        key = (f"{model.arm(arm).data_hash}:{code_fingerprint()}:{args.tolerance_configs}:"
               f"{args.tolerance_errors}" + (f":{max_pos:g}:{max_yaw:g}" if args.world else ""))
        data = load_tolerance(kept, key)
        if data is None:
            data = acquire_tolerance(model, arm, args.tolerance_configs, args.tolerance_errors,
                                     executor=executor, conditions=trial_conditions(args)[0],
                                     max_pos_std=max_pos, max_yaw_std=max_yaw)
            save_tolerance(data, kept, key)
        try:
            tolerances[arm] = learn_tolerance(arm, data.errors, data.success, data.max_std,
                                              dx_obj=data.dx_obj)
        except ValueError as e:
            raise RunFailed(f"learning the grasp tolerance failed: {e}") from None
    return Model(model.arms, model.metadata, tolerances, model.put_downs, model.heights)


def with_heights(model, args: argparse.Namespace):
    """The model with a height term per action it holds, from height trials at its best places
    (kept beside the trial store, DATA.sqlite.heights-ACTION.npz, and reused by a run that would
    repeat them); the conditions record the span of heights."""
    import hashlib

    from arplace.acquisition.acquire import code_fingerprint
    from arplace.acquisition.cells import TrialConditions
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.acquisition.heights import acquire_heights, load_heights, save_heights
    from arplace.learning.height import learn_height
    from arplace.online.model import Model

    executor = ExecutorChoice(args.workers, args.scheduler)
    robot = robot_conditions(args)
    runs = [(TrialConditions(**robot), list(model.arms.values()))] if model.arms else []
    free = [m for (_, o), m in model.put_downs.items() if o == "free"]
    if free:  # one put-down term, from the trials with the other hand free
        runs.append((TrialConditions(action="put-down", other_hand="free", **robot), free))
    heights = dict(model.heights)
    for conditions, arms in runs:
        hashes = hashlib.sha256(":".join(sorted(m.data_hash or "" for m in arms)).encode()).hexdigest()[:16]
        key = (f"{hashes}:{code_fingerprint()}:{args.height_stands}:{args.height_trials}:"
               f"{args.heights[0]}:{args.heights[1]}")
        kept = f"{args.db}.heights-{conditions.action}.npz"
        data = load_heights(kept, key)
        if data is None:
            try:
                data = acquire_heights(model, conditions, args.height_stands, args.height_trials,
                                       span=args.heights, executor=executor)
            except ValueError as e:
                raise RunFailed(f"height trials: {e}") from None
            save_heights(data, kept, key)
        try:
            heights[conditions.action] = learn_height(data)
        except ValueError as e:
            raise RunFailed(f"learning the height term failed: {e}") from None
    meta = dict(model.metadata)
    meta["conditions"] = {**model.conditions.to_dict(), "height_span": list(args.heights)}
    return Model(model.arms, meta, model.tolerances, model.put_downs, heights)


def plot_files(folder: str, arm: str, kinds: list[str] | tuple[str, ...],
               every_arm: tuple[str, ...]) -> dict[str, str]:
    """The pictures `--plots` draws for `arm` (one, or both: `every_arm` of the robot) and each
    model kind ("" for the pick-up, "put-down-free-", ...), as outputs to check before any
    trial runs: the folder must be one, or creatable, and its files writable."""
    from rpl.sexp import InputError

    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"--plots {folder}: not a directory")
    if not os.path.isdir(folder):
        parent = os.path.dirname(os.path.abspath(folder))
        if not os.path.isdir(parent):
            raise InputError(f"--plots {folder}: no such directory {parent}")
        if not os.access(parent, os.W_OK):
            raise InputError(f"--plots {folder}: cannot make it in {parent}: permission denied")
        return {}
    arms = every_arm if arm == "both" else (arm,)
    return {f"--plots {name}-{k}{a}.png": os.path.join(folder, f"{name}-{k}{a}.png")
            for k in kinds for a in arms for name in ("data-map", "modes", "arplace")}


def draw(model, datasets, folder: str) -> list[str]:
    """The learning pictures of each arm model in `folder`: data map, deformation modes, an
    ARPlace (of the object, or of the put-down's target, at 0.2 m, handle turned ±1.5 rad)."""
    import numpy as np

    from arplace import plots

    os.makedirs(folder, exist_ok=True)
    paths = []
    for data in datasets:
        arm = model.action_model(data.arm, data.action, data.other_hand)
        kind = _kind(data.action, data.other_hand)
        for name, draw_one in (("data-map", lambda p: plots.plot_data_map(arm, data, p)),
                               ("modes", lambda p: plots.plot_modes(arm, p))):
            path = os.path.join(folder, f"{name}-{kind}{data.arm}.png")
            draw_one(path)
            paths.append(path)
        place = model.arplace((0.2, 0.0, 1.5 if data.arm == "right" else -1.5),
                              np.diag([0.03 ** 2, 0.03 ** 2, 0.3 ** 2]), np.diag([0.05 ** 2] * 2),
                              seed=0, arm=data.arm, action=data.action, other_hand=data.other_hand)
        path = os.path.join(folder, f"arplace-{kind}{data.arm}.png")
        what = ("object" if data.action == "pick-up" else
                f"put-down (other hand {data.other_hand}), target")
        plots.plot_arplace(place, path, title=f"ARPlace, {data.arm} arm: {what} at 0.2 m, "
                                              f"{place.objects[0][2]:+.1f} rad")
        paths.append(path)
    return paths
