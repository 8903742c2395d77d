"""Writing a file all at once: a reader sees the old content or the new, never half of it.

    with atomic_write("run.jsonl") as f:          # text, UTF-8; "wb" for bytes
        f.write(text)
    with atomic_path("plot.png") as tmp:          # for writers that want a path
        fig.savefig(tmp, format="png")

The rule, for a target path P:
- An empty P is a ValueError (an ordinary open() would say only "No such file").
- The content goes to a new temporary file `.NAME.XXXXXXXX.tmp` in P's directory (so on the
  same file system), is flushed and fsynced, and then `os.replace`s P. If the body of the
  `with` raises, the temporary file is removed and P is untouched.
- The permission bits are those an ordinary open(P, "w") would leave: an existing file keeps
  its own, a new one gets 0o666 less the umask. (The owner is whoever writes; the directory
  is not fsynced, so a crash may lose the rename, but never leaves a half-written P.)
- If P is a symbolic link, the file it points to (all links followed) is replaced and the link
  stays a link, as open() writes through a link.
- If P is an existing character or block device, FIFO or socket (/dev/null, a named pipe), or
  leads through /proc (/dev/stdout, /dev/fd/N: the name of a file some process has open), it is
  opened and written directly: it cannot be replaced (or should not be: the process would go
  on writing to the old file), and a reader of a pipe sees each write as it comes.
- If P (its links followed) lies inside a Python package installed beside this one (a folder
  holding `__init__.py` below the folder where `reasoning` is installed: site-packages, or a
  checkout's root), it is refused with `PackageDataError`: writing there would replace a shipped
  rule file, model or module, and every later run would read the replacement.
- A directory is IsADirectoryError; other failures are the OSError that caused them.

`check_target(P)` applies the same rule without writing, for a command that checks its outputs
before it starts. Every file written is noted in the innermost `recording()` block around the
write (the `rpl` command runs each subcommand in one and lists what it collected, so that no
command can forget a file); a writer other than these two (an SQLite store) notes its file
with `record_written`.

    with recording() as written:
        run_the_command()
    for path in written.paths: ...
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import secrets
import stat
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO


class PackageDataError(PermissionError):
    """An output path that names a file of an installed Python package (see the module)."""


@dataclass
class Written:
    """The files a command wrote, in the order first written: `record(path)` each (a file
    written twice is listed once); `paths` lists them, as their writers named them."""

    paths: list[str] = field(default_factory=list)

    def record(self, path: str | os.PathLike) -> str:
        """Note that `path` was written; return it as a string."""
        name = os.fspath(path)
        if name not in self.paths:
            self.paths.append(name)
        return name


_RECORDING: contextvars.ContextVar[Written | None] = contextvars.ContextVar("written", default=None)
"""The `Written` of the innermost `recording()` block of this thread, if any."""


@contextlib.contextmanager
def recording() -> Iterator[Written]:
    """A `Written` that collects every file written inside the `with` block (by `atomic_write`,
    `atomic_path` and `record_written`; a block inside it collects its own files instead)."""
    written = Written()
    token = _RECORDING.set(written)
    try:
        yield written
    finally:
        _RECORDING.reset(token)


def record_written(path: str | os.PathLike) -> None:
    """Note in the innermost `recording()` block, if any, that `path` was written (for writers
    that do not use `atomic_write`, such as a database that grows as it goes)."""
    written = _RECORDING.get()
    if written is not None:
        written.record(path)


def check_target(path: str | os.PathLike) -> None:
    """Raise the error writing `path` would raise for its name (empty, a directory, package
    data), without writing anything."""
    _target(path)


def atomic_write(path: str | os.PathLike, mode: str = "w", *,
                 encoding: str = "utf-8") -> contextlib.AbstractContextManager[IO]:
    """A file object open for writing (`mode` "w" for text in `encoding`, "wb" for bytes) whose
    content replaces `path` when the `with` block ends without an exception (see the module)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes with mode 'w' or 'wb', not {mode!r}")
    return _atomic_write(path, mode, encoding)


@contextlib.contextmanager
def _atomic_write(path: str | os.PathLike, mode: str, encoding: str) -> Iterator[IO]:
    target, in_place = _target(path)
    if in_place:
        with open(target, mode, **_text_options(mode, encoding)) as f:
            yield f
        record_written(path)
        return
    fd, tmp = _create_beside(target)
    try:
        with os.fdopen(fd, mode, **_text_options(mode, encoding)) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
        raise
    record_written(path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A path for a writer that takes one (it exists, empty, with the right mode); when the
    `with` block ends without an exception, the file there replaces `path` (see the module)."""
    target, in_place = _target(path)
    if in_place:
        yield Path(target)
        record_written(path)
        return
    fd, tmp = _create_beside(target)
    os.close(fd)
    try:
        yield Path(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
        raise
    record_written(path)


def _text_options(mode: str, encoding: str) -> dict:
    return {} if "b" in mode else {"encoding": encoding}


def _target(path: str | os.PathLike) -> tuple[str, bool]:
    """The file that writing `path` writes, and whether it is written in place: `path` itself
    for a device, FIFO or socket or a name of an open file (below), else `path` with every
    symbolic link followed."""
    name = os.fspath(path)
    if not name:
        raise ValueError("cannot write a file with an empty name")
    try:
        mode = os.stat(name).st_mode  # follows links as open() does, /proc's too
    except OSError:
        mode = None
    if mode is not None and stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), name)
    if (mode is not None and not stat.S_ISREG(mode)) or _names_an_open_file(name):
        return name, True
    real = os.path.realpath(name)
    package = _package_holding(real)
    if package is not None:
        raise PackageDataError(errno.EPERM, f"it is a file of the installed package '{package}', "
                               "not an output; write it elsewhere", name)
    return real, False


INSTALLED_HERE = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
"""The folder this package is installed in (site-packages, or a checkout's root)."""


def _package_holding(real: str) -> str | None:
    """The dotted name of the package folder below INSTALLED_HERE that holds `real`, if any."""
    rel = os.path.relpath(real, INSTALLED_HERE)
    if rel.startswith(os.pardir) or os.path.isabs(rel):
        return None
    parts = rel.split(os.sep)[:-1]
    folder = INSTALLED_HERE
    if not parts or not os.path.isfile(os.path.join(folder, parts[0], "__init__.py")):
        return None
    return ".".join(parts)


def _names_an_open_file(name: str) -> bool:
    """True if `name` leads through /proc (/dev/stdout, /dev/fd/N, /proc/self/fd/N): such a
    link stands for a file a process has open, which is written, not replaced."""
    for _ in range(40):  # the kernel's limit on links in a row
        folder = os.path.realpath(os.path.dirname(os.path.abspath(name)))
        if folder == "/proc" or folder.startswith("/proc/"):
            return True
        if not os.path.islink(name):
            return False
        name = os.path.join(folder, os.readlink(name))
    return False


def _create_beside(target: str) -> tuple[int, str]:
    """A new file `.NAME.XXXXXXXX.tmp` beside `target`, open for writing, with the permission
    bits of `target` if it exists, else 0o666 less the umask (the kernel applies it)."""
    folder, base = os.path.split(target)
    base = base[:200]  # a long name leaves room for the temporary name's additions
    try:
        keep = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        keep = None
    for _ in range(100):
        tmp = os.path.join(folder, f".{base}.{secrets.token_hex(4)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        if keep is not None:
            try:
                os.fchmod(fd, keep)
            except BaseException:
                os.close(fd)
                _remove(tmp)
                raise
        return fd, tmp
    raise FileExistsError(errno.EEXIST, f"no free temporary file name beside {base}", folder)


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass


__all__ = ["PackageDataError", "Written", "atomic_path", "atomic_write", "check_target", "record_written",
           "recording"]
