"""Reference controllers that bound what each camera is worth, behind one small interface.

Every controller is a policy (``control.interface.Controller``): it decides one system action
for the system's observation and info each step (``decide(observation, info)``), so any
controller runs on any episode through the same loop, exactly as a learned policy would.

- ``oracle`` knows the cube's true position (``infos["cube"]``) and reaches for it greedily.
- ``blind`` ignores the cube and reaches for the centre of the cube's start distribution:
  the best fixed reach, what a policy that never looks can do.
- ``head`` / ``hand`` perception (and so for any camera of the task, by its name: ``front``)
  see only what that camera shows: each step the cube's pixel centroid in the camera's
  segmentation mask (a perfect detector) is back-projected through the camera's pose (a
  calibrated camera, from the joint angles, or fixed in the world) onto the plane of cube
  centres. When the camera does not see the cube they keep their last estimate, or the prior
  mean if there was none, and reach for the estimate like the oracle.
- ``switching`` perception does the same with whichever camera it chose, and chooses by a
  rule that uses only what it has seen and its own kinematics: keep the camera while it
  sees the cube; when it loses it, look through the next camera (in the cameras' order,
  wrapping round) whose field of view holds the estimate, and otherwise come back to (or stay
  with) the first camera, the head camera by default, which covers the most table. With two
  cameras the next camera is the other one.

Perception notices a faulty camera as a real one would, from its own pixels and never from
the info (``ImageCheck``): a constant image (blackout), an image equal to the last one it got
from that camera (a freeze: the arm and the cube move every step, so a live view changes), or
far more pixel noise than the camera's nominal level. It then keeps its last estimate, and
switching-perception looks through the next camera it has not found faulty lately, and does
not come back to a camera it found faulty until ``RECHECK_STEPS`` steps later (it cannot know when the camera recovers
without looking). A freeze that began while it looked elsewhere costs it one stale sighting:
the first frozen frame it gets is one it never saw.

A controller only ever reads the observed camera's centroid (``infos["cube_centroid"]``:
a perfect detector on the image the camera delivered, (-1, -1) where it shows no cube or the
camera delivered none; in ``switch`` mode only the observed one delivers), the observed
image (to check it), the observed joint angles, and for the oracle the true cube position.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from marl_switch.control.interface import Controller
from marl_switch.control.reaching import ArmModel, GreedyReacher
from marl_switch.envs.actions import joint_actions_from_deltas, switcher_action_for
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.observations import Observation
from marl_switch.sim.cameras import CameraName
from marl_switch.sim.scene import CUBE_CENTER_Z
from marl_switch.sim.types import FloatArray

ControllerName = str
"""``oracle``, ``blind``, ``switching``, or the name of a camera (its perception controller)."""
CONTROLLERS: tuple[ControllerName, ...] = ("oracle", "blind", "head", "hand", "switching")
"""Controller names in table order, on the default cameras (``controllers_for`` any task's)."""
NON_CAMERA_CONTROLLERS = ("oracle", "blind", "switching")
"""The controllers not named after a camera."""


def controllers_for(config: SawyerSwitchConfig) -> tuple[ControllerName, ...]:
    """The controllers of a task in table order: the oracle, the blind reach, one perception
    controller per camera (named after it) and switching-perception. Refuses a camera named like
    one of the others."""
    clashing = [name for name in config.camera_names if name in NON_CAMERA_CONTROLLERS]
    if clashing:
        raise ValueError(
            f"camera(s) {clashing} share their name with a reference controller {NON_CAMERA_CONTROLLERS}; rename them"
        )
    return ("oracle", "blind", *config.camera_names, "switching")


Observations = Mapping[str, Any]
Info = Mapping[str, Any]


class TargetSource(Protocol):
    """Where a controller thinks the cube is, updated from what it is given each step (the
    joint angles, the observed camera's newest frame, the info)."""

    def reset(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None: ...

    def update(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None: ...

    def target(self, info: Info) -> FloatArray: ...


CameraRule = Callable[[FloatArray, Info], int | None]
"""(joint angles, info) -> camera index for the next observation, or None to keep the camera."""


RECHECK_STEPS = 4
"""Steps switching-perception stays away from a camera it found faulty before it looks again."""
NOISE_TOLERANCE = 8.0
"""Gray levels of pixel noise above the camera's nominal level (``domain.image_noise``) that
make an image faulty: the rendered scene is flat-shaded, so a clean frame's estimated noise is
its nominal level, and a fault's is its own level on top."""
ImageVerdict = Literal["ok", "blank", "frozen", "noisy"]


def _latest_frame(observation: Any, config: SawyerSwitchConfig) -> NDArray[np.uint8]:
    """The newest (H, W) frame of the observed image, as uint8 gray levels."""
    image = np.asarray(observation["image"])
    frame = image[-1] if config.channels_first else image[..., -1]
    if config.float_images:
        frame = np.rint(frame * 255.0)
    return np.asarray(frame, dtype=np.uint8)


def noise_level(frame: NDArray[np.uint8]) -> float:
    """A robust estimate of the pixel noise's standard deviation (gray levels): the median
    absolute difference of horizontal neighbours over 0.6745 * sqrt(2), which is 0 on the flat
    shaded render and sigma under Gaussian noise of sigma."""
    differences = np.abs(np.diff(frame.astype(np.int16), axis=1))
    return float(np.median(differences)) / (0.6745 * math.sqrt(2.0))


class ImageCheck:
    """Whether a camera's image can be trusted, judged from the pixels alone (see module docs)."""

    def __init__(self, config: SawyerSwitchConfig) -> None:
        self.config = config
        self.tolerance = config.domain.image_noise + NOISE_TOLERANCE
        self._last: dict[CameraName, NDArray[np.uint8]] = {}

    def reset(self) -> None:
        self._last = {}

    def __call__(self, camera: CameraName, frame: NDArray[np.uint8]) -> ImageVerdict:
        last = self._last.get(camera)
        self._last[camera] = frame
        if int(frame.max()) == int(frame.min()):
            return "blank"
        if last is not None and np.array_equal(frame, last):
            return "frozen"
        if noise_level(frame) > self.tolerance:
            return "noisy"
        return "ok"


def _joints(observation: Any) -> FloatArray:
    if not isinstance(observation, Mapping) or "joints" not in observation:
        raise ValueError("reference controllers need dict observations with joint angles (obs_layout='dict')")
    return np.asarray(observation["joints"], dtype=np.float64)


class TruePosition:
    """The oracle's knowledge: the cube's true position."""

    def reset(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        """Nothing to remember."""

    def update(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        """Nothing to remember."""

    def target(self, info: Info) -> FloatArray:
        return np.asarray(info["cube"], dtype=np.float64)


class FixedPoint:
    """The blind reach's knowledge: one point, whatever happens."""

    def __init__(self, point: FloatArray) -> None:
        self.point = point

    def reset(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        """Nothing to remember."""

    def update(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        """Nothing to remember."""

    def target(self, info: Info) -> FloatArray:
        return self.point


class CameraEstimate:
    """Where ``cameras`` last saw the cube: the observed camera's pixel centroid back-projected
    through its pose (perfect detector, calibrated camera); the prior until the first sighting.
    An image the ``check`` finds faulty is not looked at: the estimate stays."""

    def __init__(self, model: ArmModel, prior: FloatArray, cameras: tuple[CameraName, ...], check: ImageCheck) -> None:
        self.model = model
        self.prior = prior
        self.cameras = cameras
        self.check = check
        self.estimate = prior.copy()
        self.sightings = 0
        self.saw_last_step = False
        self.faulty_last_step = False
        self.found_faulty: dict[CameraName, int] = {}
        """Camera -> the step its image was last found faulty."""

    def reset(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        self.estimate = self.prior.copy()
        self.sightings = 0
        self.found_faulty = {}
        self.check.reset()
        self.update(joints, frame, info)

    def update(self, joints: FloatArray, frame: NDArray[np.uint8], info: Info) -> None:
        camera: CameraName = info["camera"]
        self.saw_last_step = self.faulty_last_step = False
        if camera not in self.cameras:
            return  # e.g. the hand controller's first observation comes from the initial camera
        if self.check(camera, frame) != "ok":
            self.faulty_last_step = True
            self.found_faulty[camera] = int(info["step"])
            return
        row, column = info["cube_centroid"][camera]
        if row < 0:  # not seen (or not rendered) this step: the env's "not yet" value
            return
        estimate = self.model.estimate_cube(joints, camera, (float(row), float(column)))
        if estimate is not None:
            self.estimate = estimate
            self.sightings += 1
            self.saw_last_step = True

    def recently_faulty(self, camera: CameraName, step: int) -> bool:
        found = self.found_faulty.get(camera)
        return found is not None and step - found < RECHECK_STEPS

    def target(self, info: Info) -> FloatArray:
        return self.estimate


def keep_camera(joints: FloatArray, info: Info) -> int | None:
    """Never switch (the cameras are not used)."""
    return None


def always(camera: CameraName, cameras: tuple[CameraName, ...]) -> CameraRule:
    """Always look through ``camera`` (one of ``cameras``, the task's in order)."""
    index = cameras.index(camera)

    def rule(joints: FloatArray, info: Info) -> int:
        return index

    return rule


def switch_on_loss(estimate: CameraEstimate, cameras: tuple[CameraName, ...]) -> CameraRule:
    """Keep the camera while it sees the cube; when it loses it, try the next of ``cameras`` (in
    their order after the observed one, wrapping round) whose field of view holds the estimate,
    else the first camera (the head camera by default). A faulty image sends it to the next camera
    it has not found faulty lately (else simply the next); a camera found faulty is not chosen again
    for ``RECHECK_STEPS``. With two cameras, "the next" is the other one."""

    def rule(joints: FloatArray, info: Info) -> int | None:
        current = cameras.index(info["camera"])
        step = int(info["step"])
        others = [(current + offset) % len(cameras) for offset in range(1, len(cameras))]
        if estimate.faulty_last_step:
            trusted = [index for index in others if not estimate.recently_faulty(cameras[index], step)]
            return (trusted or others)[0]
        if estimate.saw_last_step:
            return None
        in_view = [index for index in others if estimate.model.in_view(joints, cameras[index], estimate.estimate)]
        trusted = [index for index in in_view if not estimate.recently_faulty(cameras[index], step)]
        if in_view:
            return trusted[0] if trusted else None
        home = 0
        if home != current and estimate.recently_faulty(cameras[home], step):
            return None
        return home

    return rule


class ReferenceController(Controller):
    """Reach greedily for the ``source``'s target; steer the camera by ``camera_rule``.

    A controller of the whole system through the policy interface (``train.policy``): it
    reads the system's observation and info, and starts a new estimate at each episode's
    first step (``info["step"] == 0``), so it drives one env. It never explores.
    """

    def __init__(
        self,
        name: str,
        config: SawyerSwitchConfig,
        model: ArmModel,
        source: TargetSource,
        camera_rule: CameraRule = keep_camera,
    ) -> None:
        if config.obs_layout != "dict":
            raise ValueError(f"reference controllers need obs_layout='dict', got {config.obs_layout!r}")
        if config.info_format != "rich":
            raise ValueError(f"reference controllers need info_format='rich', got {config.info_format!r}")
        self.name = name
        self.config = config
        self.source = source
        self._camera_rule = camera_rule
        self._reacher = GreedyReacher(model, config.joint_step)

    def decide(self, observation: Observation, info: Mapping[str, Any]) -> NDArray[np.int64]:
        joints = self._observe(observation, info)
        deltas = self._reacher.deltas(joints, self.source.target(info))
        actions = list(joint_actions_from_deltas(deltas, self.config.joint_step))
        if self.config.has_switcher:  # the switcher is the last agent (envs.actions.agent_names)
            actions.append(self._switcher_action(joints, info))
        return np.array(actions, dtype=np.int64)

    def camera_action(self, observation: Observation, info: Mapping[str, Any]) -> int:
        """The switcher action ``decide`` would return, without planning the joints: for a learner
        whose camera this controller chooses (the ``rule-switch`` variant). It needs a switcher."""
        if not self.config.has_switcher:
            raise ValueError(f"the {self.name} controller chooses no camera: its env has no switcher")
        return self._switcher_action(self._observe(observation, info), info)

    def _observe(self, observation: Observation, info: Mapping[str, Any]) -> FloatArray:
        """Update the target source with this observation (a fresh estimate at an episode's first
        step); the joint angles."""
        joints = _joints(observation)
        frame = _latest_frame(observation, self.config)
        if info["step"] == 0:  # a new episode: forget the last one's estimate
            self.source.reset(joints, frame, info)
        else:
            self.source.update(joints, frame, info)
        return joints

    def _switcher_action(self, joints: FloatArray, info: Mapping[str, Any]) -> int:
        cameras = self.config.camera_names
        current = cameras.index(info["camera"])
        wanted = self._camera_rule(joints, info)
        chosen = current if wanted is None else wanted
        return int(switcher_action_for(current, chosen, self.config.switcher_actions, len(cameras)))


def prior_mean(config: SawyerSwitchConfig) -> FloatArray:
    """The mean of the cube's start distribution: the estimate before any sighting."""
    return np.array([*config.workspace.center, CUBE_CENTER_Z])


def make_controller(name: ControllerName, config: SawyerSwitchConfig, model: ArmModel) -> ReferenceController:
    """A reference controller by name (``controllers_for``), sharing ``model`` (the arm's kinematics)."""
    cameras = config.camera_names
    names = controllers_for(config)
    if name == "oracle":
        return ReferenceController(name, config, model, TruePosition())
    if name == "blind":
        return ReferenceController(name, config, model, FixedPoint(prior_mean(config)))
    if name in cameras:
        if config.cameras not in ("switch", name):
            raise ValueError(f"the {name} controller needs cameras 'switch' or {name!r}, got {config.cameras!r}")
        source = CameraEstimate(model, prior_mean(config), (name,), ImageCheck(config))
        return ReferenceController(name, config, model, source, always(name, cameras))
    if name == "switching":
        if config.cameras != "switch":
            raise ValueError(f"the switching controller needs cameras='switch', got {config.cameras!r}")
        estimate = CameraEstimate(model, prior_mean(config), cameras, ImageCheck(config))
        return ReferenceController(name, config, model, estimate, switch_on_loss(estimate, cameras))
    raise ValueError(f"unknown controller {name!r}; this task's controllers are {names}")
