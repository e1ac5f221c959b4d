"""Learner presets: ``paper`` is the paper's section 4, and ``--learner.preset`` starts from one."""

from __future__ import annotations

import dataclasses

import pytest

from marl_switch import cli
from marl_switch.agents.config import LearnerConfig
from marl_switch.agents.presets import PRESET_CHANGES, PRESETS, describe, learner_preset


def test_the_paper_preset_holds_the_papers_values():
    """Section 4: gamma 0.9, RMSprop 0.001 / rho 0.9, soft target weight 0.1, buffer 2000, epsilon
    from 0.1 decaying per episode, one update per D, one-step targets, no augmentation."""
    paper = learner_preset("paper")
    assert paper == LearnerConfig()
    assert (paper.gamma, paper.learning_rate, paper.rms_rho, paper.target_update) == (0.9, 0.001, 0.9, 0.1)
    assert (paper.buffer_capacity, paper.epsilon_start, paper.epsilon_schedule) == (2000, 0.1, "episode")
    assert (paper.updates_per_trigger, paper.n_step, paper.double_dqn, paper.augment_shift) == (1, 1, False, 0)


def test_every_preset_is_a_valid_config_and_unknown_ones_are_refused():
    for name in PRESETS:
        assert dataclasses.asdict(learner_preset(name)).items() >= PRESET_CHANGES[name].items()
    with pytest.raises(ValueError, match=r"unknown learner preset 'fast'; the presets are \['paper'"):
        learner_preset("fast")


def config_of(argv: list[str]):
    args = cli.build_parser().parse_args(["train", *argv])
    return cli._config_from(args)


def test_the_preset_flag_starts_from_the_preset_and_single_flags_change_it():
    config = config_of(["--learner.preset", "paper", "--learner.n-step", "3"])
    assert config.learner == dataclasses.replace(LearnerConfig(), n_step=3)
    assert describe(config.learner) == "learner preset 'paper' with n_step=3"
    assert describe(LearnerConfig()) == "learner preset 'paper'"


def test_an_unknown_preset_flag_is_a_usage_error(capsys):
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["train", "--learner.preset", "fast"])
    assert "invalid choice: 'fast'" in capsys.readouterr().err


def test_the_default_learner_is_the_default_preset_and_train_says_so(tmp_path, capsys):
    from marl_switch.agents.presets import DEFAULT_PRESET
    from marl_switch.train.config import TrainConfig

    assert TrainConfig().learner == learner_preset(DEFAULT_PRESET) != LearnerConfig()
    assert DEFAULT_PRESET == "hindsight"  # issue 42: the best learner that needs only the reward
    assert learner_preset("replay").updates_per_trigger == 8
    argv = ["train", "--run-dir", str(tmp_path), "--episodes", "1", "--envs", "1", "--inline-env", "--no-progress",
            "--tensorboard", "false", "--env.max-cycles", "3", "--env.image-size", "16,16", "--network.conv-channels",
            "2,2", "--network.kernel-sizes", "3,3", "--network.head-hidden", "8,4"]  # fmt: skip
    assert cli.main(argv) == 0
    assert capsys.readouterr().out.startswith("switching: learner preset 'hindsight'\n")
    assert cli.main([*argv[:2], str(tmp_path / "paper"), *argv[3:], "--learner.preset", "paper"]) == 0
    assert "switching: learner preset 'paper'" in capsys.readouterr().out


def test_the_privileged_presets_are_replay_with_the_auxiliary_loss_and_averaging_on_top():
    from marl_switch.train.config import TrainConfig

    privileged = learner_preset("privileged")
    assert privileged == dataclasses.replace(learner_preset("replay"), privileged_auxiliary_weight=0.1)
    assert privileged.policy_average == 0  # the committed commands that name it reproduce their figures
    averaged = learner_preset("privileged-averaged")
    assert averaged == dataclasses.replace(privileged, policy_average=0.01)
    assert describe(privileged) == "learner preset 'privileged'"
    assert describe(averaged) == "learner preset 'privileged-averaged'"
    assert TrainConfig(variant="switching", learner=privileged).run_learner.privileged_auxiliary_weight == 0.1
    hindsight = learner_preset("hindsight")  # the same head and loss, trained on fitted labels instead
    assert hindsight == dataclasses.replace(averaged, privileged_auxiliary_weight=0.0, hindsight_auxiliary_weight=0.1)
    assert TrainConfig(variant="switching", learner=hindsight).run_learner.hindsight_auxiliary_weight == 0.1


@pytest.mark.parametrize("variant", ["blind", "state", "random"])
def test_a_variant_without_an_image_trunk_runs_the_default_learner_without_the_auxiliary_loss(
    variant, tmp_path, capsys
):
    """The auxiliary loss teaches an image trunk where the cube is: a variant without one keeps
    the rest of the learner (policy averaging included), and train's first line says so."""
    from marl_switch.train.config import TrainConfig

    config = TrainConfig(variant=variant)
    assert config.learner.hindsight_auxiliary_weight == 0.1  # what the user chose is stored
    assert config.run_learner == dataclasses.replace(
        config.learner, hindsight_auxiliary_weight=0.0, switcher_reward=config.run_learner.switcher_reward
    )
    assert config.record()["run"]["learner"]["hindsight_auxiliary_weight"] == 0.0
    privileged = TrainConfig(variant=variant, learner=learner_preset("privileged-averaged"))
    assert privileged.record()["run"]["learner"]["privileged_auxiliary_weight"] == 0.0
    argv = ["train", "--variant", variant, "--run-dir", str(tmp_path), "--episodes", "1", "--envs", "1",
            "--inline-env", "--no-progress", "--tensorboard", "false", "--env.max-cycles", "3", "--env.image-size",
            "16,16", "--network.conv-channels", "2,2", "--network.kernel-sizes", "3,3", "--network.head-hidden",
            "8,4"]  # fmt: skip
    assert cli.main(argv) == 0
    first_line = capsys.readouterr().out.splitlines()[0]
    assert first_line.startswith(f"{variant}: learner preset 'hindsight' (this variant has no image trunk")
