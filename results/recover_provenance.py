"""Recover ``provenance.json`` for the committed study runs (issue 56): the code and numerics that trained each.

Written and run on 2026-12-25 at fe973a2 (with the provenance work of issue 56 not yet committed),
on a 2-core AMD EPYC with AVX2 only, Python 3.11.7, torch 2.13.0, numpy 2.4.6::

    python results/recover_provenance.py             # writes RUN/provenance.json, prints the table
    python results/recover_provenance.py --replay    # first, replays every run's first rows (about 15 min)

The runs of ``results/decisive/faults``, ``results/decisive/default``, ``results/three-cameras``
and ``results/faults-hindsight`` were trained before the trainer recorded its sessions
(``marl_switch/train/provenance.py``), so their segments are recovered here from what the
repository records, and every segment's ``recorded`` says so and from what:

- **Sessions and commits**: each results folder's ``experiment.json`` lists its ``compare``
  commands with their ``git_commit``; a run ``VARIANT-seedS`` was trained by the commands that
  name its variant and seed. Runs copied in from other folders (origin.md) take their earlier
  episodes from those folders' manifests: the faults task's switching and head seeds 0-1 began
  in ``results/decisive-pilot`` (episodes 0-599); the default task's seeds 0-2 are
  ``results/learning/budget-privileged``'s runs, whose switching and head runs began in
  ``results/learning/privileged-switching`` and ``privileged-head`` (episodes 0-599). Each copy
  is checked: the earlier folder's ``metrics.csv`` is the start of the later one's.
- **from_episode**: a folder's part starts where the folder before it ended (0 for the first);
  the run's ``timing.json`` counts the episodes of its *last* session, so that session began at
  the budget minus them. Where that is the part's start, the run's rows are one session's (a
  command that named the run before it trained nothing that was kept) and it is attributed to
  the last command naming the run. Where it is later, the earlier session is the earlier command
  (or the same command run again, when the manifest lists one), and origin.md names any other
  resumption (random-switch seed 2 of the faults task: stopped at episode 250). Commands that
  named an already finished run trained nothing and have no segment.
- **Code**: ``code_fingerprint(files_at_commit(repo, commit))``, the training code as committed.
  Whether a run's work tree had uncommitted edits is not recorded.
- **torch**: ``requirements/test-constraints.txt`` at the commit; **Python** 3.11 (the project's
  version; its patch level is not recorded); **threads** 1: every run's ``config.json`` has
  ``learner.threads`` 1, which the trainer at each commit passes to ``torch.set_num_threads``
  (checked here in ``git show COMMIT:marl_switch/train/trainer.py``).
- **CPU**: what origin.md (or docs/learning.md) says of each part, checked by a **replay**: each
  run's first session, run again here at its commit from its ``config.json`` on this AVX2-only
  CPU, one torch thread, gives its first 8 ``metrics.csv`` rows (two rounds of the 4 envs, 16
  updates, the losses to 17 digits) exactly as committed when that session ran on AVX2 kernels;
  on another kernel set the losses differ from the first row (docs/learning.md section 11: the
  weights differ in the last bits from the first update). The replay outcomes of 2026-12-25 are
  ``REPLAYED`` below (``--replay`` runs them again; on an AVX-512 CPU set the ``avx2`` path's
  variables of tests/train/numerics_paths.py first). Later sessions resumed from checkpoints
  that are not committed, so they cannot be replayed from the first rows alone: for the default
  task's seeds 0-2, whose first 600 episodes ran on AVX2, the first session was replayed whole
  to its 600-episode checkpoint (its 600 rows exactly as committed) and the extension's first
  rows after it (``EXTENDED``, ``--replay-extensions``: 15 minutes a run). A session resumed in
  the same folder is taken to have run where the session before it did (its checkpoint stays on
  that machine); an extension in another folder that cannot be replayed takes origin.md's word.
  A replay that differs shows only that a session did not run on AVX2 kernels.

What the replays found, against origin.md: results/decisive/origin.md says parts 1-8 ran on the
AVX-512 machine, but only parts 1-3 (switching and head, seeds 0-2, code 47d0244) replay as not
AVX2; the first sessions of parts 4-8 (switching and head seeds 3-4, hand-only, random-switch)
replay exactly on AVX2 (part 4's first try "was lost with its machine" and ran again, so on
another one). The code is not why: the configs of part 4's switching-seed3, part 5's hand-seed0
and random-switch-seed0, trained at 47d0244's code here, give their committed first rows exactly,
as they do at 779b0fc, 74fff98, b5392d2 and 77dc16a. Its "(copied; they ran on the AVX-512
machine, code a768e91 and 2990dd8)" of the default task's seeds 0-2 is contradicted too: every
session of those runs (the first 600 episodes, which docs/learning.md section 11 says ran on
AVX2, the 1400-episode extensions and the hand-only runs) replays exactly on AVX2.
results/three-cameras/origin.md names no machine: all its runs' first sessions replay exactly on
AVX2.
"""

from __future__ import annotations

import argparse
import io
import itertools
import json
import os
import shlex
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from marl_switch.results import RunDir, atomic_write_text, parse_run_name, run_name
from marl_switch.train import provenance
from marl_switch.train.provenance import Segment, code_fingerprint, files_at_commit, numerics_key

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
FOLDERS = ("decisive/faults", "decisive/default", "three-cameras", "faults-hindsight")
"""The study folders whose runs get a provenance file (results-relative)."""
RECOVERED = "recovered on 2026-12-25 by results/recover_provenance.py (issue 56), not recorded at run time"
PYTHON = "3.11"
REPLAY_ROWS = 8


# -- what the repository says of the machines ----------------------------------------------------


@dataclass(frozen=True)
class Machine:
    capability: str
    """torch's CPU capability on it (``unknown`` where nothing says)."""
    model: str


AVX512 = Machine("AVX512", "AMD EPYC, 2 cores (Zen 4, AVX-512 with BF16)")
AVX2 = Machine("AVX2", "AMD EPYC, 2 cores (AVX2 only)")
UNKNOWN = Machine("unknown", "unknown")

DECISIVE_AVX512 = "results/decisive/origin.md: 'a 2-core AMD EPYC (Zen 4, AVX-512 with BF16) ... for parts 1-8'"
DECISIVE_AVX2 = "results/decisive/origin.md: 'from part 9 on, a 2-core AMD EPYC with AVX2 only'"
PRIVILEGED_AVX2 = (
    "docs/learning.md section 11: 'The committed privileged runs (results/learning/privileged-switching, "
    "results/learning/privileged-head, 600 episodes) were made on AVX2 kernels'"
)
BUDGET_AVX512 = (
    "results/decisive/origin.md, part 10: 'seeds 0-2 of budget-privileged (copied; they ran on the AVX-512 "
    "machine, code a768e91 and 2990dd8)'"
)
STATED: dict[tuple[str, str], tuple[Machine, str]] = {
    ("decisive-pilot", "47d0244"): (AVX512, DECISIVE_AVX512),
    **{
        ("decisive/faults", commit): (AVX512, DECISIVE_AVX512)
        for commit in ("47d0244", "779b0fc", "74fff98", "b5392d2")
    },
    ("decisive/faults", "77dc16a"): (AVX2, DECISIVE_AVX2),
    ("decisive/default", "77dc16a"): (AVX2, DECISIVE_AVX2),
    ("learning/privileged-head", "660dca9"): (AVX2, PRIVILEGED_AVX2),
    ("learning/privileged-switching", "0d53e99"): (AVX2, PRIVILEGED_AVX2),
    ("learning/budget-privileged", "a768e91"): (AVX512, BUDGET_AVX512),
    ("learning/budget-privileged", "2990dd8"): (AVX512, BUDGET_AVX512),
    ("faults-hindsight", "cd38423"): (AVX2, "results/faults-hindsight/origin.md: 'a 2-core AMD EPYC with AVX2 only'"),
}
"""(folder, short commit) -> the machine the repository's prose names for that folder's part at that commit."""

REPLAYED: dict[tuple[str, str], bool] = {
    **{("decisive-pilot", f"{variant}-seed{seed}"): False for variant in ("switching", "head") for seed in (0, 1)},
    **{("decisive/faults", f"{variant}-seed2"): False for variant in ("switching", "head")},
    **{
        ("decisive/faults", f"{variant}-seed{seed}"): True
        for variant, seeds in (
            ("switching", (3, 4)),
            ("head", (3, 4)),
            ("hand", (0, 1, 2, 3, 4)),
            ("random-switch", (0, 1, 2)),
            ("extrinsic-switch", (0, 1, 2)),
        )
        for seed in seeds
    },
    **{
        (f"learning/privileged-{variant}", f"{variant}-seed{seed}"): True
        for variant in ("switching", "head")
        for seed in (0, 1, 2)
    },
    **{("learning/budget-privileged", f"hand-seed{seed}"): True for seed in (0, 1, 2)},
    **{("decisive/default", f"{variant}-seed{seed}"): True for variant in ("switching", "head") for seed in (3, 4)},
    **{
        ("three-cameras", f"{variant}-seed{seed}"): True
        for variant in ("switching", "head", "hand", "front")
        for seed in (0, 1, 2)
    },
    **{("faults-hindsight", f"{variant}-seed{seed}"): True for variant in ("switching", "head") for seed in (0, 1)},
}
"""(folder of a run's first session, run) -> whether its first REPLAY_ROWS metrics rows, replayed at
that session's commit on an AVX2-only CPU on 2026-12-25 (``--replay``), were the committed ones to the
last digit."""

EXTENDED: dict[tuple[str, str, int], bool] = {
    ("learning/budget-privileged", f"{variant}-seed{seed}", 600): True
    for variant in ("switching", "head")
    for seed in (0, 1, 2)
}
"""(folder, run, from_episode) of an extension session -> whether its first rows replayed exactly on AVX2
after its first session was replayed whole to the checkpoint it resumed from (``replay_extension``)."""

RESUMED_AGAIN: dict[tuple[str, str], tuple[tuple[int, str], ...]] = {
    ("decisive/faults", "random-switch-seed2"): (
        (
            250,
            "results/decisive/origin.md, part 8: 'stopped at episode 250 in part 7's stretch, resumed twice from "
            "its checkpoints'",
        ),
    ),
}
"""Resumptions origin.md names beyond those the manifest and timing.json show: (folder, run) -> (episode, source)."""


# -- commands, parts and sessions ----------------------------------------------------------------


@dataclass(frozen=True)
class Command:
    """One ``compare`` command of a folder's experiment.json."""

    folder: str
    index: int
    """Its place in the manifest's ``commands`` (1-based)."""
    command: str
    commit: str
    package_version: str
    variants: tuple[str, ...]
    seeds: tuple[int, ...]

    @property
    def short(self) -> str:
        return self.commit[:7]

    def describe(self) -> str:
        return (
            f"command {self.index} of results/{self.folder}/experiment.json (--variants {','.join(self.variants)} "
            f"--seeds {' '.join(map(str, self.seeds))}, git_commit {self.short})"
        )


def option_values(tokens: Sequence[str], option: str) -> list[str]:
    """The words after ``option`` up to the next option."""
    if option not in tokens:
        return []
    values = []
    for token in tokens[tokens.index(option) + 1 :]:
        if token.startswith("--"):
            break
        values.append(token)
    return values


def manifest(folder: str) -> dict[str, object]:
    data: dict[str, object] = json.loads((RESULTS / folder / "experiment.json").read_text())
    return data


def commands(folder: str) -> list[Command]:
    """The folder's commands in the order they ran (an old manifest without ``commands``: its one command)."""
    data = manifest(folder)
    entries = data.get("commands") or [{key: data[key] for key in ("command", "git_commit", "package_version")}]
    profile = data["profile"]
    assert isinstance(entries, list) and isinstance(profile, dict)
    found = []
    for index, entry in enumerate(entries, start=1):
        tokens = shlex.split(entry["command"])
        variants = ",".join(option_values(tokens, "--variants")).split(",")
        seeds = [int(seed) for seed in option_values(tokens, "--seeds")] or list(range(int(profile["seeds"])))
        if variants == [""]:
            raise ValueError(f"results/{folder}: command {index} names no --variants: {entry['command']}")
        found.append(
            Command(
                folder=folder,
                index=index,
                command=entry["command"],
                commit=entry["git_commit"],
                package_version=entry["package_version"],
                variants=tuple(variants),
                seeds=tuple(seeds),
            )
        )
    return found


def budget(folder: str) -> int:
    """The episodes a run of the folder has when its part ends (its profile's)."""
    profile = manifest(folder)["profile"]
    assert isinstance(profile, dict)
    return int(profile["episodes"])


def parts(folder: str, variant: str, seed: int) -> tuple[str, ...]:
    """The folders a run's rows were trained in, first to last (origin.md): copies came from earlier ones."""
    if folder == "decisive/faults" and variant in ("switching", "head") and seed in (0, 1):
        return ("decisive-pilot", folder)  # results/decisive/origin.md, part 2: the pilot's runs copied and extended
    if folder == "decisive/default" and seed in (0, 1, 2):  # part 10: budget-privileged's runs copied
        first = {"switching": ("learning/privileged-switching",), "head": ("learning/privileged-head",)}
        return (*first.get(variant, ()), "learning/budget-privileged")  # its origin.md: extended from those
    return (folder,)


COPIED_FROM = {
    "decisive-pilot": "results/decisive/origin.md, part 2: the pilot's runs copied into faults/ and extended",
    "learning/privileged-switching": "results/learning/budget-privileged/origin.md: copied with its checkpoint and "
    "extended to 2000 episodes",
    "learning/privileged-head": "results/learning/budget-privileged/origin.md: copied with its checkpoint and "
    "extended to 2000 episodes",
    "learning/budget-privileged": "results/decisive/origin.md, part 10: budget-privileged's runs copied into default/",
}


@dataclass(frozen=True)
class Session:
    """One training session of a run, as recovered."""

    folder: str
    """The folder whose part it trained (where its command ran)."""
    command: Command
    from_episode: int
    how: str
    """How its first episode is known."""
    resumed: bool
    """Whether it resumed a checkpoint of the same folder (the same machine's: checkpoints are not committed)."""


def sessions(folder: str, variant: str, seed: int) -> list[Session]:
    """The sessions that trained the rows of ``folder``'s run ``variant``-seed``seed``, in order."""
    name = run_name(variant, seed)
    found: list[Session] = []
    start = 0
    for part in parts(folder, variant, seed):
        end = budget(part)
        timing = json.loads(RunDir(RESULTS / part / "runs" / name).timing.read_text())["episodes"]
        last = end - int(timing)
        if not start <= last < end:
            raise ValueError(f"results/{part}/runs/{name}: timing.json's {timing} episodes do not fit [{start}, {end})")
        naming = [command for command in commands(part) if variant in command.variants and seed in command.seeds]
        if not naming:
            raise ValueError(f"results/{part}: no command names {name}")
        counted = f"results/{part}/runs/{name}/timing.json counts its last session's {timing} episodes"
        began = "a fresh run"
        if start > 0:
            began = f"extended from its {start}-episode checkpoint ({COPIED_FROM[found[-1].folder]})"
        again = RESUMED_AGAIN.get((part, name), ())
        if last == start:
            note = f"{began}; {counted}"
            if len(naming) > 1:
                note += (
                    f"; the manifest lists {len(naming)} commands naming this run, and the rows are the last "
                    "session's: attributed to the last of them (the others' work was not kept)"
                )
            found.append(Session(part, naming[-1], start, note, False))
        elif len(naming) == 1:
            found.append(Session(part, naming[0], start, began, False))
            for episode, source in again:
                found.append(Session(part, naming[0], episode, f"resumed: {source}", True))
            note = f"resumed by the same command run again (the manifest lists it once); {counted}"
            found.append(Session(part, naming[0], last, note, True))
        elif len(naming) == 2 and not again:
            found.append(Session(part, naming[0], start, began, False))
            found.append(Session(part, naming[1], last, f"resumed by the next command naming it; {counted}", True))
        else:
            raise ValueError(f"results/{part}/runs/{name}: {len(naming)} commands and a resumed last session: unsure")
        start = end
    return found


def check_copies(folder: str, variant: str, seed: int) -> None:
    """Each earlier folder's metrics.csv is the start of the next one's (the copies origin.md names)."""
    name = run_name(variant, seed)
    chain = list(dict.fromkeys([*parts(folder, variant, seed), folder]))  # the run's own folder last
    for earlier, later in itertools.pairwise(chain):
        before = RunDir(RESULTS / earlier / "runs" / name).metrics.read_text().splitlines()
        after = RunDir(RESULTS / later / "runs" / name).metrics.read_text().splitlines()
        if after[: len(before)] != before:
            raise ValueError(f"results/{later}/runs/{name}/metrics.csv does not begin with results/{earlier}'s rows")


# -- the machine of each session -----------------------------------------------------------------


def by_replay(same: bool, replay: str, stated: tuple[Machine, str] | None, says: str) -> tuple[Machine, str]:
    """The machine a replay shows: AVX2 when it gives the committed rows exactly, else the stated one if that is
    not AVX2 (the replay rules out AVX2 only)."""
    if same:
        if stated and stated[0] == AVX2:
            return AVX2, f"AVX2: {replay}, are the committed ones to the last digit; {says}"
        contradicted = ", which the replay contradicts" if stated else ""
        return Machine("AVX2", "unknown (AVX2 kernels, by replay)"), (
            f"AVX2: {replay}, are the committed ones to the last digit; {says}{contradicted}"
        )
    if stated and stated[0] != AVX2:
        return stated[0], f"{says}; {replay}, differ from the committed ones, so it was not AVX2"
    return UNKNOWN, f"not AVX2 ({replay}, differ from the committed ones); {says}"


def machine(name: str, session: Session, previous: tuple[Machine, str] | None) -> tuple[Machine, str]:
    """The machine a session ran on and why it is taken to be that one (``previous``: the session it resumed
    in the same folder)."""
    stated = STATED.get((session.folder, session.command.short))
    says = stated[1] if stated else f"results/{session.folder}'s origin.md names no machine"
    if session.from_episode == 0:
        replay = (
            f"its first {REPLAY_ROWS} metrics rows, replayed at {session.command.short} on an AVX2-only CPU "
            "(results/recover_provenance.py --replay)"
        )
        return by_replay(REPLAYED[(session.folder, name)], replay, stated, says)
    extended = EXTENDED.get((session.folder, name, session.from_episode))
    if extended is not None:
        replay = (
            f"its first session replayed whole on an AVX2-only CPU to the checkpoint this session resumed, then "
            f"this session's first {REPLAY_ROWS} rows at {session.command.short} (replay_extension)"
        )
        return by_replay(extended, replay, stated, says)
    if session.resumed and previous is not None:
        return previous[0], (
            "resumed from this run's own checkpoint, which stays on the machine that wrote it (results/three-cameras/"
            "origin.md: 'each run's checkpoints/ stays on the machine that ran it'), so taken as the previous "
            f"session's ({previous[0].capability}); not replayable"
        )
    if stated:
        return stated[0], f"{says} (it resumed an uncommitted checkpoint: not replayable)"
    return UNKNOWN, says


# -- the segments ----------------------------------------------------------------------------------


def git_show(commit: str, path: str) -> str:
    """A file's text as committed."""
    return subprocess.run(
        ["git", "show", f"{commit}:{path}"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout


def torch_at(commit: str) -> str:
    """torch's version pinned by requirements/test-constraints.txt at ``commit``."""
    text = git_show(commit, "requirements/test-constraints.txt")
    versions = [line.split("==", 1)[1].strip() for line in text.splitlines() if line.lower().startswith("torch==")]
    if len(versions) != 1:
        raise ValueError(f"requirements/test-constraints.txt at {commit} pins torch {len(versions)} times")
    return provenance.torch_version(versions[0])


def check_threads(commit: str) -> None:
    """The trainer at ``commit`` passes learner.threads to torch, and compare's workers start at one thread."""
    for path, line in (
        ("marl_switch/train/trainer.py", "torch.set_num_threads(config.learner.threads)"),
        ("marl_switch/experiments/runs.py", "torch.set_num_threads(1)"),
    ):
        if line not in git_show(commit, path):
            raise ValueError(f"{path} at {commit} does not call {line}")


_CODE: dict[str, str] = {}


def code_at(commit: str) -> str:
    if commit not in _CODE:
        _CODE[commit] = code_fingerprint(files_at_commit(ROOT, commit))
    return _CODE[commit]


def segments(folder: str, variant: str, seed: int) -> list[Segment]:
    name = run_name(variant, seed)
    config = json.loads(RunDir(RESULTS / folder / "runs" / name).config.read_text())
    threads = int(config["learner"].get("threads") or 1)
    if threads != 1:
        raise ValueError(f"results/{folder}/runs/{name}: learner.threads {threads}, not the 1 this script assumes")
    found: list[Segment] = []
    previous: tuple[Machine, str] | None = None
    for session in sessions(folder, variant, seed):
        commit = session.command.commit
        check_threads(commit)
        torch = torch_at(commit)
        chosen = machine(name, session, previous if session.resumed else None)
        previous = chosen
        found.append(
            Segment(
                from_episode=session.from_episode,
                git_commit=commit,
                code=code_at(commit),
                package_version=session.command.package_version,
                python=PYTHON,
                torch=torch,
                cpu_capability=chosen[0].capability,
                cpu_model=chosen[0].model,
                threads=threads,
                numerics=numerics_key(torch, chosen[0].capability, threads),
                recorded=(
                    f"{RECOVERED}: {session.command.describe()}; from episode {session.from_episode}: {session.how}; "
                    f"CPU: {chosen[1]}; torch from requirements/test-constraints.txt at {session.command.short}; "
                    f"Python {PYTHON} (its patch level is not recorded); {threads} torch thread (config.json's "
                    f"learner.threads, which the trainer at {session.command.short} sets)"
                ),
            )
        )
    return found


def write(run_dir: Path, found: list[Segment]) -> None:
    """The run's provenance file, replaced whole (a rerun of this script rewrites what it wrote); a file with
    segments recorded at run time is never replaced."""
    existing = provenance.load(run_dir)
    if any(segment.recorded == provenance.RECORDED_AT_RUN_TIME for segment in existing):
        raise ValueError(f"{RunDir(run_dir).provenance} holds segments recorded at run time: left as it is")
    atomic_write_text(RunDir(run_dir).provenance, json.dumps([item.to_dict() for item in found], indent=2) + "\n")
    if provenance.load(run_dir) != found:
        raise AssertionError(f"{RunDir(run_dir).provenance} does not read back")


def runs(folder: str) -> list[tuple[str, int]]:
    names = [parse_run_name(path.name) for path in sorted((RESULTS / folder / "runs").iterdir()) if path.is_dir()]
    return [parsed for parsed in names if parsed is not None]


def recover() -> dict[str, dict[str, list[tuple[int, list[Segment]]]]]:
    """Write every study run's provenance file; returns folder -> variant -> [(seed, segments)]."""
    table: dict[str, dict[str, list[tuple[int, list[Segment]]]]] = {}
    for folder in FOLDERS:
        for variant, seed in runs(folder):
            check_copies(folder, variant, seed)
            found = segments(folder, variant, seed)
            write(RESULTS / folder / "runs" / run_name(variant, seed), found)
            table.setdefault(folder, {}).setdefault(variant, []).append((seed, found))
    return table


def report(table: dict[str, dict[str, list[tuple[int, list[Segment]]]]]) -> str:
    """A Markdown table: each arm's seeds and its distinct (commit, code, CPU capability) conditions."""
    lines = [
        "| folder | arm | seeds | distinct (commit, code, cpu capability), with seeds: from_episode |",
        "|---|---|---|---|",
    ]
    for folder, arms in table.items():
        for variant, seeds in arms.items():
            conditions: dict[tuple[str, str, str], list[str]] = {}
            for seed, found in seeds:
                for segment in found:
                    key = (segment.git_commit[:7], segment.code, segment.cpu_capability)
                    conditions.setdefault(key, []).append(f"{seed}: {segment.from_episode}")
            cells = "; ".join(f"({', '.join(key)}) seeds {', '.join(where)}" for key, where in conditions.items())
            seed_list = ", ".join(str(seed) for seed, _ in seeds)
            lines.append(f"| {folder} | {variant} | {seed_list} | {cells} |")
    return "\n".join(lines) + "\n"


# -- the replay check ------------------------------------------------------------------------------

CHILD = """
import sys
sys.path.insert(0, sys.argv[1])
import torch
torch.set_num_threads(1)
import marl_switch
assert marl_switch.__file__.startswith(sys.argv[1]), marl_switch.__file__
from pathlib import Path
from marl_switch.train import config_io
from marl_switch.train.config import TrainConfig
from marl_switch.train.trainer import train
config = config_io.load_json(TrainConfig, Path(sys.argv[2]))
train(config, Path(sys.argv[3]), resume=sys.argv[4] == "resume", progress=False)
"""
"""A training run at an extracted commit's code with one torch thread, as compare's workers had
(argv: the extracted source, config.json, the run folder, ``fresh`` or ``resume``)."""


def extract(commit: str, into: Path) -> Path:
    """The package as committed at ``commit``, extracted under ``into`` (once)."""
    folder = into / commit[:12]
    if not folder.is_dir():
        archive = subprocess.run(["git", "archive", commit, "marl_switch"], cwd=ROOT, capture_output=True, check=True)
        with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
            tar.extractall(folder, filter="data")
    return folder


def train_until(source: Path, config: Path, run: Path, rows: int, mode: str = "fresh") -> list[str]:
    """Train ``config`` at the code in ``source`` into ``run`` until its metrics.csv has ``rows`` rows
    (or the run ends); returns its lines."""
    metrics = RunDir(run).metrics
    environment = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    command = [sys.executable, "-c", CHILD, str(source), str(config), str(run), mode]
    child = subprocess.Popen(command, cwd=source, env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    while child.poll() is None and not (metrics.is_file() and len(metrics.read_text().splitlines()) > rows):
        time.sleep(0.5)
    child.kill()
    _, error = child.communicate()
    lines = metrics.read_text().splitlines() if metrics.is_file() else []
    if len(lines) <= rows and child.returncode not in (0, -9):
        raise RuntimeError(f"replay of {config} failed:\n{error.decode(errors='replace')[-3000:]}")
    return lines[: rows + 1]


def replay_first_rows(folder: str, name: str, commit: str, into: Path) -> bool:
    """Whether ``folder``'s run ``name`` trained at ``commit`` here gives its first REPLAY_ROWS rows exactly."""
    run = RunDir(RESULTS / folder / "runs" / name)
    with tempfile.TemporaryDirectory() as out:
        lines = train_until(extract(commit, into), run.config, Path(out), REPLAY_ROWS)
    return lines == run.metrics.read_text().splitlines()[: REPLAY_ROWS + 1]


def replay_extension(first: Session, extension: Session, name: str, into: Path) -> bool:
    """Replay ``first`` whole (to its checkpoint), then ``extension``'s first REPLAY_ROWS rows (20-30 minutes)."""
    with tempfile.TemporaryDirectory() as out:
        source = RunDir(RESULTS / first.folder / "runs" / name)
        lines = train_until(extract(first.command.commit, into), source.config, Path(out), 10**9)
        if lines != source.metrics.read_text().splitlines():
            return False
        target = RunDir(RESULTS / extension.folder / "runs" / name)
        rows = extension.from_episode + REPLAY_ROWS
        lines = train_until(extract(extension.command.commit, into), target.config, Path(out), rows, "resume")
    return lines == target.metrics.read_text().splitlines()[: rows + 1]


def replay_all() -> list[str]:
    """Every study run's first session replayed here, against ``REPLAYED``; returns the disagreements."""
    require_avx2()
    disagreements = []
    with tempfile.TemporaryDirectory() as into:
        for folder in FOLDERS:
            for variant, seed in runs(folder):
                name = run_name(variant, seed)
                first = sessions(folder, variant, seed)[0]
                same = replay_first_rows(first.folder, name, first.command.commit, Path(into))
                print(f"{first.folder}/{name} at {first.command.short}: {'same' if same else 'differs'}", flush=True)
                if REPLAYED.get((first.folder, name)) != same:
                    disagreements.append(f"{first.folder}/{name}: replayed {same}, REPLAYED says otherwise")
    return disagreements


def replay_extensions() -> list[str]:
    """Every extension of a first session replayed as AVX2 (the default task's seeds 0-2: 600 episodes of
    privileged-switching or privileged-head, then budget-privileged's), against ``EXTENDED``; returns the
    disagreements. About 15 minutes a run."""
    require_avx2()
    disagreements = []
    with tempfile.TemporaryDirectory() as into:
        for folder in FOLDERS:
            for variant, seed in runs(folder):
                name = run_name(variant, seed)
                found = sessions(folder, variant, seed)
                for first, extension in itertools.pairwise(found):
                    if (
                        first.from_episode != 0
                        or extension.folder == first.folder
                        or not REPLAYED[(first.folder, name)]
                    ):
                        continue
                    same = replay_extension(first, extension, name, Path(into))
                    print(f"{extension.folder}/{name} from {extension.from_episode}: {'same' if same else 'differs'}")
                    if EXTENDED.get((extension.folder, name, extension.from_episode)) != same:
                        disagreements.append(f"{extension.folder}/{name}: replayed {same}, EXTENDED says otherwise")
    return disagreements


def require_avx2() -> None:
    import torch

    if torch.backends.cpu.get_cpu_capability() != "AVX2":
        raise SystemExit(
            "the replay check needs AVX2 kernels: on an AVX-512 CPU run it with ATEN_CPU_CAPABILITY=avx2 "
            "ONEDNN_MAX_CPU_ISA=AVX2 NPY_DISABLE_CPU_FEATURES='X86_V4 AVX512_ICL AVX512_SPR' "
            "(tests/train/numerics_paths.py's avx2 path)"
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--replay", action="store_true", help="first replay every run's first rows (15 minutes)")
    parser.add_argument(
        "--replay-extensions", action="store_true", help="first replay the default task's extensions (90 minutes)"
    )
    args = parser.parse_args(argv)
    disagreements = [
        *(replay_all() if args.replay else []),
        *(replay_extensions() if args.replay_extensions else []),
    ]
    if disagreements:
        print("\n".join(disagreements), file=sys.stderr)
        return 1
    print(report(recover()), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
