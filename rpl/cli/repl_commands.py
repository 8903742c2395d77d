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

from rpl.sexp import InputError

from rpl.cli.repl_session import Session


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
    parser.add_argument("--seed", type=int, default=None)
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
    """The task tree of `trace` as a table, one task per line, goals shortened to fit `width`."""
    import shutil

    from rpl.sexp import to_text

    from rpl.cli.project import shorten

    width = width or shutil.get_terminal_size((120, 24)).columns
    lines = [f"{'id':>4} {'status':>7} {'start':>7} {'end':>7}  goal"]
    depth: dict[int | None, int] = {None: -1}
    for task in trace.tasks.values():
        depth[task.id] = depth.get(task.parent, -1) + 1
        status = task.statuses[-1][0] if task.statuses else "-"
        started = _time_of(task, ("running",))
        ended = _time_of(task, ("done", "failed"))
        prefix = f"{task.id:>4} {status:>7} {_time(started)} {_time(ended)}  {'  ' * depth[task.id]}"
        goal = to_text(task.goal)
        if task.error is not None:
            goal += f"  ! {to_text(task.error)}"
        lines.append(prefix + shorten(goal, max(20, width - len(prefix) - 1)))
    if not trace.tasks:
        lines.append("(no tasks)")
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


@command("quit", ":quit", "end the session (so does Ctrl-D)")
def quit_(session: Session, text: str, out: TextIO) -> None:
    """End the session."""
    raise QuitRepl
