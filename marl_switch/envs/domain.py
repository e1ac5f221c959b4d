"""Sensor and actuator imperfections, for shifted domains and domain randomisation.

The real robot differs from the simulator in ways the env can imitate: lighting and
colours (``SimConfig.light``, ``SimConfig.colors``), camera mounting errors
(``SimConfig.head_camera_offset`` / ``hand_camera_offset``), the cube's motion
(``SawyerSwitchConfig.cube``), and the sensor / actuator effects configured here:
image blur and noise, joint actuation noise and lag. ``config.shifted_domain`` bundles
one such set of differences, the stand-in for the paper's sim-to-real transfer.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marl_switch.sim.types import FloatArray


@dataclass(frozen=True, kw_only=True)
class DomainConfig:
    """Imperfections applied by the env to images and joint commands."""

    image_blur: float = 0.0
    """Gaussian blur of every image, sigma in pixels (optics out of focus)."""
    image_noise: float = 0.0
    """Standard deviation of Gaussian noise added to every pixel, in gray levels (0-255)."""
    actuation_noise: float = 0.0
    """Standard deviation (rad) of noise added to every joint's increment each step."""
    actuation_delay: int = 0
    """Steps between a joint command and its effect (commands queue up)."""

    def __post_init__(self) -> None:
        if not 0 <= self.image_blur <= 5:
            raise ValueError(f"DomainConfig.image_blur must be in [0, 5] px, got {self.image_blur}")
        if not 0 <= self.image_noise <= 64:
            raise ValueError(f"DomainConfig.image_noise must be in [0, 64] gray levels, got {self.image_noise}")
        if not 0 <= self.actuation_noise <= 0.05:
            raise ValueError(f"DomainConfig.actuation_noise must be in [0, 0.05] rad, got {self.actuation_noise}")
        if not (isinstance(self.actuation_delay, int) and 0 <= self.actuation_delay <= 10):
            raise ValueError(
                f"DomainConfig.actuation_delay must be an integer in [0, 10], got {self.actuation_delay!r}"
            )

    @property
    def touches_images(self) -> bool:
        return self.image_blur > 0 or self.image_noise > 0


def gaussian_blur(image: NDArray[np.uint8], sigma: float) -> NDArray[np.uint8]:
    """Separable Gaussian blur of a (H, W) image, edges reflected, rounded back to uint8."""
    if sigma <= 0:
        return image
    radius = max(1, math.ceil(3 * sigma))
    offsets = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (offsets / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(image.astype(np.float64), radius, mode="reflect")
    rows = np.lib.stride_tricks.sliding_window_view(padded, len(kernel), axis=0) @ kernel
    both = np.lib.stride_tricks.sliding_window_view(rows, len(kernel), axis=1) @ kernel
    return np.clip(np.rint(both), 0, 255).astype(np.uint8)


def add_pixel_noise(image: NDArray[np.uint8], sigma: float, rng: np.random.Generator) -> NDArray[np.uint8]:
    """``image`` plus Gaussian noise of ``sigma`` gray levels, rounded and clipped back to uint8."""
    noisy = image.astype(np.float64) + rng.normal(0.0, sigma, size=image.shape)
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


def degrade_image(image: NDArray[np.uint8], config: DomainConfig, rng: np.random.Generator) -> NDArray[np.uint8]:
    """Blur, then sensor noise: what a real camera adds to the ideal render."""
    out = gaussian_blur(image, config.image_blur)
    return add_pixel_noise(out, config.image_noise, rng) if config.image_noise > 0 else out


class Actuation:
    """Joint increments as the motors carry them out: delayed, then perturbed."""

    def __init__(self, config: DomainConfig, n_joints: int) -> None:
        self._config = config
        self._n = n_joints
        self._queue: deque[FloatArray] = deque()
        self.reset()

    def reset(self) -> None:
        self._queue = deque(np.zeros(self._n) for _ in range(self._config.actuation_delay))

    def pending(self) -> tuple[tuple[float, ...], ...]:
        """The queued increments, oldest first (what ``restore`` takes back)."""
        return tuple(tuple(float(v) for v in command) for command in self._queue)

    def restore(self, pending: tuple[tuple[float, ...], ...]) -> None:
        if len(pending) != self._config.actuation_delay:
            raise ValueError(
                f"the actuation queue holds {self._config.actuation_delay} commands (actuation_delay), "
                f"got {len(pending)}"
            )
        self._queue = deque(np.array(command, dtype=np.float64) for command in pending)

    def __call__(self, commanded: FloatArray, rng: np.random.Generator) -> FloatArray:
        self._queue.append(commanded)
        applied = self._queue.popleft()
        if self._config.actuation_noise > 0:
            applied = applied + rng.normal(0.0, self._config.actuation_noise, size=self._n)
        return applied
