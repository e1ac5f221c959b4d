"""How far each learning test of the suite is from its threshold, over many seeds.

``tests/train/test_learning.py`` runs each claim of ``tests/train/learning_claims.py`` at seed
0. This script runs the same claims at ``--seeds`` (two runs at a time by default, one torch
thread each) and writes one row per claim, seed and outcome to ``--out`` (a CSV, written
atomically after every run; rows already there are kept and their runs skipped, so a stopped
call resumes and a later call adds seeds; a row whose claim's run has changed since, by its
config's digest, is dropped and run again). It then prints every seed's figures and each
claim's worst margin, the figure a test's docstring quotes:

    python -m benchmarks.learning_test_margins --seeds 0 1 2 3 4 [--claims head-reward ...]
        [--out results/learning/test-margins.csv] [--jobs 2]

Run it from the repository root (``-m``: the claims live in the tests package).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from marl_switch.results import atomic_write_text, read_text_rows, records_csv
from marl_switch.train import config_io
from tests.train.learning_claims import CLAIMS, outcomes

COLUMNS = ("claim", "seed", "config", "outcome", "figure", "threshold", "margin", "holds", "minutes")
DEFAULT_OUT = Path("results/learning/test-margins.csv")


def fingerprint(claim: str, seed: int) -> str:
    """A digest of the run's whole config: rows of a claim whose run has changed since are not reused."""
    text = json.dumps(config_io.to_dict(CLAIMS[claim].at(seed)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def run_one(claim: str, seed: int) -> list[dict[str, object]]:
    """Train and judge one claim at one seed, in a scratch folder that is removed afterwards."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"{claim}-seed{seed}-") as folder:
        found = outcomes(CLAIMS[claim], seed, Path(folder))
    minutes = (time.perf_counter() - start) / 60
    return [
        {
            "claim": claim,
            "seed": seed,
            "config": fingerprint(claim, seed),
            "outcome": outcome.name,
            "figure": outcome.figure,
            "threshold": outcome.threshold,
            "margin": outcome.margin,
            "holds": int(outcome.holds),
            "minutes": round(minutes, 2),
        }
        for outcome in found
    ]


def report(rows: list[dict[str, str]]) -> str:
    """Each claim's per-seed figures and its worst margin over seeds and outcomes."""
    by_claim: dict[str, list[dict[str, str]]] = defaultdict(list)
    for row in rows:
        by_claim[row["claim"]].append(row)
    lines = []
    for claim, found in by_claim.items():
        lines.append(f"{claim}:")
        for row in sorted(found, key=lambda r: (int(r["seed"]), r["outcome"])):
            mark = "holds" if row["holds"] == "1" else "FAILS"
            lines.append(
                f"  seed {row['seed']:>2}  {row['outcome']:<26} {float(row['figure']):8.4f} against "
                f"{float(row['threshold']):.4g}  margin {float(row['margin']):+7.0%}  {mark}"
            )
        worst = min(found, key=lambda r: float(r["margin"]))
        seeds = sorted({int(r["seed"]) for r in found})
        failing = sorted({int(r["seed"]) for r in found if r["holds"] != "1"})
        lines.append(
            f"  worst margin over seeds {seeds}: {float(worst['margin']):+.0%} ({worst['outcome']}, seed "
            f"{worst['seed']}); failing seeds: {failing or 'none'}"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--claims", nargs="+", choices=sorted(CLAIMS), default=sorted(CLAIMS))
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (one torch thread each)")
    args = parser.parse_args()

    rows = read_text_rows(args.out) if args.out.exists() else []
    rows = [
        row for row in rows if row["claim"] in CLAIMS and row["config"] == fingerprint(row["claim"], int(row["seed"]))
    ]
    done = {(row["claim"], int(row["seed"])) for row in rows}
    todo = [(claim, seed) for claim in args.claims for seed in args.seeds if (claim, seed) not in done]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_one, claim, seed) for claim, seed in todo]
        for future in tqdm(as_completed(futures), total=len(futures), desc="learning claims", unit="run"):
            rows += [{key: str(value) for key, value in row.items()} for row in future.result()]
            rows.sort(key=lambda r: (r["claim"], int(r["seed"]), r["outcome"]))
            atomic_write_text(args.out, records_csv(COLUMNS, rows))
    print(report([row for row in rows if row["claim"] in args.claims and int(row["seed"]) in args.seeds]))


if __name__ == "__main__":
    main()
