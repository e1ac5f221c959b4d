"""ruff and mypy are part of the test suite, so CI keeps the code clean."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_tool(*command: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", *command], cwd=ROOT, capture_output=True, text=True, check=False)


def test_ruff_is_clean():
    pytest.importorskip("ruff", reason="ruff is not installed (pip install -e '.[dev]')")
    result = run_tool("ruff", "check", ".")
    assert result.returncode == 0, result.stdout + result.stderr
    formatted = run_tool("ruff", "format", "--check", ".")
    assert formatted.returncode == 0, formatted.stdout + formatted.stderr


def test_mypy_is_clean():
    pytest.importorskip("mypy", reason="mypy is not installed (pip install -e '.[dev]')")
    result = run_tool("mypy")
    assert result.returncode == 0, result.stdout + result.stderr


def test_only_the_simulator_wrapper_imports_pybullet():
    importers = [
        path.relative_to(ROOT).as_posix()
        for path in (ROOT / "marl_switch").rglob("*.py")
        if any(line.strip().startswith(("import pybullet", "from pybullet")) for line in path.read_text().splitlines())
    ]
    assert importers == ["marl_switch/sim/bullet.py"]


ALLOWED_BELOW: dict[str, set[str]] = {
    "choices": set(),
    "sim": {"choices"},
    "envs": {"choices", "sim"},
    "agents": {"choices"},
    "control": {"choices", "sim", "envs"},
    "results": set(),
    "train": {"choices", "sim", "envs", "agents", "control", "results"},
    "experiments": {"choices", "sim", "envs", "agents", "control", "train", "results"},
    "cli": {"choices", "sim", "envs", "agents", "control", "train", "results", "experiments"},
    "integrations": {"choices", "sim", "envs"},
    "__init__": {"envs"},
}
"""The rooms of the package each room may import, bottom up: choices, sim, envs, agents, control,
train (beside results, which names files), experiments, cli; integrations stands apart on envs."""


def package_imports() -> dict[str, set[str]]:
    """Room -> the other rooms of marl_switch its modules import (function-level imports included)."""
    import ast

    found: dict[str, set[str]] = {}
    for path in (ROOT / "marl_switch").rglob("*.py"):
        relative = path.relative_to(ROOT / "marl_switch").parts
        room = relative[0] if len(relative) > 1 else path.stem
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                parts = name.split(".")
                if parts[0] == "marl_switch" and len(parts) > 1 and parts[1] != room:
                    found.setdefault(room, set()).add(parts[1])
    return found


def test_every_import_goes_down_the_layers():
    """No arrow runs back up: the trainer does not import the experiments, the controllers not the trainer."""
    imports = package_imports()
    assert set(imports) <= set(ALLOWED_BELOW)
    upward = {room: sorted(targets - ALLOWED_BELOW[room]) for room, targets in imports.items()}
    assert {room: targets for room, targets in upward.items() if targets} == {}
    assert "experiments" not in imports["train"] and "train" not in imports["control"]
