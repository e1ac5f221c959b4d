"""marl-switch: state switching for multi-sensor robot control, as cooperative MARL.

Importing the package registers the env with PettingZoo:

    import marl_switch, pettingzoo
    env = pettingzoo.make("parallel", "marl_switch/SawyerSwitch-v0")
"""

from importlib.metadata import PackageNotFoundError, version

import pettingzoo

try:
    __version__ = version("marl-switch")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

ENV_ID = "marl_switch/SawyerSwitch-v0"

# PettingZoo's registry (pettingzoo.make / register) arrived in PettingZoo 1.27; with older
# versions use the module style, marl_switch.envs.sawyer_switch_v0.parallel_env().
if hasattr(pettingzoo, "register"):
    for _kind, _entry in (("parallel", "parallel_env"), ("aec", "env")):
        _registry = pettingzoo.parallel_registry if _kind == "parallel" else pettingzoo.aec_registry
        if ENV_ID not in _registry:
            pettingzoo.register(_kind, ENV_ID, entry_point=f"marl_switch.envs.sawyer_switch_v0:{_entry}")

__all__ = ["ENV_ID", "__version__"]
