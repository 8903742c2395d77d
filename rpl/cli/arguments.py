"""Option values and output files shared by the subcommands: checked before any work starts.

Every count, size and standard deviation of every subcommand has a range, checked here at parse
time (`integer(lo, hi)`, `number(lo, hi)`, `numbers(...)`), so that no accepted value asks for
more work than the machine holds; the ranges are the named constants below and each option's
--help states its own. Output files are checked by `check_outputs` with the rule of the one
writer (`reasoning.files`): special files are written directly, symbolic links followed, files
of an installed package refused, and an empty name is an error (`output_file`).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import tempfile
from typing import TYPE_CHECKING, Callable, Iterable, Mapping

from projection.seeds import MAX_SEED
from reasoning import files
from rpl.sexp import InputError

if TYPE_CHECKING:
    from projection.robots import Robot


def seed(text: str) -> int:
    """A seed: an integer from 0 to 2^63 - 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= n <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to 2^63 - 1, not {text}")
    return n


def integer(lo: int, hi: int) -> Callable[[str], int]:
    """An option type: an integer from `lo` to `hi`."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= n <= hi:
            why = {1: "is not a positive number", 0: "is negative"}.get(lo, "is out of range") \
                if n < lo else "is too large"
            raise argparse.ArgumentTypeError(f"{text} {why}: expected an integer from {lo:,} to {hi:,}")
        return n
    parse.__name__ = "integer"  # argparse names the type in its messages
    parse.range = (lo, hi)  # type: ignore[attr-defined]  (the tests check every option's range)
    return parse


def number(lo: float, hi: float) -> Callable[[str], float]:
    """An option type: a finite number from `lo` to `hi`."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        if not (math.isfinite(v) and lo <= v <= hi):
            want = f"a non-negative number, at most {hi:g}" if lo == 0 else f"a number from {lo:g} to {hi:g}"
            raise argparse.ArgumentTypeError(f"expected {want}, not {text!r}")
        return v
    parse.__name__ = "number"
    parse.range = (lo, hi)  # type: ignore[attr-defined]
    return parse


def _pair(text: str) -> tuple[float, float]:
    """The two numbers of `FROM:TO`."""
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected FROM:TO, two numbers, not {text!r}") from None
    return lo, hi


def span(text: str) -> tuple[float, float]:
    """An option type: `FROM:TO`, two finite numbers."""
    lo, hi = _pair(text)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise argparse.ArgumentTypeError(f"expected FROM:TO with FROM <= TO, not {text!r}")
    return (lo, hi)


def metres_range(what: str, least: float, most: float) -> Callable[[str], tuple[float, float]]:
    """An option type: `FROM:TO`, lengths in m with `least` <= FROM <= TO <= `most`."""
    def parse(text: str) -> tuple[float, float]:
        lo, hi = _pair(text)
        if not least <= lo <= hi <= most:
            raise argparse.ArgumentTypeError(f"expected {what} {least} <= FROM <= TO <= {most} m, "
                                             f"not {text!r}")
        return (lo, hi)
    return parse


def robot_name(text: str) -> str:
    """An option type: the name of a shipped robot description."""
    from projection.robots import shipped_names

    if text not in shipped_names():
        raise argparse.ArgumentTypeError(f"unknown robot {text!r} (robots: {', '.join(shipped_names())})")
    return text


def robot_or_file(text: str) -> str:
    """An option type: the name of a shipped robot description, or the path of a file that
    holds one def-robot (read by `described_robot`)."""
    from projection.robots import shipped_names

    if text not in shipped_names() and not os.path.isfile(text):
        raise argparse.ArgumentTypeError(f"unknown robot {text!r}: neither a shipped robot "
                                         f"({', '.join(shipped_names())}) nor a robot file")
    return text


@functools.lru_cache(maxsize=8)
def described_robot(text: str) -> tuple[str, "Robot | None"]:
    """The robot name of a `robot_or_file` value and, for a file, its description: the one
    robot the file defines or uses (a robot file, or a world file with its robot); an
    InputError names the file's bad clause."""
    from projection.robotfile import file_robots
    from projection.robots import shipped_names
    from rpl.sexp import read_file

    if text in shipped_names():
        return text, None
    robots = file_robots(read_file(text))
    if len(robots) != 1:
        raise InputError(f"{text}: expected one robot (a def-robot or a use-robot), found {len(robots)}")
    (robot,) = robots.values()
    return robot.name, robot


def output_file(text: str) -> str:
    """An option type: the name of a file to write (not empty)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an output file needs a name, not an empty one")
    return text


MAX_SAMPLES = 100_000
"""Monte Carlo samples of one ARPlace (the default is 100)."""

MAX_POSITION_SIGMA = 1.0
"""Standard deviation of an object's or the robot's position, metres."""

MAX_ANGLE_SIGMA = math.pi
"""Standard deviation of a handle direction, radians."""

MAX_SEEDS = 50
"""Seeds of one transform or plan-ab run (a transformation keeps every candidate's traces)."""

MAX_TRIALS = 10_000
"""Trials or positions of one experiment's bar or training set (every trial of a run is kept
until its table is made)."""

MAX_WORKERS = 256
"""Local worker processes."""

MAX_LEVELS = 100
"""Values of a list option (uncertainty levels, training-set sizes)."""


def count(text: str) -> int:
    """A non-negative integer."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text} is negative")
    return n


def positive(text: str) -> int:
    """A positive integer."""
    n = count(text)
    if n == 0:
        raise argparse.ArgumentTypeError("0 is not a positive number")
    return n


def numbers(count: int | None = None, minimum: float | None = None,
            maximum: float | Iterable[float] | None = None,
            most: int = MAX_LEVELS) -> Callable[[str], tuple[float, ...]]:
    """An option type: comma-separated finite numbers (`count` of them if given, else at most
    `most`; each at least `minimum` and at most `maximum` if given: one bound for all, or one
    per position)."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if not values or (count is not None and len(values) != count) \
                or not all(math.isfinite(v) for v in values):
            want = f"{count} comma-separated numbers" if count else "comma-separated numbers"
            raise argparse.ArgumentTypeError(f"expected {want}, not {text!r}")
        if count is None and len(values) > most:
            raise argparse.ArgumentTypeError(f"at most {most} values, not {len(values)}")
        if minimum is not None and min(values) < minimum:
            raise argparse.ArgumentTypeError(f"values must be at least {minimum:g}, not {text!r}")
        highs = [maximum] * len(values) if not isinstance(maximum, Iterable) else list(maximum)
        for v, hi in zip(values, highs):
            if hi is not None and v > hi:
                raise argparse.ArgumentTypeError(f"{v:g} is more than the largest value, {hi:g} "
                                                 f"(in {text!r})")
        return values
    parse.__name__ = "numbers"
    return parse


def check_outputs(inputs: Iterable[str | None], outputs: Mapping[str, str | None],
                  suffixes: Mapping[str, str] = {}) -> None:
    """Raise an InputError unless every output can be written without harm: it is not an input
    of the run, no two outputs share a path, its folder exists and is writable, and it has the
    suffix its option demands (e.g. `.png`). `outputs` maps option names to paths."""
    read = {_identity(p): p for p in inputs if p}
    written: dict[tuple, str] = {}
    for option, path in outputs.items():
        if not path:
            continue
        key = _identity(path)
        if key in read:
            raise InputError(f"{option} {path}: that is an input of this run ({read[key]}); "
                             "it would be overwritten")
        if key in written:
            raise InputError(f"{option} {path}: {written[key]} writes there too")
        written[key] = option
        try:
            files.check_target(path)
        except OSError as e:
            raise InputError(f"{option} {path}: cannot write it: {e.strerror or e}") from None
        want = suffixes.get(option)
        if want and not path.lower().endswith(want):
            raise InputError(f"{option} {path}: the file name must end in {want}")
        _check_writable(option, path)


def _identity(path: str) -> tuple:
    """What makes two paths the same file: its device and inode if it exists, else its real path."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.realpath(path))


def _check_writable(option: str, path: str) -> None:
    if os.path.isdir(path):
        raise InputError(f"{option} {path}: cannot write it: it is a directory")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(f"{option} {path}: cannot write it: no such directory")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".rpl-write-check-"):
            pass
    except OSError as e:
        raise InputError(f"{option} {path}: cannot write in {folder}: {e.strerror or e}") from None
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise InputError(f"{option} {path}: cannot write it: permission denied")
