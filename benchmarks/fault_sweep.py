"""The fault settings the faults task was chosen from: the perception controllers on each.

Each candidate is the default task with one fault setting (and, for some, a faster cube); the
head-, hand- and switching-perception controllers of ``marl-switch diagnose`` run over the same
seeded episodes, and the table gives each one's success and reward and switching's margins over
the better single camera. The oracle and the blind reach do not look at images, so faults
cannot change them; they are run once per cube speed. The faults task preset is the candidate
with the largest reward margin (docs/sensor-value.md, "Cameras that fail").

    python -m benchmarks.fault_sweep [--episodes 60] [--out docs/sensor-value/fault-sweep]

Rows already in the CSV (same candidate, same episodes) are kept: an interrupted sweep resumes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.sweeps import resumable_sweep, sweep_parser, write_table
from marl_switch.control.controllers import ControllerName
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.envs.presets import FAULTS_CUBE_KICK, FAULTS_CUBE_SPEED
from marl_switch.experiments.diagnose import intervals, run_diagnosis

PERCEPTION: tuple[ControllerName, ...] = ("head", "hand", "switching")
COLUMNS = (
    "candidate",
    "episodes",
    "cube_speed",
    "head_faults",
    "hand_faults",
    *(f"{name}_{metric}" for name in PERCEPTION for metric in ("success", "reward", "faulty")),
    "reward_margin",
    "success_margin",
)


def blackout(between: float, outage: float) -> CameraFaults:
    return CameraFaults(kind="blackout", mean_steps_between=between, mean_outage=outage)


def candidates() -> dict[str, SawyerSwitchConfig]:
    """Name -> task: each fault kind at a medium rate, then longer outages, both cameras, faster cubes."""
    base = SawyerSwitchConfig()
    fast = dataclasses.replace(base.cube, max_speed=FAULTS_CUBE_SPEED, kick=FAULTS_CUBE_KICK)
    faster = dataclasses.replace(base.cube, max_speed=0.2, kick=0.08)

    def task(head: CameraFaults | None = None, hand: CameraFaults | None = None, **changes: Any) -> SawyerSwitchConfig:
        faults = FaultConfig(head=head or CameraFaults(), hand=hand or CameraFaults())
        return dataclasses.replace(base, faults=faults, **changes)

    return {
        "none": task(),
        "head blackout 10/10": task(blackout(10, 10)),
        "head freeze 10/10": task(CameraFaults(kind="freeze", mean_steps_between=10, mean_outage=10)),
        "head noise 10/10": task(CameraFaults(kind="noise", mean_steps_between=10, mean_outage=10, noise_level=60)),
        "head blackout 6/12": task(blackout(6, 12)),
        "head blackout 10/10, hand blackout 20/5": task(blackout(10, 10), blackout(20, 5)),
        "head blackout 20/40": task(blackout(20, 40)),
        "head freeze 20/40": task(CameraFaults(kind="freeze", mean_steps_between=20, mean_outage=40)),
        "head blackout 50/100": task(blackout(50, 100)),
        "head and hand blackout 50/100": task(blackout(50, 100), blackout(50, 100)),
        "fast cube": task(cube=fast),
        "fast cube, head blackout 10/10": task(blackout(10, 10), cube=fast),
        "fast cube, head blackout 25/50": task(blackout(25, 50), cube=fast),
        "fast cube, head blackout 50/100": task(blackout(50, 100), cube=fast),
        "fast cube, head blackout 25/50, hand blackout 50/5": task(blackout(25, 50), blackout(50, 5), cube=fast),
        "faster cube, head blackout 25/50": task(blackout(25, 50), cube=faster),
    }


def faults_text(faults: CameraFaults) -> str:
    return faults.describe() if faults.enabled else "none"


def sweep_row(name: str, config: SawyerSwitchConfig, episodes: int) -> dict[str, Any]:
    rows = run_diagnosis(config, episodes=episodes, seed=0, controllers=PERCEPTION, progress=False)
    table = intervals(rows)
    row: dict[str, Any] = {
        "candidate": name,
        "episodes": episodes,
        "cube_speed": config.cube.max_speed,
        "head_faults": faults_text(config.faults.head),
        "hand_faults": faults_text(config.faults.hand),
    }
    for controller in PERCEPTION:
        row[f"{controller}_success"] = table[controller]["success"].mean
        row[f"{controller}_reward"] = table[controller]["reward"].mean
        row[f"{controller}_faulty"] = float(
            np.mean([r["faulty_fraction"] for r in rows if r["controller"] == controller])
        )
    row["reward_margin"] = row["switching_reward"] - max(row["head_reward"], row["hand_reward"])
    row["success_margin"] = row["switching_success"] - max(row["head_success"], row["hand_success"])
    return row


def markdown(rows: list[dict[str, Any]]) -> str:
    out = [
        f"Perception controllers on each candidate, {rows[0]['episodes']} episodes (seeds 0..), the same for all. "
        "Margins: switching minus the better single camera. a/b: a fault every a steps for b on average.",
        "",
        "| candidate | head success | hand success | switching success | head reward | hand reward "
        "| switching reward | reward margin (m) | success margin | steps on a faulty camera (head, switching) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        values = [float(row[key]) for key in COLUMNS[5:]]
        named = dict(zip(COLUMNS[5:], values, strict=True))
        out.append(
            f"| {row['candidate']} | {named['head_success']:.3f} | {named['hand_success']:.3f} "
            f"| {named['switching_success']:.3f} | {named['head_reward']:.3f} | {named['hand_reward']:.3f} "
            f"| {named['switching_reward']:.3f} | {named['reward_margin']:+.3f} | {named['success_margin']:+.3f} "
            f"| {named['head_faulty']:.2f}, {named['switching_faulty']:.2f} |"
        )
    return "\n".join(out) + "\n"


def main() -> None:
    parser = sweep_parser(__doc__, 60, Path("docs/sensor-value/fault-sweep"))
    args = parser.parse_args()
    csv_path, md_path = args.out / "fault_sweep.csv", args.out / "fault_sweep.md"
    tasks = candidates()
    rows = resumable_sweep(
        csv_path,
        COLUMNS,
        list(tasks),
        args.only,
        args.episodes,
        lambda name: sweep_row(name, tasks[name], args.episodes),
        "fault sweep",
    )
    write_table(rows, csv_path, md_path, markdown)


if __name__ == "__main__":
    main()
