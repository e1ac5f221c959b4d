"""Links from the site's pages to files of the repository that are not pages of the site.

The pages are Markdown that reads on GitHub as well as on the site, so they link to the
repository's files by relative path (`../results/decisive/origin.md`, `../marl_switch/envs/task.py`).
On the site such a link has no page to go to: this extension points it at the file in the
repository on GitHub instead, before MyST parses the page, and fails the build (a warning, an
error under ``-W``) when the file does not exist. Links between pages are left to MyST, which
checks them and their anchors itself.

``markdown_links`` is also what the test of the README's links reads (tests/docs/test_links.py):
one parser of links for the site and the README.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPOSITORY = "https://github.com/marl-switch/marl-switch"
"""The repository the site's file links point into (pyproject.toml's Homepage)."""
BRANCH = "main"

_LINK = re.compile(r"(?<!\!)\[(?P<text>[^\]]*)\]\((?P<target>[^)\s]+)\)")
_IMAGE = re.compile(r"\!\[(?P<text>[^\]]*)\]\((?P<target>[^)\s]+)\)")
_CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")
_EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.IGNORECASE)


@dataclass(frozen=True)
class Link:
    """One Markdown link or image outside code: its line (1-based), target and kind."""

    line: int
    target: str
    image: bool

    @property
    def external(self) -> bool:
        return bool(_EXTERNAL.match(self.target)) or self.target.startswith("#")

    @property
    def path(self) -> str:
        """The target without its ``#anchor``."""
        return self.target.split("#", 1)[0]


def _mask_code_spans(line: str) -> str:
    """The line with inline code replaced by spaces (same length), so links inside code are not read."""
    return _CODE_SPAN.sub(lambda match: " " * len(match.group(0)), line)


def markdown_links(text: str) -> Iterator[Link]:
    """Every link and image of a Markdown text outside fenced code blocks and code spans."""
    fence: str | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.lstrip()
        if fence is None and stripped.startswith(("```", "~~~")):
            fence = stripped[:3]
            continue
        if fence is not None:
            if stripped.startswith(fence):
                fence = None
            continue
        visible = _mask_code_spans(line)
        for match in _LINK.finditer(visible):
            yield Link(number, match.group("target"), image=False)
        for match in _IMAGE.finditer(visible):
            yield Link(number, match.group("target"), image=True)


def repository_url(path: Path, root: Path) -> str:
    """The GitHub address of a file or folder of the repository (``tree`` for a folder)."""
    kind = "tree" if path.is_dir() else "blob"
    return f"{REPOSITORY}/{kind}/{BRANCH}/{path.relative_to(root).as_posix()}"


def _rewrite(app: Any, docname: str, source: list[str]) -> None:
    from sphinx.util import logging

    logger = logging.getLogger(__name__)
    srcdir = Path(app.srcdir)
    root = srcdir.parent
    page = Path(app.env.doc2path(docname))
    lines = source[0].splitlines(keepends=True)
    for link in markdown_links(source[0]):
        if link.external or link.image:
            continue
        target = (page.parent / link.path).resolve()
        if not target.exists():
            logger.warning("%s:%d: link to a missing file: %s", page, link.line, link.target)
            continue
        if app.env.path2doc(str(target)) in app.env.found_docs:
            continue  # a page of the site: MyST resolves it and checks its anchor
        if root not in target.parents and target != root:
            logger.warning("%s:%d: link outside the repository: %s", page, link.line, link.target)
            continue
        index = link.line - 1
        anchor = link.target[len(link.path) :]
        lines[index] = lines[index].replace(f"]({link.target})", f"]({repository_url(target, root)}{anchor})")
    source[0] = "".join(lines)


def setup(app: Any) -> dict[str, Any]:
    app.connect("source-read", _rewrite)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
