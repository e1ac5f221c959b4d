"""Reference controllers that bound what each camera is worth, behind one small interface.

Every controller has ``reset(observations, infos)`` at the start of an episode and
``act(observations, infos) -> {agent: action}`` each step, taking the env's own dicts
(keyed by agent) and returning one action per live agent, so any controller runs on any
episode exactly as a learned policy would.

- ``oracle`` knows the cube's true position (``infos["cube"]``) and reaches for it greedily.
- ``blind`` ignores the cube and reaches for the centre of the cube's start distribution:
  the best fixed reach, what a policy that never looks can do.
- ``head`` / ``hand`` perception see only what that camera shows: each step the cube's
  pixel centroid in the camera's segmentation mask (a perfect detector) is back-projected
  through the camera's pose (a calibrated camera, from the joint angles) onto the plane of
  cube centres. When the camera does not see the cube they keep their last estimate, or
  the prior mean if there was none, and reach for the estimate like the oracle.
- ``switching`` perception does the same with whichever camera it chose, and chooses by a
  rule that uses only what it has seen and its own kinematics: keep the camera while it
  sees the cube; when it loses it, look through the other camera if the estimate lies in
  that camera's field of view, and otherwise come back to (or stay with) the head camera,
  which covers the most table.

A controller only ever reads the observed camera's centroid (``infos["cube_centroid"]``
holds the rendered cameras'; in ``switch`` mode that is the observed one), the observed
joint angles, and for the oracle the true cube position.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, Protocol

import numpy as np

from marl_switch.envs.actions import (
    HAND,
    HEAD,
    JOINT_AGENTS,
    SWITCHER,
    joint_actions_from_deltas,
    switcher_action_for,
)
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.reaching import ArmModel, GreedyReacher
from marl_switch.sim.bullet import FloatArray
from marl_switch.sim.cameras import CAMERA_NAMES, CameraName
from marl_switch.sim.scene import CUBE_CENTER_Z

ControllerName = Literal["oracle", "blind", "head", "hand", "switching"]
CONTROLLERS: tuple[ControllerName, ...] = ("oracle", "blind", "head", "hand", "switching")
"""Controller names in table order."""

Observations = Mapping[str, Any]
Infos = Mapping[str, Mapping[str, Any]]


class Controller(Protocol):
    """Anything that acts in the env from its observations and infos."""

    name: str

    def reset(self, observations: Observations, infos: Infos) -> None: ...

    def act(self, observations: Observations, infos: Infos) -> dict[str, int]: ...


def _joints(observations: Observations) -> FloatArray:
    observation = observations[JOINT_AGENTS[0]]
    if not isinstance(observation, Mapping) or "joints" not in observation:
        raise ValueError("reference controllers need dict observations with joint angles (obs_layout='dict')")
    return np.asarray(observation["joints"], dtype=np.float64)


def _camera_index(info: Mapping[str, Any]) -> int:
    return CAMERA_NAMES.index(info["camera"])


class ReachController:
    """Shared machinery: reach greedily for ``target()``, steer the camera by ``camera_wanted()``."""

    name = "reach"

    def __init__(self, config: SawyerSwitchConfig, model: ArmModel) -> None:
        if config.obs_layout != "dict":
            raise ValueError(f"reference controllers need obs_layout='dict', got {config.obs_layout!r}")
        self.config = config
        self.model = model
        self._reacher = GreedyReacher(model, config.joint_step)
        self.prior = np.array([*config.workspace.center, CUBE_CENTER_Z])
        """The mean of the cube's start distribution: the estimate before any sighting."""

    def reset(self, observations: Observations, infos: Infos) -> None:
        """Start of an episode: nothing remembered."""

    def target(self, joints: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        raise NotImplementedError

    def camera_wanted(self, info: Mapping[str, Any]) -> int | None:
        """Camera index for the next observation; None keeps the current one."""
        return None

    def act(self, observations: Observations, infos: Infos) -> dict[str, int]:
        info = infos[JOINT_AGENTS[0]]
        joints = _joints(observations)
        deltas = self._reacher.deltas(joints, self.target(joints, info))
        actions = dict(zip(JOINT_AGENTS, joint_actions_from_deltas(deltas, self.config.joint_step), strict=True))
        if SWITCHER in observations:
            current = _camera_index(info)
            wanted = self.camera_wanted(info)
            actions[SWITCHER] = switcher_action_for(
                current, current if wanted is None else wanted, self.config.switcher_actions
            )
        return actions


class OracleController(ReachController):
    """Knows where the cube is."""

    name = "oracle"

    def target(self, joints: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        return np.asarray(info["cube"], dtype=np.float64)


class BlindController(ReachController):
    """Never looks: reaches for the mean of the cube's start distribution."""

    name = "blind"

    def target(self, joints: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        return self.prior


class PerceptionController(ReachController):
    """Reaches for where the observed camera last saw the cube (perfect detector, calibrated camera)."""

    def __init__(self, config: SawyerSwitchConfig, model: ArmModel, cameras: tuple[CameraName, ...]) -> None:
        super().__init__(config, model)
        if config.sensor_mode != "switch" and set(cameras) != {config.sensor_mode}:
            raise ValueError(
                f"a controller that looks through {cameras} needs sensor_mode='switch' "
                f"(or that single camera), got {config.sensor_mode!r}"
            )
        self.cameras = cameras
        self.estimate = self.prior.copy()
        self.sightings = 0
        self.saw_last_step = False

    def reset(self, observations: Observations, infos: Infos) -> None:
        self.estimate = self.prior.copy()
        self.sightings = 0
        self._update(_joints(observations), infos[JOINT_AGENTS[0]])

    def _update(self, joints: FloatArray, info: Mapping[str, Any]) -> None:
        camera: CameraName = info["camera"]
        self.saw_last_step = False
        if camera not in self.cameras:
            return  # e.g. the hand controller's first observation comes from the initial camera
        pixel = info["cube_centroid"].get(camera)
        if pixel is None:
            return
        estimate = self.model.estimate_cube(joints, camera, pixel)
        if estimate is not None:
            self.estimate = estimate
            self.sightings += 1
            self.saw_last_step = True

    def target(self, joints: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        return self.estimate

    def act(self, observations: Observations, infos: Infos) -> dict[str, int]:
        if infos[JOINT_AGENTS[0]]["step"] > 0:  # reset() already read the first observation
            self._update(_joints(observations), infos[JOINT_AGENTS[0]])
        return super().act(observations, infos)


class SingleCameraController(PerceptionController):
    """Looks through one camera only."""

    def __init__(self, config: SawyerSwitchConfig, model: ArmModel, camera: CameraName) -> None:
        super().__init__(config, model, (camera,))
        self.name = camera
        self._wanted = CAMERA_NAMES.index(camera)

    def camera_wanted(self, info: Mapping[str, Any]) -> int | None:
        return self._wanted


class SwitchingController(PerceptionController):
    """Keeps the camera that sees the cube; when it loses it, tries the other one where the
    estimate says that one could see it, else the head camera."""

    name = "switching"

    def __init__(self, config: SawyerSwitchConfig, model: ArmModel) -> None:
        super().__init__(config, model, CAMERA_NAMES)
        self._joints = np.asarray(config.start_pose, dtype=np.float64)

    def act(self, observations: Observations, infos: Infos) -> dict[str, int]:
        self._joints = _joints(observations)
        return super().act(observations, infos)

    def camera_wanted(self, info: Mapping[str, Any]) -> int | None:
        if self.saw_last_step:
            return None
        other = HAND if _camera_index(info) == HEAD else HEAD
        if self.model.in_view(self._joints, CAMERA_NAMES[other], self.estimate):
            return other
        return HEAD


def make_controller(name: ControllerName, config: SawyerSwitchConfig, model: ArmModel) -> Controller:
    """A reference controller by name, sharing ``model`` (the arm's kinematics)."""
    if name == "oracle":
        return OracleController(config, model)
    if name == "blind":
        return BlindController(config, model)
    if name in ("head", "hand"):
        return SingleCameraController(config, model, name)
    if name == "switching":
        return SwitchingController(config, model)
    raise ValueError(f"unknown controller {name!r}; controllers are {CONTROLLERS}")
