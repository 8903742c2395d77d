"""Video recordings: frames as simulated time passes, and no file unless the video is finished."""

from __future__ import annotations

from projection.worldfile import load_world
from rpl.view.video import VideoRecording
from tests.view.conftest import EXAMPLES


def test_frames_follow_simulated_time_and_an_unfinished_video_leaves_nothing(tmp_path):
    recording = VideoRecording(load_world(EXAMPLES / "worlds" / "two-cups.rpl"), 0, str(tmp_path / "v.mp4"),
                               fps=2, size=(64, 48))
    try:
        recording.world.clock.advance(0.2)   # the first frame, t = 0
        recording.world.clock.advance_to(1.1)  # t = 0.5 and 1.0
        assert recording.frames == 3
    finally:
        recording.close()
    assert list(tmp_path.iterdir()) == []
