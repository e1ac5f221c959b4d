"""Named tasks: the current default, the faults task (a head camera that fails), the
three-camera task (the faults task with a fixed camera that fails too), and marl-switch v0's
task that the committed quick results (results/quick) were made with.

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
from marl_switch.envs.faults import CameraFaults, FaultConfig, NamedCameraFaults
from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera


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


FAULTS_CUBE_SPEED = 0.15
"""m/s: the faults task's cube moves three times as fast as the default's, so that a sighting
goes stale within the head camera's outages (docs/sensor-value.md, "Cameras that fail")."""
FAULTS_CUBE_KICK = 0.06
"""m/s: the random walk's kick, scaled with the speed cap as the default's (0.02 for 0.05)."""
FAULTS_HEAD_CAMERA = CameraFaults(kind="blackout", mean_steps_between=25, mean_outage=50)
"""The faults task's head camera: blacked out two steps in three, for 50 steps on average."""


def faults_task() -> SawyerSwitchConfig:
    """The default task with a head camera that blacks out for long stretches (two steps in
    three, 50 steps at a time on average, already out at reset two episodes in three) and a
    cube three times as fast: the task in which switching-perception earns the most reward
    over the better single camera of the fault settings diagnose was run on
    (docs/sensor-value.md). The wrist camera never fails."""
    base = SawyerSwitchConfig()
    cube = dataclasses.replace(base.cube, max_speed=FAULTS_CUBE_SPEED, kick=FAULTS_CUBE_KICK)
    return dataclasses.replace(base, cube=cube, faults=FaultConfig(head=FAULTS_HEAD_CAMERA))


FRONT_CAMERA = FixedCamera(name="front", eye=(1.65, 0.0, 0.35), target=(0.6, 0.05, -0.13))
"""The three-camera task's third camera: on the far side of the table, 1.65 m out and 0.35 m up,
facing the robot and looking at the centre of the cube's start distribution (robosuite's
``frontview``), 45 x 45 degrees. With a perfect detector the pose hardly matters
(docs/sensor-value.md, "A third camera"): any of the five swept sees the whole workspace."""
FRONT_CAMERA_FAULTS = NamedCameraFaults(camera="front", kind="blackout", mean_steps_between=25, mean_outage=50)
"""The third camera fails as the head camera does, independently of it."""


def three_cameras_task() -> SawyerSwitchConfig:
    """The faults task with a third camera, fixed on the far side of the table, that blacks out as
    the head camera does (two steps in three, independently): the candidate of the three-camera
    sweep in which switching-perception earns the most reward over the best single camera on the
    held-out episodes (+0.048 m and +0.29 in success, docs/sensor-value.md). Its switcher is
    ``cycle`` (Discrete(3), as the joints'): with three cameras the previous and the next camera
    are the two others, so it reaches any camera in one step, as ``direct`` does."""
    base = faults_task()
    return dataclasses.replace(
        base,
        sim=dataclasses.replace(base.sim, cameras=(HeadCamera(), WristCamera(), FRONT_CAMERA)),
        switcher_actions="cycle",
        faults=dataclasses.replace(base.faults, by_name=(FRONT_CAMERA_FAULTS,)),
    )


TASK_PRESETS: dict[str, Callable[[], SawyerSwitchConfig]] = {
    "default": default_task,
    "faults": faults_task,
    "three_cameras": three_cameras_task,
    "published_mount": published_mount_task,
    "v0": v0_task,
}
"""Preset name -> a function building it."""
TASK_SUMMARIES: dict[str, str] = {
    "default": "the eye-in-hand wrist camera on the gripper, looking along the tool axis",
    "faults": "the default task with a head camera that blacks out two steps in three and a cube three times as fast",
    "three_cameras": "the faults task with a fixed third camera across the table that fails as the head camera does",
    "published_mount": "the wrist camera at Rethink's published mount, at 90 degrees to the tool axis",
    "v0": "marl-switch v0's task: no gripper, square centre-crop images, the published wrist camera",
}
"""Preset name -> what sets it apart, in a phrase (results pages say which task their runs used)."""


def task_preset(name: str, **overrides: Any) -> SawyerSwitchConfig:
    """The named preset with ``overrides`` applied (unknown names are refused)."""
    if name not in TASK_PRESETS:
        raise ValueError(f"unknown task preset {name!r}; presets are {sorted(TASK_PRESETS)}")
    return make_config(TASK_PRESETS[name](), **overrides)


def preset_overrides(name: str) -> dict[str, Any]:
    """The fields in which the named preset differs from the default task, as keyword overrides.

    For the libraries whose adapters build the env from keyword arguments (SuperSuit / SB3,
    TorchRL, RLlib's ``env_config``, Tianshou): ``make_env(**preset_overrides("faults"))``.
    """
    preset, default = task_preset(name), SawyerSwitchConfig()
    return {
        field.name: getattr(preset, field.name)
        for field in dataclasses.fields(preset)
        if getattr(preset, field.name) != getattr(default, field.name)
    }
