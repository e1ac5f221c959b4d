"""Videos of episodes: what the robot did beside what it saw, with the numbers written on.

A visuomotor policy is judged by watching it. ``EpisodeRecorder`` is an observer of the
episode loop: after the reset and after every step it takes the env's ``rgb_array`` frame
(the third-person view beside the head and wrist images, a green border on the observed
camera) and writes on it who acts, the step, the camera observed and the gripper tip's
distance to the cube. It only renders: it draws no random number and moves nothing, so a
recorded episode is the same episode (tested). ``write_video`` saves the frames as a GIF
(imageio through pillow, in the ``train`` extra) or an MP4 (imageio's ffmpeg plugin, the
``video`` extra), with a progress bar.

Plumbing from libraries: imageio writes the files, pillow draws the text.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

VIDEO_SUFFIXES = (".gif", ".mp4")
"""The formats ``write_video`` writes, by file suffix."""
TEXT_BAND = 34
"""Height (pixels) of the dark band under each frame that carries the text."""


class EpisodeRecorder:
    """Frames of the episodes it observes (the loop's observers), annotated (see the module docs).

    Whoever builds the env ``bind``s its ``render`` (an env built with ``render_mode="rgb_array"``);
    ``scale`` shrinks each frame (0.5: half the width and height) to keep files small.
    """

    def __init__(self, *, scale: float = 1.0) -> None:
        if not 0 < scale <= 1:
            raise ValueError(f"video scale must be in (0, 1], got {scale!r}")
        self._render: Callable[[], NDArray[np.uint8] | None] | None = None
        self.scale = scale
        self.fps = 10.0
        """Frames per second of the video: the env's control rate once bound."""
        self.frames: list[NDArray[np.uint8]] = []
        self._label = ""

    def bind(self, render: Callable[[], NDArray[np.uint8] | None], fps: float) -> None:
        """Take frames from ``render`` (the env's), played back at ``fps`` (its control rate: real time)."""
        self._render = render
        self.fps = fps

    def save(self, path: Path, *, progress: bool = True) -> Path:
        """Write the recorded frames to ``path`` (see ``write_video``)."""
        return write_video(self.frames, path, fps=self.fps, progress=progress)

    def start(self, label: str) -> None:
        """Write ``label`` (e.g. "episode 3") on the frames of the next episode it observes."""
        self._label = label

    def on_reset(self, system: Any, episode: int, observation: Any, info: dict[str, Any]) -> None:
        """As an observer of the episode loop: the frame after the reset."""
        self.record(info)

    def on_step(self, actions: Any, info: dict[str, Any], step: Any) -> None:
        """The frame after a step."""
        self.record(step.info)

    def record(self, info: dict[str, Any]) -> None:
        """The frame of the state ``info`` describes (after a reset or a step)."""
        if self._render is None:
            raise RuntimeError("bind() the env's render before recording")
        frame = self._render()
        if frame is None:
            raise ValueError("videos need an env built with render_mode='rgb_array'")
        lines = [
            f"{self._label}   step {info['step']}",
            f"camera: {info['camera']}   tip to cube: {info['distance']:.3f} m"
            + ("   success" if info["is_success"] else ""),
        ]
        self.frames.append(annotate(_scaled(frame, self.scale), lines))


def _scaled(frame: NDArray[np.uint8], scale: float) -> NDArray[np.uint8]:
    if scale == 1:
        return frame
    from PIL import Image

    height, width = frame.shape[:2]
    size = (max(2, round(width * scale / 2) * 2), max(2, round(height * scale / 2) * 2))  # even: MP4 wants it
    return np.asarray(Image.fromarray(frame).resize(size, Image.Resampling.BILINEAR))


def annotate(frame: NDArray[np.uint8], lines: Sequence[str]) -> NDArray[np.uint8]:
    """``frame`` with a dark band below it carrying ``lines`` in white."""
    from PIL import Image, ImageDraw

    height, width = frame.shape[:2]
    canvas = Image.new("RGB", (width, height + TEXT_BAND), (20, 20, 20))
    canvas.paste(Image.fromarray(frame), (0, 0))
    draw = ImageDraw.Draw(canvas)
    for index, line in enumerate(lines):
        draw.text((6, height + 3 + 15 * index), line, fill=(240, 240, 240))
    return np.asarray(canvas)


def write_video(frames: Sequence[NDArray[np.uint8]], path: Path, *, fps: float, progress: bool = True) -> Path:
    """Write ``frames`` to ``path`` (.gif, or .mp4 with the ``video`` extra); atomic: a temporary
    file is renamed into place, so an interrupted write leaves no half video."""
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"a video path must end in one of {VIDEO_SUFFIXES}, got {str(path)!r}")
    if not frames:
        raise ValueError(f"no frames to write to {path}")
    import imageio.v2 as imageio

    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise ValueError(
            f"writing {path} needs imageio's ffmpeg plugin: pip install 'marl-switch[video]' (or use a .gif path)"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.stem}.partial{suffix}")
    options: dict[str, Any] = (
        {"duration": 1000.0 / fps, "loop": 0} if suffix == ".gif" else {"fps": fps, "macro_block_size": 2}
    )
    with imageio.get_writer(temporary, mode="I", **options) as writer:
        for frame in tqdm(frames, desc=f"video {path.name}", unit="frame", disable=not progress):
            writer.append_data(frame)  # type: ignore[attr-defined]
    temporary.replace(path)
    return path
