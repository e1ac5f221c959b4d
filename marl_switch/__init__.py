"""marl-switch: state switching for multi-sensor robot control, as cooperative MARL.

Importing the package registers the env with PettingZoo (1.27 and newer):

    import marl_switch, pettingzoo
    env = pettingzoo.make("parallel", "marl_switch/SawyerSwitch-v0")

and ``marl_switch.make("parallel")`` (or ``"aec"``) builds it with any PettingZoo version,
registry or not (AgileRL pins PettingZoo 1.26, which has none). It also registers the
whole robot as one Gymnasium env, for single-agent libraries:

    import marl_switch, gymnasium
    env = gymnasium.make("marl_switch/SawyerSwitchSystem-v0")
"""

from importlib.metadata import PackageNotFoundError, version
from typing import Any

import gymnasium
import pettingzoo

try:
    __version__ = version("marl-switch")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

ENV_ID = "marl_switch/SawyerSwitch-v0"
SYSTEM_ENV_ID = "marl_switch/SawyerSwitchSystem-v0"
"""The Gymnasium id of the whole robot as one env (``envs.sawyer_switch_system_v0``)."""

if SYSTEM_ENV_ID not in gymnasium.registry:
    gymnasium.register(SYSTEM_ENV_ID, entry_point="marl_switch.envs.sawyer_switch_system_v0:env")

# PettingZoo's registry (pettingzoo.make / register) arrived in PettingZoo 1.27; with older
# versions use the module style, marl_switch.envs.sawyer_switch_v0.parallel_env().
if hasattr(pettingzoo, "register"):
    for _kind, _entry in (("parallel", "parallel_env"), ("aec", "env")):
        _registry = pettingzoo.parallel_registry if _kind == "parallel" else pettingzoo.aec_registry
        if ENV_ID not in _registry:
            pettingzoo.register(_kind, ENV_ID, entry_point=f"marl_switch.envs.sawyer_switch_v0:{_entry}")

API_NAMES = ("parallel", "aec")


def make(api: str = "parallel", **kwargs: Any) -> Any:
    """The env in PettingZoo's ``parallel`` or ``aec`` API, whatever the PettingZoo version.

    ``kwargs`` are those of ``sawyer_switch_v0.parallel_env`` / ``env``: ``config``,
    ``render_mode`` and ``SawyerSwitchConfig`` field overrides.
    """
    from marl_switch.envs import sawyer_switch_v0

    if api == "parallel":
        return sawyer_switch_v0.parallel_env(**kwargs)
    if api == "aec":
        return sawyer_switch_v0.env(**kwargs)
    raise ValueError(f"api must be one of {API_NAMES}, got {api!r}")


__all__ = ["API_NAMES", "ENV_ID", "SYSTEM_ENV_ID", "__version__", "make"]
