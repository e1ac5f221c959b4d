"""The documentation's Markdown pages, as the docs tests read them: the README, the guide and the site's other pages."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"

GUIDE = (
    ROOT / "README.md",
    DOCS / "index.md",
    DOCS / "getting-started.md",
    *sorted((DOCS / "guide").glob("*.md")),
    DOCS / "cameras.md",
    DOCS / "integrations.md",
)
"""The pages whose Python code blocks run in the suite: the README and the guide (the research
notes and results pages show no code to copy)."""

NOT_RUN = "# not run by the docs tests:"
"""The first line of a code block that the suite does not run, followed by the reason, visible to the reader."""


@dataclass(frozen=True)
class CodeBlock:
    """A fenced ``python`` block of a page: the line its code starts on (1-based) and its code."""

    line: int
    code: str

    @property
    def runs(self) -> bool:
        return not self.code.lstrip().startswith(NOT_RUN)


def python_blocks(text: str) -> list[CodeBlock]:
    """Every fenced block of a Markdown text whose info string is ``python``, in order."""
    blocks: list[CodeBlock] = []
    lines = text.splitlines()
    index = 0
    while index < len(lines):
        stripped = lines[index].strip()
        if stripped.startswith("```"):
            fence = stripped[: len(stripped) - len(stripped.lstrip("`"))]
            info = stripped[len(fence) :].strip()
            start = index + 1
            end = start
            while end < len(lines) and lines[end].strip() != fence:
                end += 1
            if info == "python":
                blocks.append(CodeBlock(start + 1, "\n".join(lines[start:end]) + "\n"))
            index = end + 1
        else:
            index += 1
    return blocks
