"""A video of a projection: the scene drawn by pybullet's TinyRenderer (DIRECT mode, no screen)
from a camera that follows the robot, a few frames per simulated second, encoded with imageio
(MP4 through imageio-ffmpeg, whose wheel ships its encoder; GIF through pillow).

    recording = VideoRecording(spec, seed, "run.mp4")   # its world takes the frames
    with run_plan(program, spec, seed, world=recording.world) as run:
        ...
    recording.write()                                   # the file appears all at once
    recording.close()

Frames are taken only by a recording's world: the recording wraps that world's clock, so that
whenever simulated time passes a frame time the scene is drawn. Drawing reads the simulation's
poses and joint angles and writes nothing into it (a visual copy of the scene, in a client of
its own, is posed and drawn), so the run and its trace are the same as without a video.
MP4 frames go to the encoder as they are taken, into a temporary file beside the video (memory
stays flat however long the run); GIF frames are kept until `write`, at most MAX_GIF_FRAMES
of them (a longer run's GIF keeps every second frame, then every fourth..., each shown longer).
"""

from __future__ import annotations

import math
import os
import time
from typing import TYPE_CHECKING

from rpl.sexp import InputError

if TYPE_CHECKING:
    import numpy as np

    from projection.specs import WorldSpec
    from projection.world import World

FORMATS = (".mp4", ".gif")
FPS = 4
"""Frames per simulated second (default)."""
SIZE = (512, 384)
"""Width and height of a frame (multiples of 16, as H.264's macroblocks want)."""
CHASE_DISTANCE, CHASE_PITCH, CHASE_HEIGHT = 2.6, -28.0, 0.7
"""The camera: metres behind the robot, degrees of looking down, and the height it looks at."""
TURN_SMOOTHING = 0.35
"""How far the camera turns towards the robot's heading per frame (0-1): no jerk on a turn."""
MAX_GIF_FRAMES = 400
"""Frames a GIF keeps until it is encoded (0.6 MB each; encoding takes about three times as
much again): when a run makes more, every second one is dropped and the others shown twice as
long, so that memory stays under a gigabyte however long the run and however many frames per
second were asked for (at 30 frames per second, Plan A's GIF took 1.9 GB before)."""


def video_format(path: str) -> str:
    """The suffix of a video path (.mp4 or .gif), else an InputError."""
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in FORMATS:
        raise InputError(f"--video {path}: the file name must end in .mp4 or .gif")
    return suffix


class VideoRecording:
    """A world of `spec` whose clock takes frames while a plan runs in it, and the video file
    they make (`write`); `close` closes the world and the camera's client."""

    def __init__(self, spec: "WorldSpec", seed: int, path: str, fps: float = FPS,
                 size: tuple[int, int] = SIZE, progress: bool | None = None):
        from projection.world import World

        self.path, self.format, self.fps, self.size = path, video_format(path), fps, size
        self.world: "World" = World(spec, seed)
        self.camera = ChaseCamera(self.world, size)
        self.frames = 0
        self.render_time = 0.0
        self._gif: list["np.ndarray"] = []  # a GIF is encoded at the end; an MP4 as frames come
        self._gif_step = 1  # the GIF keeps frame k if k % _gif_step == 0
        self._file = self._mp4 = None
        self._progress = _progress_bar(progress)
        self._wrap_clock()

    def _wrap_clock(self) -> None:
        """Take frames as the world's clock passes frame times (the clock itself unchanged)."""
        clock = self.world.clock
        advance, advance_to = clock.advance, clock.advance_to

        def advance_and_film(seconds: float) -> None:
            self._before()
            advance(seconds)
            self._after()

        def advance_to_and_film(moment: float) -> None:
            self._before()
            advance_to(moment)
            self._after()
        clock.advance, clock.advance_to = advance_and_film, advance_to_and_film

    def _before(self) -> None:
        if not self.frames:
            self._take(1)  # the scene as the run starts

    def _after(self) -> None:
        due = math.floor(self.world.clock.now() * self.fps + 1e-9) + 1 - self.frames
        if due > 0:
            self._take(due)

    def _take(self, count: int) -> None:
        """Draw the scene once and add it as the next `count` frames."""
        started = time.perf_counter()
        image = self.camera.image()
        self.render_time += time.perf_counter() - started
        if self.format == ".gif":
            self._keep_for_gif(image, count)
        else:
            self._mp4_writer().send(image.tobytes())
            for _ in range(count - 1):
                self._mp4.send(image.tobytes())
        self.frames += count
        self._progress.update(count)

    def _keep_for_gif(self, image: "np.ndarray", count: int) -> None:
        """Keep the frames self.frames ... + count - 1 (one image) that the GIF's step keeps;
        past MAX_GIF_FRAMES, keep every second one and double the step."""
        self._gif += [image] * sum(k % self._gif_step == 0 for k in range(self.frames, self.frames + count))
        while len(self._gif) > MAX_GIF_FRAMES:
            self._gif, self._gif_step = self._gif[::2], self._gif_step * 2

    def _mp4_writer(self):
        """The encoder, writing into a temporary file beside the video (`reasoning.files`)."""
        if self._mp4 is None:
            import imageio_ffmpeg

            from reasoning.files import atomic_path

            self._file = atomic_path(self.path)
            tmp = self._file.__enter__()
            width, height = self.size
            self._mp4 = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=self.fps, codec="libx264",
                                                    pix_fmt_out="yuv420p", output_params=["-f", "mp4"],
                                                    macro_block_size=16, ffmpeg_log_level="error")
            self._mp4.send(None)
        return self._mp4

    def write(self) -> dict:
        """Finish the video file, which then replaces `path` at once; what was written: path,
        frames, bytes, seconds of drawing and of encoding at the end."""
        from reasoning.files import atomic_path

        if not self.frames:
            self._take(1)
        self._progress.close()
        started = time.perf_counter()
        try:
            if self.format == ".gif":
                with atomic_path(self.path) as tmp:
                    _write_gif(tmp, self._gif, self.fps / self._gif_step)
            else:
                self._mp4.close()
                self._mp4, file, self._file = None, self._file, None
                file.__exit__(None, None, None)
        except OSError as e:
            raise InputError(f"--video {self.path}: cannot write it: {e.strerror or e}") from None
        return {"path": self.path, "frames": self.frames, "bytes": os.path.getsize(self.path),
                "fps": self.fps, "render_s": round(self.render_time, 3),
                "encode_s": round(time.perf_counter() - started, 3)}

    def close(self) -> None:
        """Close the camera's client and the world; a video not written leaves no file."""
        self._progress.close()
        if self._mp4 is not None:
            self._mp4.close()
            self._file.__exit__(RuntimeError, RuntimeError("the video was not finished"), None)
            self._mp4 = self._file = None
        self.camera.close()
        self.world.close()


def _progress_bar(enabled: bool | None):
    """A tqdm bar of frames on stderr (by default only on a terminal)."""
    from tqdm import tqdm

    return tqdm(desc="video", unit=" frames", disable=None if enabled is None else not enabled, leave=False)


def _write_gif(path, frames: list, fps: float) -> None:
    import imageio.v3 as iio

    iio.imwrite(path, frames, extension=".gif", duration=1000.0 / fps, loop=0)


class ChaseCamera:
    """Draws a world from behind its robot: a visual copy of the scene in a client of its own,
    posed like the world at each `image()`."""

    def __init__(self, world: "World", size: tuple[int, int] = SIZE):
        from projection import scene
        from projection.bullet import connect_direct

        self.world, self.size = world, size
        self.client = connect_direct()
        scene.build_floor(self.client)
        for t in world.spec.tables:
            scene.build_table(self.client, t)
        for w in world.spec.walls:
            scene.build_table(self.client, w.box(), color=scene.WALL_COLOR)
        self.objects = {o.name: scene.build_mug(self.client, o, 0.0, static=True) for o in world.spec.objects}
        self.robot = scene.build_robot(self.client, world.robot_pose(), robot=world.robot.description)
        self.yaw: float | None = None

    def image(self) -> "np.ndarray":
        """The scene now, as an RGB array (height x width x 3)."""
        import numpy as np

        from projection.bullet import pybullet as p

        self._pose_copy()
        x, y, yaw = self.world.robot_pose()
        if self.yaw is None:
            self.yaw = yaw
        turn = math.atan2(math.sin(yaw - self.yaw), math.cos(yaw - self.yaw))
        self.yaw += TURN_SMOOTHING * turn
        width, height = self.size
        view = p.computeViewMatrixFromYawPitchRoll((x, y, CHASE_HEIGHT), CHASE_DISTANCE,
                                                   yaw=math.degrees(self.yaw) - 90.0, pitch=CHASE_PITCH,
                                                   roll=0.0, upAxisIndex=2, physicsClientId=self.client)
        projection = p.computeProjectionMatrixFOV(60.0, width / height, 0.05, 30.0, physicsClientId=self.client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, projection, renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()

    def _pose_copy(self) -> None:
        """Pose the copy's robot, arms and objects as the world's are (reading the world only)."""
        from projection import scene
        from projection.bullet import pybullet as p

        world = self.world
        scene.place_robot(self.client, self.robot, world.robot_pose())
        for arm, body in world.robot.arms.items():
            for j in range(p.getNumJoints(body, physicsClientId=world.client)):
                q = p.getJointState(body, j, physicsClientId=world.client)[0]
                p.resetJointState(self.robot.arms[arm], j, q, physicsClientId=self.client)
        for name, body in self.objects.items():
            scene.set_frame_pose(self.client, body, *scene.get_frame_pose(world.client, world.objects[name]))

    def close(self) -> None:
        """Disconnect the copy's client."""
        from projection.bullet import pybullet as p

        p.disconnect(self.client)
