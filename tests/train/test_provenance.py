"""Provenance: the code fingerprint, the numerics key, the segments file and the trainer's segments."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import torch

from marl_switch.train import provenance, train
from marl_switch.train.provenance import Segment, code_fingerprint, files_at_commit, package_files
from tests.train.helpers import FAST
from tests.train.numerics_paths import PATHS

MODULE = b'''"""A module docstring."""

import math


class Arm:
    """A class docstring."""

    reach: float = 1.0
    """An attribute docstring."""

    def length(self, x: float) -> float:
        """A function docstring."""
        return math.hypot(x, self.reach)  # a comment
'''

FILES = {
    "__init__.py": b"",
    "train/arm.py": MODULE,
    "sim/assets/arm.urdf": b"<robot name='arm'/>\n",
}


def fingerprint_with(path: str, content: bytes) -> str:
    return code_fingerprint({**FILES, path: content})


def test_the_fingerprint_ignores_docstrings_and_comments_and_moves_with_any_code_change():
    base = code_fingerprint(FILES)
    assert len(base) == 12 and int(base, 16) >= 0
    assert code_fingerprint(dict(reversed(FILES.items()))) == base  # by path, not by order given
    undocumented = (
        MODULE.replace(b'"""A module docstring."""\n', b"# the module, undocumented\n")
        .replace(b'"""A class docstring."""', b"")
        .replace(b'"""An attribute docstring."""', b"")
        .replace(b'"""A function docstring."""', b'"""Another docstring,\n\n        over lines."""')
        .replace(b"# a comment", b"# another comment, longer")
    )
    assert fingerprint_with("train/arm.py", undocumented) == base
    documented_only = fingerprint_with("train/empty.py", b'class Empty:\n    """Nothing but a docstring."""\n')
    assert documented_only == fingerprint_with("train/empty.py", b"class Empty:\n    pass\n")
    for edit in (
        MODULE.replace(b"math.hypot(x, self.reach)", b"math.hypot(self.reach, x)"),
        MODULE.replace(b"reach: float = 1.0", b"reach: float = 1.5"),
        MODULE.replace(b'"""A function docstring."""', b'print("A function docstring.")'),
    ):
        assert fingerprint_with("train/arm.py", edit) != base
    assert fingerprint_with("sim/assets/arm.urdf", b"<robot name='arm' />\n") != base  # other files: bytes
    assert fingerprint_with("train/extra.py", b"") != base  # a new file
    renamed = {"__init__.py": b"", "train/arm2.py": MODULE, "sim/assets/arm.urdf": FILES["sim/assets/arm.urdf"]}
    assert code_fingerprint(renamed) != base  # the path is hashed too


@pytest.mark.parametrize(
    "path", ["experiments/compare.py", "integrations/sb3.py", "cli.py", "train/__pycache__/arm.cpython-311.pyc"]
)
def test_the_fingerprint_leaves_out_what_does_not_compute_a_run(path):
    assert fingerprint_with(path, b"anything = 1\n") == code_fingerprint(FILES)


def git(repo: Path, *arguments: str) -> str:
    command = ["git", "-c", "user.name=test", "-c", "user.email=test@example.com", *arguments]
    return subprocess.run(command, cwd=repo, capture_output=True, text=True, check=True).stdout.strip()


@pytest.fixture
def repository(tmp_path: Path) -> Path:
    """A git repository holding a copy of the installed package, committed."""
    repo = tmp_path / "repo"
    shutil.copytree(provenance.package_dir(), repo / "marl_switch", ignore=shutil.ignore_patterns("__pycache__"))
    (repo / "README.md").write_text("not the package\n")
    git(repo, "init", "-q")
    git(repo, "add", ".")
    git(repo, "commit", "-q", "-m", "the package")
    return repo


def test_a_commit_gives_the_fingerprint_of_the_same_code_in_a_work_tree(repository):
    package = repository / "marl_switch"
    committed = files_at_commit(repository, "HEAD")
    assert committed == package_files(package)
    assert "train/trainer.py" in committed and "sim/assets/sawyer.urdf" in committed
    assert not any(path.startswith(("experiments/", "integrations/")) or path == "cli.py" for path in committed)
    assert code_fingerprint(committed) == code_fingerprint(package_files(package)) == code_fingerprint(package_files())
    assert provenance.git_commit(package) == git(repository, "rev-parse", "HEAD")

    trainer = package / "train" / "trainer.py"
    source = trainer.read_text()
    trainer.write_text(source.replace('"""The training loop', '"""The loop, documented otherwise', 1) + "# a note\n")
    assert code_fingerprint(package_files(package)) == code_fingerprint(committed)  # uncommitted docs: same code
    trainer.write_text(source + "\nEXTRA = 1\n")
    assert code_fingerprint(package_files(package)) != code_fingerprint(committed)  # uncommitted code: not HEAD's
    (package / "experiments" / "compare.py").write_text("changed = True\n")
    (package / "cli.py").write_text("changed = True\n")
    trainer.write_text(source)
    assert code_fingerprint(package_files(package)) == code_fingerprint(committed)

    git(repository, "commit", "-q", "-am", "drivers changed")
    assert files_at_commit(repository, "HEAD") == committed
    with pytest.raises(ValueError, match="no-such-commit"):
        files_at_commit(repository, "no-such-commit")


def test_git_commit_is_unknown_outside_a_checkout_of_the_package(repository, tmp_path):
    loose = tmp_path / "loose" / "marl_switch"
    loose.mkdir(parents=True)
    assert provenance.git_commit(loose) == "unknown"
    installed = repository / "venv" / "lib" / "marl_switch"  # a copy installed inside a clone is not the clone
    installed.mkdir(parents=True)
    assert provenance.git_commit(installed) == "unknown"


def test_the_numerics_key_names_torch_the_kernels_the_onednn_cap_and_the_threads(monkeypatch):
    assert provenance.numerics_key("2.13.0+cpu", "AVX2", 1) == "torch 2.13.0, AVX2, 1 thread"
    capped = provenance.numerics_key("2.13.0", "AVX512", 2, "avx2")
    assert capped == "torch 2.13.0, AVX512, oneDNN max ISA AVX2, 2 threads"
    monkeypatch.delenv("ONEDNN_MAX_CPU_ISA", raising=False)
    monkeypatch.setenv("DNNL_MAX_CPU_ISA", "sse41")
    assert provenance.onednn_isa_cap() == "SSE41"
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "AVX2")  # oneDNN reads its new name first
    assert provenance.onednn_isa_cap() == "AVX2"
    monkeypatch.delenv("ONEDNN_MAX_CPU_ISA")
    monkeypatch.delenv("DNNL_MAX_CPU_ISA")
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = provenance.numerics()
        torch.set_num_threads(2)
        assert provenance.numerics() != one and one.endswith(", 1 thread")  # the threads2 path
    finally:
        torch.set_num_threads(threads)
    assert one == f"torch {torch.__version__.removesuffix('+cpu')}, {torch.backends.cpu.get_cpu_capability()}, 1 thread"


def test_the_numerics_key_tells_the_suites_second_numerics_paths_from_the_native_one():
    """The variables are read when torch loads, so each path's key comes from a fresh process."""
    code = "import torch; torch.set_num_threads(1); import marl_switch.train.provenance as p; print(p.numerics())"
    keys = {}
    for name in ("native", "default"):
        environment = {key: value for key, value in os.environ.items() if key not in PATHS["default"].environment}
        done = subprocess.run(
            [sys.executable, "-c", code],
            env=environment | PATHS[name].environment,
            capture_output=True,
            text=True,
            check=True,
        )
        keys[name] = done.stdout.strip().splitlines()[-1]
    assert keys["default"].split(", ")[1:] == ["DEFAULT", "oneDNN max ISA SSE41", "1 thread"]
    assert keys["native"] != keys["default"]


SEGMENT = Segment(
    from_episode=0,
    git_commit="0" * 40,
    code="0123456789ab",
    package_version="0.1.0",
    python="3.11.7",
    torch="2.13.0",
    cpu_capability="AVX2",
    cpu_model="AMD EPYC",
    threads=1,
    numerics="torch 2.13.0, AVX2, 1 thread",
    recorded=provenance.RECORDED_AT_RUN_TIME,
)


def segment(**changes: Any) -> Segment:
    return dataclasses.replace(SEGMENT, **changes)


def test_segments_are_appended_read_back_and_not_repeated(tmp_path):
    assert provenance.load(tmp_path) == [] and provenance.conditions(tmp_path) == ()
    first, resumed = segment(), segment(from_episode=50)
    avx512 = segment(from_episode=100, cpu_capability="AVX512", numerics="torch 2.13.0, AVX512, 1 thread")
    for item in (first, first, resumed, avx512):
        provenance.record(tmp_path, item)
    assert provenance.load(tmp_path) == [first, resumed, avx512]  # an identical consecutive segment once
    assert json.loads((tmp_path / "provenance.json").read_text())[1] == dataclasses.asdict(resumed)
    assert provenance.conditions(tmp_path) == (
        "code 0123456789ab, torch 2.13.0, AVX2, 1 thread",
        "code 0123456789ab, torch 2.13.0, AVX512, 1 thread",
    )
    assert not list(tmp_path.glob("*.tmp"))


def test_a_failed_write_leaves_the_last_file_whole(tmp_path, monkeypatch):
    provenance.record(tmp_path, segment())
    before = (tmp_path / "provenance.json").read_bytes()

    def refuse(*_: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", refuse)  # the rename of results.atomic_write_bytes
    with pytest.raises(OSError, match="disk full"):
        provenance.record(tmp_path, segment(from_episode=10))
    assert (tmp_path / "provenance.json").read_bytes() == before
    assert [path.name for path in tmp_path.iterdir()] == ["provenance.json"]


@pytest.mark.parametrize(
    "text", ["[{", '{"from_episode": 0}', '[{"from_episode": 0}]', json.dumps([{**segment().to_dict(), "threads": 0}])]
)
def test_a_corrupt_provenance_file_is_refused_by_name(tmp_path, text):
    (tmp_path / "provenance.json").write_text(text)
    with pytest.raises(ValueError, match=r"provenance\.json is not a provenance file"):
        provenance.load(tmp_path)


def test_segments_are_validated():
    with pytest.raises(ValueError, match="from_episode"):
        segment(from_episode=-1)
    with pytest.raises(ValueError, match="threads"):
        segment(threads=0)
    with pytest.raises(ValueError, match="cpu_model"):
        segment(cpu_model="")


def test_a_run_records_a_segment_per_session_and_nothing_else_changes(tmp_path):
    train(FAST, tmp_path, progress=False)
    (first,) = provenance.load(tmp_path)
    assert first.from_episode == 0 and first.recorded == "at run time"
    assert first.code == code_fingerprint(package_files())
    assert first.threads == FAST.learner.threads and first.numerics == provenance.numerics_key(
        torch.__version__, torch.backends.cpu.get_cpu_capability(), FAST.learner.threads, provenance.onednn_isa_cap()
    )
    longer = dataclasses.replace(FAST, episodes=FAST.episodes + 2)
    train(longer, tmp_path, resume=True, progress=False)
    segments = provenance.load(tmp_path)
    assert [item.from_episode for item in segments] == [0, FAST.episodes]
    assert segments[1] == dataclasses.replace(first, from_episode=FAST.episodes)
    assert provenance.conditions(tmp_path) == (first.condition,)
    train(longer, tmp_path, resume=True, progress=False)  # a finished run resumed trains nothing: no segment
    assert len(provenance.load(tmp_path)) == 2
