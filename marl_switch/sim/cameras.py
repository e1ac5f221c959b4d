"""The head and wrist cameras, rendered headless.

Each camera renders from an optical frame in the ROS convention (+z looks along the view,
+x is image right, +y is image down): eye = frame origin, forward = +z, up = -y. The head
camera and the published wrist camera are fixed URDF frames of that kind (facts sheet
sections 4 and 12). The wrist camera has two mounts (``HandCameraMount``):

- ``published``: Rethink's ``right_hand_camera`` on right_l5, looking along +x of l5, at 90
  degrees to the tool axis;
- ``eye_in_hand``: the convention of the field's simulators, a camera on the gripper
  between the fingers looking out along the approach axis (robosuite's ``eye_in_hand``
  camera of its Rethink gripper model). Its optical frame is a fixed transform of the
  ``right_gripper_tip`` frame (``CameraSpec.eye_in_link``, ``axes_in_link``).

The published sensors are not square (1280 x 800 head, 752 x 480 wrist). With
``field_of_view="full"`` (the default) an image shows the whole sensor, both published
fields of view, resized to the configured shape (as the paper resizes the camera image
to 80 x 80), so its pixels are not square. ``"vertical_crop"`` keeps the published
*vertical* field of view with square pixels: an 80 x 80 image is then the centre crop of
the sensor's view (marl-switch v0's images).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from marl_switch.sim.types import FloatArray, Light

if TYPE_CHECKING:  # the simulator is passed in; importing this module does not load pybullet
    from marl_switch.sim.bullet import BulletSim

CameraName = str
"""A camera's name (``SimConfig.cameras`` names them; the default cameras are ``head`` and ``hand``)."""
DefaultCameraName = Literal["head", "hand"]
CAMERA_NAMES: tuple[CameraName, ...] = get_args(DefaultCameraName)
"""The default cameras' names in index order (``SimConfig.cameras``' default): the observation's
``camera`` value is an index into the env's camera names, these unless it was given others."""
FieldOfView = Literal["full", "vertical_crop"]
HandCameraMount = Literal["eye_in_hand", "published"]
IDENTITY_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True, kw_only=True)
class CameraSpec:
    """Where a camera sits and what it sees."""

    name: CameraName
    link: str | None
    """URDF frame of the camera (ROS optical convention); None for a camera fixed in the world,
    whose ``eye_in_link`` and ``axes_in_link`` are then in world coordinates."""
    vertical_fov_deg: float
    horizontal_fov_deg: float
    near: float
    far: float
    eye_in_link: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The eye's position (m) in the link frame."""
    axes_in_link: tuple[tuple[float, float, float], ...] = IDENTITY_AXES
    """The optical frame's image-right, image-down and view axes, in link coordinates
    (the identity: the link frame is the optical frame, as for the URDF camera frames)."""

    def optical_pose(self, origin: FloatArray, rotation: FloatArray) -> CameraPose:
        """The camera's pose from its link's world pose (``origin``, ``rotation``)."""
        if self.axes_in_link == IDENTITY_AXES and not any(self.eye_in_link):
            return CameraPose(eye=origin, rotation=rotation)
        axes = np.array(self.axes_in_link, dtype=np.float64).T  # columns: right, down, view
        return CameraPose(eye=origin + rotation @ np.array(self.eye_in_link), rotation=rotation @ axes)

    @property
    def sensor_aspect(self) -> float:
        """tan(h/2) / tan(v/2): the width / height ratio of the full sensor image."""
        return math.tan(math.radians(self.horizontal_fov_deg) / 2) / math.tan(math.radians(self.vertical_fov_deg) / 2)

    def projection_aspect(self, field_of_view: FieldOfView, *, height: int, width: int) -> float:
        """The aspect the projection uses: the sensor's (full view) or the image's (square pixels)."""
        return self.sensor_aspect if field_of_view == "full" else width / height


HEAD_CAMERA = CameraSpec(
    name="head", link="head_camera", vertical_fov_deg=88.95, horizontal_fov_deg=115.04, near=0.1, far=50.0
)
"""Head camera: 115.04 deg horizontal over 1280 x 800, i.e. 88.95 deg vertical (sawyer_base.gazebo.xacro)."""
HAND_CAMERA = CameraSpec(
    name="hand", link="right_hand_camera", vertical_fov_deg=42.71, horizontal_fov_deg=62.99, near=0.02, far=10.0
)
"""Wrist camera on right_l5: 62.99 deg horizontal over 752 x 480, i.e. 42.71 deg vertical."""
EYE_IN_HAND_SETBACK = 0.0035
"""How far (m) the eye-in-hand camera sits behind the fingertips, along the tool axis:
robosuite's ``eye_in_hand`` camera sits at ``grip_site``, level with the fingertip frames and
3.5 mm short of the ends of their boxes (rethink_gripper.xml: fingertip boxes end at z =
0.1155 m, the camera at 0.112 m beyond the flange). Here the fingers end at
``right_gripper_tip``, so the eye is 3.5 mm behind it, 0.13212 m beyond the flange. This also
keeps every face of the gripper off the eye's plane: a face lying in that plane, to one side
of the eye, makes TinyRenderer's rasteriser loop for ever (bullet3 issue 2297; docs/cameras.md)."""
EYE_IN_HAND_CAMERA = CameraSpec(
    name="hand",
    link="right_gripper_tip",
    vertical_fov_deg=75.0,
    horizontal_fov_deg=75.0,
    near=0.002,
    far=10.0,
    eye_in_link=(0.0, 0.0, -EYE_IN_HAND_SETBACK),
    axes_in_link=((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
)
"""Eye-in-hand wrist camera (robosuite's ``eye_in_hand`` on its Rethink gripper,
robosuite/models/assets/grippers/rethink_gripper.xml): ``fovy="75"`` on a square image, so 75
x 75 degrees; it looks out of the gripper along the tool axis (+z of the gripper frames); image
right is -y of the gripper (the fingers lie at the left and right edges, beyond the view) and
image up is -x, as robosuite's ``quat="0 -1 1 0"`` gives. Near clip 2 mm: robosuite's
``<map znear="0.001"/>`` (base.xml) is relative to the model's extent, about 2 m for the arm on
its table."""
HAND_CAMERAS: dict[HandCameraMount, CameraSpec] = {"published": HAND_CAMERA, "eye_in_hand": EYE_IN_HAND_CAMERA}


def camera_specs(hand_mount: HandCameraMount) -> dict[CameraName, CameraSpec]:
    """The default two cameras, with the wrist camera at ``hand_mount`` (``camera_set.camera_specs``
    builds any set)."""
    return {"head": HEAD_CAMERA, "hand": HAND_CAMERAS[hand_mount]}


def look_at(eye: FloatArray, target: FloatArray, up: FloatArray) -> CameraPose:
    """The pose of a camera at ``eye`` looking at ``target``, with ``up`` pointing up in its image.

    The optical frame's columns: right = view x up, down = view x right, view = target - eye
    (normalised), so right x down = view, as in the ROS optical convention.
    """
    view = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    view /= np.linalg.norm(view)
    right = np.cross(view, np.asarray(up, dtype=np.float64))
    right /= np.linalg.norm(right)
    down = np.cross(view, right)
    return CameraPose(eye=np.asarray(eye, dtype=np.float64), rotation=np.column_stack([right, down, view]))


@dataclass(frozen=True, kw_only=True)
class CameraPose:
    """A camera's eye position and its frame's rotation (columns: image right, down, view)."""

    eye: FloatArray
    rotation: FloatArray


@dataclass(frozen=True, kw_only=True)
class CameraOffset:
    """A fixed error in a camera's mounting, expressed in its own (optical) frame.

    Real cameras are never exactly where the URDF says: this shifts and turns the
    rendered view without moving the frame the robot's kinematics use.
    """

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Shift (m) along the camera's x (image right), y (image down), z (view) axes."""
    rotation_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Turn (degrees) about the camera's x, y, z axes, applied in that order."""

    def __post_init__(self) -> None:
        if len(self.translation) != 3 or max(abs(t) for t in self.translation) > 0.1:
            raise ValueError(f"CameraOffset.translation must be 3 values within 0.1 m, got {self.translation}")
        if len(self.rotation_deg) != 3 or max(abs(r) for r in self.rotation_deg) > 30:
            raise ValueError(f"CameraOffset.rotation_deg must be 3 values within 30 deg, got {self.rotation_deg}")

    @property
    def is_zero(self) -> bool:
        return not any(self.translation) and not any(self.rotation_deg)

    def apply(self, pose: CameraPose) -> CameraPose:
        roll, pitch, yaw = (math.radians(angle) for angle in self.rotation_deg)
        rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
        ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
        rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        return CameraPose(
            eye=pose.eye + pose.rotation @ np.asarray(self.translation),
            rotation=pose.rotation @ rx @ ry @ rz,
        )


@dataclass(frozen=True, kw_only=True)
class Capture:
    """One rendered frame: the grayscale image, and where and how large the target is in it."""

    gray: NDArray[np.uint8]
    target_pixels: int
    target_centroid: tuple[float, float] | None
    """Mean (row, column) of the target's pixels, pixel centres at +0.5; None when unseen.
    A perfect detector's output, from the segmentation mask."""


def to_gray(rgba: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """ITU-R BT.601 luma of an (H, W, 4) RGBA image: (77 R + 150 G + 29 B) / 256, in integers.

    Each pixel is read as one little-endian 32-bit word (R in the low byte), which is
    three times faster than weighting a (H, W, 3) view channel by channel.
    """
    words = np.ascontiguousarray(rgba).view("<u4")[..., 0]
    luma = (words & 0xFF) * 77 + ((words >> 8) & 0xFF) * 150 + ((words >> 16) & 0xFF) * 29
    gray: NDArray[np.uint8] = (luma >> 8).astype(np.uint8)
    return gray


def _centroid(mask: NDArray[np.bool_]) -> tuple[float, float] | None:
    rows, columns = np.nonzero(mask)
    if rows.size == 0:
        return None
    return float(rows.mean()) + 0.5, float(columns.mean()) + 0.5


def capture(
    sim: BulletSim,
    spec: CameraSpec,
    pose: CameraPose,
    *,
    height: int,
    width: int,
    light: Light,
    aspect: float,
    target_body: int,
    describe: Callable[[], str] | None = None,
) -> Capture:
    """Render one grayscale frame; count and locate the pixels the target body covers.

    ``describe`` says what is rendered, for a watching parent process (``render_watch``)."""
    rgba, mask = sim.render(  # the eye at the optical frame, looking along its +z, with -y up
        eye=pose.eye,
        forward=pose.rotation[:, 2],
        up=-pose.rotation[:, 1],
        vertical_fov_deg=spec.vertical_fov_deg,
        near=spec.near,
        far=spec.far,
        width=width,
        height=height,
        light=light,
        aspect=aspect,
        describe=describe,
    )
    target = mask == target_body
    pixels = int(np.count_nonzero(target))
    return Capture(gray=to_gray(rgba), target_pixels=pixels, target_centroid=_centroid(target) if pixels else None)


def pixel_ray(
    spec: CameraSpec, pose: CameraPose, pixel: tuple[float, float], *, height: int, width: int, aspect: float
) -> FloatArray:
    """World direction (not normalised) of the ray through ``pixel`` = (row, column).

    The inverse of the projection ``_render`` uses: normalised device coordinates from the
    pixel, scaled by the tangents of the half fields of view, in the optical frame.
    """
    row, column = pixel
    tan_v = math.tan(math.radians(spec.vertical_fov_deg) / 2)
    x = (2.0 * column / width - 1.0) * tan_v * aspect
    y = (2.0 * row / height - 1.0) * tan_v
    direction: FloatArray = pose.rotation @ np.array([x, y, 1.0])
    return direction


def back_project(
    spec: CameraSpec,
    pose: CameraPose,
    pixel: tuple[float, float],
    *,
    plane_z: float,
    height: int,
    width: int,
    aspect: float,
) -> FloatArray | None:
    """Where the ray through ``pixel`` meets the horizontal plane z = ``plane_z`` (None if it never does)."""
    direction = pixel_ray(spec, pose, pixel, height=height, width=width, aspect=aspect)
    if abs(direction[2]) < 1e-12:
        return None
    scale = (plane_z - pose.eye[2]) / direction[2]
    if scale <= 0:  # the plane is behind the camera along this ray
        return None
    point: FloatArray = pose.eye + scale * direction
    return point


def in_view(spec: CameraSpec, pose: CameraPose, points: FloatArray, aspect: float) -> NDArray[np.bool_]:
    """Which world points fall inside the camera's view frustum (before occlusion)."""
    local = (points - pose.eye) @ pose.rotation  # coordinates in the camera frame
    depth = local[:, 2]
    tan_v = math.tan(math.radians(spec.vertical_fov_deg) / 2)
    # |x / depth| <= tan_h and |y / depth| <= tan_v, multiplied out: no division, and for the
    # points in front of the near plane (depth > near > 0) the same test.
    bounds = np.abs(local[:, :2]) <= depth[:, None] * np.array((tan_v * aspect, tan_v))
    inside: NDArray[np.bool_] = (depth > spec.near) & (depth < spec.far) & bounds[:, 0] & bounds[:, 1]
    return inside


def line_of_sight(
    sim: BulletSim,
    spec: CameraSpec,
    pose: CameraPose,
    points: FloatArray,
    *,
    aspect: float,
    target_body: int,
) -> bool:
    """Whether any of ``points`` (on the target) is in view and unoccluded.

    A render-free stand-in for the segmentation mask, for cameras not rendered this
    step: rays from the near plane towards each in-view point must hit the target
    before anything else.
    """
    visible = in_view(spec, pose, points, aspect)
    if not visible.any():
        return False
    targets = points[visible]
    directions = targets - pose.eye
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    starts = pose.eye + spec.near * directions
    ends = targets + 0.01 * directions  # just past the point, through the surface
    # One ray first (the centre, when in view): it usually settles it, and a batch of one is
    # several times cheaper than of nine; the rest only when it is blocked.
    if sim.first_hits(starts[:1], ends[:1])[0] == target_body:
        return True
    return len(targets) > 1 and bool(np.any(sim.first_hits(starts[1:], ends[1:]) == target_body))
