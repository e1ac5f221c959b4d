"""Pictures for people: the third-person view with every camera's image beside it.

``rgb_array`` returns the composed frame; ``human`` shows it in a matplotlib window,
which needs a display: on a headless machine the env warns once, at construction, and
``render()`` then draws nothing (as matplotlib does with a non-interactive backend), so
code and tests that build the env in every mode (PettingZoo's ``render_test``) run on CI.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

ACTIVE_BORDER = np.array([40, 200, 60], dtype=np.uint8)
IDLE_BORDER = np.array([90, 90, 90], dtype=np.uint8)
BORDER = 3
HEADLESS_HUMAN_WARNING = (
    "render_mode='human' opens a window, but no display was found (DISPLAY and WAYLAND_DISPLAY are unset): "
    "render() will show nothing; use render_mode='rgb_array' to get frames on a headless machine"
)


def display_available() -> bool:
    """Whether a window can be opened: always on macOS / Windows, else needs X11 or Wayland."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _upscale(gray: NDArray[np.uint8], size: int) -> NDArray[np.uint8]:
    """Nearest-neighbour resize of a (H, W) image to (size, size), as RGB."""
    rows = np.arange(size) * gray.shape[0] // size
    cols = np.arange(size) * gray.shape[1] // size
    return np.repeat(gray[rows][:, cols][:, :, None], 3, axis=2)


def _framed(image: NDArray[np.uint8], color: NDArray[np.uint8]) -> NDArray[np.uint8]:
    framed = image.copy()
    framed[:BORDER], framed[-BORDER:], framed[:, :BORDER], framed[:, -BORDER:] = color, color, color, color
    return framed


def camera_column_width(height: int, cameras: int = 2) -> int:
    """Width of the camera column ``compose_frame`` puts beside a third-person view ``height`` tall:
    each camera's tile is square, so ``cameras`` tiles fill the height (H/2 for two)."""
    return height // max(cameras, 2)


def compose_frame(
    third_person: NDArray[np.uint8],
    views: Sequence[NDArray[np.uint8]],
    active: Sequence[bool],
) -> NDArray[np.uint8]:
    """Third-person RGB (H, W, 3) with every camera's image on the right, in camera order from
    the top (head above hand by default).

    The camera images are what the agents see (grayscale), enlarged to H/K each for K >= 2
    cameras (H/2 for one or two); a green border marks the camera(s) the agents observe this step.
    """
    panel = camera_column_width(third_person.shape[0], len(views))
    tiles = [
        _framed(_upscale(image, panel), ACTIVE_BORDER if is_active else IDLE_BORDER)
        for image, is_active in zip(views, active, strict=True)
    ]
    column = np.concatenate(tiles, axis=0)
    if column.shape[0] < third_person.shape[0]:  # odd heights
        pad = np.zeros((third_person.shape[0] - column.shape[0], panel, 3), np.uint8)
        column = np.concatenate([column, pad], axis=0)
    return np.concatenate([third_person, column], axis=1)


class HumanViewer:
    """A matplotlib window that shows frames as they come."""

    def __init__(self, title: str, fps: float) -> None:
        import matplotlib.pyplot as plt

        self._plt = plt
        self._pause = 1.0 / fps
        self._figure: Any = None
        self._image: Any = None
        self._title = title

    def show(self, frame: NDArray[np.uint8]) -> None:
        plt = self._plt
        if self._figure is None or not plt.fignum_exists(self._figure.number):
            plt.ion()
            self._figure = plt.figure(self._title)
            axes = self._figure.add_subplot(1, 1, 1)
            axes.set_axis_off()
            self._image = axes.imshow(frame)
        else:
            self._image.set_data(frame)
        plt.pause(self._pause)

    def close(self) -> None:
        if self._figure is not None:
            self._plt.close(self._figure)
            self._figure = None
