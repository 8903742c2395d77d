"""The REPL's commands (`:help`, `:load FILE`, ...): one function each, in one table.

A command is `fn(session, text, out)`: `text` is what follows its name, `out` where it prints.
Bad input is an `InputError` (one line at the prompt). Adding a command is adding a function
decorated with `@command(...)`.
"""

from __future__ import annotations

import argparse
import shlex
from dataclasses import dataclass
from typing import Callable, TextIO

from rpl.cli.arguments import MAX_SEEDS, check_outputs, integer, output_file, seed
from rpl.process import pose_term
from rpl.sexp import InputError, to_text

from rpl.cli.repl.session import Session


class QuitRepl(Exception):
    """`:quit`: end the session."""


@dataclass(frozen=True)
class Command:
    """A REPL command: its name, a usage line, one line of help and its function."""

    name: str
    usage: str
    help: str
    run: Callable[[Session, str, TextIO], None]
    needs_more: Callable[[str], bool] | None = None  # for commands whose argument spans lines


COMMANDS: dict[str, Command] = {}


def command(name: str, usage: str, help: str, needs_more: Callable[[str], bool] | None = None):
    """Register the decorated function as the command `:NAME`."""
    def register(fn: Callable[[Session, str, TextIO], None]):
        COMMANDS[name] = Command(name, usage, help, fn, needs_more)
        return fn
    return register


def split_command(text: str) -> tuple[str, str]:
    """`:load a.rpl` -> ('load', 'a.rpl')."""
    name, _, rest = text.strip()[1:].partition(" ")
    return name.strip(), rest.strip()


def find_command(name: str) -> Command:
    """The command called `name`; an unknown name is an InputError listing the known ones."""
    try:
        return COMMANDS[name]
    except KeyError:
        known = " ".join(f":{n}" for n in COMMANDS)
        raise InputError(f"unknown command :{name} (commands: {known})") from None


def run_command(session: Session, text: str, out: TextIO) -> None:
    """Run the command line `text` (starting with ':')."""
    name, rest = split_command(text)
    find_command(name).run(session, rest, out)


def command_needs_more(text: str) -> bool:
    """True if the command line `text` is incomplete (only commands that take code can be)."""
    name, rest = split_command(text)
    cmd = COMMANDS.get(name)
    return cmd is not None and cmd.needs_more is not None and cmd.needs_more(rest)


class _Options(argparse.ArgumentParser):
    """Options of a command: errors are InputErrors, not exits."""

    def error(self, message: str):
        raise InputError(f":{self.prog}: {message} (usage: {COMMANDS[self.prog].usage})")


def _words(text: str) -> list[str]:
    try:
        return shlex.split(text)
    except ValueError as e:
        raise InputError(f"cannot split {text!r}: {e}") from None


def _one_path(name: str, text: str) -> str:
    words = _words(text)
    if len(words) != 1:
        raise InputError(f":{name} takes one file (usage: {COMMANDS[name].usage})")
    return words[0]


def _no_arguments(name: str, text: str) -> None:
    if text:
        raise InputError(f":{name} takes no arguments, given {text!r}")


# -- the commands

@command("help", ":help", "this list")
def help_(session: Session, text: str, out: TextIO) -> None:
    """Print the commands, the keys while answers are shown, and how to write queries."""
    width = max(len(c.usage) for c in COMMANDS.values())
    lines = ["Type a query such as (member ?x (1 2)); it may span lines until its parentheses",
             "balance. After an answer: ; or space for the next one, Enter to stop. Ctrl-C",
             "stops a running query, Ctrl-D (or :quit) ends the session. Tab completes names.",
             "The query language: docs/reasoning.md.", ""]
    lines += [f"  {c.usage:<{width}}  {c.help}" for c in COMMANDS.values()]
    out.write("\n".join(lines) + "\n")


@command("load", ":load FILE", "load a plan (and its world), clause, rule or world file")
def load(session: Session, text: str, out: TextIO) -> None:
    """Load the file and say what it held."""
    out.write(session.load(_one_path("load", text)) + "\n")


@command("project", ":project [--seed S]", "project the loaded plan again and query its trace")
def project(session: Session, text: str, out: TextIO) -> None:
    """Project the loaded plan; the new trace replaces the one queried."""
    parser = _Options(prog="project", add_help=False)
    parser.add_argument("--seed", type=seed, default=None)
    options = parser.parse_args(_words(text))
    out.write(session.project(options.seed).headline() + "\n")


@command("tasks", ":tasks", "the task tree of the trace, with statuses and times")
def tasks(session: Session, text: str, out: TextIO) -> None:
    """Print every task of the trace: id, status, start and end time, goal (indented by depth)."""
    _no_arguments("tasks", text)
    if session.trace is None:
        raise InputError("no trace: give rpl repl a PLAN or --trace FILE, or :load and :project")
    out.write(task_table(session.trace) + "\n")


def task_table(trace, width: int | None = None) -> str:
    """The task tree of `trace` as a table, one task per line, goals shortened to fit `width`:
    the first MAX_TABLE_LINES tasks (the rest counted), indented to MAX_INDENT levels (deeper
    ones show their depth as `[N]`), as `rpl project` prints it."""
    import itertools
    import shutil

    from rpl.sexp import to_text

    from rpl.cli.project import MAX_INDENT, MAX_TABLE_LINES, shorten

    width = width or shutil.get_terminal_size((120, 24)).columns
    lines = [f"{'id':>4} {'status':>7} {'start':>7} {'end':>7}  goal"]
    depth: dict[int | None, int] = {None: -1}
    for task in itertools.islice(trace.tasks.values(), MAX_TABLE_LINES):
        depth[task.id] = d = depth.get(task.parent, -1) + 1
        status = task.statuses[-1][0] if task.statuses else "-"
        started = _time_of(task, ("running",))
        ended = _time_of(task, ("done", "failed"))
        indent = "  " * d if d <= MAX_INDENT else "  " * MAX_INDENT + f"[{d}] "
        prefix = f"{task.id:>4} {status:>7} {_time(started)} {_time(ended)}  {indent}"
        goal = to_text(task.goal)
        if task.error is not None:
            goal += f"  ! {to_text(task.error)}"
        lines.append(prefix + shorten(goal, max(20, width - len(prefix) - 1)))
    if not trace.tasks:
        lines.append("(no tasks)")
    if len(trace.tasks) > MAX_TABLE_LINES:
        lines.append(f"... {len(trace.tasks) - MAX_TABLE_LINES} more tasks (the trace has them all: query them)")
    return "\n".join(lines)


def _time_of(task, statuses: tuple[str, ...]) -> float | None:
    return next((t for s, t in reversed(task.statuses) if s in statuses), None)


def _time(t: float | None) -> str:
    return f"{t:7.1f}" if t is not None else f"{'-':>7}"


def _hy_needs_more(text: str) -> bool:
    """True if the Hy code `text` ends before its last form does."""
    import hy

    try:
        for _ in hy.read_many(text):
            pass
    except hy.PrematureEndOfInput:
        return True
    except Exception:  # malformed: evaluating it reports the error
        return False
    return False


@command("hy", ":hy EXPR", "evaluate Hy code with `engine` and `trace` bound", _hy_needs_more)
def hy_(session: Session, text: str, out: TextIO) -> None:
    """Evaluate the Hy forms of `text` in the session's namespace; print the last value."""
    import hy

    namespace = session.hy_namespace
    namespace.update(engine=session.engine, trace=session.trace, session=session)
    namespace.setdefault("exit", _exit)  # site's exit() and quit() would close standard input
    namespace.setdefault("quit", _exit)
    try:
        value = None
        for model in hy.read_many(text):
            value = hy.eval(model, namespace)
    except SystemExit as e:
        raise InputError(f"hy: the code called sys.exit({e.code!r}); use :quit to leave") from None
    except Exception as e:  # the user's code: any error is one line
        first = next((line for line in str(e).splitlines() if line.strip()), "")
        raise InputError(f"hy: {type(e).__name__}: {first}".rstrip(": ")) from None
    if value is not None:
        out.write(hy.repr(value) + "\n")


def _exit(code=None):
    raise SystemExit(code)


@command("flaws", ":flaws", "the flaws of the trace: the shipped rules' and those loaded")
def flaws(session: Session, text: str, out: TextIO) -> None:
    """Find the flaws of the current trace and say which rule repairs each."""
    from rules.matching import find_flaws, reasoner

    _no_arguments("flaws", text)
    if session.trace is None:
        raise InputError("no trace: :project the loaded plan or give --trace")
    rules = session.rules()
    places = session.places()
    found = find_flaws(reasoner(session.trace, places, rules), rules)
    for instance in found:
        repairs = ", ".join(r.name.name for r in rules.rules_for(instance.flaw.name)) or "none (a diagnosis)"
        out.write(f"{instance.describe()}\n  repaired by: {repairs}\n")
    for evaluation in places.evaluations:
        out.write(f"  {evaluation.describe()}\n")
    if not found:
        out.write("no flaws.\n")


@command("transform", ":transform [--seeds K]",
         "run the planner on the loaded plan: explanation, diff; Plan B becomes the loaded plan")
def transform(session: Session, text: str, out: TextIO) -> None:
    """Transform the loaded plan and make the result the loaded plan."""
    from rules.planner import Planner, WorldRunner

    options = _Options(prog="transform", add_help=False)
    options.add_argument("--seeds", type=integer(1, MAX_SEEDS), default=3)
    args = options.parse_args(_words(text))
    if session.plan is None:
        raise InputError("no plan is loaded: give rpl repl a PLAN or use :load FILE")
    program = session.plan.program
    main = program.main_plan()
    seeds = range(session.seed, session.seed + args.seeds)
    with WorldRunner(program, session.world_spec(), main.name.name, threshold=session.threshold) as runner:
        result = Planner(program, session.rules(), runner, seeds).run()
    out.write(f"before: {result.before.summary()}\n")
    for step in result.steps:
        if step.outcome is not None or step.match.why_not:
            out.write(f"flaw {step.match.instance.describe()}\n  rule {step.match.rule.name.name}: {step.why}\n")
    for note in result.notes:
        out.write(f"  {note}\n")
    for path, code in result.replacements.items():
        if program.replacements.get(path) != code:
            out.write(f"+ (replace-task-code {to_text(path)}\n+   {to_text(code)})\n")
    out.write(f"after: {result.after.summary()}\n")
    program.replacements = dict(result.replacements)
    if result.applied:
        out.write("the transformed plan is now the loaded plan (:project projects it)\n")


@command("place", ":place OBJ [--arm A] [--png P]",
         "the ARPlace of the object's current belief: a text heat map (and a picture)")
def place(session: Session, text: str, out: TextIO) -> None:
    """Show the ARPlace of one object as the trace last believed it."""
    from arplace.textmap import text_map
    from rpl.arplace_locations import PickUp, merged_place
    from rpl.place_predicates import last_beliefs

    options = _Options(prog="place", add_help=False)
    options.add_argument("object")
    options.add_argument("--arm")
    options.add_argument("--png", type=output_file)
    args = options.parse_args(_words(text))
    if session.trace is None:
        raise InputError("no trace: :project the loaded plan or give --trace")
    arms = tuple(session.model().arms)
    if args.arm is None:
        args.arm = arms[0]
    elif args.arm not in arms:
        raise InputError(f":place --arm {args.arm}: the model has no such arm (arms: {', '.join(arms)})")
    inputs = [session.plan.path if session.plan else None, session.world.path if session.world else None,
              session.trace_path]
    check_outputs(inputs, {"--png": args.png}, {"--png": ".png"})
    belief = last_beliefs(session.trace).get(args.object)
    if belief is None:
        raise InputError(f":place: the trace has no belief about an object named {args.object}")
    found = merged_place(session.model(), session.world_spec(), [PickUp(args.object, belief, args.arm)],
                         seed=session.seed)
    if found is None:
        raise InputError(f":place: {args.object} is outside the ARPlace model's range from every table edge")
    arplace, _ = found
    pose, p = arplace.best_pose()
    out.write(f"{args.object} ({args.arm} arm): best base pose {to_text(pose_term(pose))}, P {p:.2f}\n")
    out.write(text_map(arplace) + "\n")
    if args.png:
        from arplace.plots import plot_arplace

        plot_arplace(arplace, args.png)


@command("quit", ":quit", "end the session (so does Ctrl-D)")
def quit_(session: Session, text: str, out: TextIO) -> None:
    """End the session."""
    raise QuitRepl
