"""Checkpoints: written atomically, read back safely, refused clearly when wrong.

A checkpoint holds everything needed to continue a run exactly: networks, targets,
optimisers, replay buffers, RNG states, counters, the metric rows so far and the config.
It is a ``torch.save`` file loaded with ``weights_only=True`` (no arbitrary pickled code):
numpy arrays are stored as tensors and RNG states as plain dicts of ints.
"""

from __future__ import annotations

import io
import pickle
import threading
import time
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


class CheckpointWriter:
    """Writes checkpoints in a background thread, one at a time, so the loop does not wait for the disk.

    The loop hands over a snapshot (copied: ``Policy.state_dict`` copies, the rows list is a new
    list) and goes on; serialising, writing, fsync and the atomic rename happen in the thread.
    The next ``submit`` and ``wait`` first wait for the previous write and re-raise its error, so
    checkpoints land in order and a failed write is never silent. The file is still replaced
    atomically: a reader sees the previous checkpoint or the new one, never a partial file.
    """

    def __init__(self) -> None:
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self.seconds = 0.0
        """Wall time spent writing so far (in the thread)."""

    def submit(self, path: Path, payload: dict[str, Any]) -> None:
        self.wait()
        self._thread = threading.Thread(target=self._write, args=(path, payload), name="checkpoint", daemon=True)
        self._thread.start()

    def _write(self, path: Path, payload: dict[str, Any]) -> None:
        started = time.perf_counter()
        try:
            save_checkpoint(path, payload)
        except BaseException as error:  # handed to the loop's thread by wait()
            self._error = error
        self.seconds += time.perf_counter() - started

    def wait(self, *, raise_error: bool = True) -> None:
        """Block until the write in progress is on disk; raise its error (unless told not to)."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        error, self._error = self._error, None
        if error is not None and raise_error:
            raise CheckpointError(f"writing a checkpoint failed ({error})") from error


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
