"""The README's links go somewhere: every relative link and image names a file of the repository,
and every ``#anchor`` into a Markdown page names one of its headings. The site's own pages are
checked by the site build (tests/docs/test_site.py), with the same link parser."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from repo_links import markdown_links

from tests.docs.pages import ROOT

README = ROOT / "README.md"


def github_slug(heading: str) -> str:
    """The anchor GitHub (and MyST's default) gives a heading: lower case, punctuation dropped, spaces as dashes."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    headings = [line.lstrip("#").strip() for line in page.read_text().splitlines() if re.match(r"#{1,6} ", line)]
    return {github_slug(heading) for heading in headings}


def test_the_slug_is_githubs():
    assert github_slug("Flags, config files, run folders and resuming") == "flags-config-files-run-folders-and-resuming"
    assert (
        github_slug("What each camera is worth: `marl-switch diagnose`")
        == "what-each-camera-is-worth-marl-switch-diagnose"
    )


def test_the_link_reader_skips_code():
    text = "[a](x.md) `[b](y.md)` ![c](z.png)\n```\n[d](w.md)\n```\n"
    assert [(link.target, link.image) for link in markdown_links(text)] == [("x.md", False), ("z.png", True)]


@pytest.mark.parametrize("link", [link for link in markdown_links(README.read_text()) if not link.external])
def test_every_relative_link_of_the_readme_exists(link):
    target = ROOT / link.path
    assert target.exists(), f"README.md:{link.line}: {link.target} does not exist"
    if "#" in link.target and target.suffix == ".md":
        anchor = link.target.split("#", 1)[1]
        assert anchor in anchors(target), f"README.md:{link.line}: {target.name} has no heading #{anchor}"


def test_the_readme_links_into_the_site():
    """The front page reaches every page of the guide."""
    linked = {(ROOT / link.path).resolve() for link in markdown_links(README.read_text()) if not link.external}
    guide = {page.resolve() for page in (ROOT / "docs" / "guide").glob("*.md")}
    assert guide - linked == set()
