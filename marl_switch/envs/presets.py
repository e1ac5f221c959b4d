"""Named tasks: the current default, and marl-switch v0's task that the committed quick
results (results/quick) were made with.

    from marl_switch.envs.presets import task_preset
    config = task_preset("v0", max_cycles=30)   # v0's task, one field changed

Each preset is a full ``SawyerSwitchConfig``; keyword overrides replace its fields as
``make_config`` does. ``marl-switch diagnose --preset v0`` starts from one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from marl_switch.envs.config import SawyerSwitchConfig, make_config


def default_task() -> SawyerSwitchConfig:
    """The default task (see docs/sensor-value.md for how it was chosen)."""
    return SawyerSwitchConfig()


def v0_task() -> SawyerSwitchConfig:
    """marl-switch v0: the bare flange as end point and no gripper, square centre-crop images
    (the published vertical fields of view), the open table, one normal cube start
    distribution and no start-pose noise."""
    base = SawyerSwitchConfig()
    sim = dataclasses.replace(
        base.sim,
        scene="open_table",
        field_of_view="vertical_crop",
        gripper=False,
        end_effector="flange",
        hand_camera_mount="published",
    )
    cube = dataclasses.replace(base.cube, start="normal")
    return dataclasses.replace(base, sim=sim, cube=cube, start_joint_noise=0.0)


def published_mount_task() -> SawyerSwitchConfig:
    """The default task with the wrist camera at Rethink's published right_hand_camera mount
    (at 90 degrees to the tool axis): the default before the eye-in-hand mount, which
    results/medium was made with."""
    base = SawyerSwitchConfig()
    return dataclasses.replace(base, sim=dataclasses.replace(base.sim, hand_camera_mount="published"))


TASK_PRESETS: dict[str, Callable[[], SawyerSwitchConfig]] = {
    "default": default_task,
    "published_mount": published_mount_task,
    "v0": v0_task,
}
"""Preset name -> a function building it."""
TASK_SUMMARIES: dict[str, str] = {
    "default": "the eye-in-hand wrist camera on the gripper, looking along the tool axis",
    "published_mount": "the wrist camera at Rethink's published mount, at 90 degrees to the tool axis",
    "v0": "marl-switch v0's task: no gripper, square centre-crop images, the published wrist camera",
}
"""Preset name -> what sets it apart, in a phrase (results pages say which task their runs used)."""


def task_preset(name: str, **overrides: Any) -> SawyerSwitchConfig:
    """The named preset with ``overrides`` applied (unknown names are refused)."""
    if name not in TASK_PRESETS:
        raise ValueError(f"unknown task preset {name!r}; presets are {sorted(TASK_PRESETS)}")
    return make_config(TASK_PRESETS[name](), **overrides)
