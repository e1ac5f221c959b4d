"""How far each learning test of the suite is from its threshold, over seeds and numerics paths.

``tests/train/test_learning.py`` runs each claim of ``tests/train/learning_claims.py`` at seed
0, on this CPU's kernels and on a second numerics path. This script runs the same claims at
``--seeds`` on each of ``--paths`` (``tests/train/numerics_paths.py``: the native kernels, AVX2
kernels, no SIMD, two threads; each run in a fresh process with that path's variables, two at a
time by default, one torch thread each unless the path says otherwise) and writes one row per
claim, path, seed and outcome to ``--out`` (a CSV, written atomically after every run, with the
torch CPU capability the run got; rows already there are kept and their runs skipped, so a
stopped call resumes and a later call adds seeds or paths; a row whose claim's run has changed
since, by its config's digest, is dropped and run again). It then prints every seed's figures
and each claim's worst margin per path and over all, the figure a test's docstring quotes:

    python -m benchmarks.learning_test_margins --seeds 0 1 2 3 4 [--claims head-reward ...]
        [--paths native avx2 default] [--out results/learning/test-margins.csv] [--jobs 2]

Run it from the repository root (``-m``: the claims live in the tests package). Rows are
per CPU: run it on a machine of each kind and keep each machine's CSV (``--out``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from marl_switch.results import atomic_write_text, read_text_rows, records_csv
from marl_switch.train import config_io
from tests.train.learning_claims import CLAIMS, Outcome
from tests.train.numerics_paths import PATHS, run_claim

COLUMNS = (
    "claim",
    "path",
    "capability",
    "seed",
    "config",
    "outcome",
    "figure",
    "threshold",
    "margin",
    "holds",
    "minutes",
)
DEFAULT_OUT = Path("results/learning/test-margins.csv")
ONLINE = "online weights: "
"""Rows of outcomes named so are the same run judged at its final online weights (a learner with
``policy_average``): what the claim would say without the average. They are not part of the claim,
and the worst margins leave them out."""


def fingerprint(claim: str, seed: int, path: str) -> str:
    """A digest of the run's whole config and path: rows whose run has changed since are not reused."""
    config = config_io.to_dict(CLAIMS[claim].at(seed, path))
    text = json.dumps({"config": config, "environment": PATHS[path].environment}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def run_one(claim: str, seed: int, path: str) -> list[dict[str, object]]:
    """Train and judge one claim at one seed on one path, in a scratch folder removed afterwards."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"{claim}-{path}-seed{seed}-") as folder:
        result = run_claim(claim, seed, path, Path(folder))
    minutes = (time.perf_counter() - start) / 60
    judged = [(fields["name"], Outcome(**fields)) for fields in result["outcomes"]]
    judged += [(ONLINE + fields["name"], Outcome(**fields)) for fields in result.get("online_outcomes", [])]
    return [
        {
            "claim": claim,
            "path": path,
            "capability": result["kernels"]["capability"],
            "seed": seed,
            "config": fingerprint(claim, seed, path),
            "outcome": name,
            "figure": outcome.figure,
            "threshold": outcome.threshold,
            "margin": outcome.margin,
            "holds": int(outcome.holds),
            "minutes": round(minutes, 2),
        }
        for name, outcome in judged
    ]


def _own(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """The claim's own rows, without the online-weights ones."""
    return [r for r in rows if not r["outcome"].startswith(ONLINE)]


def _worst(found: list[dict[str, str]]) -> str:
    """The worst margin and the failing seeds of the claim's own rows (the online-weights rows apart)."""
    online = [r for r in found if r["outcome"].startswith(ONLINE)]
    found = _own(found)
    worst = min(found, key=lambda r: float(r["margin"]))
    seeds = sorted({int(r["seed"]) for r in found})
    failing = sorted({int(r["seed"]) for r in found if r["holds"] != "1"})
    line = (
        f"worst margin over seeds {seeds}: {float(worst['margin']):+.0%} ({worst['outcome']}, seed {worst['seed']}); "
        f"failing seeds: {failing or 'none'}"
    )
    if online:
        failing_online = sorted({int(r["seed"]) for r in online if r["holds"] != "1"})
        line += f"; at the final online weights, failing seeds: {failing_online or 'none'}"
    return line


def report(rows: list[dict[str, str]]) -> str:
    """Each claim's per-seed figures on each path, its worst margin per path and over all paths."""
    by_claim: dict[str, list[dict[str, str]]] = defaultdict(list)
    for row in rows:
        by_claim[row["claim"]].append(row)
    lines = []
    for claim, found in by_claim.items():
        lines.append(f"{claim}:")
        by_path: dict[str, list[dict[str, str]]] = defaultdict(list)
        for row in found:
            by_path[row["path"]].append(row)
        for path, on_path in by_path.items():
            lines.append(f"  path {path} (torch capability {on_path[0]['capability']}):")
            for row in sorted(on_path, key=lambda r: (int(r["seed"]), r["outcome"])):
                mark = "holds" if row["holds"] == "1" else "FAILS"
                lines.append(
                    f"    seed {row['seed']:>2}  {row['outcome']:<26} {float(row['figure']):8.4f} against "
                    f"{float(row['threshold']):.4g}  margin {float(row['margin']):+7.0%}  {mark}"
                )
            lines.append(f"    {_worst(on_path)}")
        own = _own(found)
        worst = min(own, key=lambda r: float(r["margin"]))
        lines.append(
            f"  over paths {sorted(by_path)}: worst margin {float(worst['margin']):+.0%} (path {worst['path']}, seed "
            f"{worst['seed']}); failing outcomes: {sum(r['holds'] != '1' for r in own)} of {len(own)}"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--claims", nargs="+", choices=sorted(CLAIMS), default=sorted(CLAIMS))
    parser.add_argument("--paths", nargs="+", choices=sorted(PATHS), default=["native"])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (one torch thread each)")
    args = parser.parse_args()

    rows = read_text_rows(args.out) if args.out.exists() else []
    rows = [
        row
        for row in rows
        if row["claim"] in CLAIMS
        and row.get("path") in PATHS
        and row["config"] == fingerprint(row["claim"], int(row["seed"]), row["path"])
    ]
    done = {(row["claim"], int(row["seed"]), row["path"]) for row in rows}
    todo = [
        (claim, seed, path)
        for claim in args.claims
        for path in args.paths
        for seed in args.seeds
        if (claim, seed, path) not in done
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:  # each run is a process of its own
        futures = [pool.submit(run_one, claim, seed, path) for claim, seed, path in todo]
        for future in tqdm(as_completed(futures), total=len(futures), desc="learning claims", unit="run"):
            rows += [{key: str(value) for key, value in row.items()} for row in future.result()]
            rows.sort(key=lambda r: (r["claim"], r["path"], int(r["seed"]), r["outcome"]))
            atomic_write_text(args.out, records_csv(COLUMNS, rows))
    chosen = [
        row
        for row in rows
        if row["claim"] in args.claims and int(row["seed"]) in args.seeds and row["path"] in args.paths
    ]
    print(report(chosen))


if __name__ == "__main__":
    main()
