"""Every Python code block of the README and the guide runs, in order, as a reader would run it.

The blocks of one page run in one fresh process, one after the other, in a scratch folder, so
a block may use what an earlier block of its page made (as in a tutorial). A block that cannot
run here says so in its first line (``# not run by the docs tests: REASON``), where the reader
sees it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.docs.pages import GUIDE, NOT_RUN, ROOT, python_blocks


def page_id(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


def test_the_block_reader_finds_python_blocks_only():
    text = (
        "intro\n```bash\nls\n```\n"
        "```python\nx = 1\n```\n"
        "````markdown\n```python\ny = 2\n```\n````\n"
        "```python\n# not run by the docs tests: it needs a robot\nrobot.go()\n```\n"
    )
    blocks = python_blocks(text)
    assert [block.code for block in blocks] == [
        "x = 1\n",
        "# not run by the docs tests: it needs a robot\nrobot.go()\n",
    ]
    assert [block.line for block in blocks] == [6, 14]
    assert [block.runs for block in blocks] == [True, False]


def test_the_guide_has_code_to_run():
    """The runner reads the pages it should (a renamed page must not silently drop out)."""
    assert sum(block.runs for page in GUIDE for block in python_blocks(page.read_text())) >= 10


@pytest.mark.parametrize("page", [page for page in GUIDE if python_blocks(page.read_text())], ids=page_id)
def test_every_python_block_of_the_page_runs(page: Path, tmp_path: Path):
    blocks = python_blocks(page.read_text())
    for block in blocks:
        if not block.runs:
            reason = block.code.lstrip()[len(NOT_RUN) :].splitlines()[0].strip()
            assert reason, f"{page_id(page)}:{block.line}: a block that is not run must say why"
    script = "".join(
        f"print('--- {page_id(page)}:{block.line}', flush=True)\n{block.code}\n" for block in blocks if block.runs
    )
    (tmp_path / "blocks.py").write_text(script)
    environment = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
    result = subprocess.run(
        [sys.executable, "blocks.py"], cwd=tmp_path, env=environment, capture_output=True, text=True, timeout=900
    )
    started = [line for line in result.stdout.splitlines() if line.startswith("--- ")]
    where = started[-1][4:] if started else page_id(page)
    assert result.returncode == 0, f"the block at {where} failed:\n{result.stderr[-3000:]}"
