"""Run the paper's experiments (section 6) and the calibration tests on this project's robot and model.

`rpl evaluate EXPERIMENT` runs one (the list below); `rpl evaluate all --out DIR` runs every one
into DIR and its report, `--quick` a reduced version of each (well under a minute in all: it
checks that everything runs, its numbers measure nothing).

Each prints its table, the paper's numbers next to ours and the exact command (JSON with
--json). `--out DIR` also writes, per experiment NAME, DIR/NAME.md (the table), DIR/NAME.json,
its pictures DIR/NAME*.png and DIR/NAME-fragment.md, and DIR/report.md gathers every section
written into DIR so far (least-commitment adds its trace, DIR/least-commitment-trace.jsonl);
every file written is listed. Trials run on local worker processes (--workers) or, for
robustness, accuracy and calibration, on a dask.distributed cluster (--scheduler); the same
--seed gives the same results whatever the number of workers. A progress bar shows on a terminal.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

from rpl.cli import EXIT_OK, Parser, RunFailed, say
from rpl.cli.arguments import (MAX_ANGLE_SIGMA, MAX_POSITION_SIGMA, MAX_SEEDS, MAX_TRIALS, MAX_WORKERS,
                               check_outputs, integer, metres_range, number, numbers, output_file, seed)
from rpl.sexp import InputError

if TYPE_CHECKING:
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.online.model import Model
    from rpl.evaluation.results import Result


def trials(default: int, what: str, most: int = MAX_TRIALS, least: int = 1) -> dict:
    """The keyword arguments of a count option: `least` to `most`, `default`."""
    return {"type": integer(least, most), "default": default,
            "help": f"{what}, {least} to {most:,} (default {default})"}


MAX_SIGMAS = 10
"""Uncertainty levels of one robustness run."""

MAX_REPEATS = 100
"""Training sets per size of one accuracy run."""

MAX_POSES = 1000
"""Object poses of one calibration run."""

MAX_TRIALS_PER_POSE = 100
"""Trials from each pose of one calibration run (with MAX_POSES: 100,000 trials at most)."""


# -- the experiments -----------------------------------------------------------------------


def _grasp_belief(parser: argparse.ArgumentParser) -> None:
    from_module = ("reperceived", "true", "decision")   # rpl.evaluation.decisions.GRASP_BELIEFS
    parser.add_argument("--grasp-belief", choices=from_module, default="reperceived",
                        help="what the robot believes when it plans the grasp: it looks again "
                             "from where it stands (default), knows the true poses, or keeps "
                             "the perceived object pose it decided on")


def robustness_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate robustness`."""
    parser.add_argument("--trials", **trials(100, "trials per bar and strategy (the paper's 100)"))
    parser.add_argument("--sigmas", type=numbers(None, 0.0, MAX_POSITION_SIGMA, most=MAX_SIGMAS),
                        default=(0.0, 0.05, 0.10, 0.15, 0.20), metavar="S,S,...",
                        help=f"uncertainty levels (m), at most {MAX_SIGMAS} of them, each 0 to "
                             f"{MAX_POSITION_SIGMA:g} (default 0,0.05,0.1,0.15,0.2)")
    _grasp_belief(parser)


def run_robustness(args: argparse.Namespace, model: Model, choice: ExecutorChoice,
                   command: str) -> Result:
    """ARPLACE against FIXED."""
    from rpl.evaluation.robustness import run_robustness as run

    return run(model, args.trials, sigmas=args.sigmas, seed=args.seed, choice=choice,
               grasp_belief=args.grasp_belief, command=command)



def accuracy_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate accuracy`."""
    parser.add_argument("--object", type=numbers(2, None, (100.0, 100.0)), default=(0.2, 1.5),
                        metavar="DX,DPSI",
                        help="the object pose (default 0.2,1.5: the paper's example)")
    parser.add_argument("--arm", default="right", metavar="ARM", help="an arm of the model (default right)")
    parser.add_argument("--train", **trials(1000, "random training positions"))
    parser.add_argument("--test", **trials(150, "random test positions (the paper's 150)"))
    parser.add_argument("--repeats", type=integer(1, MAX_REPEATS), default=20,
                        help=f"training sets per size, 1 to {MAX_REPEATS} (default 20)")
    parser.add_argument("--sizes", type=numbers(None, 1.0, MAX_TRIALS), metavar="N,N,...",
                        help=f"training-set sizes, at most 100 of them, each 1 to {MAX_TRIALS:,} "
                             "(default 10,20,...,1000)")


def run_accuracy(args: argparse.Namespace, model: Model, choice: ExecutorChoice,
                 command: str) -> Result:
    """The learning curve."""
    from rpl.evaluation.accuracy_curve import run_accuracy as run

    sizes = None if args.sizes is None else [int(s) for s in args.sizes]
    return run(model, tuple(args.object), args.arm, train=args.train, test=args.test,
               repeats=args.repeats, sizes=sizes, seed=args.seed, choice=choice, command=command)



def calibration_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate calibration`."""
    parser.add_argument("--poses", **trials(30, "object poses off the training grid", MAX_POSES))
    parser.add_argument("--trials-per-pose", **trials(20, "trials from each pose's best cell",
                                                      MAX_TRIALS_PER_POSE))
    parser.add_argument("--obj-sigma", type=numbers(3, 0.0, (MAX_POSITION_SIGMA, MAX_POSITION_SIGMA,
                                                           MAX_ANGLE_SIGMA)),
                        default=(0.03, 0.03, 0.30), metavar="SX,SY,SPSI",
                        help="object belief standard deviations, at most "
                             f"{MAX_POSITION_SIGMA:g},{MAX_POSITION_SIGMA:g},{MAX_ANGLE_SIGMA:.2f} "
                             "(default 0.03,0.03,0.3: the paper's)")
    parser.add_argument("--rob-sigma", type=number(0.0, MAX_POSITION_SIGMA), default=0.05, metavar="S",
                        help=f"robot position standard deviation, 0 to {MAX_POSITION_SIGMA:g} m "
                             "(default 0.05)")
    _grasp_belief(parser)


def run_calibration(args: argparse.Namespace, model: Model, choice: ExecutorChoice,
                    command: str) -> Result:
    """The reliability table."""
    from rpl.evaluation.calibration import run_calibration as run
    from rpl.evaluation.decisions import Uncertainty

    return run(model, args.poses, args.trials_per_pose,
               uncertainty=Uncertainty(tuple(args.obj_sigma), args.rob_sigma), seed=args.seed,
               choice=choice, grasp_belief=args.grasp_belief, command=command)



def plan_ab_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate plan-ab`."""
    parser.add_argument("--plan-file", metavar="PLAN",
                        help="Plan A (default: the shipped example two-cups.rpl)")
    parser.add_argument("--distances", type=_distances, metavar="FROM:TO:STEP",
                        help="distances between the cups (m; 0 < FROM <= TO <= 10, at most 1000 "
                             "steps; default 0.1:2.0:0.1)")
    parser.add_argument("--handles", choices=("facing", "apart", "random"), default="apart",
                        help="the cups' handles: both facing the robot, turned 0.5 rad apart "
                             "(default), or random within ±1 rad")
    parser.add_argument("--seeds", type=integer(1, MAX_SEEDS), default=3,
                        help=f"the planner's seeds per distance, from --seed, on which it decides, "
                             f"1 to {MAX_SEEDS} (default 3)")
    parser.add_argument("--held-out", type=integer(0, MAX_SEEDS), default=10, metavar="N",
                        help="held-out seeds per distance, from --seed + 100 (disjoint from the "
                             f"planner's), on which success and time are reported, 0 to {MAX_SEEDS} "
                             "(default 10; 0 reports on the planner's seeds)")
    parser.add_argument("--threshold", type=_probability, default=0.85, metavar="P",
                        help="merged probability that merges two locations (default 0.85)")


def default_example(name: str) -> str:
    """The path of a shipped example plan: the installed package data `rpl.examples`, or in a
    checkout (or an editable install) the examples/ folder beside the packages; found from
    any current folder."""
    from importlib import resources

    try:
        ref = resources.files("rpl.examples").joinpath(name)
        if ref.is_file():
            return str(ref)
    except ModuleNotFoundError:
        pass
    import rpl

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(rpl.__file__))), "examples", name)
    if not os.path.isfile(path):
        raise InputError(f"the example plan {name} is not installed: give --plan-file PLAN")
    return path


def _distances(text: str) -> str:
    from rpl.evaluation.plan_ab import distances

    try:
        found = distances(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if found[-1] > 10.0:
        raise argparse.ArgumentTypeError(f"distances reach at most 10 m, not {found[-1]:g} (in {text!r})")
    return text


def _probability(text: str) -> float:
    from rpl.cli.query import probability

    return probability(text)


def run_plan_ab(args: argparse.Namespace, model: Model, choice: ExecutorChoice, command: str) -> Result:
    """Plan A and Plan B over the distances."""
    from rpl.evaluation.plan_ab import distances, held_out_seeds, run_plan_ab as run

    return run(model, args.plan_file or default_example("two-cups.rpl"), distances(args.distances),
               args.handles,
               range(args.seed, args.seed + args.seeds), choice, getattr(args, "model", None),
               args.threshold, command, held_out_seeds(args.seed, args.seeds, args.held_out))


def least_commitment_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate least-commitment`."""
    parser.add_argument("--plan-file", metavar="PLAN",
                        help="the plan (default: the shipped example least-commitment.rpl)")
    parser.add_argument("--seeds", **trials(40, "seeds the plan is projected on to compare the P its places "
                                                "promised with the outcome (0: none)", most=1000, least=0))


def run_least_commitment(args: argparse.Namespace, model: Model, choice: ExecutorChoice,
                         command: str) -> Result:
    """Project the plan and draw each decision's ARPlace into --out; its promise over seeds."""
    from rpl.evaluation.least_commitment import run_least_commitment as run

    return run(model, args.plan_file or default_example("least-commitment.rpl"), args.seed, args.out,
               getattr(args, "model", None), command, args.seeds, choice)


MAX_RUNS = 100_000
"""Projected fetches of `rpl evaluate pipeline --runs` (a run keeps a few kilobytes)."""


def pipeline_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `rpl evaluate pipeline`."""
    parser.add_argument("--runs", type=integer(1, MAX_RUNS),
                        help=f"projected fetches, 1 to {MAX_RUNS} (default 900), layouts and noise "
                             "levels in turn")
    parser.add_argument("--heights", type=metres_range("table heights", 0.3, 1.2), metavar="FROM:TO",
                        help="the range of the tables' heights, m, within 0.3:1.2 (default 0.55:1.10)")
    parser.add_argument("--counter-depths", type=metres_range("counter depths", 0.4, 1.2),
                        metavar="FROM:TO",
                        help="the range of the deep counter's depths, m, within 0.4:1.2 (default 0.60:0.75)")
    if "--quick" not in parser._option_string_actions:  # `rpl evaluate` may share one --quick
        parser.add_argument("--quick", action="store_true",
                            help="a small run: two fetches per layout and noise level")


def run_pipeline(args: argparse.Namespace, model: Model, choice: ExecutorChoice,
                 command: str) -> Result:
    """Project sampled fetches and compare each place's promised P with the outcome."""
    from rpl.evaluation.pipeline import DEFAULT_RUNS, QUICK_RUNS, Ranges, run_pipeline as run

    runs = args.runs or (QUICK_RUNS if getattr(args, "quick", False) else DEFAULT_RUNS)
    default = Ranges()
    ranges = Ranges(getattr(args, "heights", None) or default.heights,
                    getattr(args, "counter_depths", None) or default.counter_depths)
    return run(model, runs, args.seed, choice, getattr(args, "model", None), command, ranges=ranges)


@dataclass(frozen=True)
class Experiment:
    """One `rpl evaluate` subcommand: its help, its options, how it runs (to a `Result`), and
    the options of its reduced run in `rpl evaluate all --quick` (a few seconds)."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace, "Model", "ExecutorChoice", str], "Result"]
    uses_model: bool = True
    quick: tuple[str, ...] = ()
    uses_cluster: bool = True
    """Whether its trials may run on a dask.distributed cluster (`--scheduler`)."""


EXPERIMENTS = {
    "pipeline": Experiment("promised P against the outcome of whole projected fetches",
                           pipeline_arguments, run_pipeline, quick=("--runs", "3")),
    "robustness": Experiment("ARPLACE against FIXED and FIXED-BEST under growing uncertainty "
                             "(figure 19)", robustness_arguments, run_robustness,
                             quick=("--trials", "1", "--sigmas", "0.1")),
    "accuracy": Experiment("SVM accuracy against training-set size, on all and on executed test "
                           "positions (figure 18)", accuracy_arguments, run_accuracy,
                           quick=("--train", "20", "--test", "10", "--repeats", "1",
                                  "--sizes", "10,20")),
    "calibration": Experiment("predicted against observed success of ARPlaces' best cells off the "
                              "training grid",
                              calibration_arguments, run_calibration,
                              quick=("--poses", "1", "--trials-per-pose", "2")),
    "plan-ab": Experiment("Plan A against Plan B over the distance between two cups, decided "
                          "and reported on disjoint seeds (section 6.3)",
                          plan_ab_arguments, run_plan_ab, uses_cluster=False,
                          quick=("--distances", "0.4:0.4:0.1", "--seeds", "1", "--held-out", "1")),
    "least-commitment": Experiment("where the robot decides to stand, look by look (section 1.1)",
                                   least_commitment_arguments, run_least_commitment,
                                   uses_cluster=False, quick=("--seeds", "2")),
}
"""The experiments by name; a new one is a row here (REPORT_ORDER places it in the report)."""

NOT_IN_COMMAND = {"json", "help"}
"""Options that change how results are shown, not what they are."""


# -- the subcommand ------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The sub-subcommands of `rpl evaluate`, one per experiment and `all`, with the shared
    options."""
    sub = parser.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True,
                                parser_class=Parser)
    for name in report_order():
        experiment = EXPERIMENTS[name]
        p = sub.add_parser(name, help=experiment.help, description=experiment.help)
        p.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                       help="print machine-readable JSON")
        p.add_argument("--workers", type=integer(1, MAX_WORKERS), metavar="N",
                       help=f"local worker processes, 1 to {MAX_WORKERS} (default: the number of CPUs)")
        if experiment.uses_cluster:
            p.add_argument("--scheduler", metavar="ADDR",
                           help="run trials on a dask.distributed scheduler, e.g. tcp://host:8786")
        p.add_argument("--seed", type=seed, default=0, help="seed of every random choice (default 0)")
        if experiment.uses_model:
            p.add_argument("--model", metavar="M.npz", help="model file (default: the shipped model)")
        p.add_argument("--out", type=output_file, metavar="DIR",
                       help="write the table, JSON, pictures and report fragment into DIR")
        experiment.add_arguments(p)
        options = [(next(s for s in a.option_strings if s.startswith("--")), a.dest)
                   for a in p._actions if a.option_strings and a.dest not in NOT_IN_COMMAND]
        p.set_defaults(command_options=options)
    p = sub.add_parser("all", help=ALL_HELP, description=ALL_HELP)
    p.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                   help="print machine-readable JSON")
    p.add_argument("--out", type=output_file, metavar="DIR", required=True,
                   help="write every experiment's files and DIR/report.md with every section")
    p.add_argument("--quick", action="store_true",
                   help="a reduced run of each experiment (well under a minute in all)")
    p.add_argument("--workers", type=integer(1, MAX_WORKERS), metavar="N",
                   help=f"local worker processes, 1 to {MAX_WORKERS} (default: the number of CPUs)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run trials on a dask.distributed scheduler, e.g. tcp://host:8786")
    p.add_argument("--seed", type=seed, default=0, help="seed of every random choice (default 0)")
    p.add_argument("--model", metavar="M.npz", help="model file (default: the shipped model)")


ALL_HELP = "every experiment, in the report's order, into --out DIR and DIR/report.md"


def command_line(args: argparse.Namespace) -> str:
    """The complete command that reproduces this run (every option with its value)."""
    words = ["rpl", "evaluate", args.experiment]
    for flag, dest in args.command_options:
        value = getattr(args, dest, None)
        if value is None or value is False:
            continue
        if value is True:
            words.append(flag)
        elif isinstance(value, (tuple, list)):
            words += [flag, ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)]
        else:
            words += [flag, str(value)]
    from rpl.evaluation.results import without_folders

    return without_folders(shlex.join(words))


def _check_out(args: argparse.Namespace, pictures: list[str]) -> None:
    if not args.out:
        return
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise InputError(f"--out {args.out}: not a directory")
    parent = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(parent):
        raise InputError(f"--out {args.out}: no such directory {parent}")
    if os.path.isdir(args.out):
        names = pictures + [f"{args.experiment}{s}" for s in (".md", ".json", "-fragment.md")]
        check_outputs([getattr(args, "model", None)],
                      {f"--out {n}": os.path.join(args.out, n) for n in names})


OUT_FILES = {"least-commitment": ["least-commitment-trace.jsonl", "least-commitment-1.png"]}
"""Files an experiment writes into --out besides NAME.md, NAME.json and NAME-fragment.md (the
default: NAME.png), checked before it runs."""

REPORT_ORDER = ("pipeline", "calibration", "robustness", "accuracy", "plan-ab", "least-commitment")
"""The sections of DIR/report.md: the whole-pipeline calibration first (the experiment a reader
should trust most), then the others; an experiment missing here comes after them."""


def report_order() -> list[str]:
    """The names of the experiments in the report's order (those of EXPERIMENTS only)."""
    return ([n for n in REPORT_ORDER if n in EXPERIMENTS]
            + [n for n in EXPERIMENTS if n not in REPORT_ORDER])


HELP = "run the experiments (" + ", ".join(report_order()) + "), one or all into a report"
"""The line of `rpl --help`."""


def assemble_report(folder: str) -> str:
    """DIR/report.md: the fragments of every experiment written into DIR, in the report's order."""
    from arplace.files import atomic_path

    parts = ["# rpl-planner: the paper's experiments on this project's robot", "",
             "Each section gives our numbers next to the paper's (Stulp et al., JAIR 2012, "
             "section 6) and the exact command and model that produced them.", ""]
    for name in report_order():
        path = os.path.join(folder, f"{name}-fragment.md")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                parts += [f.read().rstrip("\n"), ""]
    out = os.path.join(folder, "report.md")
    with atomic_path(out) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    return out


def run(args: argparse.Namespace) -> int:
    """Run one experiment (or all), print it, write --out."""
    from rpl.evaluation.results import plain

    if args.experiment == "all":
        return run_all(args)
    result, written = execute(args)
    if getattr(args, "json", False):
        say(json.dumps({"ok": True, **plain(result.as_dict()), "outputs": written}, indent=2,
                       allow_nan=False))
        return EXIT_OK
    say(result.fragment())
    return EXIT_OK


def execute(args: argparse.Namespace) -> tuple[Result, list[str]]:
    """Run the experiment of parsed `rpl evaluate NAME` arguments; its result and the files
    written into --out (with DIR/report.md)."""
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.online.modelfile import load_model
    from rpl.evaluation.physical_trials import ExperimentError
    from rpl.evaluation.results import write_outputs

    experiment = EXPERIMENTS[args.experiment]
    _check_out(args, OUT_FILES.get(args.experiment, [f"{args.experiment}.png"]))
    choice = ExecutorChoice(args.workers, getattr(args, "scheduler", None))
    try:
        model = load_model(getattr(args, "model", None))
    except ValueError as e:
        raise InputError(str(e)) from None
    try:
        result = experiment.run(args, model, choice, command_line(args))
    except ExperimentError as e:
        raise RunFailed(str(e)) from None
    except ValueError as e:
        raise InputError(str(e)) from None
    written = [*getattr(result, "files", []), *(write_outputs(result, args.out) if args.out else [])]
    if args.out:
        written.append(assemble_report(args.out))
    return result, written


def experiment_arguments(name: str, args: argparse.Namespace) -> argparse.Namespace:
    """The parsed `rpl evaluate NAME` that `rpl evaluate all` runs: its shared options, and the
    experiment's reduced ones with --quick."""
    words = [name, "--out", args.out, "--seed", str(args.seed)]
    if args.workers:
        words += ["--workers", str(args.workers)]
    if args.scheduler:
        words += ["--scheduler", args.scheduler]
    if args.model and EXPERIMENTS[name].uses_model:
        words += ["--model", args.model]
    if args.quick:
        words += list(EXPERIMENTS[name].quick)
    parser = Parser(prog="rpl evaluate")
    add_arguments(parser)
    return parser.parse_args(words)


def run_all(args: argparse.Namespace) -> int:
    """Every experiment in the report's order into --out DIR, then DIR/report.md; an experiment
    that fails is named and the others still run (exit code 1 at the end)."""
    done: dict[str, dict] = {}
    failed: list[str] = []
    for name in report_order():
        sub = experiment_arguments(name, args)
        started = time.perf_counter()
        try:
            _, written = execute(sub)
        except (InputError, RunFailed) as e:
            failed.append(f"{name}: {e}")
            continue
        done[name] = {"command": command_line(sub), "wall_s": round(time.perf_counter() - started, 3),
                      "outputs": written}
        if not getattr(args, "json", False):
            say(f"{name}: {done[name]['wall_s']:.1f} s, wrote {len(written)} files "
                f"({command_line(sub)})")
    report = assemble_report(args.out)
    if getattr(args, "json", False):
        say(json.dumps({"ok": not failed, "experiments": done, "failed": failed, "report": report},
                       indent=2))
    if failed:
        raise RunFailed("; ".join(failed))
    return EXIT_OK
