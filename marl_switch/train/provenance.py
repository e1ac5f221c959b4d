"""Provenance: the conditions each training session of a run ran under, in ``RUN/provenance.json``.

Why: a seeded run is reproducible per code and per numerics path, not across them. PyTorch and
oneDNN choose their SIMD kernels from the CPU at run time, and another kernel sums in another
order; after a few dozen updates the rounding difference flips a greedy action and the run
becomes another draw of the same random process (docs/learning.md section 11). A code change
that touches the loop does the same, or more. So two arms of a comparison are like for like
only when they ran on the same code and the same numerics, and a results page can say so
only if each run wrote down what it ran on. ``config.json`` says what a run was asked to be;
this file says what computed it.

A run may be trained in several sessions (``--resume``, a ``compare`` call run again after an
interruption), possibly at another commit or on another machine, so the file is a list of
**segments**, one per session, each from the episode that session started at. The trainer
appends one before a session's first episode (``record(run_dir, current(start))``); folders
made before this file existed get theirs recovered from what the repository recorded
(``results/recover_provenance.py``), and say so in ``Segment.recorded``.

**The code fingerprint** names the code that decides a run's numbers: the ``marl_switch``
package without ``experiments/`` (drivers that only call the trainer), ``integrations/``
(other libraries' adapters) and ``cli.py`` (argument parsing). Python files are hashed as the
``ast.unparse`` text of the module with every bare string statement removed (module, class and
function docstrings and the attribute docstrings under fields and constants), so a comment or
docstring edit leaves the fingerprint as it was and any code change moves it. Other files (the
URDFs in ``sim/assets``) are hashed as bytes. ``ast.unparse``'s spelling can change between
Python minor versions, so compare fingerprints made by the same Python minor version (every
segment records its Python).
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import hashlib
import json
import os
import platform
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import marl_switch
from marl_switch.results import RunDir, atomic_write_text

__all__ = [
    "RECORDED_AT_RUN_TIME",
    "Segment",
    "code_fingerprint",
    "conditions",
    "current",
    "files_at_commit",
    "git_commit",
    "is_training_code",
    "load",
    "numerics",
    "numerics_key",
    "package_files",
    "record",
]

PACKAGE = "marl_switch"
"""The package's folder name, in an installed tree and in the repository."""

NOT_TRAINING_CODE = ("experiments", "integrations")
"""Sub-packages left out of the fingerprint: they drive or wrap the trainer, they do not compute a run."""

NOT_TRAINING_FILES = ("cli.py",)
"""Top-level modules left out of the fingerprint (argument parsing only)."""

ONEDNN_ISA_VARIABLES = ("ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA")
"""The variables that cap oneDNN's instruction set, in the order oneDNN reads them (ONEDNN_ first)."""

FINGERPRINT_DIGITS = 12
RECORDED_AT_RUN_TIME = "at run time"
"""``Segment.recorded`` of the segments the trainer writes."""


# -- the code fingerprint -----------------------------------------------------------------------


def is_training_code(path: str) -> bool:
    """Whether a package-relative path (``train/trainer.py``) is part of the training code.

    Caches (``__pycache__``, ``.pyc``) and hidden files (editor swap files) are not code."""
    parts = PurePosixPath(path).parts
    if not parts or parts[0] in NOT_TRAINING_CODE or path in NOT_TRAINING_FILES:
        return False
    return "__pycache__" not in parts and not path.endswith(".pyc") and not parts[-1].startswith(".")


def _is_string_statement(statement: ast.stmt) -> bool:
    return (
        isinstance(statement, ast.Expr)
        and isinstance(statement.value, ast.Constant)
        and isinstance(statement.value.value, str)
    )


def code_text(source: bytes) -> bytes:
    """A Python module's code without its documentation: ``ast.unparse`` of the module with every
    bare string statement removed (docstrings and attribute docstrings; comments are not in the
    tree). A file that does not parse is its own bytes: the fingerprint must always exist."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return source
    for node in ast.walk(tree):
        for name in ("body", "orelse", "finalbody"):
            statements = getattr(node, name, None)
            if not isinstance(statements, list) or not statements or not isinstance(statements[0], ast.stmt):
                continue
            kept = [statement for statement in statements if not _is_string_statement(statement)]
            if not kept and name == "body":  # a body of documentation only is a body that does nothing
                kept = [ast.Pass()]
            setattr(node, name, kept)
    return ast.unparse(tree).encode()


def code_fingerprint(files: Mapping[str, bytes]) -> str:
    """Twelve hex digits of a sha256 over the training code in ``files`` (package-relative path ->
    bytes; paths that are not training code, see ``is_training_code``, are ignored).

    Each file is hashed in path order as its path, its length and its content (``code_text`` for
    ``.py`` files, the bytes for the rest), so a renamed or moved file changes it too."""
    digest = hashlib.sha256()
    for path in sorted(path for path in files if is_training_code(path)):
        content = code_text(files[path]) if path.endswith(".py") else files[path]
        digest.update(path.encode() + b"\0" + str(len(content)).encode() + b"\0")
        digest.update(content)
    return digest.hexdigest()[:FINGERPRINT_DIGITS]


def package_dir() -> Path:
    """The directory of the imported ``marl_switch`` package (a checkout or an installed copy)."""
    return Path(marl_switch.__file__).resolve().parent


def package_files(root: Path | None = None) -> dict[str, bytes]:
    """The training code of the package at ``root`` (default: the imported one), by package-relative path."""
    root = root or package_dir()
    files = {}
    for path in sorted(root.rglob("*")):
        relative = path.relative_to(root).as_posix()
        if is_training_code(relative) and path.is_file():
            files[relative] = path.read_bytes()
    return files


def _git(repo: Path, *arguments: str, data: bytes | None = None) -> bytes:
    try:
        done = subprocess.run(["git", *arguments], cwd=repo, input=data, capture_output=True, check=True, timeout=120)
    except subprocess.CalledProcessError as error:
        message = error.stderr.decode(errors="replace").strip()
        raise ValueError(f"git {' '.join(arguments)} in {repo} failed: {message}") from error
    return done.stdout


def files_at_commit(repo: Path, commit: str) -> dict[str, bytes]:
    """The training code of the package as committed at ``commit`` in the git repository ``repo``
    (the same selection as ``package_files``), for the fingerprint of a run made before
    provenance was recorded. One ``git ls-tree`` for the paths and one ``git cat-file --batch``
    for all their contents."""
    listing = _git(repo, "ls-tree", "-r", "-z", commit, "--", f"{PACKAGE}/")
    blobs: list[tuple[str, str]] = []  # (object id, package-relative path)
    for entry in filter(None, listing.split(b"\0")):
        meta, path = entry.decode().split("\t", 1)
        mode, kind, sha = meta.split()
        relative = path.removeprefix(f"{PACKAGE}/")
        if kind == "blob" and mode != "120000" and is_training_code(relative):  # links are no code
            blobs.append((sha, relative))
    if not blobs:
        return {}
    output = _git(repo, "cat-file", "--batch", data="".join(f"{sha}\n" for sha, _ in blobs).encode())
    files, offset = {}, 0
    for sha, relative in blobs:
        end = output.index(b"\n", offset)
        header = output[offset:end].split()
        if header[0].decode() != sha or len(header) != 3:
            raise ValueError(f"git cat-file in {repo} gave {output[offset:end]!r} for {sha} ({relative})")
        size = int(header[2])
        files[relative] = output[end + 1 : end + 1 + size]
        offset = end + 1 + size + 1  # the content, then a newline
    return files


def git_commit(folder: Path | None = None) -> str:
    """The commit checked out where the package at ``folder`` (default: the imported one) lives,
    or ``"unknown"``: outside a git checkout, or for a copy installed inside some other
    repository (a virtual environment in a clone would otherwise report the clone's commit).
    It names the commit only; the fingerprint says whether the code was that commit's."""
    folder = (folder or package_dir()).resolve()
    try:
        done = subprocess.run(
            ["git", "rev-parse", "--show-toplevel", "HEAD"],
            cwd=folder,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    lines = done.stdout.split()
    if len(lines) != 2 or (Path(lines[0]) / folder.name).resolve() != folder:
        return "unknown"
    return lines[1]


# -- the numerics path --------------------------------------------------------------------------


def torch_version(version: str) -> str:
    """torch's version without the CPU wheel's local ``+cpu`` tag (the same kernels as without it)."""
    return version.removesuffix("+cpu")


def numerics_key(torch: str, capability: str, threads: int, onednn_isa: str | None = None) -> str:
    """The numerics path in words: ``"torch 2.13.0, AVX2, 1 thread"``, with ``"oneDNN max ISA X"``
    after the capability when oneDNN's instruction set is capped. Two runs whose keys differ may
    round differently; tests/train/numerics_paths.py's paths all have keys of their own (the
    capability tells native, ``avx2`` and ``default`` apart on an AVX-512 CPU, the thread count
    ``threads2``, the oneDNN cap the ``avx2`` and ``default`` paths from a CPU's own kernels)."""
    parts = [f"torch {torch_version(torch)}", capability]
    if onednn_isa:
        parts.append(f"oneDNN max ISA {onednn_isa.upper()}")
    parts.append(f"{threads} thread{'' if threads == 1 else 's'}")
    return ", ".join(parts)


def onednn_isa_cap() -> str | None:
    """oneDNN's instruction-set cap from the environment (``ONEDNN_MAX_CPU_ISA`` before ``DNNL_MAX_CPU_ISA``)."""
    for name in ONEDNN_ISA_VARIABLES:
        value = os.environ.get(name, "").strip()
        if value:
            return value.upper()
    return None


def numerics() -> str:
    """This process's numerics path (``numerics_key`` of torch's version, CPU capability, which
    honours ``ATEN_CPU_CAPABILITY``, the oneDNN cap and torch's thread count now)."""
    import torch

    return numerics_key(
        torch.__version__, torch.backends.cpu.get_cpu_capability(), torch.get_num_threads(), onednn_isa_cap()
    )


def cpu_model() -> str:
    """The CPU's name: /proc/cpuinfo's first ``model name`` (Linux), else ``platform.processor()``."""
    try:
        for line in Path("/proc/cpuinfo").read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# -- segments -----------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Segment:
    """One training session of a run: the episodes from ``from_episode`` on, until the next
    segment's (or the run's end), and what computed them."""

    from_episode: int
    """The first episode this session trained (0-based, as the trainer counts: a resumed run's checkpoint episode)."""
    git_commit: str
    """The commit of the checkout that ran (``"unknown"`` outside one); see ``code`` for whether it was edited."""
    code: str
    """``code_fingerprint`` of the training code that ran."""
    package_version: str
    """``marl_switch.__version__``."""
    python: str
    """``platform.python_version()``."""
    torch: str
    """torch's version (without ``+cpu``)."""
    cpu_capability: str
    """``torch.backends.cpu.get_cpu_capability()``: the kernels torch's own CPU code ran (AVX512, AVX2, DEFAULT...)."""
    cpu_model: str
    """The CPU's name (``cpu_model()``)."""
    threads: int
    """torch's intra-op threads (``torch.get_num_threads()``) once the learner was built."""
    numerics: str
    """``numerics_key``: what a comparison's arms must share to round alike."""
    recorded: str
    """How this segment is known: ``"at run time"`` when the trainer wrote it, else how it was recovered."""

    def __post_init__(self) -> None:
        if isinstance(self.from_episode, bool) or not isinstance(self.from_episode, int) or self.from_episode < 0:
            raise ValueError(f"Segment.from_episode must be an episode index >= 0, got {self.from_episode!r}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise ValueError(f"Segment.threads must be an int >= 1, got {self.threads!r}")
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type == "str" and (not isinstance(value, str) or not value):
                raise ValueError(f"Segment.{field.name} must be a non-empty string, got {value!r}")

    @property
    def condition(self) -> str:
        """What two arms of a comparison must share to be like for like: the code and the numerics."""
        return f"code {self.code}, {self.numerics}"

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@functools.cache
def _installed_code() -> tuple[str, str]:
    """(commit, fingerprint) of the imported package, once per process: the code loaded is the code
    at its first use, whatever is checked out later."""
    return git_commit(), code_fingerprint(package_files())


def current(from_episode: int) -> Segment:
    """The segment of a session starting at ``from_episode`` in this process, as it is now (call it
    after the learner set torch's threads)."""
    import torch

    commit, code = _installed_code()
    return Segment(
        from_episode=from_episode,
        git_commit=commit,
        code=code,
        package_version=marl_switch.__version__,
        python=platform.python_version(),
        torch=torch_version(torch.__version__),
        cpu_capability=torch.backends.cpu.get_cpu_capability(),
        cpu_model=cpu_model(),
        threads=torch.get_num_threads(),
        numerics=numerics(),
        recorded=RECORDED_AT_RUN_TIME,
    )


def load(run_dir: Path) -> list[Segment]:
    """The segments of the run in ``run_dir`` in the order recorded ([] when it has no provenance file)."""
    path = RunDir(run_dir).provenance
    if not path.is_file():
        return []
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, list):
            raise TypeError(f"a JSON list of segments, not {type(data).__name__}")
        return [Segment(**item) for item in data]
    except (ValueError, TypeError) as error:
        raise ValueError(f"{path} is not a provenance file (a JSON list of Segment objects): {error}") from error


def record(run_dir: Path, segment: Segment) -> None:
    """Append ``segment`` to the run's provenance file, written atomically (a reader sees the old
    list or the new one); a segment equal to the last one is not written twice (a session that
    restarts where the last one did, on the same code and machine, adds nothing)."""
    segments = load(run_dir)
    if segments and segments[-1] == segment:
        return
    text = json.dumps([item.to_dict() for item in [*segments, segment]], indent=2) + "\n"
    atomic_write_text(RunDir(run_dir).provenance, text)


def conditions(run_dir: Path) -> tuple[str, ...]:
    """The distinct ``Segment.condition`` of the run's segments, in the order they first appear
    (one for a run trained on one code and numerics path, () for a run without provenance)."""
    return tuple(dict.fromkeys(segment.condition for segment in load(run_dir)))
