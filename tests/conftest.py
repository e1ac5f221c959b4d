"""Shared fixtures (envs that are closed after each test) and the order tests start in."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv

LONGEST_FIRST = ("tests/train/test_learning.py",)
"""Modules whose tests take minutes each (short training runs): they start first, so that with
``pytest -n 2`` each runs beside the many short tests instead of alone at the end of the suite."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: not item.nodeid.startswith(LONGEST_FIRST))  # stable: the rest keep their order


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
