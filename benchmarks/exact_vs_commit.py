"""Is a speed change bit-exact? The same training run with another commit's code and with this one.

Extracts ``--commit`` (``git archive``) into a temporary folder, runs ``marl-switch train``
with that code (``PYTHONPATH``) and then with this checkout's, same flags, each in a fresh
process, and compares the two ``metrics.csv`` files byte for byte (and prints their
SHA-256). Issue 11's loop changes (the env worker, the update deferred into the env step,
checkpoints off the hot path) were checked this way against the commit before them, with
``--learner.threads 1`` on both sides (the old default, PyTorch's thread count, makes the
last bits depend on the machine's cores).

    python -m benchmarks.exact_vs_commit --commit c73c28b -- --variant switching --episodes 8 --checkpoint-every 3

Issue 21's many-envs loop was checked with ``--this "--envs 1"`` against c6c674a, the commit before it.
"""

from __future__ import annotations

import argparse
import hashlib
import subprocess
import tempfile
from pathlib import Path

from benchmarks.runner import code_of, marl_switch_on


def run(code: Path | None, run_dir: Path, flags: list[str]) -> bytes:
    marl_switch_on(
        code, ["train", "--run-dir", str(run_dir), "--no-progress", *flags], check=True, stdout=subprocess.DEVNULL
    )
    return (run_dir / "metrics.csv").read_bytes()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--commit", required=True, help="the commit to compare with (e.g. the one before a change)")
    parser.add_argument(
        "--this",
        default="",
        help="flags for this checkout's run only, one string (e.g. '--envs 1' for an option the old commit lacks)",
    )
    parser.add_argument("flags", nargs="*", help="marl-switch train flags for both runs (after --)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder, code_of(args.commit) as old_code:
        before = run(old_code, Path(folder) / "before", ["--learner.threads", "1", *args.flags])
        after = run(None, Path(folder) / "after", ["--learner.threads", "1", *args.flags, *args.this.split()])
    print(
        f"flags: {' '.join(args.flags)} --learner.threads 1"
        + (f"; this checkout also {args.this}" if args.this else "")
    )
    print(f"{args.commit}: metrics.csv {len(before)} bytes, sha256 {hashlib.sha256(before).hexdigest()}")
    print(f"this checkout: metrics.csv {len(after)} bytes, sha256 {hashlib.sha256(after).hexdigest()}")
    print("bit-exact: the files are equal" if before == after else "NOT bit-exact: the files differ")


if __name__ == "__main__":
    main()
