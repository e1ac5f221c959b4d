"""The test environments are pinned, the library is not.

The README's test command and ``.ci/run`` install through committed constraints files, so the
suite's verdict does not depend on the day's releases (a new mypy once failed it on an unused
``type: ignore``); users who install the library get pyproject.toml's ranges, never these pins.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from tests.test_readme import readme_commands

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
MAIN = ROOT / "requirements" / "test-constraints.txt"
OWN_ENVIRONMENTS = ("agilerl", "benchmarl")
"""The integrations .ci/run tests in environments of their own, each with its constraints file."""
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([0-9][A-Za-z0-9.!+_-]*)$")


def normalized(name: str) -> str:
    """PEP 503's normal form of a distribution name."""
    return re.sub(r"[-_.]+", "-", name).lower()


def pins(path: Path) -> dict[str, str]:
    """name -> version of every line of a constraints file, which must all be exact pins."""
    found = {}
    for line in path.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        match = PIN.match(line)
        assert match, f"{path.name}: {line!r} is not an exact pin (name==version)"
        found[normalized(match[1])] = match[2]
    return found


def requirement_name(requirement: str) -> str:
    return normalized(re.split(r"[\s\[<>=!~;]", requirement, maxsplit=1)[0])


def extra_requirements(*extras: str) -> set[str]:
    """The distributions the project's ``extras`` ask for, self-references (marl-switch[...]) expanded."""
    names: set[str] = set()
    for extra in extras:
        for requirement in PYPROJECT["project"]["optional-dependencies"][extra]:
            own = re.fullmatch(r"marl-switch\[(.*)\]", requirement.replace(" ", ""))
            if own:
                names |= extra_requirements(*own[1].split(","))
            else:
                names.add(requirement_name(requirement))
    return names


def test_the_readme_test_command_installs_through_the_constraints_file():
    _, tests = readme_commands()
    assert f"-c {MAIN.relative_to(ROOT).as_posix()} " in tests


@pytest.mark.parametrize("name", OWN_ENVIRONMENTS)
def test_ci_installs_each_own_environment_through_its_constraints_file(name):
    ci = (ROOT / ".ci" / "run").read_text()
    assert f'-c requirements/{name}-constraints.txt -e ".[dev,{name}]"' in ci


@pytest.mark.parametrize(
    "path", [MAIN, *(ROOT / "requirements" / f"{name}-constraints.txt" for name in OWN_ENVIRONMENTS)]
)
def test_every_line_is_an_exact_pin_and_the_tools_are_pinned(path):
    pinned = pins(path)
    for tool in ("pytest", "ruff", "mypy", "types-tqdm"):
        assert tool in pinned, f"{path.name} does not pin {tool}"


def test_the_test_pins_cover_every_package_the_test_command_asks_for():
    """A dependency added to pyproject.toml without ``bash requirements/refresh`` fails here, not on a later day."""
    extras = re.search(r'-e "\.\[([^\]]+)\]"', readme_commands()[1])
    assert extras
    asked = {requirement_name(r) for r in PYPROJECT["project"]["dependencies"]}
    asked |= extra_requirements(*extras[1].split(","))
    assert asked - set(pins(MAIN)) == set()


def test_the_library_itself_keeps_ranges():
    """Users inherit pyproject.toml's runtime dependencies: ranges, not the test pins."""
    runtime = [*PYPROJECT["project"]["dependencies"], *PYPROJECT["project"]["optional-dependencies"]["train"]]
    assert runtime
    assert [requirement for requirement in runtime if "==" in requirement] == []
