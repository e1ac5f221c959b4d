"""Cameras: grayscale conversion, frustum test, and what each camera can and cannot see."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.sim.cameras import CAMERA_NAMES, CameraName, CameraPose, camera_specs, in_view, to_gray
from marl_switch.sim.sawyer import NAMED_POSES
from marl_switch.sim.world import SawyerWorld, SimConfig

START = np.array(NAMED_POSES["camera_down"])
PUBLISHED = camera_specs("published")  # these tests were written for the published wrist camera


@pytest.fixture(scope="module")
def world():
    world = SawyerWorld(SimConfig(hand_camera_mount="published"))
    yield world
    world.close()


def test_to_gray_uses_bt601_weights():
    rgba = np.array(
        [[[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [255, 255, 255, 255], [10, 20, 30, 7]]], dtype=np.uint8
    )
    expected = [(77 * r + 150 * g + 29 * b) // 256 for r, g, b, _ in rgba[0].tolist()]
    assert to_gray(rgba)[0].tolist() == expected
    assert expected[3] == 255  # white stays white


def test_in_view_follows_the_optical_axis():
    pose = CameraPose(eye=np.zeros(3), rotation=np.eye(3))  # looks along +z
    spec = PUBLISHED["hand"]
    points = np.array([[0, 0, 1.0], [0, 0, -1.0], [0.5, 0, 1.0], [0, 0.3, 1.0], [0, 0, 0.01], [0, 0, 20.0]])
    # vertical half-angle 21.4 deg: tan = 0.391; y = 0.3 at depth 1 is inside, x = 0.5 is outside
    assert in_view(spec, pose, points, aspect=1.0).tolist() == [True, False, False, True, False, False]


def grid_pixels(world: SawyerWorld, camera: CameraName) -> dict[tuple[float, float], tuple[int, bool]]:
    """Cube pixel count and frustum membership over a grid of cube positions, arm at the start pose."""
    result = {}
    for x in np.linspace(0.35, 0.85, 6):
        for y in np.linspace(-0.25, 0.35, 7):
            world.reset(START, np.array([x, y]))
            pixels = world.capture(camera, height=80, width=80).target_pixels
            framed = bool(in_view(PUBLISHED[camera], world.camera_pose(camera), world.cube_position()[None], 1.0)[0])
            result[(round(x, 3), round(y, 3))] = (pixels, framed)
    return result


def test_head_camera_sees_the_cube_mostly_but_the_arm_occludes_it_sometimes(world):
    pixels = grid_pixels(world, "head")
    seen = [key for key, (count, _) in pixels.items() if count > 0]
    occluded = [key for key, (count, framed) in pixels.items() if count == 0 and framed]
    assert len(seen) > len(pixels) // 2
    assert occluded, "some cube positions in the head camera's view must be hidden behind the arm"


def test_hand_camera_sees_the_cube_only_below_the_wrist(world):
    pixels = grid_pixels(world, "hand")
    seen = [key for key, (count, _) in pixels.items() if count > 0]
    unseen = [key for key, (count, _) in pixels.items() if count == 0]
    assert seen and unseen
    world.reset(START, np.array([0.45, 0.1]))  # just below the wrist camera
    close_up = world.capture("hand", height=80, width=80).target_pixels
    world.reset(START, np.array([0.45, 0.1]))
    far = world.capture("head", height=80, width=80).target_pixels
    assert close_up > 5 * max(far, 1)  # from above, the cube is far larger in the wrist image (full views)
    world.reset(np.array(NAMED_POSES["neutral"]), np.array([0.45, 0.1]))
    assert world.capture("hand", height=80, width=80).target_pixels == 0  # wrist camera looks back at the robot


def test_line_of_sight_agrees_with_the_segmentation_mask(world):
    rng = np.random.default_rng(3)
    low = np.array(NAMED_POSES["camera_down"]) - 0.6
    high = np.array(NAMED_POSES["camera_down"]) + 0.6
    agree = total = 0
    for _ in range(120):
        world.reset(rng.uniform(low, high), rng.uniform((0.35, -0.25), (0.85, 0.35)))
        for camera in CAMERA_NAMES:
            visible = world.capture(camera, height=80, width=80).target_pixels > 0
            agree += visible == world.cube_in_line_of_sight(camera, height=80, width=80)
            total += 1
    assert agree / total >= 0.95
