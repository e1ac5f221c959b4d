"""The documentation site builds with warnings as errors, and its link check can fail.

The build is the README's: ``sphinx-build -W -b html docs OUT``. Under ``-W`` a link between
pages to a missing page or heading, a link to a repository file that does not exist
(docs/_ext/repo_links.py), a page left out of every table of contents and an API page that
cannot be generated all fail it.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.docs.pages import DOCS, ROOT
from tests.integrations.requirements import require

require("sphinx", reason="the site needs the docs extra: pip install -e '.[docs]'")


def sphinx_build(source: Path, out: Path) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "-d", str(out / "doctrees")]
    return subprocess.run(
        [*command, str(source), str(out / "html")], cwd=ROOT, capture_output=True, text=True, check=False
    )


def test_the_site_builds_with_warnings_as_errors(tmp_path: Path):
    result = sphinx_build(DOCS, tmp_path)
    assert result.returncode == 0, result.stderr[-5000:]
    html = tmp_path / "html"
    cli = (html / "cli.html").read_text()
    for subcommand in ("train", "evaluate", "compare", "transfer", "plot", "diagnose"):
        assert f"marl-switch {subcommand}" in cli
    assert "--learner.preset" in cli and "--env.cube.model" in cli  # the config flags, from the parser
    api = html / "apidocs" / "marl_switch" / "marl_switch.envs.sawyer_switch.html"
    assert "SawyerSwitchEnv" in api.read_text()
    getting_started = (html / "getting-started.html").read_text()
    assert 'href="guide/env.html"' in getting_started  # a link between pages stays on the site


def small_site(tmp_path: Path, page: str) -> Path:
    """A repository with one file and a one-page site that loads the link extension."""
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    (repo / "present.py").write_text("x = 1\n")
    (repo / "docs" / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        "extensions = ['myst_parser', 'repo_links']\nexclude_patterns = ['_build']\n"
    )
    (repo / "docs" / "index.md").write_text(page)
    return repo / "docs"


def test_a_link_to_a_repository_file_goes_to_github(tmp_path: Path):
    result = sphinx_build(small_site(tmp_path, "# Home\n\nSee [the code](../present.py).\n"), tmp_path / "out")
    assert result.returncode == 0, result.stderr
    index = (tmp_path / "out" / "html" / "index.html").read_text()
    assert 'href="https://github.com/marl-switch/marl-switch/blob/main/present.py"' in index


def test_a_link_to_a_missing_file_fails_the_build(tmp_path: Path):
    result = sphinx_build(small_site(tmp_path, "# Home\n\nSee [the code](../absent.py).\n"), tmp_path / "out")
    assert result.returncode != 0
    assert "link to a missing file: ../absent.py" in result.stderr


def test_a_link_to_a_missing_heading_fails_the_build(tmp_path: Path):
    source = small_site(tmp_path, "# Home\n\nSee [below](other.md#nowhere).\n\n```{toctree}\nother\n```\n")
    (source / "other.md").write_text("# Other\n\n## Somewhere\n")
    result = sphinx_build(source, tmp_path / "out")
    assert result.returncode != 0
    assert "nowhere" in result.stderr
