"""The simulated world the env talks to: arm, scene and cameras behind one small API.

Numpy in, numpy out. The env asks for joint moves, cube placements, distances and
images; how PyBullet does them stays in this package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from marl_switch.choices import check_choice
from marl_switch.sim.camera_set import (
    DEFAULT_CAMERAS,
    CameraConfig,
    HeadCamera,
    WristCamera,
    camera_specs,
    check_camera_set,
)
from marl_switch.sim.cameras import (
    CameraName,
    CameraOffset,
    CameraPose,
    CameraSpec,
    Capture,
    FieldOfView,
    HandCameraMount,
    capture,
    line_of_sight,
)
from marl_switch.sim.sawyer import HEAD_PAN_LIMITS, EndEffector, SawyerArm
from marl_switch.sim.scene import Scene, SceneColors, SceneLayout, cube_corners
from marl_switch.sim.types import FloatArray, Light

ControlMode = Literal["position", "kinematic"]


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """Physics, control and appearance of the simulated world."""

    ADDED_FIELDS: ClassVar[dict[str, Any]] = {"hand_camera_mount": "published", "cameras": DEFAULT_CAMERAS}
    """Fields added since config.json files were first written, with the value those runs had:
    a whole ``sim`` section without them (results/quick, results/medium) loads as it ran."""

    timestep: float = 1.0 / 240.0
    """Physics step in seconds (PyBullet's default)."""
    substeps: int = 24
    """Physics steps per env step: 24 x 1/240 s = 0.1 s, the cameras' 10 Hz rate."""
    control: ControlMode = "position"
    """``position``: PD position control within the joints' force and velocity limits,
    settled over the substeps, with gravity and table contact; ``kinematic``: joints jump
    to their targets and no physics runs (faster; the arm can pass through the table)."""
    position_gain: float = 0.3
    """Position-control gain; 0.3 settles a 0.05 rad step to about 2 mrad in 0.1 s."""
    head_pan: float = 0.0
    """Fixed head_pan angle (rad); the head also turns with right_j0, as on the robot."""
    colors: SceneColors = field(default_factory=SceneColors)
    light: Light = field(default_factory=Light)
    cameras: tuple[CameraConfig, ...] = DEFAULT_CAMERAS
    """The cameras, in index order (``sim.camera_set``): the head and the wrist camera by
    default; any number of them, each a ``HeadCamera``, a ``WristCamera`` or a ``FixedCamera``
    in the world, by name."""
    head_camera_offset: CameraOffset = field(default_factory=CameraOffset)
    """Mounting error of the head camera (rendering only)."""
    hand_camera_offset: CameraOffset = field(default_factory=CameraOffset)
    """Mounting error of the wrist camera (rendering only)."""
    hand_camera_mount: HandCameraMount = "eye_in_hand"
    """Where the wrist camera sits: ``eye_in_hand`` (on the gripper, 3.5 mm behind the
    fingertips, looking out along the tool axis, 75 x 75 deg: robosuite's Rethink gripper
    camera; needs ``gripper``) or ``published`` (Rethink's right_hand_camera on right_l5,
    looking at 90 degrees to the tool axis, 63 x 43 deg). See sim/cameras.py."""
    field_of_view: FieldOfView = "full"
    """``full``: each image shows the camera's whole field of view (115 x 89 deg head; wrist
    75 x 75 eye-in-hand or 63 x 43 published), resized to the image shape as the paper does;
    ``vertical_crop``: the vertical field of view with square pixels, i.e. the centre of the
    sensor (v0's images: 89 and 43 deg horizontally at 80 x 80)."""
    gripper: bool = True
    """Mount the Rethink electric gripper (standard narrow fingers, open) on the flange: it
    renders, occludes the cameras and collides with the table; ``False``: the bare flange (v0)."""
    end_effector: EndEffector = "gripper_tip"
    """The end point whose distance to the cube gives reward and success: ``gripper_tip``
    (right_gripper_tip, 0.13562 m beyond the flange; needs ``gripper``) or ``flange``
    (right_hand, v0's end point)."""
    scene: SceneLayout = "open_table"
    """Furniture around the table: ``open_table`` (none), ``shelf`` (a board on posts above
    the table's right-hand part), ``clutter`` (a tall crate left of centre and a tray); see
    sim/scene.py and docs/sensor-value.md for what each does to the cameras' worth."""

    def __post_init__(self) -> None:
        if not 0 < self.timestep <= 0.05:
            raise ValueError(f"SimConfig.timestep must be in (0, 0.05] s, got {self.timestep}")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ValueError(f"SimConfig.substeps must be an integer >= 1, got {self.substeps!r}")
        check_choice("SimConfig.control", self.control, ControlMode)
        if not 0 < self.position_gain <= 1:
            raise ValueError(f"SimConfig.position_gain must be in (0, 1], got {self.position_gain}")
        low, high = HEAD_PAN_LIMITS
        if not low <= self.head_pan <= high:
            raise ValueError(f"SimConfig.head_pan must be within its limits [{low}, {high}] rad, got {self.head_pan}")
        check_choice("SimConfig.field_of_view", self.field_of_view, FieldOfView)
        check_choice("SimConfig.end_effector", self.end_effector, EndEffector)
        check_choice("SimConfig.scene", self.scene, SceneLayout)
        check_choice("SimConfig.hand_camera_mount", self.hand_camera_mount, HandCameraMount)
        check_camera_set(self.cameras)
        if not isinstance(self.gripper, bool):
            raise TypeError(f"SimConfig.gripper must be true or false, got {self.gripper!r}")
        if self.end_effector == "gripper_tip" and not self.gripper:
            raise ValueError(
                "SimConfig.end_effector='gripper_tip' needs the gripper mounted (gripper=True); "
                "use end_effector='flange' for the bare arm"
            )
        if self.hand_camera_mount == "eye_in_hand" and not self.gripper and self.has_wrist_camera:
            raise ValueError(
                "SimConfig.hand_camera_mount='eye_in_hand' puts the wrist camera on the gripper, between its "
                "fingers, so it needs the gripper mounted (gripper=True); use hand_camera_mount='published' "
                "for the bare arm"
            )

    @property
    def camera_names(self) -> tuple[CameraName, ...]:
        """The cameras' names in index order."""
        return tuple(camera.name for camera in self.cameras)

    @property
    def has_wrist_camera(self) -> bool:
        return any(isinstance(camera, WristCamera) for camera in self.cameras)

    @property
    def control_period(self) -> float:
        """Seconds of simulated time per env step."""
        return self.timestep * self.substeps


@dataclass(frozen=True, kw_only=True, eq=False)
class WorldState:
    """Everything the world needs to carry on bit for bit: PyBullet's world and the motor targets."""

    bullet: bytes
    """PyBullet's ``saveBullet`` file: joint positions and velocities, the cube's pose, contacts."""
    joint_targets: tuple[float, ...]
    """The seven position-control targets (PyBullet keeps motor commands outside its state)."""


THIRD_PERSON_EYE = np.array([2.0, -1.55, 1.05])
THIRD_PERSON_TARGET = np.array([0.4, 0.05, 0.0])


class SawyerWorld:
    """Sawyer arm, table, cube and cameras in one headless PyBullet client."""

    def __init__(self, config: SimConfig) -> None:
        # Imported here, where a world is built: importing this module (for SimConfig, as every
        # env config does) does not load pybullet.
        from marl_switch.sim.bullet import BulletSim

        self.config = config
        self._sim = BulletSim(timestep=config.timestep)
        self._arm = SawyerArm(
            self._sim,
            position_gain=config.position_gain,
            head_pan=config.head_pan,
            gripper=config.gripper,
            end_effector=config.end_effector,
        )
        self._scene = Scene(self._sim, config.colors, config.scene)
        # The cube is a tracked target, not an obstacle: the arm passes through it.
        self._sim.disable_collisions(SawyerArm.BODY, Scene.CUBE)
        self._cube_id = self._scene.cube_body_id()
        self._camera_specs = camera_specs(config.cameras, config.hand_camera_mount)
        self._camera_links = {
            name: self._sim.link_index(SawyerArm.BODY, spec.link)
            for name, spec in self._camera_specs.items()
            if spec.link is not None
        }
        self._camera_offsets = {
            camera.name: config.head_camera_offset if isinstance(camera, HeadCamera) else config.hand_camera_offset
            for camera in config.cameras
            if isinstance(camera, HeadCamera | WristCamera)
        }
        self._mounts = {camera.name: camera.mount for camera in config.cameras}
        self._initial_state = self._sim.save_state()

    @property
    def joint_lower(self) -> FloatArray:
        return self._arm.lower.copy()

    @property
    def joint_upper(self) -> FloatArray:
        return self._arm.upper.copy()

    def close(self) -> None:
        self._sim.close()

    @property
    def closed(self) -> bool:
        return self._sim.closed

    def reset(self, joint_angles: FloatArray, cube_xy: FloatArray) -> None:
        """Back to the world as built (contacts included), then place arm and cube."""
        self._sim.restore_state(self._initial_state)
        self._arm.reset(joint_angles)
        self._scene.place_cube(cube_xy)

    def save_state(self) -> WorldState:
        """A picklable snapshot that ``restore_state`` puts back into this or a like-built world."""
        return WorldState(bullet=self._sim.snapshot(), joint_targets=tuple(self._arm.targets.tolist()))

    def restore_state(self, state: WorldState) -> None:
        self._sim.restore_snapshot(state.bullet)
        self._arm.restore_targets(np.array(state.joint_targets))

    def advance(self, joint_deltas: FloatArray, cube_xy: FloatArray) -> None:
        """One control period: move the cube, shift the joint targets, settle the arm."""
        self._scene.place_cube(cube_xy)
        kinematic = self.config.control == "kinematic"
        self._arm.move_by(joint_deltas, kinematic=kinematic)
        if not kinematic:
            self._sim.step(self.config.substeps)

    def place_arm(self, joint_angles: FloatArray) -> None:
        """Teleport the joints (no physics, no controller change): for kinematic models."""
        self._arm.teleport(joint_angles)

    def joint_angles(self) -> FloatArray:
        return self._arm.angles()

    def end_effector_position(self) -> FloatArray:
        return self._arm.end_effector_position()

    def cube_position(self) -> FloatArray:
        return self._scene.cube_position()

    @property
    def camera_names(self) -> tuple[CameraName, ...]:
        """The cameras' names in index order (``SimConfig.cameras``)."""
        return tuple(self._camera_specs)

    def camera_spec(self, camera: CameraName) -> CameraSpec:
        """The camera's mount and optics (the wrist camera's follow ``SimConfig.hand_camera_mount``)."""
        return self._camera_specs[camera]

    def camera_pose(self, camera: CameraName) -> CameraPose:
        """Where the camera renders from: its link's frame through the mount, moved by its mounting
        offset; a fixed camera's own pose in the world."""
        spec = self._camera_specs[camera]
        if spec.link is None:
            return spec.optical_pose(np.zeros(3), np.eye(3))
        origin, rotation = self._sim.link_frame(SawyerArm.BODY, self._camera_links[camera])
        pose = spec.optical_pose(origin, rotation)
        offset = self._camera_offsets[camera]
        return pose if offset.is_zero else offset.apply(pose)

    def projection_aspect(self, camera: CameraName, *, height: int, width: int) -> float:
        """tan(h/2) / tan(v/2) of the camera's images at this size (see ``SimConfig.field_of_view``)."""
        return self._camera_specs[camera].projection_aspect(self.config.field_of_view, height=height, width=width)

    def capture(self, camera: CameraName, *, height: int, width: int) -> Capture:
        """The grayscale image the camera sees now, and the cube's pixel count and centroid in it."""
        pose = self.camera_pose(camera)
        return capture(
            self._sim,
            self._camera_specs[camera],
            pose,
            height=height,
            width=width,
            light=self.config.light,
            aspect=self.projection_aspect(camera, height=height, width=width),
            target_body=self._cube_id,
            describe=lambda: self.describe_view(camera, pose),
        )

    def describe_view(self, camera: CameraName, pose: CameraPose) -> str:
        """The camera, its pose and the arm's joint angles and cube position: enough to render it again."""
        mount = self._mounts[camera]
        return (
            f"the {camera} camera ({self.config.hand_camera_mount if mount == 'wrist' else mount} mount) "
            f"at eye {pose.eye.tolist()} looking along {pose.rotation[:, 2].tolist()}, "
            f"joint angles {self.joint_angles().tolist()}, cube at {self.cube_position().tolist()}"
        )

    def cube_in_line_of_sight(
        self, camera: CameraName, *, height: int, width: int, cube: FloatArray | None = None
    ) -> bool:
        """Render-free visibility: the cube (at ``cube``, default: where it is) is in view, unoccluded."""
        return line_of_sight(
            self._sim,
            self._camera_specs[camera],
            self.camera_pose(camera),
            cube_corners(self.cube_position() if cube is None else cube),
            aspect=self.projection_aspect(camera, height=height, width=width),
            target_body=self._cube_id,
        )

    def third_person_rgb(self, *, height: int, width: int) -> NDArray[np.uint8]:
        """A fixed overview camera in front of and to the right of the robot."""
        forward = THIRD_PERSON_TARGET - THIRD_PERSON_EYE
        forward /= np.linalg.norm(forward)
        rgba, _ = self._sim.render(
            eye=THIRD_PERSON_EYE,
            forward=forward,
            up=np.array([0.0, 0.0, 1.0]),
            vertical_fov_deg=45.0,
            near=0.05,
            far=20.0,
            width=width,
            height=height,
            light=self.config.light,
        )
        return rgba[:, :, :3].copy()
