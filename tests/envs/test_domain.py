"""Domain options: each changes what it claims, and only that, deterministically."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from marl_switch.envs.config import SHIFTED_COLORS, make_config, shifted_domain
from marl_switch.envs.domain import DomainConfig, gaussian_blur
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.cameras import CameraOffset, CameraPose
from marl_switch.sim.types import Light
from marl_switch.sim.world import SimConfig

HEAD_ONLY = {"cameras": "head"}
KEEP = 1


def first_image(env: SawyerSwitchEnv, seed: int = 0, **options: Any) -> tuple[np.ndarray, dict[str, Any]]:
    observations, infos = env.reset(seed=seed, options=options or None)
    return observations["joint_0"]["image"][..., 0].astype(np.float64), infos["joint_0"]


def test_gaussian_blur_keeps_mass_and_flattens_an_impulse():
    image = np.zeros((21, 21), np.uint8)
    image[10, 10] = 255
    blurred = gaussian_blur(image, 1.0)
    assert blurred[10, 10] < 255 and blurred[10, 11] > 0
    assert abs(int(blurred.astype(int).sum()) - 255) <= 15  # rounding only
    flat = np.full((9, 9), 77, np.uint8)
    assert np.array_equal(gaussian_blur(flat, 2.0), flat)


def test_image_blur_smooths_the_observation(make_env):
    sharp, _ = first_image(make_env(**HEAD_ONLY))
    soft, _ = first_image(make_env(**HEAD_ONLY, domain=DomainConfig(image_blur=1.5)))
    energy = [(np.diff(image, axis=1) ** 2).mean() for image in (sharp, soft)]  # edge energy falls under blur
    assert energy[1] < 0.7 * energy[0]


def test_image_noise_has_the_configured_spread_and_leaves_the_rest(make_env):
    clean_env = make_env(**HEAD_ONLY)
    noisy_env = make_env(**HEAD_ONLY, domain=DomainConfig(image_noise=8.0))
    clean, clean_info = first_image(clean_env)
    noisy, noisy_info = first_image(noisy_env)
    difference = (noisy - clean)[(clean > 30) & (clean < 225)]  # away from clipping
    assert difference.std() == pytest.approx(8.0, rel=0.15)
    assert abs(difference.mean()) < 1.0
    assert np.array_equal(clean_info["end_effector"], noisy_info["end_effector"])
    again, _ = first_image(make_env(**HEAD_ONLY, domain=DomainConfig(image_noise=8.0)))
    assert np.array_equal(again, noisy)  # seeded


def test_camera_offset_geometry():
    pose = CameraPose(eye=np.zeros(3), rotation=np.eye(3))
    moved = CameraOffset(translation=(0.01, 0.0, 0.02), rotation_deg=(0.0, 0.0, 30.0)).apply(pose)
    np.testing.assert_allclose(moved.eye, [0.01, 0.0, 0.02])
    half = np.sqrt(3) / 2
    # image right turns about the view axis, which stays put
    np.testing.assert_allclose(moved.rotation[:, 0], [half, 0.5, 0], atol=1e-12)
    np.testing.assert_allclose(moved.rotation[:, 2], [0, 0, 1], atol=1e-12)
    with pytest.raises(ValueError, match="rotation_deg must be 3 values within 30 deg"):
        CameraOffset(rotation_deg=(45.0, 0.0, 0.0))


def test_camera_offset_changes_the_view_but_not_the_kinematics(make_env):
    offset = SimConfig(head_camera_offset=CameraOffset(rotation_deg=(3.0, 0.0, 0.0)))
    straight, straight_info = first_image(make_env(**HEAD_ONLY))
    tilted, tilted_info = first_image(make_env(**HEAD_ONLY, sim=offset))
    assert np.abs(tilted - straight).mean() > 1.0
    assert np.array_equal(straight_info["end_effector"], tilted_info["end_effector"])


def test_light_and_colours_change_the_picture(make_env):
    base, _ = first_image(make_env(**HEAD_ONLY))
    dim, _ = first_image(make_env(**HEAD_ONLY, sim=SimConfig(light=Light(ambient=0.3, diffuse=0.3))))
    assert dim.mean() < base.mean() - 10
    env = make_env(cameras="hand", sim=SimConfig(colors=SHIFTED_COLORS, hand_camera_mount="published"))
    image, info = first_image(env, cube_position=(0.45, 0.1))  # the cube below the published wrist camera
    assert info["cube_pixels"]["hand"] > 50
    assert image.min() < 60 < np.median(image)  # a black cube on a lighter table


def test_actuation_delay_postpones_every_command(make_env):
    env = make_env(domain=DomainConfig(actuation_delay=1), sim=SimConfig(control="kinematic"))
    observations, _ = env.reset(seed=0)
    start = observations["joint_0"]["joints"].copy()
    observations, *_ = env.step(dict.fromkeys(env.agents, 2))
    np.testing.assert_allclose(observations["joint_0"]["joints"], start, atol=1e-6)  # not yet
    observations, *_ = env.step(dict.fromkeys(env.agents, KEEP))
    np.testing.assert_allclose(observations["joint_0"]["joints"] - start, 0.05, atol=1e-6)  # now, one step late


def test_actuation_noise_perturbs_increments_with_its_spread(make_env):
    sigma = 0.01
    env = make_env(domain=DomainConfig(actuation_noise=sigma), sim=SimConfig(control="kinematic"))
    errors = []
    for seed in range(6):
        observations, _ = env.reset(seed=seed)
        previous = observations["joint_0"]["joints"].astype(np.float64)
        for _ in range(10):
            observations, *_ = env.step(dict.fromkeys(env.agents, KEEP))
            current = observations["joint_0"]["joints"].astype(np.float64)
            errors.append(current - previous)
            previous = current
    assert np.std(errors) == pytest.approx(sigma, rel=0.15)


def test_shifted_domain_changes_each_part_and_stays_deterministic(make_env):
    base = make_config()
    shifted = shifted_domain(base)
    for field in ("domain", "cube"):
        assert getattr(shifted, field) != getattr(base, field)
    for field in ("light", "colors", "head_camera_offset", "hand_camera_offset"):
        assert getattr(shifted.sim, field) != getattr(base.sim, field)
    assert dataclasses.replace(shifted, domain=base.domain, cube=base.cube, sim=base.sim) == base  # nothing else
    a, b = make_env(config=shifted), make_env(config=shifted)
    trace_a = [a.reset(seed=4)] + [a.step(dict.fromkeys(a.agents, 2)) for _ in range(3)]
    trace_b = [b.reset(seed=4)] + [b.step(dict.fromkeys(b.agents, 2)) for _ in range(3)]
    assert data_equivalence(trace_a, trace_b)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"image_blur": -1.0}, "image_blur must be in"),
        ({"image_noise": 100.0}, "image_noise must be in"),
        ({"actuation_noise": 0.5}, "actuation_noise must be in"),
        ({"actuation_delay": 1.5}, "actuation_delay must be an integer"),
    ],
)
def test_bad_domain_values_are_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        DomainConfig(**fields)
