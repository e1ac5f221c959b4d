"""The light install: the env needs only numpy, gymnasium, pettingzoo and pybullet.

The check runs the env in a fresh interpreter in which the training and example
dependencies cannot be imported at all, which is what a user who installed marl-switch
without extras has (``pip install .`` in a new venv was also checked by hand; see README).
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXTRAS_ONLY = ("torch", "matplotlib", "scipy", "tqdm", "tensorboard", "supersuit", "PIL")

WITHOUT_EXTRAS = f"""
import importlib.abc, sys

class Uninstalled(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {EXTRAS_ONLY!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}} (not installed)")
        return None

sys.meta_path.insert(0, Uninstalled())
"""


def run_python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_core_dependencies_are_the_env_s_only():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = [requirement.split(">")[0].split("=")[0].split("[")[0] for requirement in project["dependencies"]]
    assert names == ["numpy", "gymnasium", "pettingzoo", "pybullet"]
    assert "torch>=2.2" in project["optional-dependencies"]["train"]


def test_the_env_imports_and_runs_without_any_extra():
    result = run_python(
        WITHOUT_EXTRAS
        + """
import marl_switch.envs
from marl_switch.envs import SawyerSwitchConfig, sawyer_switch_v0
env = sawyer_switch_v0.parallel_env(SawyerSwitchConfig(max_cycles=3))
env.reset(seed=0)
while env.agents:
    _, _, _, _, infos = env.step({agent: env.action_space(agent).sample() for agent in env.agents})
env.close()
print(infos["joint_0"]["step"])
"""
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "3"
    # the blocker itself works: an extra's module really cannot be imported there
    blocked = run_python(WITHOUT_EXTRAS + "import torch")
    assert "No module named 'torch' (not installed)" in blocked.stderr


def test_building_a_config_does_not_load_the_simulator():
    result = run_python(
        "import sys\nfrom marl_switch.envs.config import SawyerSwitchConfig, shifted_domain\n"
        "shifted_domain(SawyerSwitchConfig())\nprint('pybullet' in sys.modules)"
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def test_the_command_without_the_train_extra_says_what_to_install():
    result = run_python(WITHOUT_EXTRAS + "from marl_switch import cli")
    assert "marl-switch needs the training extra" in result.stderr
    assert "pip install 'marl-switch[train]'" in result.stderr


def test_importing_the_trainer_and_writing_figures_leaves_the_matplotlib_backend_alone(tmp_path):
    result = run_python(
        f"""
import sys, matplotlib
before = dict.__getitem__(matplotlib.rcParams, "backend")
import marl_switch.train.trainer, marl_switch.experiments.figures
from marl_switch.train.plots import plot_training
row = {{"return_ext": 0.1, "tracking_error": 0.01, "success": 0, "hand_fraction": 0.5}}
rows = [{{"episode": e, **row}} for e in range(3)]
plot_training(rows, __import__("pathlib").Path({str(tmp_path / "t.png")!r}), title="t")
print(dict.__getitem__(matplotlib.rcParams, "backend") == before, "matplotlib.pyplot" in sys.modules)
"""
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "False"]
    assert (tmp_path / "t.png").stat().st_size > 0
