"""Every flag of ``marl-switch train`` either reaches what runs or is refused by name.

Each flag gets a valid non-default value; then the env the trainer builds, the learner it
builds (its config, its networks' shapes) or the run's recorded config must hold it. The
fields a run sets itself (``SET_BY_THE_RUN``) are refused, naming who sets them.
"""

from __future__ import annotations

import dataclasses
import json
import typing
from typing import Any, Literal, get_args, get_origin

import pytest

from marl_switch.cli import build_parser
from marl_switch.envs.config import CAMERA_SETUPS, SawyerSwitchConfig
from marl_switch.envs.faults import NamedCameraFaults
from marl_switch.train import config_io
from marl_switch.train.config import SET_BY_THE_RUN, TASK_MAY_GIVE, TrainConfig
from marl_switch.train.config_io import ConfigError
from marl_switch.train.trainer import build_env, build_learner
from tests.envs.camera_sets import THREE_CAMERAS

DEFAULTS = config_io.to_dict(TrainConfig())
REFUSED_ALONE: dict[str, Any] = {
    "env.faults.by_name": (NamedCameraFaults(camera="front", kind="blackout"),),  # the default task has no front
    "env.sim.gripper": False,  # the default end point is the gripper tip: it needs the gripper
    "learner.device": "cuda:7",  # no such GPU here
    "env.faults.head.noise_level": 30.0,  # a noise level needs kind 'noise'
    "env.faults.hand.noise_level": 30.0,
    "learner.privileged_auxiliary_weight": 0.1,  # the default learner's hindsight labels train the head already
}
"""Flags whose non-default values need another flag too (or a machine this is not): refused, by name."""
EXPLICIT: dict[str, Any] = {
    "variant": "head",  # a table variant, or a camera's name (tests/train/test_three_cameras.py)
    "env.sim.cameras": THREE_CAMERAS.cameras,  # the trainer takes any camera set: switching gets three networks
    "env.initial_camera": "hand",
    "env.image_size": (64, 48),
    "env.start_pose": (0.1, -1.18, 0.0, 2.18, 0.0, -1.0008, 3.3161),
    "env.sim.timestep": 1 / 480,
    "env.sim.end_effector": "flange",  # with the gripper still on: the flange as the end point
    "env.sim.head_pan": 0.1,
    "env.domain.actuation_delay": 1,
    "network.conv_channels": (8, 16, 4),
    "network.kernel_sizes": (3, 3, 3),
    "network.head_hidden": (64, 32),
    "env.workspace.half_extents": (0.2, 0.3),
    "env.domain.actuation_noise": 0.01,
    "learner.rms_eps": 1e-6,
    "learner.epsilon_start": 0.2,
    "learner.epsilon_min": 0.02,
    "learner.buffer_capacity": 4000,
    "network.auxiliary_hidden": (64,),  # the default learner has the position head it shapes
}


def default_at(dotted: str) -> Any:
    value: Any = DEFAULTS
    for part in dotted.split("."):
        value = value[part]
    return value


def other_value(dotted: str, kind: Any) -> Any:
    """A value of ``kind`` other than the default, valid on its own."""
    if dotted in EXPLICIT or dotted in REFUSED_ALONE:
        return {**EXPLICIT, **REFUSED_ALONE}[dotted]
    default = default_at(dotted)
    if get_origin(kind) is Literal:
        return next(choice for choice in get_args(kind) if choice != default)
    if kind is bool:
        return not default
    if kind is int:
        return default + 1
    if kind is float:
        return default * 0.5 if default else 0.1
    if get_origin(kind) is tuple:
        values = list(default)
        values[0] = values[0] + 0.05 if isinstance(values[0], float) else values[0] + 1
        return tuple(values)
    raise AssertionError(f"no non-default value for {dotted} ({kind})")


def at(config: Any, dotted: str) -> Any:
    value = config_io.to_dict(config)
    for part in dotted.split("."):
        value = value[part]
    return value


def listed(value: Any) -> Any:
    """A tuple as to_dict writes it: a list, of dicts where it holds configs."""
    if isinstance(value, tuple):
        return [config_io.to_dict(v) if dataclasses.is_dataclass(v) else v for v in value]
    return value


FLAGS = [(dotted, kind) for dotted, kind in config_io.flat_fields(TrainConfig) if dotted not in SET_BY_THE_RUN]


@pytest.mark.parametrize(("dotted", "kind"), FLAGS, ids=[dotted for dotted, _ in FLAGS])
def test_the_flag_reaches_the_run_or_is_refused_by_name(dotted, kind):
    value = other_value(dotted, kind)
    flag = f"--{dotted.replace('_', '-')}"
    text = (
        json.dumps([config_io.to_dict(v) for v in value])  # a tuple of configs: a JSON list
        if isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0])
        else ",".join(str(v) for v in value)
        if isinstance(value, tuple)
        else str(value).lower()
        if kind is bool
        else str(value)
    )
    args = build_parser().parse_args(["train", flag, text])
    overrides = args.config_flags.overrides(args)
    assert overrides == {dotted: value} or overrides[dotted] == pytest.approx(value), (dotted, overrides)
    if dotted in REFUSED_ALONE:
        with pytest.raises((ConfigError, ValueError), match=dotted.split(".")[-1].replace("_", ".")):
            built_learner(config_io.apply_overrides(TrainConfig(), overrides))
        return
    config = config_io.apply_overrides(TrainConfig(), overrides)
    section = dotted.split(".")[0]
    if section == "env":
        env = build_env(config)
        try:
            reached = listed(at(env.config, dotted.removeprefix("env.")))
            assert reached == listed(value) or reached == pytest.approx(listed(value))
        finally:
            env.close()
    elif section == "learner":
        assert listed(at(built_learner(config).config, dotted.removeprefix("learner."))) == pytest.approx(listed(value))
    elif section == "network":
        learner = built_learner(config)
        if dotted == "network.switcher_output":  # no shape: the switcher head's output squashing
            assert not any(learner.layout.sigmoid_heads) and any(built_learner(TrainConfig()).layout.sigmoid_heads)
        else:
            assert head_shapes(learner) != head_shapes(built_learner(TrainConfig()))
    else:
        assert listed(at(config, dotted)) == listed(value)
        if dotted == "variant":
            assert config.run_env.cameras == config.variant_spec.camera_setup(config.env.camera_names)


def built_learner(config: TrainConfig) -> Any:
    env = build_env(config)
    try:
        return build_learner(config, env)
    finally:
        env.close()


def head_shapes(learner: Any) -> dict[str, tuple[int, ...]]:
    return {key: tuple(value.shape) for key, value in learner.online["head"].state_dict().items()}


@pytest.mark.parametrize("dotted", sorted(set(SET_BY_THE_RUN) - set(TASK_MAY_GIVE)))
def test_a_field_the_run_sets_is_refused_in_a_config_file_too(dotted):
    """Unless it holds the value the run sets (what config.json files recorded before ``run``)."""
    section, name = dotted.split(".")
    kind = typing.get_type_hints(SawyerSwitchConfig if section == "env" else type(TrainConfig().learner))[name]
    default = getattr(getattr(TrainConfig(), section), name)
    ran = getattr(getattr(TrainConfig(variant="head"), f"run_{section}"), name)
    if dotted == "env.cameras":  # a setup: switch, both or a camera's name
        choices: list[Any] = [*CAMERA_SETUPS, *SawyerSwitchConfig().camera_names]
    else:
        choices = list(get_args(kind)) if get_origin(kind) is Literal else [True, False]
    others = [choice for choice in choices if choice not in (default, ran)]
    for value in others:
        with pytest.raises(ValueError, match=rf"{dotted}={value!r}: a run sets this field itself"):
            config_io.from_dict(TrainConfig, {"variant": "head", section: {name: value}})
    if ran != default:
        assert config_io.from_dict(TrainConfig, {"variant": "head", section: {name: ran}}) == TrainConfig(
            variant="head"
        )


@pytest.mark.parametrize("dotted", TASK_MAY_GIVE)
def test_a_field_a_task_may_give_is_kept_in_the_config_and_replaced_in_the_run(dotted):
    """The three-camera preset's cycle switcher: config.json keeps the task's, the run uses its own."""
    section, name = dotted.split(".")
    for value in ("cycle", "direct"):  # binary is what older files recorded for the run: read as the default
        config = config_io.from_dict(TrainConfig, {section: {name: value}})
        assert getattr(config.env, name) == value
        assert getattr(config.run_env, name) == "binary"  # two cameras: the switcher head names the next one
