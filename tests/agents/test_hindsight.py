"""Hindsight multilateration against tracks whose truth is known: the rewards are computed here
from distances to a cube of our choosing, and the fit must give that cube back."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.agents.hindsight import fit_cube_track, label_episode

PLANE_Z = -0.13
GRID = np.array([[x, y] for x in (0.45, 0.75, 1.05) for y in (-0.3, 0.0, 0.3)])


def track(rng: np.random.Generator, steps: int, cube: np.ndarray, velocity: np.ndarray, spread: float = 0.04):
    """A wandering tip path above the table and the rewards a cube moving by ``velocity`` gives it."""
    tips = np.array([0.5, 0.0, 0.15]) + np.cumsum(rng.normal(0.0, spread, (steps + 1, 3)), axis=0)
    cubes = np.column_stack(
        [cube[0] + np.arange(steps + 1) * velocity[0], cube[1] + np.arange(steps + 1) * velocity[1]]
    )
    distance = np.linalg.norm(tips - np.column_stack([cubes, np.full(steps + 1, PLANE_Z)]), axis=1)
    rewards = distance[:-1] - distance[1:]
    returns = np.concatenate([[0.0], np.cumsum(rewards)])
    return tips, returns, cubes


@pytest.mark.parametrize("seed", range(4))
def test_a_still_cube_is_found_from_rewards_and_tip_path_alone(seed):
    rng = np.random.default_rng(seed)
    cube = rng.uniform([0.5, -0.25], [0.95, 0.25])
    tips, returns, _ = track(rng, 30, cube, np.zeros(2))
    fit = fit_cube_track(tips, returns, plane_z=PLANE_Z, starts=GRID)
    np.testing.assert_allclose(fit.start, cube, atol=1e-4)
    assert fit.residual < 1e-6 and fit.sensitivity > 0.05


def test_a_moving_cube_is_tracked_with_its_velocity():
    rng = np.random.default_rng(7)
    cube, velocity = np.array([0.7, 0.1]), np.array([0.004, -0.003])  # 4 and 3 mm per step
    tips, returns, cubes = track(rng, 40, cube, velocity)
    fit = fit_cube_track(tips, returns, plane_z=PLANE_Z, starts=GRID, velocity_prior=0.01)
    np.testing.assert_allclose(fit.positions(41), cubes, atol=2e-3)
    np.testing.assert_allclose(fit.velocity, velocity, atol=2e-4)


def test_a_tip_that_barely_moves_says_the_fit_is_undetermined():
    rng = np.random.default_rng(3)
    tips, returns, _ = track(rng, 20, np.array([0.8, 0.0]), np.zeros(2), spread=1e-5)
    fit = fit_cube_track(tips, returns, plane_z=PLANE_Z, starts=GRID)
    assert fit.sensitivity < 1e-3  # a 1 cm error in the cube moves the residuals by < 0.01 mm


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match=r"tips \(T \+ 1, 3\) with T >= 2"):
        fit_cube_track(np.zeros((2, 3)), np.zeros(2), plane_z=0.0, starts=GRID)


def changing_track(rng: np.random.Generator, points: int, turn: int):
    """Tips and rewards of a cube that moves at one velocity until point ``turn`` and another after."""
    velocities = np.where(np.arange(points - 1)[:, None] < turn, [0.004, 0.0], [-0.003, 0.004])
    start = np.array([0.7, 0.0])
    cubes = np.vstack([start, start + np.cumsum(velocities, axis=0)])
    tips = np.array([0.5, 0.0, 0.15]) + np.cumsum(rng.normal(0.0, 0.04, (points, 3)), axis=0)
    distance = np.linalg.norm(tips - np.column_stack([cubes, np.full(points, PLANE_Z)]), axis=1)
    return tips, distance[:-1] - distance[1:], cubes


def test_episode_labels_come_from_one_fit_per_block_of_window_points():
    """The cube turns at point 10, the block boundary: each block's constant-velocity fit gives its
    points back (a fit over the whole episode, or blocks cut elsewhere, cannot). The 4-point
    remainder (points 20-23), under half a window, joins the block before it."""
    tips, rewards, cubes = changing_track(np.random.default_rng(5), 24, turn=10)
    labels = label_episode(
        tips, rewards, window=10, plane_z=PLANE_Z, starts=GRID, max_residual=0.01, velocity_prior=0.01
    )
    assert labels.shape == (24, 2)
    np.testing.assert_allclose(labels, cubes, atol=1e-3)
    whole = label_episode(tips, rewards, window=24, plane_z=PLANE_Z, starts=GRID, max_residual=1.0, velocity_prior=0.01)
    assert np.max(np.linalg.norm(whole - cubes, axis=1)) > 5e-3


def test_a_block_the_model_does_not_explain_gets_no_label():
    """The cube turns inside the second block (at point 15): that block's residual exceeds a tight
    threshold and its points are NaN, while the first block keeps its labels."""
    tips, rewards, cubes = changing_track(np.random.default_rng(6), 20, turn=15)
    labels = label_episode(
        tips, rewards, window=10, plane_z=PLANE_Z, starts=GRID, max_residual=1e-4, velocity_prior=0.01
    )
    np.testing.assert_allclose(labels[:10], cubes[:10], atol=1e-3)
    assert np.isnan(labels[10:]).all()


def test_an_episode_ending_in_success_puts_the_cube_within_the_radius_of_the_last_tip():
    """Two points and one reward say little; success says the last tip was within the radius.
    With the success row, the label of the last point is within the radius of the last tip."""
    tips = np.array([[0.5, 0.0, 0.1], [0.6, 0.05, 0.0], [0.7, 0.02, -0.1]])
    cube = np.array([0.72, 0.0])
    distance = np.linalg.norm(tips - [*cube, PLANE_Z], axis=1)
    labels = label_episode(
        tips,
        distance[:-1] - distance[1:],
        window=10,
        plane_z=PLANE_Z,
        starts=GRID,
        max_residual=0.01,
        success_radius=0.05,
    )
    assert np.linalg.norm([*labels[-1], PLANE_Z] - tips[-1]) <= 0.05 + 1e-6


def test_bad_episode_shapes_and_windows_are_refused():
    with pytest.raises(ValueError, match=r"tips \(T \+ 1, 3\) and rewards \(T,\)"):
        label_episode(np.zeros((5, 3)), np.zeros(5), window=10, plane_z=0.0, starts=GRID, max_residual=0.01)
    with pytest.raises(ValueError, match="window of at least 3 points, got 2"):
        label_episode(np.zeros((5, 3)), np.zeros(4), window=2, plane_z=0.0, starts=GRID, max_residual=0.01)


def test_a_block_whose_track_leaves_the_workspace_gets_no_label():
    """The cube's area is known to the task: a fit outside it is wrong whatever its residual. With
    bounds that cut the second block's track (y beyond 0.02), that block is NaN, the first kept."""
    tips, rewards, cubes = changing_track(np.random.default_rng(5), 20, turn=10)
    bounds = (np.array([0.0, -1.0]), np.array([2.0, 0.02]))
    labels = label_episode(
        tips, rewards, window=10, plane_z=PLANE_Z, starts=GRID, max_residual=0.01, velocity_prior=0.01, bounds=bounds
    )
    assert cubes[:10, 1].max() < 0.02 < cubes[10:, 1].max()
    np.testing.assert_allclose(labels[:10], cubes[:10], atol=1e-3)
    assert np.isnan(labels[10:]).all()
