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
        ({"variant": "genius"}, r"variant must be one of"),
        ({"learner": {"gamma": True}}, "learner.gamma must be a number"),
        ({"env": {"cube": {"speed": 1}}}, r"unknown field\(s\) \['env.cube.speed'\]"),
        ({"network": {"head_hidden": [1, "x"]}}, r"network.head_hidden\[1\] must be an integer"),
    ],
)
def test_bad_json_names_the_field(data, message):
    with pytest.raises((TypeError, ValueError), match=message):
        config_io.from_dict(TrainConfig, data)


def test_train_config_refuses_conflicting_env_settings():
    with pytest.raises(ValueError, match=r"env.cameras='hand' conflicts with variant='head'"):
        config_io.apply_overrides(TrainConfig(variant="head"), {"env.cameras": "hand"})
    with pytest.raises(ValueError, match=r"env.obs_layout='flat': the learner reads the 'dict' format"):
        config_io.apply_overrides(TrainConfig(), {"env.obs_layout": "flat"})
    with pytest.raises(ValueError, match="seed must be an integer in"):
        TrainConfig(seed=2_000_000)


def test_the_config_holds_the_env_that_runs_and_refuses_what_the_trainer_cannot_honour():
    assert TrainConfig(variant="head").env.cameras == "head"
    assert TrainConfig(variant="random").env.cameras == "switch"
    saved = json.loads(config_io.save_json(TrainConfig(variant="both")))
    assert saved["env"]["cameras"] == "both" and saved["env"]["switcher_actions"] == "binary"
    assert not saved["env"]["agent_id"]
    for field, value in (("switcher_actions", "ternary"), ("agent_id", True)):
        with pytest.raises(ValueError, match=rf"env.{field}={value!r}: the learner reads"):
            config_io.apply_overrides(TrainConfig(), {f"env.{field}": value})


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
