"""The three-camera task's sweep: where a fixed third camera (and which faults) give switching
room to pay in reward, by the reference controllers alone (issue 44, item 6).

Each candidate is the faults task (its head-camera blackouts and fast cube) with a third, fixed
camera at one pose, and a fault setting for it. The perception controllers of ``marl-switch
diagnose`` (one per camera, and switching-perception over all three) and the oracle run over the
same seeded episodes; the table gives each one's success and reward, switching's margins over the
best single camera with their Welch p-values, and the bound: the oracle's reward minus the best
single camera's, more than any switcher can add. The targets: a reward margin of at least 0.05 m
and a success margin of at least 0.15, both at p < 0.01, on 200 held-out episodes. No learner is
involved: the task is chosen by what the sensors carry, never by what a learner makes of them.

    python -m benchmarks.camera_sweep --episodes 100                 # the screen: seeds 0..99
    python -m benchmarks.camera_sweep --episodes 200 --held-out --only NAME ...   # the check

``--held-out`` plays the learned runs' held-out evaluation episodes (``experiments.reference``)
instead of seeds 0.., so the chosen candidate is checked on episodes the screen never saw. Rows
already in the CSV (same candidate, episodes and seeds) are kept: an interrupted sweep resumes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from benchmarks.sweeps import resumable_sweep, sweep_parser, write_table
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig, NamedCameraFaults
from marl_switch.envs.presets import FAULTS_HEAD_CAMERA, FRONT_CAMERA, faults_task
from marl_switch.experiments.diagnose import comparisons, intervals, run_diagnosis
from marl_switch.experiments.reference import evaluation_seeds
from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera

THIRD = "front"
"""The third camera's name in every candidate (its pose differs from candidate to candidate)."""
SINGLE = ("head", "hand", THIRD)
CONTROLLERS = ("oracle", *SINGLE, "switching")
TARGETS = {"reward": 0.05, "success": 0.15}
"""Switching-perception's margins over the best single camera that the task must reach (p < ALPHA)."""
ALPHA = 0.01
COLUMNS = (
    "candidate",
    "episodes",
    "seeds",
    "pose",
    "third_faults",
    "cube_speed",
    *(f"{name}_{metric}" for name in CONTROLLERS for metric in ("success", "reward")),
    "best_reward_camera",
    "reward_margin",
    "reward_p",
    "best_success_camera",
    "success_margin",
    "success_p",
    "reward_bound",
)

POSES: dict[str, FixedCamera] = {
    "far side, low": FRONT_CAMERA,  # the three_cameras preset's, chosen by this sweep
    "far side, high": FixedCamera(name=THIRD, eye=(1.45, 0.05, 0.85), target=(0.6, 0.05, -0.13)),
    "left side": FixedCamera(name=THIRD, eye=(0.6, 1.0, 0.35), target=(0.6, 0.05, -0.13)),
    "right side": FixedCamera(name=THIRD, eye=(0.6, -0.95, 0.35), target=(0.6, 0.05, -0.13)),
    "overhead": FixedCamera(name=THIRD, eye=(0.6, 0.05, 1.1), target=(0.6, 0.05, -0.13), up=(1.0, 0.0, 0.0)),
}
"""Where the third camera may stand: on the far side of the table facing the robot (robosuite's
``frontview``), on either side (``sideview``), or above the workspace; each looks at the centre
of the cube's start distribution, with a 45 x 45 degree field of view (``FixedCamera``'s)."""

FAULTS: dict[str, CameraFaults] = {
    "none": CameraFaults(),
    "blackout 25/50": FAULTS_HEAD_CAMERA,
    "blackout 50/50": CameraFaults(kind="blackout", mean_steps_between=50, mean_outage=50),
}
"""The third camera's faults: none, the head camera's own (independent of it), or half as often."""


FASTER_CUBE = (0.2, 0.08)
"""(max_speed m/s, kick): a cube a third faster again than the faults task's (fault_sweep's "faster cube"): a stale
estimate costs more, so a camera that is up counts for more."""


def three_camera_task(
    camera: FixedCamera, faults: CameraFaults, cube: tuple[float, float] | None = None
) -> SawyerSwitchConfig:
    """The faults task with ``camera`` as the third camera, its ``faults``, and the cube's (max_speed, kick)."""
    base = faults_task()
    speed, kick = cube or (base.cube.max_speed, base.cube.kick)
    named = (NamedCameraFaults(camera=THIRD, **dataclasses.asdict(faults)),) if faults.enabled else ()
    return base.replace(
        sim=dataclasses.replace(base.sim, cameras=(HeadCamera(), WristCamera(), camera)),
        switcher_actions="direct",
        faults=FaultConfig(head=base.faults.head, hand=base.faults.hand, by_name=named),
        cube=dataclasses.replace(base.cube, max_speed=speed, kick=kick),
    )


def candidates() -> dict[str, tuple[str, str, SawyerSwitchConfig]]:
    """Name -> (pose, the third camera's faults, task): every pose with every fault setting, and on
    the far side (robosuite's frontview) the faster cube and longer outages."""
    tasks = {}
    for pose, camera in POSES.items():
        for faults_name, faults in FAULTS.items():
            tasks[f"{pose}; {THIRD} {faults_name}"] = (pose, faults_name, three_camera_task(camera, faults))
    far = POSES["far side, low"]
    longer = CameraFaults(kind="blackout", mean_steps_between=25, mean_outage=100)
    tasks[f"far side, low; {THIRD} blackout 25/100"] = (
        "far side, low",
        "blackout 25/100",
        three_camera_task(far, longer),
    )
    for faults_name in ("none", "blackout 25/50"):
        faster = three_camera_task(far, FAULTS[faults_name], FASTER_CUBE)
        tasks[f"far side, low; {THIRD} {faults_name}; faster cube"] = ("far side, low", faults_name, faster)
    return tasks


def sweep_row(
    name: str, pose: str, faults: str, config: SawyerSwitchConfig, episodes: int, held_out: bool
) -> dict[str, Any]:
    seeds = evaluation_seeds(episodes) if held_out else list(range(episodes))
    rows = run_diagnosis(config, seeds=seeds, controllers=CONTROLLERS, progress=False)
    table, tests = intervals(rows), comparisons(rows)
    row: dict[str, Any] = {
        "candidate": name,
        "episodes": episodes,
        "seeds": "held-out" if held_out else "0..",
        "pose": pose,
        "third_faults": faults,
        "cube_speed": config.cube.max_speed,
    }
    for controller in CONTROLLERS:
        row[f"{controller}_success"] = table[controller]["success"].mean
        row[f"{controller}_reward"] = table[controller]["reward"].mean
    for metric in ("reward", "success"):
        best = max(SINGLE, key=lambda camera: table[camera][metric].mean)
        test = tests[(best, "switching")][metric]  # best - switching: the margin is its negative
        row[f"best_{metric}_camera"] = best
        row[f"{metric}_margin"] = -test.difference
        row[f"{metric}_p"] = test.p_value
    row["reward_bound"] = table["oracle"]["reward"].mean - max(table[camera]["reward"].mean for camera in SINGLE)
    return row


def meets_targets(row: dict[str, Any]) -> bool:
    return all(
        float(row[f"{metric}_margin"]) >= bar and float(row[f"{metric}_p"]) < ALPHA for metric, bar in TARGETS.items()
    )


def markdown(rows: list[dict[str, Any]]) -> str:
    seeds = "the held-out evaluation episodes" if rows[0]["seeds"] == "held-out" else "seeds 0.."
    out = [
        f"Reference controllers on each three-camera candidate (the faults task with a fixed `{THIRD}` camera), "
        f"{rows[0]['episodes']} episodes ({seeds}), the same for all. Margins: switching minus the best single "
        f"camera (Welch p). Bound: the oracle's reward minus the best single camera's, more than any switcher can "
        f"add. Targets: reward >= {TARGETS['reward']} m and success >= {TARGETS['success']}, p < {ALPHA}. a/b: a "
        "fault every a steps for b on average.",
        "",
        "| pose | front faults | cube (m/s) | success: oracle, head, hand, front, switching "
        "| reward (m): oracle, head, hand, front, switching | reward margin (m) | success margin | bound (m) "
        "| targets |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        value = {
            key: float(row[key]) for key in COLUMNS if key.endswith(("_success", "_reward", "_margin", "_p", "_bound"))
        }
        successes = ", ".join(f"{value[f'{c}_success']:.2f}" for c in CONTROLLERS)
        rewards = ", ".join(f"{value[f'{c}_reward']:.3f}" for c in CONTROLLERS)
        out.append(
            f"| {row['pose']} | {row['third_faults']} | {float(row['cube_speed']):g} | {successes} | {rewards} "
            f"| {value['reward_margin']:+.3f} over {row['best_reward_camera']} (p {value['reward_p']:.2g}) "
            f"| {value['success_margin']:+.2f} over {row['best_success_camera']} (p {value['success_p']:.2g}) "
            f"| {value['reward_bound']:.3f} | {'met' if meets_targets(row) else 'not met'} |"
        )
    return "\n".join(out) + "\n"


def main() -> None:
    parser = sweep_parser(__doc__, 40, Path("docs/sensor-value/camera-sweep"))
    parser.add_argument("--held-out", action="store_true", help="play the held-out evaluation episodes")
    args = parser.parse_args()
    stem = "camera_check" if args.held_out else "camera_sweep"
    csv_path, md_path = args.out / f"{stem}.csv", args.out / f"{stem}.md"
    tasks = candidates()
    rows = resumable_sweep(
        csv_path,
        COLUMNS,
        list(tasks),
        args.only,
        args.episodes,
        lambda name: sweep_row(name, *tasks[name], args.episodes, args.held_out),
        "camera sweep",
    )
    write_table(rows, csv_path, md_path, markdown)


if __name__ == "__main__":
    main()
