"""n-step returns across Algorithm 1's mode switches: one env's 1-step transitions in, n-step out.

Transition k of an episode becomes (x_k, a_k, sum_(i<n) gamma^i r_(k+i), x_(k+n)), stored in the
buffer of the mode x_k was collected in and bootstrapped from the target network of the mode of
x_(k+n) (``next_mode`` of the last step), ``steps`` = n. At the episode's end the last transitions
sum the rewards that are left (``steps`` < n): after success nothing is bootstrapped, after the
time limit the last x_(k+1) is. The switcher head's intrinsic rewards are summed with its own
discount. With n = 1 every transition passes through unchanged, in order.
"""

from __future__ import annotations

import dataclasses
from collections import deque

from marl_switch.agents.replay import Transition


class NStepWindow:
    """The last n-1 transitions of one env's episode, waiting for their n-th reward."""

    def __init__(self, n: int, gamma: float, switcher_gamma: float) -> None:
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"n-step window needs n >= 1, got {n!r}")
        self.n = n
        self.gamma = gamma
        self.switcher_gamma = switcher_gamma
        self._pending: deque[tuple[str, Transition]] = deque()

    def __len__(self) -> int:
        return len(self._pending)

    def push(self, mode: str, transition: Transition, *, ended: bool) -> list[tuple[str, Transition]]:
        """Add the episode's next transition (collected in ``mode``); the n-step transitions now
        complete, oldest first, with their modes. ``ended``: the episode ended with this step
        (success or time limit), which completes every transition still waiting."""
        self._pending.append((mode, transition))
        ready = []
        while self._pending and (ended or len(self._pending) == self.n):
            ready.append((self._pending[0][0], self._combined()))
            self._pending.popleft()
        return ready

    def _combined(self) -> Transition:
        first, last = self._pending[0][1], self._pending[-1][1]
        if len(self._pending) == 1:
            return first
        reward = sum(self.gamma**i * t.reward for i, (_, t) in enumerate(self._pending))
        intrinsic = sum(self.switcher_gamma**i * t.intrinsic for i, (_, t) in enumerate(self._pending))
        return dataclasses.replace(
            first,
            reward=float(reward),
            intrinsic=float(intrinsic),
            next_image=last.next_image,
            next_joints=last.next_joints,
            terminated=last.terminated,
            next_mode=last.next_mode,
            steps=len(self._pending),
        )
