"""Configs to JSON and back, and from command-line flags."""

from __future__ import annotations

import json

import pytest

from marl_switch.train import config_io
from marl_switch.train.config import TrainConfig
from tests.train.helpers import FAST


def test_json_round_trip_is_exact():
    text = config_io.save_json(FAST)
    assert config_io.from_dict(TrainConfig, json.loads(text)) == FAST


def test_every_leaf_field_has_a_dotted_name():
    names = dict(config_io.flat_fields(TrainConfig))
    assert {"variant", "episodes", "env.cube.model", "env.sim.substeps", "learner.gamma", "network.head_hidden"} <= set(
        names
    )


@pytest.mark.parametrize(
    ("dotted", "text", "expected"),
    [
        ("episodes", "12", 12),
        ("learner.learning_rate", "5e-4", 5e-4),
        ("learner.gamma", "1", 1.0),
        ("env.cube.model", "static", "static"),
        ("network.head_hidden", "256,64", (256, 64)),
        ("network.head_hidden", "[32]", (32,)),
        ("tensorboard", "false", False),
        ("env.image_size", "64,48", (64, 48)),
    ],
)
def test_command_line_text_is_parsed_by_field_type(dotted, text, expected):
    kind = dict(config_io.flat_fields(TrainConfig))[dotted]
    assert config_io.parse_text(kind, text, dotted) == expected


def test_overrides_reach_nested_fields_and_are_validated():
    config = config_io.apply_overrides(TrainConfig(), {"env.cube.model": "bounce", "learner.batch_size": 16})
    assert config.env.cube.model == "bounce" and config.learner.batch_size == 16
    with pytest.raises(ValueError, match="batch_size must be an integer >= 1"):
        config_io.apply_overrides(TrainConfig(), {"learner.batch_size": 0})


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"episodes": "ten"}, "episodes must be an integer"),
        ({"variant": "genius"}, r"variant: unknown variant 'genius'; choose one of"),
        ({"learner": {"gamma": True}}, "learner.gamma must be a number"),
        ({"env": {"cube": {"speed": 1}}}, r"unknown field\(s\) \['env.cube.speed'\]"),
        ({"network": {"head_hidden": [1, "x"]}}, r"network.head_hidden\[1\] must be an integer"),
    ],
)
def test_bad_json_names_the_field(data, message):
    with pytest.raises((TypeError, ValueError), match=message):
        config_io.from_dict(TrainConfig, data)


def test_train_config_refuses_the_fields_a_run_sets_itself():
    with pytest.raises(ValueError, match=r"env.cameras='hand': a run sets this field itself \(it follows the variant"):
        config_io.apply_overrides(TrainConfig(variant="head"), {"env.cameras": "hand"})
    with pytest.raises(
        ValueError, match=r"env.obs_layout='flat': a run sets this field itself \(it follows the learner"
    ):
        config_io.apply_overrides(TrainConfig(), {"env.obs_layout": "flat"})
    with pytest.raises(ValueError, match=r"env.missing_actions='noop': .*the learner acts for every agent"):
        config_io.apply_overrides(TrainConfig(), {"env.missing_actions": "noop"})
    with pytest.raises(ValueError, match="seed must be an integer in"):
        TrainConfig(seed=2_000_000)


def test_the_config_holds_the_choices_and_computes_the_env_that_runs():
    assert TrainConfig(variant="head").env == TrainConfig().env  # the variant changes no choice
    assert TrainConfig(variant="head").run_env.cameras == "head"
    assert TrainConfig(variant="random").run_env.cameras == "switch"
    run_env = TrainConfig(variant="both").run_env
    assert run_env.cameras == "both" and run_env.switcher_actions == "binary" and not run_env.agent_id
    recorded = TrainConfig(variant="both").record()
    assert recorded["env"]["cameras"] == "switch" and recorded["env"]["switcher_actions"] == "ternary"  # choices
    assert recorded["run"]["env"]["cameras"] == "both" and recorded["run"]["env"]["switcher_actions"] == "binary"
    assert recorded["run"]["learner"]["switcher_reward"] == "intrinsic"
    assert TrainConfig(variant="extrinsic-switch").record()["run"]["learner"]["switcher_reward"] == "extrinsic"
    assert config_io.from_dict(TrainConfig, recorded) == TrainConfig(variant="both")  # "run" is derived


def test_config_files_that_recorded_the_run_env_as_the_env_still_load():
    """Before ``run``, config.json's env was the env that ran (the variant's cameras, the learner's format)."""
    old = {
        "variant": "head",
        "env": {"cameras": "head", "switcher_actions": "binary", "agent_id": False, "max_cycles": 9},
    }
    assert config_io.from_dict(TrainConfig, old) == config_io.apply_overrides(
        TrainConfig(variant="head"), {"env.max_cycles": 9}
    )
    extrinsic = {"variant": "extrinsic-switch", "learner": {"switcher_reward": "extrinsic"}}
    assert config_io.from_dict(TrainConfig, extrinsic) == TrainConfig(variant="extrinsic-switch")
    with pytest.raises(ValueError, match=r"env\.cameras='hand': a run sets this field itself"):
        config_io.from_dict(TrainConfig, {"variant": "head", "env": {"cameras": "hand"}})  # not what ran: refused


def test_a_partial_config_file_changes_only_the_fields_it_names():
    config = config_io.from_dict(TrainConfig, {"env": {"max_cycles": 5}})
    assert config == config_io.apply_overrides(TrainConfig(), {"env.max_cycles": 5})


def test_config_files_written_before_the_vocabulary_rename_still_load():
    """config.json files and checkpoints of 0.1 say ``agent`` and ``env.sensor_mode``."""
    old = config_io.from_dict(TrainConfig, {"agent": "hand", "env": {"sensor_mode": "hand", "max_cycles": 7}})
    assert old == config_io.apply_overrides(TrainConfig(variant="hand"), {"env.max_cycles": 7})
    with pytest.raises(config_io.ConfigError, match=r"agent is the old name of variant; give only variant"):
        config_io.from_dict(TrainConfig, {"agent": "hand", "variant": "head"})
    with pytest.raises(config_io.ConfigError, match=r"env.sensor_mode is the old name of env.cameras"):
        config_io.from_dict(TrainConfig, {"env": {"sensor_mode": "hand", "cameras": "hand"}})


def test_a_whole_config_json_from_before_the_wrist_camera_mount_loads_as_it_ran(tmp_path):
    """results/medium's runs predate SimConfig.hand_camera_mount: they ran the published camera."""
    from pathlib import Path

    saved = Path(__file__).resolve().parents[2] / "results" / "medium" / "runs" / "switching-seed0" / "config.json"
    data = json.loads(saved.read_text())
    assert "hand_camera_mount" not in data["env"]["sim"]
    assert config_io.load_json(TrainConfig, saved).env.sim.hand_camera_mount == "published"
    # today's files say so themselves, and load as written
    today = tmp_path / "today.json"
    today.write_text(config_io.save_json(TrainConfig()))
    assert json.loads(today.read_text())["env"]["sim"]["hand_camera_mount"] == "eye_in_hand"
    assert config_io.load_json(TrainConfig, today) == TrainConfig()
    # a partial section (a user's override file) keeps today's default for what it omits
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"env": {"sim": {"scene": "shelf"}}}))
    assert config_io.load_json(TrainConfig, partial).env.sim.hand_camera_mount == "eye_in_hand"


@pytest.mark.parametrize("folder", ["medium", "quick"])
def test_a_whole_older_learner_section_loads_as_it_ran_not_as_todays_default_learner(folder):
    """Both folders' runs predate the replay and privileged options, and quick's the epsilon
    schedule and the switcher reward too: they ran the paper's learner (the fields their files
    recorded, the rest as LearnerConfig.ADDED_FIELDS says), whatever today's default preset is."""
    from pathlib import Path

    from marl_switch.agents.config import LearnerConfig
    from marl_switch.agents.presets import learner_preset

    saved = Path(__file__).resolve().parents[2] / "results" / folder / "runs" / "switching-seed0" / "config.json"
    if not saved.is_file():
        pytest.skip(f"no committed {folder} results in this checkout")
    recorded = json.loads(saved.read_text())["learner"]
    assert "updates_per_trigger" not in recorded and "privileged_auxiliary_weight" not in recorded
    learner = config_io.load_json(TrainConfig, saved).learner
    assert learner == config_io.from_dict(LearnerConfig, {**LearnerConfig.ADDED_FIELDS, **recorded})
    assert (learner.updates_per_trigger, learner.privileged_auxiliary_weight, learner.policy_average) == (1, 0.0, 0.0)
    assert learner != learner_preset("privileged-averaged")


def test_resume_reads_an_older_checkpoints_config_as_it_ran(tmp_path):
    """A checkpoint's config in the older format (the run env in ``env``, no wrist camera mount)
    is the same run as today's config of it, and not the same as today's default mount."""
    from marl_switch.train.checkpoint import CheckpointError
    from marl_switch.train.trainer import check_same_run

    published = config_io.apply_overrides(TrainConfig(variant="head"), {"env.sim.hand_camera_mount": "published"})
    old = config_io.to_dict(published)
    old["env"].update(cameras="head", switcher_actions="binary", agent_id=False)  # as older files recorded it
    del old["env"]["sim"]["hand_camera_mount"]  # before the field existed
    check_same_run({"config": old, "episode": 3}, published, tmp_path / "last.pt")
    with pytest.raises(
        CheckpointError, match=r"env.sim.hand_camera_mount: checkpoint 'published' vs now 'eye_in_hand'"
    ):
        check_same_run({"config": old, "episode": 3}, TrainConfig(variant="head"), tmp_path / "last.pt")
