"""The trainer over three cameras: the variants' networks follow the task's camera names, every
camera is a single-camera variant of its own name, and the metrics, step logs and closed-loop
figures carry every camera. The expectations are counted from step logs and from the env's own
infos, not from the code under test."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from benchmarks.camera_sweep import FAULTS, POSES, three_camera_task
from marl_switch.envs.actions import next_camera, switcher_action_for
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import task_preset
from marl_switch.experiments.compare import comparison_specs, run_comparison
from marl_switch.experiments.figures import comparison_pairs
from marl_switch.experiments.profiles import PROFILES
from marl_switch.results import read_numeric_rows as read_csv
from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera
from marl_switch.train import evaluate, train
from marl_switch.train.checkpoint import load_checkpoint
from marl_switch.train.closed_loop import EpisodeTrace, camera_on_cube
from marl_switch.train.config import TrainConfig
from marl_switch.train.metrics import COLUMNS, metrics_columns
from marl_switch.train.observers import STEP_COLUMNS
from marl_switch.train.trainer import CHECKPOINT, build_env, build_learner, load_run_config
from marl_switch.train.variants import COMPARED_VARIANTS, compared_variants
from tests.envs.camera_sets import FRONT, THREE_CAMERAS
from tests.train.helpers import FAST

THREE = dataclasses.replace(
    FAST, env=FAST.env.replace(sim=dataclasses.replace(FAST.env.sim, cameras=THREE_CAMERAS.cameras))
)
"""The fast training config on the head, wrist and front cameras."""


def three(**changes) -> TrainConfig:
    return dataclasses.replace(THREE, **changes)


def test_the_default_cameras_keep_their_column_names():
    """Files written before K cameras read the same: the default task's columns are the old ones."""
    assert COLUMNS[COLUMNS.index("switches") + 1 : COLUMNS.index("loss")] == (
        "hand_fraction",
        "head_visible",
        "hand_visible",
    )
    assert STEP_COLUMNS == ("episode", "step", "camera", "distance", "head_visible", "hand_visible")


@pytest.mark.parametrize(
    ("variant", "modes", "setup"),
    [
        ("switching", ("head", "hand", "front"), "switch"),
        ("random-switch", ("head", "hand", "front"), "switch"),
        ("rule-switch", ("head", "hand", "front"), "switch"),
        ("extrinsic-switch", ("head", "hand", "front"), "switch"),
        ("shared-switch", ("shared",), "switch"),
        ("front", ("front",), "front"),
        ("hand", ("hand",), "hand"),
        ("both", ("both",), "both"),
        ("blind", ("blind",), "head"),
    ],
)
def test_each_variant_gets_its_networks_from_the_task_cameras(variant, modes, setup):
    config = three(variant=variant)
    assert config.modes == modes
    assert config.run_env.cameras == setup
    assert config.run_env.switcher_actions == "direct"  # the camera of the next observation, one action each
    env = build_env(config)
    try:
        learner = build_learner(config, env)
        assert learner.modes == modes
        assert learner.layout.head_actions[-1] == 3  # the switcher: one output per camera
        extra = 3 if variant == "shared-switch" else 0  # the one-hot of the observed camera
        assert len(learner.layout.joint_low) == 7 + extra
    finally:
        env.close()


def test_switching_over_three_cameras_trains_one_buffer_per_camera_and_logs_each(tmp_path):
    exploring = dataclasses.replace(THREE.learner, epsilon_start=1.0, epsilon_min=1.0)  # every camera gets used
    config = three(episodes=4, envs=2, learner=exploring)
    train(config, tmp_path, progress=False)
    rows = read_csv(tmp_path / "metrics.csv")
    assert list(rows[0]) == list(metrics_columns(2, ("head", "hand", "front")))
    buffers = load_checkpoint(tmp_path / CHECKPOINT)["policy"]["buffers"]
    assert set(buffers) == {"head", "hand", "front"}
    assert sum(buffer["added"] for buffer in buffers.values()) == sum(row["steps"] for row in rows)
    assert all(buffer["added"] > 0 for buffer in buffers.values())  # exploration looked through every camera
    for row in rows:
        assert 0 <= row["hand_fraction"] + row["front_fraction"] <= 1

    steps: list[dict] = []
    result = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, step_log=steps, epsilon=1.0)
    assert result.columns[: len(metrics_columns(1, ("head", "hand", "front")))] == metrics_columns(
        1, ("head", "hand", "front")
    )
    for episode, row in enumerate(result.rows):
        logged = [step for step in steps if step["episode"] == episode]
        assert len(logged) == row["steps"]
        for camera in ("hand", "front"):
            assert row[f"{camera}_fraction"] == pytest.approx(np.mean([s["camera"] == camera for s in logged]))
        for camera in ("head", "hand", "front"):
            assert row[f"{camera}_visible"] == pytest.approx(np.mean([s[f"{camera}_visible"] for s in logged]))


def test_a_run_over_three_cameras_resumes_exactly(tmp_path):
    train(three(episodes=4, checkpoint_every=2), tmp_path / "whole", progress=False)
    train(three(episodes=2, checkpoint_every=2), tmp_path / "split", progress=False)
    assert load_run_config(tmp_path / "split").env.camera_names == ("head", "hand", "front")  # config.json round trip
    train(three(episodes=4, checkpoint_every=2), tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()


def test_the_front_camera_alone_is_a_variant_of_its_name(tmp_path):
    train(three(variant="front", episodes=2), tmp_path, progress=False)
    rows = read_csv(tmp_path / "metrics.csv")
    assert all(row["front_fraction"] == 1.0 and row["hand_fraction"] == 0.0 for row in rows)
    assert all(row["switches"] == 0 for row in rows)
    assert set(load_checkpoint(tmp_path / CHECKPOINT)["policy"]["buffers"]) == {"front"}


def test_blind_renders_the_first_camera_of_a_task_without_a_head_camera():
    wrist_first = SawyerSwitchConfig(
        image_size=(24, 24),
        initial_camera="hand",
        sim=dataclasses.replace(FAST.env.sim, cameras=(WristCamera(), FRONT)),
    )
    config = dataclasses.replace(FAST, variant="blind", env=wrist_first)
    assert config.run_env.cameras == "hand" and config.modes == ("blind",)
    assert dataclasses.replace(FAST, variant="switching", env=wrist_first).modes == ("hand", "front")


def test_variants_the_task_cannot_have_are_refused_by_name():
    with pytest.raises(
        ValueError,
        match=r"unknown variant 'side'.*a camera of the task for that camera alone \(\['head', 'hand', 'front'\]\)",
    ):
        three(variant="side")
    no_hand = FAST.env.replace(sim=dataclasses.replace(FAST.env.sim, cameras=(HeadCamera(), FRONT)))
    with pytest.raises(ValueError, match=r"variant 'hand' observes the camera 'hand', which this task lacks"):
        dataclasses.replace(FAST, variant="hand", env=no_hand)
    blind = FixedCamera(name="blind", eye=(1.65, 0.0, 0.35), target=(0.7, 0.0, -0.15))
    clash = FAST.env.replace(sim=dataclasses.replace(FAST.env.sim, cameras=(HeadCamera(), WristCamera(), blind)))
    with pytest.raises(ValueError, match=r"camera\(s\) \['blind'\] share their name with a variant"):
        dataclasses.replace(FAST, env=clash)


def test_compare_takes_a_camera_name_as_a_variant_and_tests_it_like_a_single_camera(tmp_path):
    specs = comparison_specs(tmp_path, PROFILES["quick"], ["switching", "front"], [0], THREE, env_worker=False)
    assert [spec.config["variant"] for spec in specs] == ["switching", "front"]
    with pytest.raises(Exception, match=r"unknown variant\(s\) \['side'\]"):
        comparison_specs(tmp_path, PROFILES["quick"], ["side"], [0], THREE, env_worker=False)
    pairs = comparison_pairs(["switching", "head", "front", "blind"])
    assert ("switching", "front") in pairs and ("front", "blind") in pairs
    assert ("switching", "head") in pairs and not any("side" in pair for pair in pairs)


def test_camera_on_cube_counts_the_steps_one_camera_of_three_saw_the_cube():
    trace = EpisodeTrace(
        cameras=["head", "front", "head", "hand"],
        next_cameras=["front", "head", "hand", "hand"],
        seeing=[("front",), ("head", "hand"), ("front",), ("hand",)],
    )
    assert camera_on_cube(trace) == pytest.approx(2 / 3)  # steps 0, 2, 3 qualify; 0 and 3 chose the seeing camera


def test_a_comparison_on_three_cameras_tests_switching_against_the_front_camera(tmp_path):
    """compare over a task with a third camera: its runs, a summary row per variant, the Welch rows
    of switching against the front camera alone, and the reference rows of every camera's controller."""
    report = run_comparison(
        tmp_path, PROFILES["tiny"], variants=["switching", "front"], base=THREE, workers=1, progress=False
    )
    for variant in ("switching", "front"):
        for seed in (0, 1):
            header = (tmp_path / "runs" / f"{variant}-seed{seed}" / "evaluation_steps.csv").read_text().splitlines()[0]
            assert header == "episode,step,camera,distance,head_visible,hand_visible,front_visible"
    summary = (tmp_path / "summary.md").read_text()
    assert "state switching" in summary
    assert "front camera only" in summary and "| switching - front |" in summary
    assert "| reference: front-perception |" in summary and "(over " in summary  # the headroom over the best camera
    # the verdict tests switching against every camera alone, front included, and front against blind
    assert "**Does learned switching beat head-only, hand-only and front-only?**" in summary
    assert ": switching - front:" in summary and ": front - blind:" in summary
    assert report.written


def test_rule_switching_over_three_cameras_takes_the_cameras_the_rule_chooses(tmp_path):
    """rule-switch: diagnose's switching rule over three cameras picks the camera the learner stores."""
    train(three(variant="rule-switch", episodes=2), tmp_path, progress=False)
    rows = read_csv(tmp_path / "metrics.csv")
    assert {"hand_fraction", "front_fraction"} <= set(rows[0])
    assert set(load_checkpoint(tmp_path / CHECKPOINT)["policy"]["buffers"]) == {"head", "hand", "front"}


def test_a_comparison_runs_every_camera_alone_unless_told():
    assert compared_variants(("head", "hand")) == COMPARED_VARIANTS  # the default task: as before
    three = compared_variants(("head", "hand", "front"))
    assert three == (
        *COMPARED_VARIANTS[: COMPARED_VARIANTS.index("hand") + 1],
        "front",
        *COMPARED_VARIANTS[COMPARED_VARIANTS.index("hand") + 1 :],
    )
    no_hand = compared_variants(("head", "front"))
    assert "hand" not in no_hand and no_hand.index("front") == no_hand.index("head") + 1


def test_the_three_camera_preset_is_the_sweeps_choice_and_trains(tmp_path):
    """The preset is the candidate the held-out check ranked first (docs/sensor-value.md), with the
    cycle switcher, which reaches either other camera in one step; the run replaces it by direct."""
    preset = task_preset("three_cameras")
    swept = three_camera_task(POSES["far side, low"], FAULTS["blackout 25/50"])
    assert preset == swept.replace(switcher_actions="cycle")
    for current, wanted in itertools.product(range(3), repeat=2):
        action = switcher_action_for(current, wanted, "cycle", 3)
        assert next_camera(current, action, "cycle", 3) == wanted
    config = dataclasses.replace(FAST, env=preset.replace(max_cycles=6, image_size=(24, 24)))
    assert config.run_env.switcher_actions == "direct" and config.modes == ("head", "hand", "front")
    train(dataclasses.replace(config, episodes=1), tmp_path, progress=False)
    assert "front_fraction" in (tmp_path / "metrics.csv").read_text().splitlines()[0]
