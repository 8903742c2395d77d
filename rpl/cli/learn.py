"""Learn the ARPlace model: acquire labelled grasp trials in the projection, learn the
Generalized Success Model from them, save it, and print the learning report.

Trials go to an SQLite file as they finish (`--db`): a second run resumes and runs only what is
missing, so an interrupted acquisition loses nothing that had finished. Trials run on local
processes (`--workers`) or on a dask.distributed cluster (`--scheduler tcp://HOST:PORT`). The
report gives, per arm, the trial counts (run against pre-filtered), the SVMs' accuracy on
held-out trials (counting the cells the capability map labelled without a trial, and on the
executed trials only), the energy of each deformation mode and the R² of the regression per mode,
next to the paper's numbers (94 %, 96 % in 2 modes, R² 0.99 / 0.96).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys

from rpl.cli import EXIT_FAILED, EXIT_OK, RunFailed, say
from rpl.cli.arguments import MAX_WORKERS, check_outputs, integer, output_file

DEFAULT_DB = "acquisition.sqlite"
DEFAULT_MODEL = "arplace-model.npz"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl learn`."""
    parser.add_argument("--arm", choices=("left", "right", "both"), default="both",
                        help="which arm to learn (default both)")
    parser.add_argument("--poses", type=size(MAX_POSES, "object poses"), default="4x4", metavar="NxM",
                        help=f"object poses: Δx_obj x Δψ_obj values, each 1 to {MAX_POSES} (default 4x4)")
    parser.add_argument("--grid", type=size(MAX_GRID, "base grid"), default="11x17", metavar="NxM",
                        help=f"base positions: Δx_rob x Δy_rob values, each 1 to {MAX_GRID} (default 11x17)")
    parser.add_argument("--dx-obj", type=span, default=(0.10, 0.60), metavar="FROM:TO",
                        help="range of the objects' distance from the edge, m (default 0.1:0.6)")
    parser.add_argument("--dpsi-obj", type=span, default=(-1.5, 1.5), metavar="FROM:TO",
                        help="range of the handle directions, rad (default -1.5:1.5)")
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
    parser.add_argument("--plots", type=output_file, metavar="DIR",
                        help="also draw the data maps, deformation modes and an ARPlace there")


MAX_POSES = 10
"""Object poses along each axis of `--poses` (with MAX_GRID: 320,000 trials for both arms)."""

MAX_GRID = 40
"""Base positions along each axis of `--grid`."""

MAX_TOLERANCE_CONFIGS = 5000
"""Stands per arm of `--tolerance-configs`."""

MAX_TOLERANCE_ERRORS = 20
"""Erring grasps per stand of `--tolerance-errors`."""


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


def span(text: str) -> tuple[float, float]:
    """An option type: `FROM:TO`, two finite numbers."""
    import math

    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected FROM:TO, two numbers, not {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise argparse.ArgumentTypeError(f"expected FROM:TO with FROM <= TO, not {text!r}")
    return (lo, hi)


def run(args: argparse.Namespace) -> int:
    """Acquire, learn, save, report."""
    from arplace.acquisition.acquire import AcquisitionError, acquire, load_dataset
    from arplace.acquisition.cells import TrialConditions
    from arplace.acquisition.grid import TrialGrid, parse_size
    from arplace.learning.learn import LearnParams, learn
    from arplace.learning.tolerance import report_lines
    from arplace.online.modelfile import save_model

    plots = plot_files(args.plots, args.arm) if args.plots else {}
    check_outputs([args.db], {"-o": args.out, **plots}, {"-o": ".npz"})
    grid = TrialGrid(parse_size(args.poses, "object poses"), parse_size(args.grid, "base grid"),
                     dx_obj=args.dx_obj, dpsi_obj=args.dpsi_obj)
    try:
        report = acquire(grid, args.arm, db=args.db, workers=args.workers, scheduler=args.scheduler)
    except AcquisitionError as e:
        raise RunFailed(str(e)) from None
    if report.status != "done":
        raise RunFailed(f"acquisition {report.status}")
    datasets = [load_dataset(args.db, a.arm, config=report.config) for a in report.arms]
    from rpl.evaluation.results import without_folders

    command = without_folders("rpl learn " + shlex.join(sys.argv[2:] if sys.argv[1:2] == ["learn"] else []))
    try:
        model = learn(*datasets, params=LearnParams(empty=args.empty), command=command.strip(),
                      conditions=TrialConditions().learned())
    except ValueError as e:  # an object pose with no success region, ...
        raise RunFailed(f"learning failed: {e}") from None
    if args.tolerance_configs:
        model = with_tolerances(model, args)
    save_model(model, args.out)
    plots = draw(model, datasets, args.plots) if args.plots else []
    if args.json:
        say(json.dumps({"ok": True, "acquisition": report.as_dict(), "report": {a: r.to_dict() for a, r in model.report.arms.items()},
                        "model": args.out, "plots": plots}, indent=2, default=str))
    else:
        say("\n".join(report.lines()))
        say(str(model.report))
        for t in model.tolerances.values():
            say("\n".join(report_lines(t)))
    return EXIT_OK if model.arms else EXIT_FAILED


def with_tolerances(model, args: argparse.Namespace):
    """The model with each arm's grasp tolerance, from tolerance trials run at its best places."""
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.acquisition.tolerance import acquire_tolerance
    from arplace.learning.tolerance import learn_tolerance
    from arplace.online.model import Model

    executor = ExecutorChoice(args.workers, args.scheduler)
    tolerances = {}
    for arm in model.arms:
        data = acquire_tolerance(model, arm, args.tolerance_configs, args.tolerance_errors,
                                 executor=executor)
        try:
            tolerances[arm] = learn_tolerance(arm, data.errors, data.success, data.max_std)
        except ValueError as e:
            raise RunFailed(f"learning the grasp tolerance failed: {e}") from None
    return Model(model.arms, model.metadata, tolerances)


def plot_files(folder: str, arm: str) -> dict[str, str]:
    """The pictures `--plots` draws for `arm` (left, right or both), as outputs to check
    before any trial runs: the folder must be one, or creatable, and its files writable."""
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
    arms = ("left", "right") if arm == "both" else (arm,)
    return {f"--plots {name}-{a}.png": os.path.join(folder, f"{name}-{a}.png")
            for a in arms for name in ("data-map", "modes", "arplace")}


def draw(model, datasets, folder: str) -> list[str]:
    """The learning pictures of each arm in `folder`: data map, deformation modes, an ARPlace."""
    import numpy as np

    from arplace import plots

    os.makedirs(folder, exist_ok=True)
    paths = []
    for data in datasets:
        arm = model.arm(data.arm)
        for name, draw_one in (("data-map", lambda p: plots.plot_data_map(arm, data, p)),
                               ("modes", lambda p: plots.plot_modes(arm, p))):
            path = os.path.join(folder, f"{name}-{data.arm}.png")
            draw_one(path)
            paths.append(path)
        place = model.arplace((0.2, 0.0, 1.5 if data.arm == "right" else -1.5),
                              np.diag([0.03 ** 2, 0.03 ** 2, 0.3 ** 2]), np.diag([0.05 ** 2] * 2),
                              seed=0, arm=data.arm)
        path = os.path.join(folder, f"arplace-{data.arm}.png")
        plots.plot_arplace(place, path, title=f"ARPlace, {data.arm} arm: object at 0.2 m, "
                                              f"{place.objects[0][2]:+.1f} rad")
        paths.append(path)
    return paths
