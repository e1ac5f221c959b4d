"""The README's two commands stay true: CI runs the test command verbatim."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_commands() -> list[str]:
    return re.findall(r"```bash\n(python3 -m venv .venv.*?)\n```", (ROOT / "README.md").read_text())


def test_readme_gives_a_main_job_and_a_test_command():
    commands = readme_commands()
    assert len(commands) == 2
    main_job, tests = commands
    assert main_job.startswith("python3 -m venv .venv && .venv/bin/pip install -q torch==2.13.0")
    assert "pytest" in tests


def test_ci_runs_the_readme_test_command_verbatim():
    _, tests = readme_commands()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests in ci


def test_torch_is_declared_as_a_range():
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert '"torch>=2.2"' in pyproject


def test_getting_started_gives_the_readme_two_commands():
    """The site's getting-started page repeats the two commands: it must repeat them exactly."""
    page = (ROOT / "docs" / "getting-started.md").read_text()
    assert re.findall(r"```bash\n(python3 -m venv .venv.*?)\n```", page) == readme_commands()
