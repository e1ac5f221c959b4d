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
