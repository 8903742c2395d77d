"""The REPL on a terminal: prompt_toolkit's line editor with history, completion and
highlighting, and answers shown one at a time.

Imported only when the REPL runs on a terminal (it imports prompt_toolkit and pygments).
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Iterable, Iterator, TextIO

from prompt_toolkit import PromptSession
from prompt_toolkit.completion import CompleteEvent, Completer, Completion, PathCompleter
from prompt_toolkit.document import Document
from prompt_toolkit.filters import is_searching
from prompt_toolkit.history import FileHistory, History, InMemoryHistory
from prompt_toolkit.key_binding import KeyBindings
from prompt_toolkit.lexers import PygmentsLexer
from pygments.lexers.lisp import CommonLispLexer

from rpl.cli.query import answer_text
from rpl.cli.repl.commands import COMMANDS, QuitRepl, command_needs_more
from rpl.cli.repl.completion import complete
from rpl.cli.repl.reading import is_command, needs_more
from rpl.cli.repl.session import Session

PROMPT, CONTINUATION = "?- ", "|  "
NEXT_KEYS = frozenset(";n r\t")      # as in SWI-Prolog: the next solution
STOP_KEYS = frozenset("\r\n.ca\x04")  # Enter, '.', c, a, Ctrl-D: stop here


def history_path(environ: os._Environ | dict) -> str:
    """The history file: `$XDG_STATE_HOME/rpl/history`, else `$XDG_DATA_HOME/rpl/history`,
    else `~/.local/state/rpl/history` (relative XDG paths are ignored, as the spec says)."""
    for variable in ("XDG_STATE_HOME", "XDG_DATA_HOME"):
        base = environ.get(variable, "")
        if os.path.isabs(base):
            return os.path.join(base, "rpl", "history")
    home = environ.get("HOME") or os.path.expanduser("~")
    return os.path.join(home, ".local", "state", "rpl", "history")


def open_history(path: str, err: TextIO) -> History:
    """A history kept in the file at `path`; in memory (with a warning) if it cannot be written."""
    try:
        os.makedirs(os.path.dirname(path), mode=0o700, exist_ok=True)
        with open(path, "a", encoding="utf-8"):
            pass
    except OSError as e:
        err.write(f"rpl repl: history is not saved: cannot write {path}: {e.strerror or e}\n")
        return InMemoryHistory()
    return FileHistory(path)


class SessionCompleter(Completer):
    """prompt_toolkit's side of `completion.complete`; file names after `:load`."""

    def __init__(self, names: Callable[[], dict[str, str]]):
        self.names = names
        self.paths = PathCompleter(expanduser=True)

    def get_completions(self, document: Document, event: CompleteEvent) -> Iterator[Completion]:
        """Completions of the word before the cursor."""
        before = document.text_before_cursor
        stripped = before.lstrip()
        if stripped.startswith(":load "):
            argument = stripped[len(":load "):].lstrip()
            yield from self.paths.get_completions(Document(argument, len(argument)), event)
            return
        for c in complete(before, document.text, self.names(), COMMANDS):
            yield Completion(c.text, -c.replace, display_meta=c.kind)


def input_needs_more(text: str) -> bool:
    """True if Enter should start a new line rather than run `text`."""
    return command_needs_more(text) if is_command(text) else needs_more(text)


def key_bindings() -> KeyBindings:
    """Enter runs the input once it is complete, else starts a new line."""
    bindings = KeyBindings()

    @bindings.add("enter", filter=~is_searching)
    def _enter(event) -> None:
        buffer = event.current_buffer
        if input_needs_more(buffer.text):
            buffer.insert_text("\n")
        else:
            buffer.validate_and_handle()

    return bindings


def prompt_session(session: Session, err: TextIO) -> PromptSession:
    """The line editor: `?- ` prompt, history file, completion, Common Lisp highlighting."""
    return PromptSession(
        PROMPT,
        multiline=True,
        prompt_continuation=CONTINUATION,
        key_bindings=key_bindings(),
        history=open_history(history_path(os.environ), err),
        completer=SessionCompleter(session.completion_names),
        complete_while_typing=False,
        lexer=PygmentsLexer(CommonLispLexer),
    )


def read_key() -> str:
    """What the terminal has for us, without echo: one key press, or several typed ahead
    (Ctrl-C still interrupts); `Keys` hands them out one at a time."""
    try:
        import termios
        import tty
    except ImportError:  # no POSIX terminal: a line stands for its first key
        line = sys.stdin.readline()
        return line[:1] or "\x04"
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd, termios.TCSANOW)  # TCSAFLUSH would drop keys typed ahead
        data = os.read(fd, 16)
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
    return data.decode("utf-8", "replace") or "\x04"


class Keys:
    """Key presses one at a time from `read` (which may return several typed ahead: `;;;`
    is three answers asked for, none lost); an escape sequence (an arrow key) is one key."""

    def __init__(self, read: Callable[[], str] = read_key):
        self.read, self.pending = read, ""

    def __call__(self) -> str:
        if not self.pending:
            self.pending = self.read()
        if self.pending.startswith("\x1b"):
            key, self.pending = self.pending, ""
        else:
            key, self.pending = self.pending[:1], self.pending[1:]
        return key


def step_answers(solutions: Iterable[dict], out: TextIO, key: Callable[[], str] | None = None) -> None:
    """Show the solutions one at a time, as a Prolog toplevel does.

    Each answer is shown before the next is looked for; if there is none, it ends in `.`,
    else the user chooses: `;` (space, n, r, Tab) for the next one, Enter (`.`, c, a) to stop.
    """
    key = key or Keys()
    it = iter(solutions)
    current = next(it, None)
    if current is None:
        out.write("no.\n")
        return
    while True:
        text = answer_text(current)
        out.write(text)
        out.flush()
        try:
            following = next(it, None)
        except BaseException:  # the answer stays; the caller reports what ended the search
            out.write(" ;\n")
            raise
        if following is None:
            out.write(".\n")
            return
        if not _wants_next(out, key, text):
            out.write(".\n")
            return
        out.write(" ;\n")
        current = following


def _wants_next(out: TextIO, key: Callable[[], str], answer: str) -> bool:
    """Wait for the user's choice after `answer`: True for the next solution."""
    while True:
        try:
            pressed = key()
        except KeyboardInterrupt:
            return False
        if pressed in NEXT_KEYS:
            return True
        if pressed in STOP_KEYS:
            return False
        out.write(f"\n% ; or space: next solution, Enter: stop (not {pressed!r})\n{answer}")
        out.flush()


def interact(session: Session, evaluate: Callable[[str, Callable], bool],
             out: TextIO = sys.stdout, err: TextIO = sys.stderr) -> int:
    """Read, run and answer on the terminal until `:quit` or Ctrl-D."""
    editor = prompt_session(session, err)
    err.write("rpl repl: type a query, :help for commands, Ctrl-D or :quit to leave\n")

    keys = Keys()  # keys typed ahead during one query's answers wait for the next answer

    def answers(solutions: Iterable[dict]) -> None:
        step_answers(solutions, out, keys)

    while True:
        try:
            try:
                text = editor.prompt()
            except KeyboardInterrupt:  # Ctrl-C while editing: drop the line
                continue
            except EOFError:
                out.write("\n")
                return 0
            evaluate(text, answers)
        except QuitRepl:
            return 0
        except KeyboardInterrupt:  # between reading and running: nothing to stop
            err.write("% interrupted\n")
