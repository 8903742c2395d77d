"""`rpl view`, `rpl project --html/--video` and `rpl transform --html` on the command line:
the files they write, and one-line errors with nothing written for bad input."""

from __future__ import annotations

import json

import pytest

from rpl.cli import main
from tests.view.conftest import EXAMPLES

LOOK = """(use-world "{world}")
(def-plan look ()
  (perceive (an object (type cup) (name cup-1))))
"""


@pytest.fixture
def look_plan(tmp_path):
    """A plan of one look (1.2 s simulated): a video of it has a few frames."""
    path = tmp_path / "look.rpl"
    path.write_text(LOOK.format(world=EXAMPLES / "worlds" / "two-cups.rpl"))
    return path


def test_rpl_view_writes_the_page(plan_a_trace, tmp_path, cli):
    out = tmp_path / "page.html"
    code, report, _ = cli("view", str(plan_a_trace), "-o", str(out))
    assert code == 0 and report["page"] == str(out) and report["tasks"] == 13
    assert out.stat().st_size == report["bytes"] > 1_000_000  # plotly's bundle is inline


def bad_view(capsys, *args):
    code = main(["view", *args])
    err = capsys.readouterr().err
    return code, err.strip().splitlines()


def test_a_trace_of_another_version_is_one_line_at_its_file(plan_a_trace, tmp_path, capsys):
    other = tmp_path / "other.jsonl"
    other.write_text(plan_a_trace.read_text().replace('"version": 1', '"version": 9', 1))
    out = tmp_path / "other.html"
    code, lines = bad_view(capsys, str(other), "-o", str(out))
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"{other}:1:1: trace format version 9")
    assert not out.exists()


def test_a_truncated_trace_is_one_line_at_its_last_line(plan_a_trace, tmp_path, capsys):
    cut = tmp_path / "cut.jsonl"
    text = plan_a_trace.read_text()
    cut.write_text(text[: len(text) // 2])
    out = tmp_path / "cut.html"
    code, lines = bad_view(capsys, str(cut), "-o", str(out))
    assert code == 2 and len(lines) == 1 and "truncated trace" in lines[0]
    assert lines[0].startswith(f"{cut}:{text[: len(text) // 2].count(chr(10)) + 1}:")
    assert not out.exists() and list(tmp_path.iterdir()) == [cut]  # no temporary file left


def test_a_page_over_its_own_trace_is_refused(plan_a_trace, capsys):
    before = plan_a_trace.read_bytes()
    code, lines = bad_view(capsys, str(plan_a_trace), "-o", str(plan_a_trace))
    assert code == 2 and len(lines) == 1 and "that is an input of this run" in lines[0]
    assert plan_a_trace.read_bytes() == before


def test_a_video_over_the_plan_is_refused(look_plan, capsys):
    code = main(["project", str(look_plan), "--video", str(look_plan)])
    assert code == 2 and "that is an input" in capsys.readouterr().err


def test_a_video_needs_a_video_suffix(look_plan, tmp_path, capsys):
    code = main(["project", str(look_plan), "--video", str(tmp_path / "run.avi")])
    assert code == 2 and "must end in .mp4 or .gif" in capsys.readouterr().err
    assert not (tmp_path / "run.avi").exists()


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_the_video_does_not_change_the_run(look_plan, tmp_path, suffix, capsys):
    plain, filmed, video = tmp_path / "plain.jsonl", tmp_path / "filmed.jsonl", tmp_path / f"run{suffix}"
    assert main(["project", str(look_plan), "--trace-out", str(plain)]) == 0
    capsys.readouterr()
    assert main(["project", str(look_plan), "--json", "--trace-out", str(filmed), "--video", str(video),
                 "--video-fps", "2"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert filmed.read_bytes() == plain.read_bytes()
    assert report["video"]["frames"] == 3  # t = 0, 0.5 and 1.0 of a 1.2 s run
    assert video.stat().st_size == report["video"]["bytes"] > 1000
    if suffix == ".mp4":
        import imageio_ffmpeg

        assert imageio_ffmpeg.count_frames_and_secs(str(video))[0] == 3
    else:  # pillow keeps one frame of a still scene, shown as long as the three
        import imageio.v3 as iio

        assert iio.imread(video, index=None).shape[1:3] == (384, 512)


def test_project_writes_a_page(look_plan, tmp_path, cli):
    page = tmp_path / "run.html"
    code, report, _ = cli("project", str(look_plan), "--html", str(page))
    assert code == 0 and report["html"] == str(page) and 'data-task-id="1"' in page.read_text()


def test_transform_writes_a_report(transform_report):
    html = transform_report.read_text()
    assert "Plan A (before)" in html and "Plan B (after)" in html and "fix-unoptimized-locations" in html
    assert "Merged ARPlace" in html and "replace-task-code" in html
