"""pybullet, without the build banner it prints on standard error at import and connect.

The banner would break the promise of one-line errors on the command line, so the package
imports pybullet and opens its clients through here.
"""

from __future__ import annotations

import contextlib
import os
import sys
from typing import Iterator


@contextlib.contextmanager
def _fd_silenced(fd: int = 2) -> Iterator[None]:
    """Send what C code writes to file descriptor `fd` (2, or 1) to /dev/null for the duration
    (C writes there whatever Python's sys.stderr is, even when a test harness captures it)."""
    try:
        os.fstat(fd)
    except OSError:  # no such file descriptor at all: nothing to hide
        yield
        return
    import ctypes

    libc = ctypes.CDLL(None)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    libc.fflush(None)
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), fd)
            try:
                yield
            finally:
                libc.fflush(None)
    finally:
        os.dup2(saved, fd)
        os.close(saved)


with _fd_silenced():
    import pybullet

TIME_STEP = 1.0 / 120.0
"""Physics step (s) of a simulation. Twice Bullet's default 1/240 s (REFERENCE_TIME_STEP): the
1,122 trials of the success maps (benchmarks/projection.py --map) and the 5,984 cells of an
ARPlace acquisition end alike trial by trial at both, and a projection takes half the steps."""
REFERENCE_TIME_STEP = 1.0 / 240.0
"""Bullet's default step, which the reference implementation (`World(fast=False)`) keeps."""


@contextlib.contextmanager
def silenced() -> Iterator[None]:
    """Hide what Bullet prints on standard output and error for the duration (its URDF
    importer's warnings, which would break one-line errors)."""
    with _fd_silenced(1), _fd_silenced(2):
        yield


def connect_direct() -> int:
    """A new headless (DIRECT) physics client."""
    with _fd_silenced():
        return pybullet.connect(pybullet.DIRECT)
