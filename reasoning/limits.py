"""The limits that keep a query from running away: the process memory a query may take, and
the largest integer that is a term.

`Engine(memory_limit=BYTES)` stops a query whose process has grown by more than BYTES since
the query started; by default `default_memory_limit()`, a quarter of the machine's memory but
at most 2 GiB, so that a left recursion stops with a message before it exhausts the machine.
Memory is the resident set size from `/proc/self/statm` (Linux); elsewhere the peak resident
size, which only grows, so the limit then bounds the process's peak.
"""

from __future__ import annotations

import os

from rpl.sexp.syntax import MAX_INTEGER_DIGITS

LARGEST_INTEGER = 10 ** MAX_INTEGER_DIGITS - 1
"""The largest integer the reader reads and the printer prints (MAX_INTEGER_DIGITS digits)."""

CELL_BYTES = 96
"""Bytes of one cell of a list of fresh variables (a pair and a variable), as measured."""

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def default_memory_limit() -> int:
    """Bytes a query may grow the process by unless told otherwise: a quarter of physical
    memory, at most 2 GiB (1 GiB where the size of memory is unknown)."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * _PAGE
    except (AttributeError, ValueError, OSError):
        return 1 << 30
    return min(2 << 30, total // 4)


def memory_in_use() -> int:
    """The process's resident memory in bytes (its peak where the current size is unknown)."""
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        pass
    try:
        import resource
        import sys
    except ImportError:  # no way to tell: the limit never triggers
        return 0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024


def megabytes(n: int) -> str:
    """`n` bytes as text for a message, e.g. `2048 MB`."""
    return f"{n / (1 << 20):.0f} MB"
