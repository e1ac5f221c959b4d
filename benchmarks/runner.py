"""The plumbing the benchmarks share: another commit's code, a fresh interpreter on some code, the machine.

Benchmarks that compare this checkout with a commit (is a change bit-exact? how much faster is
it?) extract that commit once (``code_of``), run each measurement in a fresh process that
imports marl_switch from one tree or the other (``python_on``, ``marl_switch_on``), and print
which trees and which machine they measured (``trees_line``, ``machine_line``), because
machines are noisy and figures only compare side by side.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent


def git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(REPOSITORY), *args], capture_output=True, text=True, check=True).stdout


@contextlib.contextmanager
def code_of(commit: str) -> Iterator[Path]:
    """The tree of ``commit`` (``git archive``) in a temporary folder, removed afterwards."""
    archive = subprocess.run(["git", "archive", commit], cwd=REPOSITORY, check=True, capture_output=True)
    with tempfile.TemporaryDirectory(prefix="marl-switch-commit-") as folder:
        tree = Path(folder) / "code"
        with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
            tar.extractall(tree, filter="data")
        yield tree


def environment_on(code: Path | None) -> dict[str, str]:
    """This process's environment, importing marl_switch from ``code`` (None: this checkout)."""
    environment = dict(os.environ)
    if code is not None:
        environment["PYTHONPATH"] = str(code)
    return environment


def python_on(code: Path | None, args: Sequence[str], **run: object) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in a fresh interpreter that imports marl_switch from ``code``."""
    return subprocess.run(  # type: ignore[call-overload, no-any-return]
        [sys.executable, *args], env=environment_on(code), text=True, **run
    )


def marl_switch_on(code: Path | None, args: Sequence[str], **run: object) -> subprocess.CompletedProcess[str]:
    """``marl-switch ARGS`` (``python -m marl_switch.cli``) with the code of ``code``."""
    return python_on(code, ["-m", "marl_switch.cli", *args], **run)


def trees_line(base: str) -> str:
    """Which commits a comparison measured: the base, and this checkout (with uncommitted changes or not)."""
    base_sha, head = git("rev-parse", base).strip(), git("rev-parse", "HEAD").strip()
    dirty = git("status", "--porcelain", "--untracked-files=no").strip()
    return f"base: {base} = {base_sha[:12]}; this: {head[:12]}{' + uncommitted changes' if dirty else ''}"


def machine_line() -> str:
    """Python, cores and load: what a reader needs to weigh a timing."""
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return f"python {sys.version.split()[0]}; {os.cpu_count()} CPUs, load average {load}"
