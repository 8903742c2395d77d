"""Every file a command writes is listed: the one writer notes each, and `rpl` prints one
`wrote: PATH` line per file after the command (on stderr with --json), also when it fails."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from reasoning.files import atomic_path, atomic_write, record_written, recording
from rpl.cli import main
from tests.conftest import EXAMPLES
from tests.rpl.test_learn_place import model_file, synthetic_trials  # noqa: F401 (fixtures)

WORLD = EXAMPLES / "worlds" / "two-cups.rpl"
SHORT_PLAN = f'(use-world "{WORLD}")\n(def-plan look () (perceive (an object (name cup-1))))\n'
"""A plan whose run lasts a simulated second or two: a video of a few frames."""


def files_under(folder: Path) -> dict[str, tuple]:
    """Each file below `folder` (relative name) with what changes when it is written."""
    return {str(p.relative_to(folder)): (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


def written_since(before: dict, folder: Path) -> set[str]:
    return {name for name, stamp in files_under(folder).items() if before.get(name) != stamp}


def listed(text: str, folder: Path) -> set[str]:
    return {os.path.relpath(os.path.join(folder, line[len("wrote: "):]), folder)
            for line in text.splitlines() if line.startswith("wrote: ")}


COMMANDS = {  # each writes every output it has, into the current folder
    "project": ["project", "look.rpl", "--trace-out", "t.jsonl", "--snapshot", "s.png", "--html", "r.html",
                "--video", "v.gif", "--video-fps", "1"],
    "transform": ["transform", str(EXAMPLES / "two-cups.rpl"), "--seeds", "1", "-o", "b.rpl",
                  "--html", "b.html"],
    "place": ["place", "--object", "0.2,1.5", "--png", "p.png"],
    "view": ["view", "t.jsonl", "-o", "t.html"],
    "evaluate": ["evaluate", "least-commitment", "--out", "out"],
    "learn": ["learn", "--arm", "right", "--poses", "2x3", "--dx-obj", "0.15:0.25", "--dpsi-obj=-0.6:0.6", "--grid", "6x9",
              "--workers", "1", "--tolerance-configs", "0", "--height-stands", "0", "--db", "d.sqlite", "-o", "m.npz",
              "--plots", "plots"],
}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A folder (the current one) with a short plan and its trace."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "look.rpl").write_text(SHORT_PLAN)
    assert main(["project", "look.rpl", "--trace-out", "t.jsonl"]) == 0
    return tmp_path


@pytest.mark.parametrize("as_json", [False, True], ids=["text", "json"])
@pytest.mark.parametrize("name", [n for n in COMMANDS if n != "learn"])
def test_every_file_a_command_writes_is_listed(folder, capsys, name, as_json):
    capsys.readouterr()
    before = files_under(folder)
    code = main(COMMANDS[name] + (["--json"] if as_json else []))
    out, err = capsys.readouterr()
    assert code == 0, err
    appeared = written_since(before, folder)
    assert appeared and listed(err if as_json else out, folder) == appeared
    assert not listed(out if as_json else err, folder)


def test_learn_lists_its_model_plots_and_trial_store(tmp_path, capsys, monkeypatch, synthetic_trials):  # noqa: F811
    monkeypatch.chdir(tmp_path)
    code = main(COMMANDS["learn"])
    out, err = capsys.readouterr()
    assert code == 0, err
    appeared = written_since({}, tmp_path)
    assert {"m.npz", "d.sqlite", "plots/modes-right.png"} <= appeared
    assert listed(out, tmp_path) == appeared


def test_files_written_before_a_failure_are_listed_too(tmp_path, capsys, monkeypatch):
    """A command that fails after writing a file still says which files it wrote."""
    from rpl.cli import project

    def fails(args):
        with atomic_write(tmp_path / "half.txt") as f:
            f.write("written")
        raise KeyboardInterrupt

    monkeypatch.setattr(project, "run", fails)
    assert main(["project", "x.rpl"]) == 130
    out, err = capsys.readouterr()
    assert out == f"wrote: {tmp_path / 'half.txt'}\n" and err.strip().endswith("interrupted")


def test_the_writer_notes_each_file_in_the_innermost_recording(tmp_path):
    with recording() as outer:
        with atomic_write(tmp_path / "a") as f:
            f.write("a")
        with recording() as inner:
            with atomic_path(tmp_path / "b") as p:
                p.write_text("b")
            with atomic_write(os.devnull) as f:
                f.write("c")
        record_written(tmp_path / "a")  # a file written twice is listed once
        with pytest.raises(ZeroDivisionError), atomic_write(tmp_path / "failed") as f:
            1 / 0
    assert outer.paths == [str(tmp_path / "a")] and inner.paths == [str(tmp_path / "b"), os.devnull]


def test_the_repl_lists_the_files_each_input_wrote(folder, capsys, monkeypatch):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO(":place cup-1 --png p.png\n(true)\n"))
    capsys.readouterr()
    assert main(["repl", "--trace", "t.jsonl"]) == 0
    out = capsys.readouterr().out
    assert out.count("wrote: ") == 1 and "wrote: p.png\ntrue.\n" in out
