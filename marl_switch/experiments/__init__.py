"""Reproducing the paper's evidence: the agent comparison and the transfer experiment.

The names below load on first use (PEP 562): the CLI reads the profiles and the diagnose
task to build its parser without importing matplotlib, scipy or the drivers.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from marl_switch.experiments.compare import run_comparison
    from marl_switch.experiments.figures import plot_all
    from marl_switch.experiments.profiles import PROFILES, Profile
    from marl_switch.experiments.transfer import run_transfer

__all__ = ["PROFILES", "Profile", "plot_all", "run_comparison", "run_transfer"]

_HOMES = {
    "run_comparison": "compare",
    "plot_all": "figures",
    "PROFILES": "profiles",
    "Profile": "profiles",
    "run_transfer": "transfer",
}


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"marl_switch.experiments.{_HOMES[name]}"), name)
