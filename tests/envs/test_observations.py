"""Observation layouts: shapes from the config, shared images, ids, stacking, both cameras."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER
from marl_switch.sim.world import SimConfig


def test_default_dict_observation(make_env):
    env = make_env()
    observations, _ = env.reset(seed=0)
    space = env.observation_space("joint_0")
    assert set(space.spaces) == {"image", "joints", "camera", "agent_id"}
    assert space["image"].shape == (80, 80, 1) and space["image"].dtype == np.uint8
    np.testing.assert_allclose(space["joints"].low, env._world.joint_lower.astype(np.float32))
    ids = np.array([observations[agent]["agent_id"] for agent in env.agents])
    np.testing.assert_array_equal(ids, np.eye(8, dtype=np.float32))
    images = [observations[agent]["image"] for agent in env.agents]
    assert all(image is images[0] for image in images)  # one shared array, not eight copies
    with pytest.raises(ValueError, match="read-only"):
        images[0][0, 0, 0] = 1


def test_observation_space_is_the_same_object_each_call(make_env):
    env = make_env()
    assert env.observation_space("switcher") is env.observation_space("switcher")
    assert env.action_space("joint_2") is env.action_space("joint_2")


def test_agent_id_can_be_turned_off(make_env):
    env = make_env(agent_id=False)
    observations, _ = env.reset(seed=0)
    assert "agent_id" not in observations["joint_0"]


def test_flat_layout_concatenates_image_joints_camera_and_id(make_env):
    env = make_env(obs_layout="flat", float_images=True)
    observations, _ = env.reset(seed=0)
    dict_env = make_env()
    reference, _ = dict_env.reset(seed=0)
    flat = observations["joint_3"]
    assert flat.shape == (80 * 80 + 7 + 1 + 8,) == env.observation_space("joint_3").shape
    np.testing.assert_allclose(flat[: 80 * 80], reference["joint_3"]["image"].ravel() / 255.0, atol=1e-6)
    np.testing.assert_allclose(flat[6400:6407], reference["joint_3"]["joints"])
    assert flat[6407] == reference["joint_3"]["camera"]
    np.testing.assert_array_equal(flat[6408:], np.eye(8)[3])
    assert not np.array_equal(observations["joint_3"], observations["joint_4"])


def test_image_layout_channels_first_and_float(make_env):
    env = make_env(obs_layout="image", channels_first=True, float_images=True, image_size=(48, 64))
    observations, _ = env.reset(seed=0)
    image = observations["joint_0"]
    assert image.shape == (1, 48, 64) and image.dtype == np.float32
    assert image.min() >= 0.0 and image.max() <= 1.0 and image.max() > image.min()


def test_frame_stack_keeps_the_last_frames_in_order(make_env):
    env = make_env(frame_stack=3)
    observations, _ = env.reset(seed=0)
    stacked = observations["joint_0"]["image"]
    assert stacked.shape == (80, 80, 3)
    assert np.array_equal(stacked[..., 0], stacked[..., 2])  # reset fills every slot
    previous = stacked[..., 2].copy()
    observations, _, _, _, _ = env.step({**dict.fromkeys(JOINT_AGENTS, 1), SWITCHER: 2})
    stacked = observations["joint_0"]["image"]
    assert np.array_equal(stacked[..., 1], previous)  # the old newest frame moved one slot back
    assert not np.array_equal(stacked[..., 2], previous)  # the newest is the hand camera now


def test_both_mode_has_the_head_and_hand_images_as_channels(make_env):
    both = make_env(cameras="both")
    head = make_env(cameras="head")
    hand = make_env(cameras="hand")
    image = both.reset(seed=9)[0]["joint_0"]["image"]
    assert image.shape == (80, 80, 2)
    assert "camera" not in both.observation_space("joint_0").spaces
    np.testing.assert_array_equal(image[..., 0], head.reset(seed=9)[0]["joint_0"]["image"][..., 0])
    np.testing.assert_array_equal(image[..., 1], hand.reset(seed=9)[0]["joint_0"]["image"][..., 0])


def test_images_show_the_scene_not_a_blank(make_env):
    env = make_env(cameras="hand", sim=SimConfig(hand_camera_mount="published"))
    observations, infos = env.reset(seed=0, options={"cube_position": (0.45, 0.1)})
    image = observations["joint_0"]["image"][..., 0]
    assert infos["joint_0"]["cube_pixels"]["hand"] > 25  # the full 63 x 43 deg view in 80 x 80 pixels
    assert int(image.max()) - int(image.min()) > 30 and image.std() > 2  # table and cube differ in brightness
