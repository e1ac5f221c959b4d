"""The marl-switch command line: declared flags, their help, resume checks, clear input errors."""

from __future__ import annotations

import json

import pytest

from marl_switch import cli
from marl_switch.train import config_io
from marl_switch.train.config import SET_BY_THE_RUN, TrainConfig

TINY = [
    "--episodes", "2", "--tensorboard", "false", "--env.max-cycles", "4", "--env.image-size", "16,16",
    "--env.sim.control", "kinematic", "--network.conv-channels", "2,2", "--network.kernel-sizes", "3,3",
    "--network.head-hidden", "8,4", "--learner.batch-size", "4", "--no-progress",
]  # fmt: skip


def train_help(capsys) -> str:
    with pytest.raises(SystemExit):
        cli.main(["train", "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_help_gives_every_field_its_meaning_choices_and_default(capsys):
    text = train_help(capsys)
    assert "--env.max-cycles INT Steps before truncation (the paper's K = 50)" in text
    assert "--learner.gamma FLOAT Discount factor (paper: 0.9). (default: 0.9)" in text
    assert "--network.head-hidden INT[,INT...] Dense layers of every agent's head" in text
    for dotted, _ in config_io.flat_fields(TrainConfig):
        assert config_io.field_doc(TrainConfig, dotted), f"{dotted} has no docstring, so its flag has no help"
        listed = f"--{dotted.replace('_', '-')} " in text
        assert listed == (dotted not in SET_BY_THE_RUN), dotted  # a run sets those itself: no flag


def test_dashed_and_underscored_spellings_are_one_flag():
    parser = cli.build_parser()
    dashed = parser.parse_args(["train", "--checkpoint-every", "3", "--run-dir", "a", "--learner.batch-size", "4"])
    underscored = parser.parse_args(["train", "--checkpoint_every", "3", "--run_dir", "a", "--learner.batch_size", "4"])
    assert dashed.config_flags.overrides(dashed) == underscored.config_flags.overrides(underscored)
    assert dashed.config_flags.overrides(dashed) == {"checkpoint_every": 3, "learner.batch_size": 4}
    assert dashed.run_dir == underscored.run_dir == "a"


def test_flags_of_renamed_fields_still_work_and_are_not_listed(capsys):
    parser = cli.build_parser()
    old = parser.parse_args(["train", "--agent", "head"])
    new = parser.parse_args(["train", "--variant", "head"])
    assert old.config_flags.overrides(old) == new.config_flags.overrides(new) == {"variant": "head"}
    text = train_help(capsys)
    assert "--agent" not in text and "sensor-mode" not in text


def test_the_fields_a_run_sets_are_refused_as_flags_naming_who_sets_them(capsys):
    for flag, setter in (
        ("--env.cameras", "the variant"),
        ("--env.info-format", "the learner"),
        ("--env.agent_id", "the learner"),
    ):
        with pytest.raises(SystemExit):
            cli.build_parser().parse_args(["train", flag, "head"])
        error = capsys.readouterr().err
        assert f"{flag.replace('_', '-')} is not a choice: a run sets it from {setter}" in error


def test_resume_accepts_the_same_command_line_and_names_each_change(tmp_path, capsys):
    run_dir = str(tmp_path / "run")
    assert cli.main(["train", "--run-dir", run_dir, *TINY]) == 0
    again = [arg if arg != "2" else "3" for arg in TINY]  # the same flags, more episodes
    assert cli.main(["train", "--run-dir", run_dir, "--resume", *again]) == 0
    capsys.readouterr()
    changed = [*TINY, "--learner.gamma", "0.5", "--env.max-cycles", "6"]
    assert cli.main(["train", "--run-dir", run_dir, "--resume", *changed]) == 2
    error = capsys.readouterr().err
    assert "learner.gamma: saved 0.9 vs given 0.5" in error and "env.max_cycles: saved 4 vs given 6" in error


def test_bad_flag_values_and_config_files_name_the_flag_or_file(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli.main(["train", "--network.head_hidden", "512,abc"])
    assert "argument --network.head_hidden: must be comma-separated numbers or a JSON list, got '512,abc'" in (
        capsys.readouterr().err
    )
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert cli.main(["train", "--config", str(bad)]) == 2
    assert f"config file {bad} is not valid JSON" in capsys.readouterr().err
    bad.write_text(json.dumps({"learner": {"gamma": "high"}}))
    assert cli.main(["train", "--config", str(bad)]) == 2
    assert f"config file {bad}: learner.gamma must be a number, got 'high'" in capsys.readouterr().err
    assert cli.main(["train", "--config", str(tmp_path / "missing.json")]) == 2
    assert "cannot read config file" in capsys.readouterr().err


def test_only_bad_input_becomes_a_one_line_error(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise TypeError("a bug, not bad input")

    monkeypatch.setattr(cli, "train", broken)
    with pytest.raises(TypeError, match="a bug"):
        cli.main(["train", "--run-dir", str(tmp_path), *TINY])


def test_seeds_are_listed_or_ranged_and_bad_ones_refused(capsys):
    from marl_switch.cli import _seeds, build_parser

    args = build_parser().parse_args(["compare", "R", "--profile", "medium", "--seeds", "3", "4", "0-1"])
    assert _seeds(args) == [0, 1, 3, 4]
    assert _seeds(build_parser().parse_args(["transfer", "R"])) is None  # the profile's seeds
    for bad in ("x", "4-2", "-1"):
        with pytest.raises(SystemExit):
            build_parser().parse_args(["compare", "R", "--seeds", bad])
    assert "a seed" in capsys.readouterr().err


def test_a_task_preset_is_the_base_the_env_flags_change(tmp_path):
    run_dir = tmp_path / "faults"
    assert cli.main(["train", "--run-dir", str(run_dir), "--env.preset", "faults", *TINY]) == 0
    saved = json.loads((run_dir / "config.json").read_text())
    assert saved["env"]["faults"]["head"]["kind"] == "blackout"  # from the preset
    assert saved["env"]["cube"]["max_speed"] == 0.15 and saved["env"]["max_cycles"] == 4  # and the flag on top


THREE_CAMERAS_FLAG = json.dumps(
    [
        {"mount": "head"},
        {"mount": "wrist"},
        {"mount": "fixed", "name": "front", "eye": [1.65, 0, 0.35], "target": [0.7, 0, -0.15]},
    ]
)


def test_a_three_camera_task_trains_from_the_command_line_with_a_camera_as_variant(tmp_path):
    """``--env.sim.cameras`` takes a JSON list; ``--variant front`` is the front camera alone."""
    for variant in ("switching", "front"):
        run_dir = tmp_path / variant
        assert (
            cli.main(
                [
                    "train",
                    "--run-dir",
                    str(run_dir),
                    "--variant",
                    variant,
                    *TINY,
                    "--env.sim.cameras",
                    THREE_CAMERAS_FLAG,
                ]
            )
            == 0
        )
        saved = json.loads((run_dir / "config.json").read_text())
        assert [camera["name"] for camera in saved["env"]["sim"]["cameras"]] == ["head", "hand", "front"]
        assert saved["run"]["env"]["switcher_actions"] == "direct"
        header = (run_dir / "metrics.csv").read_text().splitlines()[0].split(",")
        assert {"hand_fraction", "front_fraction", "head_visible", "hand_visible", "front_visible"} <= set(header)
