"""Checkpoints: written atomically, read back safely, refused clearly when wrong.

A checkpoint holds everything needed to continue a run exactly: networks, targets,
optimisers, replay buffers, RNG states, counters, the metric rows so far and the config.
It is a ``torch.save`` file loaded with ``weights_only=True`` (no arbitrary pickled code):
numpy arrays are stored as tensors and RNG states as plain dicts of ints.
"""

from __future__ import annotations

import io
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

from marl_switch.results import atomic_write_bytes

FORMAT = "marl-switch-checkpoint"
VERSION = 2
"""2: one ``policy`` state (a learner's, or the random policy's RNG) instead of ``learner`` and ``rng``."""


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used: missing, corrupt, foreign, or for another run."""


def _to_storable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, dict):
        return {key: _to_storable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_to_storable(item) for item in value]
    return value


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """Atomically write ``payload`` (plus format tags) to ``path``."""
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, "version": VERSION, **_to_storable(payload)}, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint, or raise ``CheckpointError`` saying what is wrong with it."""
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, OSError, ValueError) as error:
        raise CheckpointError(f"checkpoint {path} is corrupt or not a torch checkpoint ({error})") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a marl-switch checkpoint")
    if payload.get("version") != VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {payload.get('version')}, this code reads {VERSION}"
        )
    return payload
