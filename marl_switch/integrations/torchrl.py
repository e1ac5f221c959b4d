"""TorchRL: the one place the env is wrapped as a TorchRL env (BenchMARL's task uses it too).

``PettingZooWrapper`` groups agents by name prefix by default: a ``joint`` group (seven
agents stacked on one tensor dimension, one shared network in a MARL algorithm) and a
``switcher`` group. ``MarlGroupMapType.ALL_IN_ONE_GROUP`` stacks all eight agents, which
needs identical specs: the default ternary switcher gives that. TorchRL builds info specs
from the reset's infos, so the env is built with ``info_format="numeric"``.

Use ``PettingZooWrapper`` (an env built here), not ``PettingZooEnv(task=...)``: the latter
looks tasks up in PettingZoo's own families and imports ``pettingzoo.mpe``, which
PettingZoo 1.28 no longer ships, so it fails for any task.
"""

from __future__ import annotations

from typing import Any

from torchrl.envs import EnvBase, ParallelEnv
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import with_per_camera_switcher


def make_env(*, one_group: bool = False, seed: int | None = None, device: Any = None, **overrides: Any) -> EnvBase:
    """A TorchRL env: groups ``joint`` and ``switcher``, or one group ``agents`` with ``one_group``."""
    overrides.setdefault("info_format", "numeric")
    if not one_group:  # per-group specs may differ: one switcher action per camera
        overrides = with_per_camera_switcher(overrides)
    env = sawyer_switch_v0.parallel_env(**overrides)
    group_map = MarlGroupMapType.ALL_IN_ONE_GROUP if one_group else None
    options: dict[str, Any] = {"seed": seed} if seed is not None else {}
    if device is not None:
        options["device"] = device
    return PettingZooWrapper(env=env, group_map=group_map, categorical_actions=True, **options)


def parallel_rollout(workers: int, steps: int, **overrides: Any) -> Any:
    """A random-action rollout of ``workers`` envs, each in its own process."""
    env = ParallelEnv(workers, lambda: make_env(**overrides))
    try:
        return env.rollout(steps)
    finally:
        env.close()
