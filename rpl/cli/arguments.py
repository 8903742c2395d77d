"""Option values and output files shared by the subcommands: checked before any work starts."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from typing import Callable, Iterable, Mapping

from projection.seeds import MAX_SEED
from rpl.sexp import InputError


def seed(text: str) -> int:
    """A seed: an integer from 0 to 2^63 - 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= n <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to 2^63 - 1, not {text}")
    return n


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


def numbers(count: int | None = None, minimum: float | None = None) -> Callable[[str], tuple[float, ...]]:
    """An option type: comma-separated finite numbers (`count` of them if given, each at least
    `minimum` if given)."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if not values or (count is not None and len(values) != count) \
                or not all(math.isfinite(v) for v in values):
            want = f"{count} comma-separated numbers" if count else "comma-separated numbers"
            raise argparse.ArgumentTypeError(f"expected {want}, not {text!r}")
        if minimum is not None and min(values) < minimum:
            raise argparse.ArgumentTypeError(f"values must be at least {minimum}, not {text!r}")
        return values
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
