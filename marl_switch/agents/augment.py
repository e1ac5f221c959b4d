"""Random-shift image augmentation of a sampled minibatch (DrQ, Kostrikov et al., 2021).

Each image is padded by ``shift`` pixels, repeating its border, and cropped back to its size
at an offset drawn uniformly in [0, 2 * shift] on each axis: a translation by up to ``shift``
pixels that keeps the image's content and statistics. It runs on the numpy batch where it is
sampled (the loop's thread), from the learner's own generator, so a seeded run is the same
with or without background updates.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from marl_switch.agents.replay import Batch


def random_shift(images: NDArray[np.uint8], shift: int, rng: np.random.Generator) -> NDArray[np.uint8]:
    """``images`` (B, H, W, C), each translated by its own offset of up to ``shift`` pixels."""
    if shift == 0:
        return images
    height, width = images.shape[1:3]
    padded = np.pad(images, ((0, 0), (shift, shift), (shift, shift), (0, 0)), mode="edge")
    offsets = rng.integers(0, 2 * shift + 1, size=(len(images), 2))
    return np.stack([padded[b, dy : dy + height, dx : dx + width] for b, (dy, dx) in enumerate(offsets)])


def augmented(batch: Batch, shift: int, rng: np.random.Generator) -> Batch:
    """The batch with x_k's and x_(k+1)'s images shifted independently (nothing else changes)."""
    if shift == 0:
        return batch
    return dataclasses.replace(
        batch, image=random_shift(batch.image, shift, rng), next_image=random_shift(batch.next_image, shift, rng)
    )
