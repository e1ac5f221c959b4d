"""Cube start distribution and motion models: on the table, moving as configured."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.choices import choices_of
from marl_switch.sim.cube_motion import CubeMotion, CubeMotionConfig, MotionModel, Workspace, reflect, sample_start


def test_start_distribution_is_normal_with_three_sigma_at_the_edges():
    workspace = Workspace(center=(0.6, 0.05), half_extents=(0.25, 0.3))
    rng = np.random.default_rng(0)
    draws = np.array([sample_start(rng, workspace) for _ in range(20000)])
    assert np.all(draws >= workspace.low) and np.all(draws <= workspace.high)
    np.testing.assert_allclose(draws.mean(axis=0), workspace.center, atol=0.003)
    # A normal truncated at 3 sigma keeps 98.6 % of its standard deviation.
    np.testing.assert_allclose(draws.std(axis=0), np.array(workspace.half_extents) / 3 * 0.9865, rtol=0.03)


def test_reflect_mirrors_at_each_edge_and_flips_velocity():
    workspace = Workspace(center=(0.0, 0.0), half_extents=(1.0, 1.0))
    position, velocity = reflect(np.array([1.2, -1.5]), np.array([0.3, -0.4]), workspace)
    np.testing.assert_allclose(position, [0.8, -0.5])
    np.testing.assert_allclose(velocity, [-0.3, 0.4])
    inside, same = reflect(np.array([0.2, 0.1]), np.array([0.3, -0.4]), workspace)
    np.testing.assert_allclose(inside, [0.2, 0.1])
    np.testing.assert_allclose(same, [0.3, -0.4])


@pytest.mark.parametrize("model", choices_of(MotionModel))
def test_every_model_keeps_the_cube_on_the_workspace(model):
    config = CubeMotionConfig(model=model, max_speed=0.5)  # fast, so it hits the edges often
    workspace = Workspace()
    motion = CubeMotion(config, workspace)
    rng = np.random.default_rng(1)
    start = sample_start(rng, workspace)
    motion.reset(rng, start)
    path = np.array([motion.step(rng, 0.1) for _ in range(5000)])
    assert np.all(path >= workspace.low - 1e-12) and np.all(path <= workspace.high + 1e-12)
    steps = np.linalg.norm(np.diff(np.vstack([start, path]), axis=0), axis=1)
    if model == "static":
        assert np.all(steps == 0)
    else:
        assert steps.max() <= config.max_speed * 0.1 + 1e-12
        assert np.ptp(path[:, 0]) > 0.2 and np.ptp(path[:, 1]) > 0.2  # it really goes places


def test_bounce_keeps_constant_speed_and_random_walk_has_momentum():
    workspace = Workspace()
    rng = np.random.default_rng(2)
    bounce = CubeMotion(CubeMotionConfig(model="bounce", max_speed=0.05), workspace)
    bounce.reset(rng, np.array(workspace.center))
    for _ in range(300):
        bounce.step(rng, 0.1)
        assert np.hypot(*bounce.velocity) == pytest.approx(0.05)
    walk = CubeMotion(CubeMotionConfig(model="random_walk", momentum=0.9, kick=0.005, max_speed=1.0), workspace)
    walk.reset(rng, np.array(workspace.center))
    velocities = []
    for _ in range(3000):
        walk.step(rng, 0.01)
        velocities.append(walk.velocity.copy())
    v = np.array(velocities)[:, 0]
    lag_one = np.corrcoef(v[:-1], v[1:])[0, 1]
    assert lag_one == pytest.approx(0.9, abs=0.05)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"model": "teleport"}, "model must be one of"),
        ({"max_speed": -1.0}, "max_speed"),
        ({"momentum": 1.0}, "momentum"),
        ({"kick": float("nan")}, "kick"),
    ],
)
def test_bad_motion_config_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CubeMotionConfig(**kwargs)


def test_bad_workspace_is_refused():
    with pytest.raises(ValueError, match="half_extents must be positive"):
        Workspace(half_extents=(0.0, 0.1))
