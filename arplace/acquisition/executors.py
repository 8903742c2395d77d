"""Where acquisition cells run: a local process pool, or a dask.distributed cluster.

Both are `concurrent.futures` executors (`submit` returns a `concurrent.futures.Future`): a
`ProcessPoolExecutor` of spawned processes that ignore SIGINT (a Ctrl-C reaches the parent,
which stops cleanly), or the executor of a dask `Client` connected to a scheduler address.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import sys
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Iterator

from rpl.sexp import InputError

CONNECT_TIMEOUT = 20.0
"""Seconds to wait for a dask scheduler."""

log = logging.getLogger(__name__)


def progress_bar(total: int, desc: str, unit: str = "trial", enabled: bool | None = None):  # -> tqdm | None
    """A tqdm bar on stderr for `total` units of work when stderr is a terminal (or when
    `enabled`), else None."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or total == 0:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        log.warning("no progress bar: tqdm is not installed")
        return None
    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, smoothing=0.05, dynamic_ncols=True)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclass(frozen=True)
class ExecutorChoice:
    """Local worker processes (`workers`) or a dask scheduler address (`scheduler`)."""

    workers: int | None = None
    scheduler: str | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and self.scheduler is not None:
            raise InputError("give a number of local workers or a scheduler address, not both")
        if self.workers is not None and (isinstance(self.workers, bool) or not isinstance(self.workers, int)
                                         or self.workers < 1):
            raise InputError(f"workers must be a positive integer, not {self.workers!r}")
        if self.scheduler is not None and (not isinstance(self.scheduler, str) or "://" not in self.scheduler):
            raise InputError(f"scheduler address {self.scheduler!r} is not of the form tcp://HOST:PORT")

    @property
    def local_workers(self) -> int:
        """Number of local processes (default: the CPU count)."""
        return self.workers or os.cpu_count() or 1

    def describe(self) -> str:
        """'processes:N' or 'dask:ADDRESS'."""
        return f"dask:{self.scheduler}" if self.scheduler else f"processes:{self.local_workers}"

    @contextlib.contextmanager
    def open(self) -> Iterator[Executor]:
        """The executor; on leaving, pending futures are cancelled and the executor shut down."""
        if self.scheduler:
            with _dask_executor(self.scheduler) as ex:
                yield ex
        else:
            with _process_executor(self.local_workers) as ex:
                yield ex


@contextlib.contextmanager
def _process_executor(workers: int) -> Iterator[Executor]:
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_ignore_sigint)
    try:
        yield ex
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown(wait=True)


@contextlib.contextmanager
def _dask_executor(address: str) -> Iterator[Executor]:
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs dask.distributed (pip install 'dask[distributed]')") from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"cannot connect to the dask scheduler at {address}: {e}") from None
    ex = client.get_executor(pure=False)
    try:
        yield ex
    except BaseException:
        ex.shutdown(wait=False)
        raise
    else:
        ex.shutdown(wait=True)
    finally:
        client.close()
