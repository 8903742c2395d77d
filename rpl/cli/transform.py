"""Transform a plan: project it, find its flaws, repair them with transformation rules, and
keep the repairs that project better (more successful, or as successful and faster).

Prints each flaw found with its bindings, the rule applied, the projected numbers before and
after (means over the seeds), why a candidate was rejected, the diagnoses (flaws no rule
repairs), and the diff of the plan file. The transformed plan is written to `-o` (default:
PLAN-transformed.rpl in the current folder) as the original plan plus `replace-task-code`
forms: it loads, checks and projects again. Rules come from the shipped library
(rules/library/) and from `--rules FILE`.

A plan that does not run (what `rpl project` rejects with exit 2), a flaw query that calls an
undefined predicate or takes more than `--step-limit` inference steps, a transformation that
raises or calls sys.exit: each is a one-line error, exit 2, and nothing is written. On a
terminal, one line on stderr shows which projection is running.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from rpl.cli import EXIT_OK, say
from rpl.cli.arguments import MAX_SEEDS, check_outputs, integer, numbers, output_file, seed
from rpl.cli.query import probability
from rpl.sexp import InputError
from rpl.sexp.syntax import printable


MAX_ITERATIONS = 20
"""Rounds of one transformation."""

MAX_STEP_LIMIT = 10 ** 9
"""The largest --step-limit (the engine's memory limit bounds a query's memory besides)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl transform`."""
    parser.add_argument("plan_file", metavar="PLAN", help="plan file (.rpl)")
    parser.add_argument("--plan", metavar="NAME", help="plan to transform (default: the file's first def-plan)")
    parser.add_argument("--world", metavar="W", help="world file (default: the plan's use-world)")
    parser.add_argument("--rules", action="append", default=[], metavar="R",
                        help="a rule file, besides the shipped library (repeatable)")
    parser.add_argument("--no-library", action="store_true", help="do not load the shipped rules")
    parser.add_argument("--seed", type=seed, default=0, metavar="S", help="first seed (default 0)")
    parser.add_argument("--seeds", type=integer(1, MAX_SEEDS), default=3, metavar="K",
                        help=f"number of seeds each plan is projected on, 1 to {MAX_SEEDS} (default 3)")
    parser.add_argument("--set", action="append", default=[], metavar="K=V", dest="overrides",
                        help="override a world value, e.g. cup-2.y=0.35 (repeatable)")
    parser.add_argument("--threshold", type=probability, default=0.85, metavar="P",
                        help="merged ARPlace probability that merges two locations (default 0.85)")
    parser.add_argument("--strategy", choices=("arplace", "fixed"), default="arplace",
                        help="how pick-up and put-down locations are resolved while projecting (default arplace)")
    parser.add_argument("--model", metavar="M.npz", help="ARPlace model file (default: the shipped model)")
    parser.add_argument("--iterations", type=integer(1, MAX_ITERATIONS), default=5, metavar="N",
                        help=f"at most N rounds of projecting and repairing, 1 to {MAX_ITERATIONS} "
                             "(default 5)")
    parser.add_argument("--goal-tolerance", type=numbers(2, 0.0, (1.0, 3.2)), default=(0.02, 0.05),
                        metavar="D,A", help="how far (m, rad) a navigation may end from its goal "
                                            "before the diagnosis unachieved-goal-location reports it "
                                            "(default 0.02,0.05)")
    parser.add_argument("--step-limit", type=integer(1, MAX_STEP_LIMIT), default=5_000_000, metavar="N",
                        help="inference steps each flaw query may take, 1 to 10^9 (default 5,000,000)")
    parser.add_argument("-o", "--out", type=output_file, metavar="OUT.rpl", help="where to write the transformed plan")
    parser.add_argument("--html", type=output_file, metavar="REPORT.html",
                        help="write a web page of the transformation here: Plan A and Plan B side by side")


def run(args: argparse.Namespace) -> int:
    """Transform the plan and explain what happened."""
    import rules  # noqa: F401 (registers def-flaw and def-tr-rule)
    from rpl.runs import load_plan_in_world
    from rules.planner import Planner, PlanRunError, WorldRunner
    from rules.loading import load_rules
    from rules.writer import diff, transformed_text

    loaded = load_plan_in_world(args.plan_file, args.plan, args.world, args.overrides)
    forms, program, plan, path, spec = (loaded.forms, loaded.program, loaded.plan,
                                        loaded.world_file, loaded.spec)
    rule_set = load_rules(args.rules, library=not args.no_library, extra=[forms])
    out = args.out or os.path.splitext(os.path.basename(args.plan_file))[0] + "-transformed.rpl"
    check_outputs([args.plan_file, path, args.model, *args.rules], {"-o": out, "--html": args.html},
                  {"-o": ".rpl", "--html": ".html"})
    seeds = range(args.seed, args.seed + args.seeds)
    try:
        with WorldRunner(program, spec, plan.name.name, args.strategy, args.model, args.threshold) as runner:
            result = Planner(program, rule_set, runner, seeds, tuple(args.goal_tolerance),
                             max_iterations=args.iterations, step_limit=args.step_limit,
                             progress=None if args.json else progress_line()).run()
    except PlanRunError as e:
        raise PlanRunError(e.message + missing_arm_note(e.cause, spec), e.cause) from None
    except ValueError as e:  # a model file that does not load
        raise InputError(str(e)) from None
    finally:
        if not args.json and sys.stderr.isatty():
            sys.stderr.write("\r\x1b[K")
    with open(args.plan_file, encoding="utf-8") as f:
        before_text = f.read()
    after_text = transformed_text(before_text, args.plan_file, out, result.replacements,
                                  [f"{s.match.rule.name.name} repairs {s.match.instance.flaw.name.name}: "
                                   f"{s.why}" for s in result.applied])
    write_atomically(out, after_text)
    changes = diff(before_text, after_text, args.plan_file, out)
    report = summary(result, out, changes)
    if not args.json:
        for line in report["warnings"]:
            say(f"warning: {line}", file=sys.stderr)
    explanation = human(result, report, args)
    if args.html:
        from rpl.cli.view import page_model
        from rpl.view.page import transform_page, write_page

        told = explanation.replace(changes.rstrip("\n"), "(the diff is below)") if changes else explanation
        write_page(args.html, transform_page(result, spec, page_model(args.model, spec.robot.model),
                                             f"rpl transform {args.plan_file}", told, changes))
        report["html"] = args.html
    say(json.dumps(report, indent=2) if args.json else explanation)
    return EXIT_OK


def missing_arm_note(cause: Exception | None, spec) -> str:
    """What a plan that names an arm the robot lacks means for the planner: on a robot with one
    arm, no merge of two grasps applies ("" for any other mistake)."""
    from rpl.failures import MissingArm
    from rpl.place_predicates import one_arm

    robot = spec.robot_description
    if not isinstance(cause, MissingArm) or len(robot.arms) != 1:
        return ""
    return f"; merging its locations is not applicable: {one_arm(robot.name)}"


def progress_line():
    """A progress callback that shows the latest step on one line of a terminal's stderr
    (nothing when stderr is not a terminal, so that logs and pipes get only the report)."""
    import sys

    if not sys.stderr.isatty():
        return None

    def show(text: str) -> None:
        sys.stderr.write("\r\x1b[K" + printable(text))
        sys.stderr.flush()
    return show


def write_atomically(path: str, text: str) -> None:
    """Write `text` to `path` all at once (`reasoning.files.atomic_write`)."""
    from reasoning.files import atomic_write

    with atomic_write(path) as f:
        f.write(text)


def summary(result, out: str, changes: str) -> dict:
    """The JSON report of a transformation."""
    from rpl.sexp import to_text

    def bindings(step) -> dict:
        return {k: to_text(v) for k, v in step.match.instance.bindings.items()}

    return {
        "ok": True,
        "applied": [{"rule": s.match.rule.name.name, "flaw": s.match.instance.flaw.name.name,
                     "bindings": bindings(s), "outcome": s.outcome.as_dict()} for s in result.applied],
        "rejected": [{"rule": s.match.rule.name.name, "flaw": s.match.instance.flaw.name.name,
                      "bindings": bindings(s), "why": s.why} for s in result.steps if not s.accepted],
        "diagnoses": [{"flaw": d.flaw.name.name, "bindings": {k: to_text(v) for k, v in d.bindings.items()}}
                      for d in result.diagnoses],
        "notes": result.notes,
        "before": result.before.as_dict(),
        "after": result.after.as_dict(),
        "seeds": list(result.before.seeds),
        "plan_out": out,
        "diff": changes,
        "wall_time_s": round(result.wall_time, 3),
        "warnings": run_warnings(result),
    }


def run_warnings(result) -> list[str]:
    """What the projections warned of (their traces' meta), each line once."""
    runs = [result.before, *(s.outcome for s in result.steps if s.outcome is not None)]
    return list(dict.fromkeys(w for r in runs for t in r.traces for w in t.meta.get("warnings", [])))


def short_bindings(instance) -> str:
    """The bindings of a flaw instance that are atoms, or object names, in a few words."""
    from rpl.sexp import Symbol, to_text

    out = []
    for k, v in instance.bindings.items():
        name = next((i[1] for i in v if hasattr(i, "__len__") and len(i) == 2 and i[0] is Symbol("name")),
                    None) if hasattr(v, "__iter__") and not isinstance(v, str) else None
        if name is not None or not hasattr(v, "__iter__") or isinstance(v, str):
            out.append(f"{k} = {to_text(name if name is not None else v)}")
    return ", ".join(out)


def shorten(text: str, width: int = 100) -> str:
    """One line of at most `width` characters."""
    return text if len(text) <= width else text[: width - 3] + "..."


def human(result, report: dict, args: argparse.Namespace) -> str:
    """The explanation for people."""
    from rpl.sexp import to_text

    seeds = result.before.seeds
    lines = [f"rpl transform {args.plan_file}: {len(seeds)} seeds ({seeds[0]}-{seeds[-1]})",
             f"before: {result.before.summary()}"]
    for step in result.steps:
        instance = step.match.instance
        if step.outcome is None and not step.match.why_not:
            lines.append(f"flaw {instance.flaw.name.name} again ({short_bindings(instance)}): "
                         f"rule {step.match.rule.name.name} would give a plan already projected")
            continue
        lines.append(f"flaw {instance.flaw.name.name}:")
        lines += [f"    {k} = {shorten(to_text(v))}" for k, v in instance.bindings.items()]
        lines.append(f"  rule {step.match.rule.name.name}: {step.why}")
    if not result.steps:
        lines.append("no flaw that a rule repairs")
    for note in result.notes:
        lines.append(f"  {note}")
    shown = result.diagnoses[:3]
    for d in shown:
        lines.append(f"diagnosis {d.describe()}")
    if len(result.diagnoses) > len(shown):
        lines.append(f"  ... and {len(result.diagnoses) - len(shown)} more diagnoses (--json lists them)")
    if report["diff"]:
        lines.append(report["diff"].rstrip("\n"))
    change = (result.after.duration - result.before.duration) / result.before.duration * 100 \
        if result.before.duration else 0.0
    lines.append(f"after: {result.after.summary()} ({change:+.1f} % time; {result.wall_time:.1f} s wall)")
    return "\n".join(lines)
