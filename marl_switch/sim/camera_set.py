"""Which cameras the world has: an ordered tuple of camera configs, any number of them.

Each entry names a camera and says where it is mounted:

- ``HeadCamera``: Sawyer's head camera (the ``head_camera`` frame, 115 x 89 deg);
- ``WristCamera``: the wrist camera, at ``SimConfig.hand_camera_mount`` (``eye_in_hand`` on the
  gripper, or Rethink's ``published`` right_hand_camera);
- ``FixedCamera``: a camera fixed in the world, at ``eye`` looking at ``target`` (a lab's tripod
  camera; robosuite's ``frontview`` and ``sideview``), with its own field of view.

The head and the wrist camera take their optics from the facts sheet; a fixed camera brings its
own. The order is the cameras' index order: the observation's ``camera`` value, the switcher's
actions and the channels of ``cameras="both"`` follow it. The default, ``(HeadCamera(),
WristCamera())``, is the paper's pair, named ``head`` and ``hand``.

Each config is a frozen dataclass whose ``mount`` field is fixed by its class: it names the kind
in a config.json file (``{"mount": "fixed", "name": "front", ...}``), so a file says which
kind each entry is without any Python in it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from marl_switch.sim.cameras import (
    HAND_CAMERAS,
    HEAD_CAMERA,
    CameraName,
    CameraSpec,
    HandCameraMount,
    look_at,
)
from marl_switch.sim.scene import FLOOR_Z, TABLE_CENTER_XY, TABLE_SIZE, TABLE_TOP_Z

Vector = tuple[float, float, float]
RESERVED_NAMES = ("switch", "both")
"""Words that name a camera setup (``SawyerSwitchConfig.cameras``), never a camera."""
NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]*")
"""Camera names become info keys (``cube_visible_<name>``) and CLI words: lower-case identifiers."""


def _check_name(kind: str, name: object) -> None:
    if not (isinstance(name, str) and NAME_PATTERN.fullmatch(name)) or name in RESERVED_NAMES:
        raise ValueError(
            f"{kind}.name must be a lower-case identifier (letters, digits, _) other than {RESERVED_NAMES}, "
            f"got {name!r}"
        )


def _check_mount(kind: str, mount: object, expected: str) -> None:
    if mount != expected:
        raise ValueError(f"{kind}.mount is fixed by the class ({expected!r}), got {mount!r}")


@dataclass(frozen=True, kw_only=True)
class HeadCamera:
    """Sawyer's head camera: the head_camera frame, which turns with right_j0 and head_pan."""

    mount: Literal["head"] = "head"
    """The mount kind (fixed by the class; it names the kind in config files)."""
    name: CameraName = "head"
    """The camera's name in observations, infos and setups (``cameras="head"``)."""

    def __post_init__(self) -> None:
        _check_mount("HeadCamera", self.mount, "head")
        _check_name("HeadCamera", self.name)


@dataclass(frozen=True, kw_only=True)
class WristCamera:
    """The wrist camera, mounted where ``SimConfig.hand_camera_mount`` says."""

    mount: Literal["wrist"] = "wrist"
    """The mount kind (fixed by the class; it names the kind in config files)."""
    name: CameraName = "hand"
    """The camera's name in observations, infos and setups (``cameras="hand"``)."""

    def __post_init__(self) -> None:
        _check_mount("WristCamera", self.mount, "wrist")
        _check_name("WristCamera", self.name)


@dataclass(frozen=True, kw_only=True)
class FixedCamera:
    """A camera fixed in the world, looking from ``eye`` at ``target``.

    Its image is ``vertical_fov_deg`` tall and ``horizontal_fov_deg`` wide (with
    ``SimConfig.field_of_view="full"``; ``"vertical_crop"`` keeps the vertical one with square
    pixels), like the head and the wrist camera's.
    """

    mount: Literal["fixed"] = "fixed"
    """The mount kind (fixed by the class; it names the kind in config files)."""
    name: CameraName
    """The camera's name in observations, infos and setups (``cameras="<name>"``)."""
    eye: Vector
    """Where the camera is (m, world frame: the arm's base at the origin, x towards the table)."""
    target: Vector
    """The point it looks at (m, world frame)."""
    up: Vector = (0.0, 0.0, 1.0)
    """The world direction that points up in its image (any vector not along the view)."""
    vertical_fov_deg: float = 45.0
    """Vertical field of view (degrees)."""
    horizontal_fov_deg: float = 45.0
    """Horizontal field of view (degrees)."""
    near: float = 0.05
    """Near clipping distance (m)."""
    far: float = 10.0
    """Far clipping distance (m)."""

    def __post_init__(self) -> None:
        _check_mount("FixedCamera", self.mount, "fixed")
        _check_name("FixedCamera", self.name)
        where = f"FixedCamera {self.name!r}"
        for field_name in ("eye", "target", "up"):
            value = getattr(self, field_name)
            if not (
                isinstance(value, tuple) and len(value) == 3 and all(isinstance(v, int | float) for v in value)
            ) or not all(math.isfinite(v) for v in value):
                raise ValueError(f"{where}: {field_name} must be 3 finite numbers (m), got {value!r}")
        for field_name in ("vertical_fov_deg", "horizontal_fov_deg"):
            fov = getattr(self, field_name)
            if not 0 < fov < 180:
                raise ValueError(f"{where}: {field_name} must be in (0, 180) degrees, got {fov}")
        if not 0 < self.near < self.far:
            raise ValueError(f"{where}: needs 0 < near < far (m), got near={self.near}, far={self.far}")
        view = np.subtract(self.target, self.eye)
        distance = float(np.linalg.norm(view))
        if distance < 1e-6:
            raise ValueError(f"{where}: eye and target are the same point {self.eye}; it must look somewhere")
        up_norm = float(np.linalg.norm(self.up))
        if up_norm < 1e-9 or np.linalg.norm(np.cross(view / distance, np.divide(self.up, up_norm))) < 1e-6:
            raise ValueError(f"{where}: up {self.up} must not be zero or along the view {tuple(view.round(6))}")
        if inside_table(self.eye):
            raise ValueError(
                f"{where}: eye {self.eye} is inside the table (over its {TABLE_SIZE} m square top centred at "
                f"{TABLE_CENTER_XY} and below the top, z <= {TABLE_TOP_Z} m); put it above or beside the table"
            )
        if self.eye[2] <= FLOOR_Z:
            raise ValueError(f"{where}: eye {self.eye} is under the floor (z <= {FLOOR_Z} m)")


CameraConfig = HeadCamera | WristCamera | FixedCamera
"""One entry of ``SimConfig.cameras``."""
CAMERA_CONFIG_KINDS: dict[str, type[HeadCamera] | type[WristCamera] | type[FixedCamera]] = {
    "head": HeadCamera,
    "wrist": WristCamera,
    "fixed": FixedCamera,
}
"""The config class of each ``mount`` value (how a config file's entry is read)."""
CameraMount = Literal["head", "wrist", "fixed"]
assert set(get_args(CameraMount)) == set(CAMERA_CONFIG_KINDS)
DEFAULT_CAMERAS: tuple[CameraConfig, ...] = (HeadCamera(), WristCamera())
"""The paper's pair: the head camera (index 0) and the wrist camera (index 1)."""


def inside_table(point: Vector) -> bool:
    """Whether ``point`` lies within the table: over its top's footprint and below its top."""
    half = TABLE_SIZE / 2
    over = all(abs(point[axis] - TABLE_CENTER_XY[axis]) <= half for axis in range(2))
    return over and point[2] <= TABLE_TOP_Z


def check_camera_set(cameras: object, where: str = "SimConfig.cameras") -> None:
    """Refuse a camera set that is not a non-empty tuple of camera configs with distinct names,
    at most one head and one wrist camera."""
    if not isinstance(cameras, tuple) or not cameras:
        raise ValueError(
            f"{where} must be a non-empty tuple of HeadCamera, WristCamera or FixedCamera, got {cameras!r}"
        )
    for index, camera in enumerate(cameras):
        if not isinstance(camera, HeadCamera | WristCamera | FixedCamera):
            raise TypeError(f"{where}[{index}] must be a HeadCamera, WristCamera or FixedCamera, got {camera!r}")
    names = [camera.name for camera in cameras]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise ValueError(f"{where} names each camera once; {repeated} appear more than once in {names}")
    for kind in (HeadCamera, WristCamera):
        mounted = [camera.name for camera in cameras if isinstance(camera, kind)]
        if len(mounted) > 1:
            raise ValueError(
                f"{where} has {len(mounted)} cameras on the {kind().mount} mount ({mounted}); the arm has one"
            )


def camera_specs(cameras: tuple[CameraConfig, ...], hand_mount: HandCameraMount) -> dict[CameraName, CameraSpec]:
    """Each camera's mount and optics, in the cameras' order.

    The head and the wrist camera are the facts sheet's (the wrist one at ``hand_mount``),
    renamed when their config names them otherwise; a fixed camera's frame is the world's, so
    its eye and axes are given in world coordinates."""
    specs: dict[CameraName, CameraSpec] = {}
    for camera in cameras:
        if isinstance(camera, HeadCamera):
            spec = HEAD_CAMERA
        elif isinstance(camera, WristCamera):
            spec = HAND_CAMERAS[hand_mount]
        else:
            pose = look_at(np.array(camera.eye), np.array(camera.target), np.array(camera.up))
            axes = pose.rotation.T  # rows: right, down, view
            spec = CameraSpec(
                name=camera.name,
                link=None,
                vertical_fov_deg=camera.vertical_fov_deg,
                horizontal_fov_deg=camera.horizontal_fov_deg,
                near=camera.near,
                far=camera.far,
                eye_in_link=(float(camera.eye[0]), float(camera.eye[1]), float(camera.eye[2])),
                axes_in_link=tuple((float(row[0]), float(row[1]), float(row[2])) for row in axes),
            )
        specs[camera.name] = spec if spec.name == camera.name else dataclasses.replace(spec, name=camera.name)
    return specs
