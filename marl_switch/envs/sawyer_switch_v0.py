"""PettingZoo-style module for the Sawyer camera-switching env, version 0.

    from marl_switch.envs import sawyer_switch_v0
    env = sawyer_switch_v0.parallel_env(cameras="switch", max_cycles=50)  # ParallelEnv
    aec = sawyer_switch_v0.env()                                             # AECEnv

Keyword overrides are fields of ``SawyerSwitchConfig``; unknown names are refused.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import AECEnv, parallel_to_aec, wrappers

from marl_switch.envs.config import SawyerSwitchConfig, make_config
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv

__all__ = ["SawyerSwitchConfig", "env", "parallel_env", "raw_env"]


def parallel_env(
    config: SawyerSwitchConfig | None = None, render_mode: str | None = None, **overrides: Any
) -> SawyerSwitchEnv:
    """The env in PettingZoo's Parallel API."""
    return SawyerSwitchEnv(make_config(config, **overrides), render_mode=render_mode)


def raw_env(config: SawyerSwitchConfig | None = None, render_mode: str | None = None, **overrides: Any) -> AECEnv:
    """The env in PettingZoo's AEC API, without the order-enforcing wrapper."""
    return parallel_to_aec(parallel_env(config, render_mode, **overrides))


def env(config: SawyerSwitchConfig | None = None, render_mode: str | None = None, **overrides: Any) -> AECEnv:
    """The env in PettingZoo's AEC API, order-enforced (the PettingZoo default)."""
    return wrappers.OrderEnforcingWrapper(raw_env(config, render_mode, **overrides))
