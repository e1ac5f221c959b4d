"""How often each learned run looked through a faulty camera, beside the rule and random switching.

Reads a ``marl-switch compare`` folder made on a task with camera faults (its runs'
``evaluation_steps.csv`` and ``evaluation.csv``, and ``reference/steps.csv``: the
switching-perception rule on the same held-out episodes) and scores every logged camera
against the fault schedule of its episode's seed (``experiments.fault_use``). Writes
``fault_use.md`` and ``fault_use.csv`` into the folder.

    python -m benchmarks.fault_use_report results/faults-check
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from marl_switch.experiments.fault_use import faulty_shares, random_switching_shares
from marl_switch.experiments.reference import evaluation_seeds
from marl_switch.results import ResultsDir, atomic_write_text, read_text_rows, records_csv
from marl_switch.train.config import TrainConfig
from marl_switch.train.config_io import load_json

COLUMNS = ("who", "episodes", "reward", "success", "faulty_share", "hand_share")


def run_row(name: str, run: Path) -> dict[str, Any]:
    config = load_json(TrainConfig, run / "config.json")
    steps = read_text_rows(run / "evaluation_steps.csv")
    evaluation = read_text_rows(run / "evaluation.csv")
    seeds = evaluation_seeds(len(evaluation))
    return {
        "who": name,
        "episodes": len(evaluation),
        "reward": float(np.mean([float(row["return_ext"]) for row in evaluation])),
        "success": float(np.mean([float(row["success"]) for row in evaluation])),
        "faulty_share": float(np.mean(faulty_shares(config.env, steps, seeds))),
        "hand_share": float(np.mean([row["camera"] == "hand" for row in steps])),
    }


def report(folder: Path) -> str:
    results = ResultsDir(folder)
    runs = sorted(path for path in (folder / "runs").iterdir() if (path / "evaluation_steps.csv").exists())
    if not runs:
        raise SystemExit(f"{folder} has no evaluated runs yet")
    rows = [run_row(path.name, path) for path in runs]
    config = load_json(TrainConfig, runs[0] / "config.json").env
    episodes = rows[0]["episodes"]
    seeds = evaluation_seeds(episodes)
    reference = read_text_rows(results.reference.episodes)
    rule = [row for row in reference if row["controller"] == "switching"]
    rule_steps = read_text_rows(results.reference.steps)
    rows.append(
        {
            "who": "rule: switching-perception",
            "episodes": len(rule),
            "reward": float(np.mean([float(row["reward"]) for row in rule])),
            "success": float(np.mean([float(row["success"]) for row in rule])),
            "faulty_share": float(np.mean(faulty_shares(config, rule_steps, seeds))),
            "hand_share": float(np.mean([row["camera"] == "hand" for row in rule_steps])),
        }
    )
    rows.append(
        {
            "who": "random switching (camera only)",
            "episodes": episodes,
            "reward": float("nan"),
            "success": float("nan"),
            "faulty_share": float(np.mean(random_switching_shares(config, seeds))),
            "hand_share": 0.5,
        }
    )
    atomic_write_text(folder / "fault_use.csv", records_csv(COLUMNS, rows))
    lines = [
        f"How often each policy looked through a faulty camera on the {episodes} held-out episodes: the share of "
        "the observations it acted on that came from a faulty camera (scored against each episode's fault "
        "schedule, which depends on its seed alone), and the share through the wrist camera. The rule is "
        "diagnose's switching-perception on the same episodes; random switching picks head / keep / hand "
        "uniformly every step (50 steps per episode; no reward: only its camera is random).",
        "",
        "| policy | episodes | reward (m) | success | faulty camera | wrist camera |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        reward = "-" if np.isnan(row["reward"]) else f"{row['reward']:.3f}"
        success = "-" if np.isnan(row["success"]) else f"{row['success']:.2f}"
        lines.append(
            f"| {row['who']} | {row['episodes']} | {reward} | {success} | {row['faulty_share']:.3f} "
            f"| {row['hand_share']:.3f} |"
        )
    text = "\n".join(lines) + "\n"
    atomic_write_text(folder / "fault_use.md", text)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", type=Path)
    args = parser.parse_args()
    print(report(args.results))


if __name__ == "__main__":
    main()
