"""Shared fixtures: envs that are closed after each test."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv


@pytest.fixture
def make_env() -> Iterator[Callable[..., SawyerSwitchEnv]]:
    """``make_env(**overrides)`` builds a parallel env that is closed after the test."""
    made: list[SawyerSwitchEnv] = []

    def factory(**overrides: Any) -> SawyerSwitchEnv:
        env = sawyer_switch_v0.parallel_env(**overrides)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()


def random_actions(env: SawyerSwitchEnv, rng: np.random.Generator) -> dict[str, int]:
    return {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents}
