"""Reproducing the paper's evidence: the agent comparison and the transfer experiment."""

from marl_switch.experiments.compare import run_comparison
from marl_switch.experiments.figures import plot_all
from marl_switch.experiments.profiles import PROFILES, Profile
from marl_switch.experiments.transfer import run_transfer

__all__ = ["PROFILES", "Profile", "plot_all", "run_comparison", "run_transfer"]
