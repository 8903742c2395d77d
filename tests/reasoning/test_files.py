"""The one atomic file writer: temporary file, fsync, the mode open() gives, then a rename;
devices and pipes written in place, symbolic links written through."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from reasoning.files import atomic_path, atomic_write


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_a_new_file_gets_the_content_and_the_mode_of_the_umask(tmp_path, umask_027):
    path = tmp_path / "new.txt"
    with atomic_write(path) as f:
        f.write("héllo\n")
    assert path.read_bytes() == "héllo\n".encode("utf-8")
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    with atomic_write(tmp_path / "new.bin", "wb") as f:
        f.write(b"\x00\x01")
    assert (tmp_path / "new.bin").read_bytes() == b"\x00\x01"
    assert sorted(os.listdir(tmp_path)) == ["new.bin", "new.txt"]  # no temporary file left


@pytest.mark.parametrize("writer", ["file", "path"])
def test_the_content_is_fsynced_before_the_rename(tmp_path, monkeypatch, writer):
    events = []
    fsync, replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (events.append("fsync"), fsync(fd))[1])
    monkeypatch.setattr(os, "replace", lambda a, b: (events.append("replace"), replace(a, b))[1])
    if writer == "file":
        with atomic_write(tmp_path / "t.txt") as f:
            f.write("x")
    else:
        with atomic_path(tmp_path / "t.txt") as tmp:
            tmp.write_text("x")
    assert events == ["fsync", "replace"]


def test_an_existing_file_keeps_its_mode(tmp_path, umask_027):
    path = tmp_path / "old.txt"
    path.write_text("old")
    os.chmod(path, 0o604)  # more than the umask allows: open() would keep it, so do we
    with atomic_write(path) as f:
        f.write("new")
    assert path.read_text() == "new" and stat.S_IMODE(path.stat().st_mode) == 0o604


def test_a_path_writer_gets_an_empty_file_beside_the_target(tmp_path, umask_027):
    path = tmp_path / "picture.png"
    with atomic_path(path) as tmp:
        assert tmp.parent == tmp_path and tmp.exists() and tmp.stat().st_size == 0
        assert stat.S_IMODE(tmp.stat().st_mode) == 0o640
        tmp.write_bytes(b"png")
        assert not path.exists()
    assert path.read_bytes() == b"png" and os.listdir(tmp_path) == ["picture.png"]


@pytest.mark.parametrize("writer", ["file", "path"])
def test_nothing_is_half_written_when_the_writer_raises(tmp_path, writer):
    path = tmp_path / "t.txt"
    path.write_text("the old content")
    with pytest.raises(RuntimeError):
        if writer == "file":
            with atomic_write(path) as f:
                f.write("half of the new")
                raise RuntimeError("midway")
        else:
            with atomic_path(path) as tmp:
                tmp.write_text("half of the new")
                raise RuntimeError("midway")
    assert path.read_text() == "the old content" and os.listdir(tmp_path) == ["t.txt"]


def test_dev_null_stays_a_character_device():
    with atomic_write(os.devnull) as f:
        f.write("nothing")
    with atomic_path(os.devnull) as tmp:
        tmp.write_text("nothing")
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)


def test_a_symlink_stays_a_link_and_its_target_gets_the_content(tmp_path, umask_027):
    target = tmp_path / "real" / "file.txt"
    target.parent.mkdir()
    target.write_text("old")
    os.chmod(target, 0o600)
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    with atomic_write(link) as f:
        f.write("new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o600
    assert os.listdir(target.parent) == ["file.txt"]
    dangling = tmp_path / "dangling.txt"
    dangling.symlink_to(tmp_path / "real" / "made.txt")
    with atomic_path(dangling) as tmp:
        tmp.write_text("made")
    assert dangling.is_symlink() and (tmp_path / "real" / "made.txt").read_text() == "made"


def test_a_fifo_is_written_directly(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    try:
        with atomic_write(fifo) as f:
            f.write("through the pipe\n")
    finally:
        reader.join(timeout=10)
    assert got == ["through the pipe\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and os.listdir(tmp_path) == ["pipe"]


def test_an_empty_path_or_a_directory_is_refused(tmp_path):
    with pytest.raises(ValueError, match="empty name"):
        with atomic_write(""):
            pass
    with pytest.raises(ValueError, match="empty name"):
        with atomic_path(""):
            pass
    with pytest.raises(IsADirectoryError):
        with atomic_write(tmp_path):
            pass
    with pytest.raises(ValueError, match="mode"):
        atomic_write(tmp_path / "x", "a")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name", ["/proc/self/fd/{}", "/dev/fd/{}"])
def test_the_name_of_an_open_pipe_is_written_directly(name):
    read_end, write_end = os.pipe()
    try:
        with atomic_write(name.format(write_end)) as f:
            f.write("into the pipe")
        assert os.read(read_end, 100) == b"into the pipe"
    finally:
        os.close(read_end)
        os.close(write_end)


def test_dev_stdout_redirected_to_a_file_writes_that_file_not_a_new_one(tmp_path):
    out = tmp_path / "out.txt"
    script = ("from reasoning.files import atomic_write\n"
              "with atomic_write('/dev/stdout') as f:\n    f.write('the trace\\n')\n")
    with open(out, "w") as stdout:
        inode = os.fstat(stdout.fileno()).st_ino
        subprocess.run([sys.executable, "-c", script], stdout=stdout, check=True,
                       cwd=Path(__file__).resolve().parents[2])
    assert out.read_text() == "the trace\n" and out.stat().st_ino == inode
    assert os.listdir(tmp_path) == ["out.txt"]
