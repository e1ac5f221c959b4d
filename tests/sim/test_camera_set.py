"""Cameras as data: the camera set's configs, their validation, their JSON form, and a fixed
camera that renders the cube where an independent pinhole projection puts it."""

from __future__ import annotations

import json
import math
import typing

import numpy as np
import pytest

from marl_switch.sim import camera_set
from marl_switch.sim.camera_set import DEFAULT_CAMERAS, FixedCamera, HeadCamera, WristCamera
from marl_switch.sim.cameras import CAMERA_NAMES, look_at
from marl_switch.sim.cameras import camera_specs as default_camera_specs
from marl_switch.sim.sawyer import NAMED_POSES
from marl_switch.sim.scene import CUBE_CENTER_Z, TABLE_TOP_Z
from marl_switch.sim.world import SawyerWorld, SimConfig
from marl_switch.train.config_io import ConfigError, from_dict, parse_text, to_dict

ABOVE = FixedCamera(name="above", eye=(0.75, 0.0, 0.6), target=(0.75, 0.0, TABLE_TOP_Z), up=(1.0, 0.0, 0.0))
"""Straight down onto the table's centre, image up towards +x (away from the robot)."""
OBLIQUE = FixedCamera(
    name="side", eye=(0.9, 0.9, 0.25), target=(0.7, 0.0, -0.15), vertical_fov_deg=40.0, horizontal_fov_deg=60.0
)


@pytest.mark.parametrize("mount", ["eye_in_hand", "published"])
def test_the_default_set_is_the_two_cameras_of_before(mount):
    specs = camera_set.camera_specs(DEFAULT_CAMERAS, mount)
    assert tuple(specs) == CAMERA_NAMES == ("head", "hand")
    assert specs == default_camera_specs(mount)
    assert SimConfig().camera_names == ("head", "hand")


def test_look_at_builds_a_right_handed_optical_frame():
    eye, target, up = np.array([1.0, 2.0, 0.5]), np.array([0.2, -0.3, -0.1]), np.array([0.0, 0.0, 1.0])
    pose = look_at(eye, target, up)
    right, down, view = pose.rotation.T
    np.testing.assert_allclose(pose.rotation.T @ pose.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(right, down), view, atol=1e-12)  # ROS optical: x right, y down, z view
    np.testing.assert_allclose(view, (target - eye) / np.linalg.norm(target - eye), atol=1e-12)
    assert down @ up < 0  # the world's up is up in the image
    assert abs(right @ up) < 1e-12  # and the horizon is level


def projected_pixel(camera: FixedCamera, point: np.ndarray, height: int, width: int) -> tuple[float, float]:
    """Where a pinhole camera with ``camera``'s pose and fields of view images ``point`` (row, column),
    computed from the definition: the basis by Gram-Schmidt, no marl_switch code."""
    eye, target, up = (np.array(v, dtype=float) for v in (camera.eye, camera.target, camera.up))
    forward = (target - eye) / np.linalg.norm(target - eye)
    image_up = up - (up @ forward) * forward
    image_up /= np.linalg.norm(image_up)
    image_right = np.cross(forward, image_up)
    local = point - eye
    depth = local @ forward
    x = (local @ image_right) / depth / math.tan(math.radians(camera.horizontal_fov_deg) / 2)
    y = (local @ image_up) / depth / math.tan(math.radians(camera.vertical_fov_deg) / 2)
    return (1 - y) / 2 * height, (1 + x) / 2 * width


@pytest.mark.parametrize("camera", [ABOVE, OBLIQUE], ids=["above", "oblique"])
@pytest.mark.parametrize("cube_xy", [(0.75, 0.0), (0.6, 0.15), (0.9, -0.2)])
def test_a_fixed_camera_sees_the_cube_where_a_pinhole_projection_puts_it(camera, cube_xy):
    height, width = 96, 128
    world = SawyerWorld(SimConfig(cameras=(HeadCamera(), camera)))
    try:
        world.reset(np.array(NAMED_POSES["shipping"]), np.array(cube_xy))  # the arm folded, out of the way
        shot = world.capture(camera.name, height=height, width=width)
        assert world.camera_names == ("head", camera.name)
    finally:
        world.close()
    expected = projected_pixel(camera, np.array([*cube_xy, CUBE_CENTER_Z]), height, width)
    assert shot.target_pixels > 20
    assert shot.target_centroid is not None
    # the centroid of the cube's visible faces lies within a couple of pixels of its centre's image
    assert np.hypot(*np.subtract(shot.target_centroid, expected)) < 3.0, (shot.target_centroid, expected)


def test_the_head_and_wrist_camera_can_be_renamed_and_reordered():
    cameras = (WristCamera(name="wrist"), HeadCamera(name="top"))
    config = SimConfig(cameras=cameras)
    specs = camera_set.camera_specs(cameras, config.hand_camera_mount)
    assert config.camera_names == ("wrist", "top")
    assert specs["top"].link == default_camera_specs(config.hand_camera_mount)["head"].link
    assert specs["wrist"].link == default_camera_specs(config.hand_camera_mount)["hand"].link


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: SimConfig(cameras=(HeadCamera(), HeadCamera(name="hand"))), r"2 cameras on the head mount"),
        (lambda: SimConfig(cameras=(HeadCamera(), WristCamera(name="head"))), r"\['head'\] appear more than once"),
        (lambda: SimConfig(cameras=()), r"non-empty tuple"),
        (lambda: SimConfig(cameras=[HeadCamera()]), r"non-empty tuple"),  # type: ignore[arg-type]  # a list
        (
            lambda: SimConfig(cameras=("head",)),  # type: ignore[arg-type]
            r"cameras\[0\] must be a HeadCamera, WristCamera or FixedCamera",
        ),
        (lambda: HeadCamera(name="both"), r"HeadCamera.name must be a lower-case identifier .* got 'both'"),
        (lambda: WristCamera(name="Wrist Cam"), r"got 'Wrist Cam'"),
        (
            lambda: HeadCamera(mount="wrist"),  # type: ignore[arg-type]
            r"HeadCamera.mount is fixed by the class \('head'\), got 'wrist'",
        ),
        (
            lambda: FixedCamera(name="under", eye=(0.75, 0.1, -0.4), target=(0.0, 0.0, 0.0)),
            r"FixedCamera 'under': eye \(0.75, 0.1, -0.4\) is inside the table",
        ),
        (
            lambda: FixedCamera(name="cellar", eye=(3.0, 0.0, -1.5), target=(0.0, 0.0, 0.0)),
            r"under the floor",
        ),
        (
            lambda: FixedCamera(name="f", eye=(1.5, 0, 0.3), target=(0.7, 0, 0), vertical_fov_deg=0.0),
            r"FixedCamera 'f': vertical_fov_deg must be in \(0, 180\) degrees, got 0.0",
        ),
        (
            lambda: FixedCamera(name="f", eye=(1.5, 0, 0.3), target=(0.7, 0, 0), horizontal_fov_deg=180.0),
            r"horizontal_fov_deg must be in \(0, 180\)",
        ),
        (lambda: FixedCamera(name="f", eye=(1.5, 0, 0.3), target=(1.5, 0, 0.3)), r"eye and target are the same"),
        (lambda: FixedCamera(name="f", eye=(0.75, 0, 0.6), target=(0.75, 0, 0)), r"up \(0.0, 0.0, 1.0\) must not"),
        (lambda: FixedCamera(name="f", eye=(1.5, 0, 0.3), target=(0.7, 0, 0), near=0.0), r"0 < near < far"),
        (lambda: FixedCamera(name="f", eye=(1.5, 0, math.nan), target=(0.7, 0, 0)), r"eye must be 3 finite numbers"),
        (
            lambda: FixedCamera(name="f", eye=(1.5, 0), target=(0.7, 0, 0)),  # type: ignore[arg-type]
            r"eye must be 3 finite numbers",
        ),
    ],
)
def test_bad_camera_sets_are_refused_by_name(make, message):
    with pytest.raises((ValueError, TypeError), match=message):
        make()


def test_a_camera_set_goes_through_config_json_and_flags():
    config = SimConfig(cameras=(HeadCamera(), WristCamera(), OBLIQUE))
    written = json.loads(json.dumps(to_dict(config)))
    assert written["cameras"][2] == {
        "mount": "fixed",
        "name": "side",
        "eye": [0.9, 0.9, 0.25],
        "target": [0.7, 0.0, -0.15],
        "up": [0.0, 0.0, 1.0],
        "vertical_fov_deg": 40.0,
        "horizontal_fov_deg": 60.0,
        "near": 0.05,
        "far": 10.0,
    }
    assert from_dict(SimConfig, written) == config
    assert from_dict(SimConfig, {}) == SimConfig()  # a file without the field: the two cameras of before
    flag = (
        '[{"mount": "wrist"}, '
        '{"mount": "fixed", "name": "above", "eye": [0.75, 0, 0.6], "target": [0.75, 0, -0.155], "up": [1, 0, 0]}]'
    )
    parsed = parse_text(typing.get_type_hints(SimConfig)["cameras"], flag, "--sim.cameras")
    assert parsed == (WristCamera(), ABOVE)


@pytest.mark.parametrize(
    ("entries", "message"),
    [
        (
            [{"mount": "tripod", "name": "t"}],
            r"cameras\[0\].mount must be one of \['fixed', 'head', 'wrist'\], got 'tripod'",
        ),
        ([{"name": "t"}], r"cameras\[0\].mount must be one of"),
        ([{"mount": "fixed", "name": "t"}], r"cameras\[0\] \(FixedCamera\) needs the field\(s\) \['eye', 'target'\]"),
        ([{"mount": "head", "fov": 3}], r"unknown field\(s\) \['fov'\] in cameras\[0\] \(HeadCamera\)"),
        ([{"mount": "head"}, "hand"], r"cameras\[1\] must be a mapping"),
        ("head,hand", r"cameras must be a list, got 'head,hand'"),
    ],
)
def test_bad_camera_entries_in_a_file_are_refused_by_name(entries, message):
    with pytest.raises(ConfigError, match=message):
        from_dict(SimConfig, {"cameras": entries})
