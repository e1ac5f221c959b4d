"""The URDF against the facts sheet: FK table, an independent numpy chain, limits, cameras."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marl_switch.sim.bullet import BulletSim
from marl_switch.sim.sawyer import (
    ARM_JOINT_LIMITS,
    ARM_JOINTS,
    ARM_VELOCITY_LIMITS,
    NAMED_POSES,
    SawyerArm,
)

# Facts sheet section 7: right_hand position in base (m) and quaternion xyzw.
FK_TABLE = {
    "zero": ((1.0155, 0.1603, 0.3170), (0.5417, -0.4545, 0.5417, -0.4545)),
    "neutral": ((0.4496, 0.1603, 0.2158), (0.7071, 0.7071, 0.0003, 0.0003)),
    "shipping": ((0.2189, 0.1603, 0.4759), (0.0003, 0.0003, 0.7071, 0.7071)),
}

# Facts sheet section 2: (xyz, rpy) of right_j0..right_j6, then the fixed right_hand joint.
HALF_PI = 1.57079632679
CHAIN = [
    ((0, 0, 0.08), (0, 0, 0)),
    ((0.081, 0.05, 0.237), (-HALF_PI, HALF_PI, 0)),
    ((0, -0.14, 0.1425), (HALF_PI, 0, 0)),
    ((0, -0.042, 0.26), (-HALF_PI, 0, 0)),
    ((0, -0.125, -0.1265), (HALF_PI, 0, 0)),
    ((0, 0.031, 0.275), (-HALF_PI, 0, 0)),
    ((0, -0.11, 0.1053), (-HALF_PI, -0.17453, 3.1416)),
]
RIGHT_HAND = ((0, 0, 0.0245), (0, 0, 1.570796))
HEAD_PAN = ((0, 0, 0.2965), (0, 0, 0))
HEAD_CAMERA = ((0.0228027, 0, 0.216572), (-2.1293, 0, -HALF_PI))
HAND_CAMERA = ((0.039552, -0.033, 0.0695), (0, HALF_PI, 0))


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return np.asarray(rz @ ry @ rx)


def transform(xyz, rpy, angle: float = 0.0) -> np.ndarray:
    """Joint origin transform followed by a rotation about the child's z axis."""
    t = np.eye(4)
    t[:3, :3] = rpy_matrix(*rpy) @ rpy_matrix(0, 0, angle)
    t[:3, 3] = xyz
    return t


def numpy_fk(angles) -> dict[str, np.ndarray]:
    """4x4 frames of right_l5, right_hand, head_camera, right_hand_camera, by hand."""
    frame = np.eye(4)
    frames = {}
    for index, ((xyz, rpy), angle) in enumerate(zip(CHAIN, angles, strict=True)):
        frame = frame @ transform(xyz, rpy, angle)
        if index == 0:
            frames["right_l0"] = frame
        if index == 5:
            frames["right_l5"] = frame
    frames["right_hand"] = frame @ transform(*RIGHT_HAND)
    frames["head_camera"] = frames["right_l0"] @ transform(*HEAD_PAN) @ transform(*HEAD_CAMERA)
    frames["right_hand_camera"] = frames["right_l5"] @ transform(*HAND_CAMERA)
    return frames


@pytest.fixture(scope="module")
def arm():
    sim = BulletSim(timestep=1 / 240)
    yield SawyerArm(sim, position_gain=0.3, head_pan=0.0), sim
    sim.close()


def quat_angle(q1, q2) -> float:
    """Rotation angle between two orientations (the table's quaternions are rounded, so normalise)."""
    q1, q2 = q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2)
    return 2 * math.acos(min(1.0, abs(float(np.dot(q1, q2)))))


@pytest.mark.parametrize("pose", sorted(FK_TABLE))
def test_forward_kinematics_matches_facts_table(arm, pose):
    robot, sim = arm
    robot.reset(np.array(NAMED_POSES[pose]))
    position = robot.end_effector_position()
    expected_position, expected_quat = FK_TABLE[pose]
    assert np.max(np.abs(position - expected_position)) < 1e-3
    state = sim.client.getLinkState(sim.body_id(SawyerArm.BODY), sim.link_index(SawyerArm.BODY, "right_hand"))
    assert quat_angle(np.array(state[5]), np.array(expected_quat)) < 1e-3


def test_forward_kinematics_matches_numpy_chain_at_random_poses(arm):
    robot, _ = arm
    rng = np.random.default_rng(7)
    limits = np.array(ARM_JOINT_LIMITS)
    for _ in range(25):
        angles = rng.uniform(limits[:, 0], limits[:, 1])
        robot.reset(angles)
        expected = numpy_fk(angles)
        for link in ("right_hand", "head_camera", "right_hand_camera"):
            position, rotation = robot.link_frame(link)
            np.testing.assert_allclose(position, expected[link][:3, 3], atol=1e-6)
            np.testing.assert_allclose(rotation, expected[link][:3, :3], atol=1e-6)


def test_joint_limits_in_urdf_match_facts(arm):
    robot, _ = arm
    assert tuple(joint.name for joint in robot.joints) == ARM_JOINTS
    for joint, (low, high), velocity, effort in zip(
        robot.joints, ARM_JOINT_LIMITS, ARM_VELOCITY_LIMITS, (80, 80, 40, 40, 9, 9, 9), strict=True
    ):
        assert (joint.lower, joint.upper) == (low, high)
        assert joint.max_velocity == velocity
        assert joint.max_force == effort


def test_masses_match_facts(arm):
    _, sim = arm
    body = sim.body_id(SawyerArm.BODY)
    masses = {
        "right_arm_base_link": 2.0687,
        "right_l0": 5.3213,
        "head": 1.5795,
        "right_l1": 4.505,
        "right_l2": 1.745,
        "right_l3": 2.5097,
        "right_l4": 1.1136,
        "right_l5": 1.5625,
        "right_l6": 0.3292,
    }
    for link, mass in masses.items():
        assert sim.client.getDynamicsInfo(body, sim.link_index(SawyerArm.BODY, link))[0] == pytest.approx(mass)
    assert sum(masses.values()) == pytest.approx(20.73, abs=0.01)  # facts sheet: the arm adds up to 20.73 kg


def test_camera_poses_at_neutral_match_facts(arm):
    robot, _ = arm
    robot.reset(np.array(NAMED_POSES["neutral"]))
    head_eye, head_rotation = robot.link_frame("head_camera")
    np.testing.assert_allclose(head_eye, (0.0228, 0, 0.5931), atol=1e-4)
    np.testing.assert_allclose(head_rotation[:, 2], (0.848, 0, -0.530), atol=1e-3)  # 32 deg below horizontal
    hand_eye, hand_rotation = robot.link_frame("right_hand_camera")
    np.testing.assert_allclose(hand_eye, (0.410, 0.1245, 0.3172), atol=1e-3)
    np.testing.assert_allclose(hand_rotation[:, 2], (-1, 0, -0.0008), atol=1e-3)  # 90 deg to the flange


def test_hand_camera_looks_straight_down_at_zero_and_start_poses(arm):
    robot, _ = arm
    for pose in ("zero", "camera_down"):
        robot.reset(np.array(NAMED_POSES[pose]))
        _, rotation = robot.link_frame("right_hand_camera")
        np.testing.assert_allclose(rotation[:, 2], (0, 0, -1), atol=1e-3)
