"""Renders never hang: thousands of adversarial camera poses render under a time bound, and a
render that would loop for ever (TinyRenderer, a face in the eye plane) is reported, not waited for.

The poses are rendered in an env worker (``train.env_worker``), whose parent stops a render that
runs past ``render_timeout_s`` and raises ``RenderTimeoutError`` naming the camera and its pose.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.cameras import EYE_IN_HAND_SETBACK, CameraOffset, HandCameraMount
from marl_switch.sim.scene import TABLE_TOP_Z
from marl_switch.sim.world import SawyerWorld, SimConfig
from marl_switch.train.env_worker import EnvWorker, RenderTimeoutError

# The pose of issue 25: with the wrist camera's eye in the plane of the fingertips' end faces,
# TinyRenderer never returned from this render; 2 cm forward or 1.5 cm back it took 3 ms.
ISSUE_25_JOINTS = [
    -0.28709244471546774,
    -0.8099209909472893,
    -0.2745775248303164,
    2.60263821437727,
    0.12152240660500038,
    -0.7214270792789514,
    3.2601483551183583,
]
ISSUE_25_CUBE = [0.5503726887452803, 0.338757642727345]
CONFIGS_PER_KIND = 500
"""Random, gripper-at-the-table and cube-at-the-lens poses each: 1500 poses, 3000 renders per mount."""
BOUND_S = 20.0
"""Per render; a render takes milliseconds, so only an endless one comes near this."""


def config_for(mount: HandCameraMount, **sim: Any) -> SawyerSwitchConfig:
    return SawyerSwitchConfig(render_all_cameras=True, sim=SimConfig(hand_camera_mount=mount, **sim))


def adversarial_starts(config: SawyerSwitchConfig, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Reset options: joints across their limits; the gripper tip at (or in) the table; the cube
    under the wrist camera's eye, at the lens, with the gripper down at the table."""
    world = SawyerWorld(config.sim)  # kinematics only: where the tip and the camera are
    low, high = world.joint_lower, world.joint_upper
    workspace = config.workspace
    starts: list[dict[str, Any]] = []
    kinds = {"random": 0, "table": 0, "lens": 0}
    try:
        while min(kinds.values()) < CONFIGS_PER_KIND:
            joints = rng.uniform(low, high)
            world.place_arm(joints)
            cube = rng.uniform(workspace.low, workspace.high)
            if kinds["random"] < CONFIGS_PER_KIND:
                kinds["random"] += 1
                starts.append({"joint_angles": joints, "cube_position": cube})
                continue
            tip = world.end_effector_position()
            if abs(tip[2] - TABLE_TOP_Z) > 0.06:
                continue
            if kinds["table"] < CONFIGS_PER_KIND:
                kinds["table"] += 1
                starts.append({"joint_angles": joints, "cube_position": cube})
                continue
            eye = world.camera_pose("hand").eye[:2]
            if workspace.contains(eye):
                kinds["lens"] += 1
                starts.append({"joint_angles": joints, "cube_position": eye + rng.normal(0.0, 0.01, size=2)})
    finally:
        world.close()
    return [
        {**start, "cube_position": np.clip(start["cube_position"], workspace.low, workspace.high)} for start in starts
    ]


@pytest.mark.parametrize("mount", ["eye_in_hand", "published"])
def test_thousands_of_adversarial_poses_render_in_time(mount):
    config = config_for(mount)
    starts = [
        {"joint_angles": ISSUE_25_JOINTS, "cube_position": ISSUE_25_CUBE},
        *adversarial_starts(config, np.random.default_rng(25)),
    ]
    worker = EnvWorker(config, render_timeout_s=BOUND_S)
    try:
        pixels = []
        for index, options in enumerate(starts):
            _, info = worker.reset(seed=index, options=options)
            assert info["cube_rendered"] == {"head": True, "hand": True}
            pixels.append(info["cube_pixels"]["hand"])
    finally:
        worker.close()
    assert len(starts) == 1 + 3 * CONFIGS_PER_KIND
    assert sum(count > 0 for count in pixels) > 50  # the wrist camera did see the cube, often at the lens


def test_issue_25s_pose_renders_with_the_shipped_mount_in_process():
    from marl_switch.envs import sawyer_switch_v0

    env = sawyer_switch_v0.parallel_env(config_for("eye_in_hand"))
    _, infos = env.reset(seed=0, options={"joint_angles": ISSUE_25_JOINTS, "cube_position": ISSUE_25_CUBE})
    assert infos["joint_0"]["cube_rendered"]["hand"]
    env.close()


def test_a_render_that_never_returns_is_reported_with_the_camera_and_pose():
    """The eye moved forward into the fingertips' plane: issue 25's endless render, bounded."""
    degenerate = config_for("eye_in_hand", hand_camera_offset=CameraOffset(translation=(0, 0, EYE_IN_HAND_SETBACK)))
    worker = EnvWorker(degenerate, render_timeout_s=2.0)
    with pytest.raises(RenderTimeoutError) as raised:
        worker.reset(seed=0, options={"joint_angles": ISSUE_25_JOINTS, "cube_position": ISSUE_25_CUBE})
    message = str(raised.value)
    assert "did not return within 2 s" in message
    assert "the hand camera (eye_in_hand mount) at eye [" in message
    assert f"joint angles [{ISSUE_25_JOINTS[0]:.6f}"[:22] in message
    assert not worker._process.is_alive()  # the stuck child was stopped
    worker.close()  # and closing again is harmless
