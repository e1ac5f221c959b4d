"""Gymnasium module for the whole robot as one env, version 0 (the PettingZoo env's ``v0`` task).

    from marl_switch.envs import sawyer_switch_system_v0
    env = sawyer_switch_system_v0.env(max_cycles=50)                        # gymnasium.Env

    import gymnasium, marl_switch
    env = gymnasium.make("marl_switch/SawyerSwitchSystem-v0", max_cycles=50)
    envs = gymnasium.make_vec("marl_switch/SawyerSwitchSystem-v0", num_envs=4, vectorization_mode="async")

Keyword overrides are fields of ``SawyerSwitchConfig``; unknown names are refused.
"""

from __future__ import annotations

from typing import Any

from marl_switch.envs.config import SawyerSwitchConfig, make_config
from marl_switch.envs.sawyer_switch_system import SawyerSwitchSystemEnv

__all__ = ["SawyerSwitchConfig", "SawyerSwitchSystemEnv", "env"]


def env(
    config: SawyerSwitchConfig | None = None, render_mode: str | None = None, **overrides: Any
) -> SawyerSwitchSystemEnv:
    """The env as one ``gymnasium.Env``; with no ``config``, the default task without agent ids."""
    base = config if config is not None else SawyerSwitchConfig(agent_id=False)
    return SawyerSwitchSystemEnv(make_config(base, **overrides), render_mode=render_mode)
