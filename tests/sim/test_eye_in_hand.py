"""The eye-in-hand wrist camera against independent expectations: its pose from the facts
sheet's kinematics, a cube on the tool axis at the image centre, the mount's validation, and
the published mount unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.presets import task_preset
from marl_switch.sim.cameras import camera_specs
from marl_switch.sim.sawyer import ARM_JOINT_LIMITS, NAMED_POSES
from marl_switch.sim.scene import CUBE_CENTER_Z
from marl_switch.sim.world import SawyerWorld, SimConfig
from tests.sim.test_sawyer_model import numpy_fk

GRIPPER_TIP = 0.13562
"""right_gripper_tip beyond right_hand along the flange's z (facts sheet section 5)."""
SETBACK = 0.0035
"""robosuite's eye_in_hand camera sits 3.5 mm short of the fingertip ends (rethink_gripper.xml)."""
# The optical frame in flange coordinates: image right = -y, image down = +x, view = +z
# (robosuite's quat "0 -1 1 0": view out of the gripper, image up = -x of the gripper).
OPTICAL_IN_FLANGE = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def expected_pose(angles) -> tuple[np.ndarray, np.ndarray]:
    flange = numpy_fk(angles)["right_hand"]
    eye = flange[:3, 3] + flange[:3, :3] @ np.array([0.0, 0.0, GRIPPER_TIP - SETBACK])
    return eye, flange[:3, :3] @ OPTICAL_IN_FLANGE


@pytest.fixture(scope="module")
def world():
    world = SawyerWorld(SimConfig(hand_camera_mount="eye_in_hand"))
    yield world
    world.close()


def test_pose_is_the_flange_composed_with_the_mount_at_random_configurations(world):
    rng = np.random.default_rng(18)
    limits = np.array(ARM_JOINT_LIMITS)
    for _ in range(25):
        angles = rng.uniform(limits[:, 0], limits[:, 1])
        world.place_arm(angles)
        pose = world.camera_pose("hand")
        eye, rotation = expected_pose(angles)
        np.testing.assert_allclose(pose.eye, eye, atol=1e-6)
        np.testing.assert_allclose(pose.rotation, rotation, atol=1e-6)


def test_optics_are_robosuites():
    spec = camera_specs("eye_in_hand")["hand"]
    assert (spec.vertical_fov_deg, spec.horizontal_fov_deg) == (75.0, 75.0)  # fovy 75 on a square image
    assert spec.sensor_aspect == pytest.approx(1.0)
    assert spec.near == pytest.approx(0.002)


def tool_down_pose() -> np.ndarray:
    """Rethink's neutral pose: the flange's z (the tool axis) points straight down."""
    return np.array(NAMED_POSES["neutral"])


@pytest.mark.parametrize("size", [(80, 80), (64, 96)])
def test_a_cube_on_the_tool_axis_lands_at_the_image_centre(size):
    env = sawyer_switch_v0.parallel_env(cameras="hand", image_size=size, sim=SimConfig(hand_camera_mount="eye_in_hand"))
    rng = np.random.default_rng(3)
    for _ in range(5):
        joints = tool_down_pose() + rng.uniform(-0.05, 0.05, size=7)
        eye, rotation = expected_pose(joints)
        view = rotation[:, 2]
        assert view[2] < -0.95  # looking down
        hit = eye + view * (CUBE_CENTER_Z - eye[2]) / view[2]  # the tool axis meets the plane of cube centres
        _, infos = env.reset(seed=0, options={"joint_angles": joints, "cube_position": hit[:2]})
        info = infos["joint_0"]
        assert info["cube_pixels"]["hand"] > 100  # large: 0.2 m below the fingertips
        row, column = info["cube_centroid"]["hand"]
        height, width = size
        # the centroid of the visible faces, not the centre's projection: within 2 pixels of it
        assert abs(row - height / 2) < 2.0 and abs(column - width / 2) < 2.0
    env.close()


def test_image_up_is_minus_x_of_the_gripper():
    """A cube a little along -x of the flange (seen from the neutral pose) is in the upper half."""
    joints = tool_down_pose()
    eye, rotation = expected_pose(joints)
    up = -rotation[:, 1]
    view = rotation[:, 2]
    axis_hit = eye + view * (CUBE_CENTER_Z - eye[2]) / view[2]
    env = sawyer_switch_v0.parallel_env(cameras="hand", sim=SimConfig(hand_camera_mount="eye_in_hand"))
    _, infos = env.reset(seed=0, options={"joint_angles": joints, "cube_position": (axis_hit + 0.06 * up)[:2]})
    row, column = infos["joint_0"]["cube_centroid"]["hand"]
    assert row < 30 and abs(column - 40) < 3
    env.close()


def test_the_fingers_stay_out_of_the_view(world):
    """The eye sits 3.5 mm behind the fingertips, which lie 2.7 cm to its sides (82 degrees off the
    axis, outside the 37.5 degree half field of view): the gripper covers no pixel."""
    world.place_arm(np.array(NAMED_POSES["zero"]))  # the tool axis points out over the floor
    from marl_switch.sim.sawyer import SawyerArm

    seg_ids = world._sim.render(
        eye=world.camera_pose("hand").eye,
        forward=world.camera_pose("hand").rotation[:, 2],
        up=-world.camera_pose("hand").rotation[:, 1],
        vertical_fov_deg=75.0,
        near=0.002,
        far=10.0,
        width=160,
        height=160,
        light=world.config.light,
    )[1]
    robot = world._sim.body_id(SawyerArm.BODY)
    assert not np.any((seg_ids & ((1 << 24) - 1)) == robot)


def test_the_mount_needs_the_gripper_and_is_a_named_choice():
    with pytest.raises(ValueError, match=r"hand_camera_mount='eye_in_hand'.*needs the gripper"):
        SimConfig(gripper=False, end_effector="flange")
    assert SimConfig(gripper=False, end_effector="flange", hand_camera_mount="published").gripper is False
    with pytest.raises(ValueError, match="hand_camera_mount must be one of"):
        SimConfig(hand_camera_mount="on_the_head")  # type: ignore[arg-type]


def test_the_published_mount_is_todays_camera_and_v0_keeps_it():
    assert task_preset("v0").sim.hand_camera_mount == "published"
    assert task_preset("published_mount").sim.hand_camera_mount == "published"
    assert task_preset("default").sim.hand_camera_mount == "eye_in_hand"
    world = SawyerWorld(SimConfig(hand_camera_mount="published"))
    world.place_arm(np.array(NAMED_POSES["camera_down"]))
    position, rotation = world._sim.link_frame("sawyer", world._sim.link_index("sawyer", "right_hand_camera"))
    pose = world.camera_pose("hand")
    assert np.array_equal(pose.eye, position) and np.array_equal(pose.rotation, rotation)  # the URDF frame itself
    world.close()
    assert math.isclose(camera_specs("published")["hand"].horizontal_fov_deg, 62.99)
