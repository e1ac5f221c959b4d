"""Where the loop's time goes: a lap timer the loop and the policies charge their parts to."""

from __future__ import annotations

from collections import defaultdict
from time import perf_counter


class LoopTimer:
    """Charges the time since the previous lap to a named part of the loop (env, act, update, other)."""

    def __init__(self) -> None:
        self.totals: defaultdict[str, float] = defaultdict(float)
        self._last = perf_counter()
        self.loop_wall_s = 0.0
        """Wall time of the trainer's episode loop (set by ``train``)."""
        self.loop_cpu_s = 0.0
        """CPU time of this process (all its threads) over the episode loop (set by ``train``)."""
        self.worker_cpu_s = 0.0
        """CPU time of the env worker process over the episode loop, 0 without one (set by ``train``)."""
        self.checkpoint_write_s = 0.0
        """Wall time of the checkpoint writer thread (serialise, write, fsync), off the loop's path."""

    def restart(self) -> None:
        self._last = perf_counter()

    def lap(self, part: str) -> None:
        now = perf_counter()
        self.totals[part] += now - self._last
        self._last = now
