"""Hindsight multilateration against tracks whose truth is known: the rewards are computed here
from distances to a cube of our choosing, and the fit must give that cube back."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.agents.hindsight import fit_cube_track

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
