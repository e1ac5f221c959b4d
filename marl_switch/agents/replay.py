"""A replay buffer for one camera mode: numpy ring storage, seeded sampling.

Algorithm 1 keeps one buffer B_m per mode: a transition goes into the buffer of the mode
that was active when it was collected, and remembers the mode the system switched to, so
the update can bootstrap from that mode's target network.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, kw_only=True)
class Transition:
    """One step (x_k, a_k, r_k, x_(k+1)) as the learner stores it."""

    image: NDArray[np.uint8]
    joints: NDArray[np.float32]
    actions: NDArray[np.int64]
    """One action per head, in agent order."""
    reward: float
    """Extrinsic reward r_ext (the joint heads' reward)."""
    intrinsic: float
    """Intrinsic reward r_int (the switcher head's reward)."""
    next_image: NDArray[np.uint8]
    next_joints: NDArray[np.float32]
    terminated: bool
    """True only for a real end (success): truncation by the time limit still bootstraps."""
    next_mode: int
    """Index of the mode of x_(k+1): whose target network gives the bootstrap value."""
    steps: int = 1
    """Rewards summed in ``reward`` and ``intrinsic`` (an n-step transition: ``nstep``); the
    bootstrap is discounted by gamma ** steps, and x_(k+1) is then x_(k+steps)."""
    privileged: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, np.float32))
    """The privileged-training target of x_k (``LearnerConfig.privileged_auxiliary_weight``: the
    cube's scaled x, y), read during training only; empty without an auxiliary head."""
    to_go: float = float("nan")
    """The distance-to-go target of x_k (``LearnerConfig.distance_to_go_weight``: d_k - d_T, the
    sum of the episode's rewards from step k on), NaN until its episode has ended and labelled it."""


@dataclass(frozen=True, kw_only=True)
class Batch:
    """Stacked transitions, each field with a leading batch axis."""

    image: NDArray[np.uint8]
    joints: NDArray[np.float32]
    actions: NDArray[np.int64]
    reward: NDArray[np.float32]
    intrinsic: NDArray[np.float32]
    next_image: NDArray[np.uint8]
    next_joints: NDArray[np.float32]
    terminated: NDArray[np.bool_]
    next_mode: NDArray[np.int64]
    steps: NDArray[np.int64]
    privileged: NDArray[np.float32]
    to_go: NDArray[np.float32]


FIELDS: tuple[str, ...] = tuple(field.name for field in fields(Transition))
"""The stored fields, named once by ``Transition`` (``Batch`` has the same ones, stacked)."""
LABELLED: tuple[str, ...] = ("privileged", "to_go")
"""The fields ``ReplayBuffer.label`` may set after a transition was stored."""


def _stored_dtype(name: str) -> np.dtype[Any]:
    """The storage dtype of a field: the element type of its ``Batch`` annotation."""
    array_type = typing.get_type_hints(Batch)[name]  # NDArray[X] is ndarray[Any, dtype[X]]
    dtype: np.dtype[Any] = np.dtype(typing.get_args(typing.get_args(array_type)[1])[0])
    return dtype


class ReplayBuffer:
    """Fixed-capacity ring of transitions; the oldest is overwritten first."""

    def __init__(
        self,
        capacity: int,
        *,
        image_shape: tuple[int, ...],
        n_joints: int,
        n_heads: int,
        seed: int,
        privileged_size: int = 0,
    ) -> None:
        self.capacity = capacity
        item_shapes = {  # others: scalars
            "image": tuple(image_shape),
            "joints": (n_joints,),
            "actions": (n_heads,),
            "privileged": (privileged_size,),
        }
        self._arrays: dict[str, NDArray[Any]] = {
            name: np.zeros((capacity, *item_shapes.get(name.removeprefix("next_"), ())), _stored_dtype(name))
            for name in FIELDS
        }
        self._rng = np.random.default_rng(seed)
        self._cursor = 0
        self.size = 0
        self.added = 0
        """Transitions ever added (kept in the state dict; the learner's 'grew by D' schedule
        counts its own pending transitions)."""

    def __len__(self) -> int:
        return self.size

    def add(self, transition: Transition) -> int:
        """Store ``transition`` (over the oldest when full); returns its serial, the count of
        transitions added before it, by which ``label`` finds it while it is still held."""
        index = self._cursor
        for name in FIELDS:
            self._arrays[name][index] = getattr(transition, name)
        self._cursor = (index + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1
        return self.added - 1

    def label(self, serials: Sequence[int], values: NDArray[np.floating], *, target: str = "privileged") -> int:
        """Set the auxiliary ``target`` (``privileged`` or ``to_go``) of the transitions ``serials``
        (``add``'s returns) to the rows of ``values``, skipping those overwritten since (hindsight
        and distance-to-go labels come when an episode ends, after its transitions were stored).
        Returns how many were still held.

        Serial s sits ``added - s`` slots behind the cursor, in the ring."""
        if target not in LABELLED:
            raise ValueError(f"label sets one of the targets {list(LABELLED)}, got {target!r}")
        stored = self._arrays[target]
        values = np.asarray(values, dtype=np.float32)
        if values.shape != (len(serials), *stored.shape[1:]):
            raise ValueError(
                f"label needs one target of shape {stored.shape[1:]} per serial ({len(serials)}), got {values.shape}"
            )
        held = [row for row, serial in enumerate(serials) if self.added - self.size <= serial < self.added]
        slots = [(self._cursor - (self.added - serials[row])) % self.capacity for row in held]
        stored[slots] = values[held]
        return len(held)

    def standardiser(self, name: str) -> tuple[float, float]:
        """Mean and standard deviation of field ``name`` over the transitions held whose value is
        finite (an auxiliary target's scale, from the data: rewards are a few mm, distances to go
        tens of cm); (0, 1) when none is, and a standard deviation of 0 reads as 1."""
        values = self._arrays[name][: self.size].astype(np.float64)
        values = values[np.isfinite(values)]
        if values.size == 0:
            return 0.0, 1.0
        scale = float(values.std())
        return float(values.mean()), scale if scale > 0 else 1.0

    def sample(self, batch_size: int) -> Batch:
        """A uniform minibatch (with replacement across calls, without within one)."""
        if batch_size > self.size:
            raise ValueError(f"cannot sample {batch_size} transitions from a buffer holding {self.size}")
        indices = self._rng.choice(self.size, size=batch_size, replace=False)
        return Batch(**{name: self._arrays[name][indices] for name in FIELDS})

    # -- checkpointing -----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Contents, cursor, counters and the sampler's RNG state (arrays as numpy)."""
        return {
            "arrays": {name: self._arrays[name][: self.size].copy() for name in FIELDS},
            "cursor": self._cursor,
            "size": self.size,
            "added": self.added,
            "rng": self._rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        size = int(state["size"])
        if size > self.capacity:
            raise ValueError(f"saved buffer holds {size} transitions, more than this buffer's capacity {self.capacity}")
        arrays = {  # saved before n-step returns: 1-step; before privileged targets: none; before to_go: NaN
            "steps": np.ones(size, np.int64),
            "privileged": np.zeros((size, 0), np.float32),
            "to_go": np.full(size, np.nan, np.float32),
            **state["arrays"],
        }
        for name in FIELDS:
            saved = np.asarray(arrays[name])
            expected = (size, *self._arrays[name].shape[1:])
            if saved.shape != expected:
                raise ValueError(f"saved buffer field {name!r} has shape {saved.shape}, expected {expected}")
            self._arrays[name][:size] = saved
        self._cursor = int(state["cursor"])
        self.size = size
        self.added = int(state["added"])
        self._rng.bit_generator.state = state["rng"]
