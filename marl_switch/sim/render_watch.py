"""A record of the render in progress, readable from another process: how a hung render is told apart.

PyBullet's TinyRenderer can loop for ever inside ``getCameraImage`` when a face of some body
lies in the camera's eye plane, to one side of the eye (bullet3 issue 2297; the rasteriser's
bounding box then starts near -2**31 pixels; docs/cameras.md). A C call cannot be interrupted
from Python in the same process, so the bound lives in a parent process: the child (the env
worker) arms a ``RenderRecord`` in shared memory, ``BulletSim.render`` writes what it is about
to render (camera, pose, joint angles) and when it started, and the parent, which waits for the
child's answer anyway, reads the record and reports a render that has run past its limit.

In a process that armed no record (an env in your own process), ``begin`` and ``end`` cost
one attribute read, and a hung render hangs that process: run the env in a worker (the
default of ``marl-switch train`` and ``compare`` with 2+ cores) to have it reported.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from multiprocessing.context import BaseContext
from typing import Any

TEXT_BYTES = 2048
"""Room for the description of one render (UTF-8, truncated to fit)."""


class RenderRecord:
    """The start time and description of the render in progress, in memory that a child shares.

    Made in the parent with ``RenderRecord(context)`` and passed to the child as a process
    argument (shared ctypes objects travel to a spawned child that way); the child calls
    ``arm(record)``.
    """

    def __init__(self, context: BaseContext) -> None:
        self._started: Any = context.RawValue("d", 0.0)
        self._text: Any = context.RawArray("c", TEXT_BYTES)

    def begin(self, description: str) -> None:
        self._text.value = description.encode("utf-8")[: TEXT_BYTES - 1]
        self._started.value = time.monotonic()  # CLOCK_MONOTONIC: one clock for every process

    def end(self) -> None:
        self._started.value = 0.0

    def overdue(self, limit_s: float) -> str | None:
        """The description of a render that has run for more than ``limit_s`` seconds, else None."""
        started = float(self._started.value)
        if started and time.monotonic() - started > limit_s:
            return str(self._text.value.decode("utf-8", errors="replace"))
        return None


_armed: RenderRecord | None = None


def arm(record: RenderRecord | None) -> None:
    """Make every render of this process write to ``record`` (None: stop)."""
    global _armed
    _armed = record


def begin(describe: Callable[[], str]) -> None:
    """Note that a render starts (``describe`` is called only when a record is armed)."""
    if _armed is not None:
        _armed.begin(describe())


def end() -> None:
    """Note that the render returned."""
    if _armed is not None:
        _armed.end()
