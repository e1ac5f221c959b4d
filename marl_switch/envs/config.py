"""Configuration of the Sawyer camera-switching env: one frozen dataclass, checked at birth.

Every field has a docstring; every bad value is refused in ``__post_init__`` with a
message that names the field, the value and what is allowed. Shapes and bounds that
follow from the config (image shape, the extrinsic reward's bound) are derived here,
never hard-coded elsewhere.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from marl_switch.choices import check_choice
from marl_switch.envs.domain import DomainConfig
from marl_switch.envs.faults import FIELD_CAMERA_NAMES, FaultConfig
from marl_switch.sim.cameras import CameraName, CameraOffset
from marl_switch.sim.cube_motion import CubeMotionConfig, Workspace
from marl_switch.sim.sawyer import (
    ARM_JOINT_LIMITS,
    ARM_VELOCITY_LIMITS,
    GRIPPER_TIP_OFFSET,
    MAX_FLANGE_DISTANCE,
    NAMED_POSES,
)
from marl_switch.sim.scene import CUBE_SIZE, TABLE_CENTER_XY, TABLE_SIZE, SceneColors
from marl_switch.sim.types import Light
from marl_switch.sim.world import SimConfig

CameraSetup = str
"""``switch``, ``both``, or the name of one camera (``head`` and ``hand`` by default)."""
CAMERA_SETUPS = ("switch", "both")
"""The setups that use every camera; any other setup names one camera."""
SwitcherActions = Literal["ternary", "binary", "cycle", "direct"]
ObsLayout = Literal["dict", "flat", "image"]
MissingActions = Literal["error", "noop"]
SwitcherAgentReward = Literal["extrinsic", "none"]
"""What the env hands the switcher agent (a learner may train it on its own reward instead)."""
InfoFormat = Literal["rich", "numeric"]

TWO_CAMERA_ACTIONS: tuple[SwitcherActions, ...] = ("ternary", "binary")
"""Switcher action sets defined for two cameras only."""

MAX_EXTRINSIC_REWARD = 1.0
"""The paper restricts |r_ext| <= 1 m per step (section 3.2); configs must respect it, and a
switcher head trained on r_ext outputs that range, scaled by 1 / (1 - switcher_gamma)."""


@dataclass(frozen=True, kw_only=True)
class SawyerSwitchConfig:
    """Everything that shapes a ``SawyerSwitchEnv``. Defaults follow the paper."""

    RENAMED_FIELDS: ClassVar[dict[str, str]] = {"sensor_mode": "cameras"}
    """Fields renamed since 0.1 (old name -> new); old config files and keyword arguments still work."""

    cameras: CameraSetup = "switch"
    """``switch``: one camera at a time, chosen by the ``switcher`` agent; a camera's name
    (``head`` / ``hand``): that camera only and no switcher agent (the paper's single-sensor
    baselines); ``both``: every camera's image at once, one channel each, no switcher agent.
    The cameras are ``sim.cameras``."""
    switcher_actions: SwitcherActions = "ternary"
    """``ternary``: the switcher has Discrete(3) like the joints (0 head, 1 keep, 2 hand), as
    SuperSuit / SB3 / Tianshou need identical spaces; ``binary``: Discrete(2), the camera of
    the next observation (0 head, 1 hand), the paper's exact action set. Both are for two
    cameras; for any number, ``cycle``: Discrete(3) (0 previous camera, 1 keep, 2 next) and
    ``direct``: Discrete(K), the camera of the next observation (``envs.actions``)."""
    initial_camera: CameraName = "head"
    """Camera of the first observation after ``reset`` in ``switch`` mode (a name in ``sim.cameras``)."""
    image_size: tuple[int, int] = (80, 80)
    """(height, width) of every image in pixels; an int means a square image."""
    obs_layout: ObsLayout = "dict"
    """``dict``: Dict(image, joints, camera, agent_id); ``flat``: one float32 Box of all of them
    concatenated; ``image``: the image Box alone."""
    channels_first: bool = False
    """Images as (C, H, W) instead of (H, W, C)."""
    float_images: bool = False
    """Images as float32 in [0, 1] instead of uint8 in [0, 255]."""
    frame_stack: int = 1
    """Number of most recent frames stacked along the channel axis."""
    agent_id: bool = True
    """Add a one-hot agent id so a shared policy can tell the agents apart."""
    max_cycles: int = 50
    """Steps before truncation (the paper's K = 50)."""
    success_radius: float = 0.05
    """Episode terminates when the end point (``sim.end_effector``: the gripper tip by default,
    or the flange) is this close to the cube centre (m)."""
    joint_step: float = 0.05
    """Joint increment (rad) of the decrease / increase actions."""
    start_pose: tuple[float, ...] = NAMED_POSES["camera_down"]
    """Joint angles (rad) at reset; the default has the wrist camera looking down."""
    start_joint_noise: float = 0.05
    """Half-width (rad) of uniform noise added to each start joint angle (0 in v0), so that
    no single memorised motion does well."""
    workspace: Workspace = field(default_factory=Workspace)
    """Table rectangle the cube starts (3 sigma) and stays in."""
    cube: CubeMotionConfig = field(default_factory=CubeMotionConfig)
    """How the cube moves during an episode."""
    sim: SimConfig = field(default_factory=SimConfig)
    """Physics, control, appearance and camera mounting."""
    domain: DomainConfig = field(default_factory=DomainConfig)
    """Image blur and noise, joint actuation noise and lag (all off by default)."""
    faults: FaultConfig = field(default_factory=FaultConfig)
    """Each camera's fault process: blackouts, freezes or noise that come and go (off by
    default; ``envs.faults``)."""
    render_all_cameras: bool = False
    """Render both cameras every step (for the cube visibility of both from segmentation
    masks); otherwise only the camera the agents observe is rendered."""
    missing_actions: MissingActions = "error"
    """What ``step`` does when a live agent has no action: ``error`` raises, ``noop`` uses
    the agent's no-op (joint: keep; switcher: keep the camera)."""
    switcher_reward: SwitcherAgentReward = "extrinsic"
    """Reward the env gives the switcher: ``extrinsic`` (the joints' reward) or ``none`` (0).
    The paper's intrinsic reward is the learner's business, computed from its Q-values."""

    info_format: InfoFormat = "rich"
    """``rich``: nested, readable infos; ``numeric``: flat numbers with fixed keys from the first
    reset on (TorchRL and BenchMARL build tensor specs from the reset's infos)."""

    def __post_init__(self) -> None:
        if isinstance(self.image_size, int):
            object.__setattr__(self, "image_size", (self.image_size, self.image_size))
        self._check_choices()
        self._check_cameras()
        self._check_image()
        self._check_episode()
        self._check_joints()
        self._check_workspace()

    def _check_choices(self) -> None:
        for name, choices in (
            ("switcher_actions", SwitcherActions),
            ("obs_layout", ObsLayout),
            ("missing_actions", MissingActions),
            ("switcher_reward", SwitcherAgentReward),
            ("info_format", InfoFormat),
        ):
            check_choice(f"SawyerSwitchConfig.{name}", getattr(self, name), choices)
        for name, kind in (
            ("workspace", Workspace),
            ("cube", CubeMotionConfig),
            ("sim", SimConfig),
            ("domain", DomainConfig),
            ("faults", FaultConfig),
        ):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"SawyerSwitchConfig.{name} must be a {kind.__name__}, got {getattr(self, name)!r}")

    def _check_cameras(self) -> None:
        names = self.sim.camera_names
        if self.cameras not in (*CAMERA_SETUPS, *names):
            raise ValueError(
                f"SawyerSwitchConfig.cameras must be one of {[*CAMERA_SETUPS, *names]} "
                f"('switch', 'both' or a camera of sim.cameras), got {self.cameras!r}"
            )
        if self.cameras == "switch" and len(names) < 2:
            raise ValueError(f"SawyerSwitchConfig.cameras='switch' needs two cameras or more; sim.cameras has {names}")
        if self.initial_camera not in names:
            raise ValueError(
                f"SawyerSwitchConfig.initial_camera must be one of the cameras {names}, got {self.initial_camera!r}"
            )
        fielded = [name for name in FIELD_CAMERA_NAMES if self.faults.of(name).enabled and name not in names]
        if fielded:
            raise ValueError(
                f"SawyerSwitchConfig.faults.{fielded[0]} gives the camera {fielded[0]!r} faults, but sim.cameras "
                f"has no camera of that name ({names})"
            )
        named = sorted(faults.camera for faults in self.faults.by_name if faults.camera not in names)
        if named:
            raise ValueError(
                f"SawyerSwitchConfig.faults.by_name names the camera(s) {named}, which sim.cameras does not have "
                f"({names})"
            )

    def _check_image(self) -> None:
        size = self.image_size
        if not (
            isinstance(size, tuple) and len(size) == 2 and all(isinstance(s, int) and 8 <= s <= 1024 for s in size)
        ):
            raise ValueError(
                f"SawyerSwitchConfig.image_size must be (height, width) with integers in [8, 1024], got {size!r}"
            )
        if not (isinstance(self.frame_stack, int) and 1 <= self.frame_stack <= 16):
            raise ValueError(f"SawyerSwitchConfig.frame_stack must be an integer in [1, 16], got {self.frame_stack!r}")

    def _check_episode(self) -> None:
        if not (isinstance(self.max_cycles, int) and self.max_cycles >= 1):
            raise ValueError(f"SawyerSwitchConfig.max_cycles must be an integer >= 1, got {self.max_cycles!r}")
        if not 0 < self.success_radius < 1:
            raise ValueError(f"SawyerSwitchConfig.success_radius must be in (0, 1) m, got {self.success_radius}")

    def _check_joints(self) -> None:
        if not 0 < self.joint_step <= 0.5:
            raise ValueError(f"SawyerSwitchConfig.joint_step must be in (0, 0.5] rad, got {self.joint_step}")
        bound = self.extrinsic_reward_bound
        if bound > MAX_EXTRINSIC_REWARD:
            raise ValueError(
                f"SawyerSwitchConfig.joint_step={self.joint_step} rad with cube.max_speed={self.cube.max_speed} m/s "
                f"allows |r_ext| up to {bound:.3f} m per step, above the paper's {MAX_EXTRINSIC_REWARD} m; "
                "use a smaller joint_step"
            )
        if self.sim.control == "position":
            needed = self.joint_step / self.sim.control_period
            slowest = min(ARM_VELOCITY_LIMITS)
            if needed > slowest:
                raise ValueError(
                    f"SawyerSwitchConfig.joint_step={self.joint_step} rad per {self.sim.control_period:.3f} s needs "
                    f"{needed:.3f} rad/s, above the slowest joint's velocity limit {slowest} rad/s; "
                    "lower joint_step or raise sim.substeps"
                )
        pose = self.start_pose
        if len(pose) != len(ARM_JOINT_LIMITS):
            raise ValueError(f"SawyerSwitchConfig.start_pose must have {len(ARM_JOINT_LIMITS)} angles, got {len(pose)}")
        for index, (angle, (low, high)) in enumerate(zip(pose, ARM_JOINT_LIMITS, strict=True)):
            if not low <= angle <= high:
                raise ValueError(
                    f"SawyerSwitchConfig.start_pose[{index}]={angle} rad is outside "
                    f"right_j{index}'s limits [{low}, {high}]"
                )
        if not 0 <= self.start_joint_noise <= 0.5:
            raise ValueError(
                f"SawyerSwitchConfig.start_joint_noise must be in [0, 0.5] rad, got {self.start_joint_noise}"
            )

    def _check_workspace(self) -> None:
        margin = CUBE_SIZE / 2
        half_table = TABLE_SIZE / 2
        for axis, name in enumerate("xy"):
            table_low = TABLE_CENTER_XY[axis] - half_table + margin
            table_high = TABLE_CENTER_XY[axis] + half_table - margin
            if self.workspace.low[axis] < table_low or self.workspace.high[axis] > table_high:
                raise ValueError(
                    f"SawyerSwitchConfig.workspace spans {name} in [{self.workspace.low[axis]:.3f}, "
                    f"{self.workspace.high[axis]:.3f}] m, beyond the table top [{table_low:.3f}, {table_high:.3f}] "
                    "(cube half-size included)"
                )

    # -- derived -------------------------------------------------------------------------
    @property
    def has_switcher(self) -> bool:
        return self.cameras == "switch"

    def check_switcher_actions(self) -> None:
        """Refuse a two-camera switcher action set over another number of cameras.

        The env checks this when it is built, not the config: a config's ``switcher_actions`` may
        be one that a trainer replaces (``TrainConfig.run_env``), which then says what it needs."""
        names = self.camera_names
        if self.has_switcher and self.switcher_actions in TWO_CAMERA_ACTIONS and len(names) != 2:
            raise ValueError(
                f"SawyerSwitchConfig.switcher_actions={self.switcher_actions!r} is defined for two cameras; "
                f"with the {len(names)} cameras {names} use 'cycle' (Discrete(3): previous, keep, next) "
                "or 'direct' (one action per camera)"
            )

    @property
    def camera_names(self) -> tuple[CameraName, ...]:
        """The cameras' names in index order (``sim.cameras``)."""
        return self.sim.camera_names

    @property
    def extrinsic_reward_bound(self) -> float:
        """Largest possible |r_ext| in one step (m).

        |d_k - d_(k+1)| is at most the end point's displacement plus the cube's. Seven joints
        each turning by ``joint_step`` move the end point by at most 7 * R * joint_step, R
        the largest distance of the end point from a joint axis (MAX_FLANGE_DISTANCE, plus
        the gripper's length for the gripper tip); the cube moves at most max_speed * period.
        """
        reach = MAX_FLANGE_DISTANCE + (GRIPPER_TIP_OFFSET if self.sim.end_effector == "gripper_tip" else 0.0)
        end_point = len(ARM_JOINT_LIMITS) * reach * self.joint_step
        return end_point + self.cube.max_speed * self.sim.control_period

    def replace(self, **changes: Any) -> SawyerSwitchConfig:
        """A copy with some fields changed (validated like a new config)."""
        return make_config(self, **changes)


CONFIG_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SawyerSwitchConfig))


def make_config(config: SawyerSwitchConfig | None = None, **overrides: Any) -> SawyerSwitchConfig:
    """``config`` (or the defaults) with ``overrides`` applied; unknown names are refused."""
    for old, new in SawyerSwitchConfig.RENAMED_FIELDS.items():
        if old in overrides:
            if new in overrides:
                raise TypeError(f"{old!r} is the old name of {new!r}; give only {new!r}")
            warnings.warn(f"SawyerSwitchConfig field {old!r} is now called {new!r}", DeprecationWarning, stacklevel=3)
            overrides[new] = overrides.pop(old)
    unknown = sorted(set(overrides) - set(CONFIG_FIELDS))
    if unknown:
        raise TypeError(f"unknown SawyerSwitchConfig field(s) {unknown}; valid fields are {list(CONFIG_FIELDS)}")
    base = config if config is not None else SawyerSwitchConfig()
    if not isinstance(base, SawyerSwitchConfig):
        raise TypeError(f"config must be a SawyerSwitchConfig, got {type(base).__name__}")
    return dataclasses.replace(base, **overrides) if overrides else base


SHIFTED_LIGHT = Light(direction=(-0.3, 0.5, 0.8), ambient=0.45, diffuse=0.5, specular=0.1)
SHIFTED_COLORS = SceneColors(table=(0.58, 0.52, 0.44, 1.0), cube=(0.12, 0.12, 0.14, 1.0), floor=(0.6, 0.62, 0.66, 1.0))
SHIFTED_HEAD_OFFSET = CameraOffset(translation=(0.01, -0.01, 0.0), rotation_deg=(2.0, -1.5, 1.0))
SHIFTED_HAND_OFFSET = CameraOffset(translation=(0.005, 0.005, 0.0), rotation_deg=(1.5, 2.0, 0.0))
SHIFTED_DOMAIN = DomainConfig(image_blur=0.8, image_noise=6.0, actuation_noise=0.005, actuation_delay=1)
SHIFTED_CUBE = CubeMotionConfig(model="bounce", max_speed=0.04)


def shifted_domain(config: SawyerSwitchConfig | None = None) -> SawyerSwitchConfig:
    """The stand-in for the paper's real robot: ``config`` moved to a shifted domain.

    It changes what a real setup changes: other lighting (from the side, dimmer) and
    colours (a black cube, as in the paper's real experiment, on a lighter table), image
    blur (0.8 px) and noise (6 gray levels), cameras mounted 1-2 deg and 5-10 mm off,
    joint increments 1 step late and with 5 mrad noise, and a cube that glides at 4 cm/s
    and bounces instead of wandering.
    """
    base = config if config is not None else SawyerSwitchConfig()
    sim = dataclasses.replace(
        base.sim,
        light=SHIFTED_LIGHT,
        colors=SHIFTED_COLORS,
        head_camera_offset=SHIFTED_HEAD_OFFSET,
        hand_camera_offset=SHIFTED_HAND_OFFSET,
    )
    return dataclasses.replace(base, sim=sim, domain=SHIFTED_DOMAIN, cube=SHIFTED_CUBE)
