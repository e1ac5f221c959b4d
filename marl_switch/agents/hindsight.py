"""Where the cube was, in hindsight, from the rewards and the tip's path alone (multilateration).

r_ext = d_(k-1) - d_k, d the tip-to-cube distance, so over a stretch of steps the rewards give
every distance relative to the first: d_k = d_0 - R_k, R_k the rewards summed up to step k.
The tip's positions p_k come from the joint angles by forward kinematics (the paper's section
3.1), which every deployment of the learner has. A cube on the table at c_k then has to satisfy

    |p_k - c_k| - |p_0 - c_0| = -R_k   for every k,

the problem of locating a transmitter from differences of arrival times. With the cube moving
slowly, c_k = c + k u (a constant velocity over the stretch, shrunk towards rest by a prior),
and this is a small non-linear least-squares problem in (c, u): four numbers, here solved by
Levenberg-Marquardt from a few starts over the workspace. An episode that ends in success
adds what success says: the tip within the success radius of the cube at the last step.

Nothing here reads the cube's position. The fit's residual (m) and the sensitivity of its
residuals to the cube's position say how far to trust it: a tip that barely moved leaves the distance along its line
of sight undetermined, and the fit says so.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class HindsightFit:
    """The fitted cube track of one stretch of steps, and how well it fits."""

    start: FloatArray
    """The cube centre (x, y) at the stretch's first step (m)."""
    velocity: FloatArray
    """Its motion per step (m), constant over the stretch."""
    residual: float
    """Root mean square of the distance-difference residuals (m): near 0 when the model fits."""
    sensitivity: float
    """The smallest singular value of the residuals' Jacobian in the cube's (x, y) at the fit: a
    start moved 1 cm the worst way changes the residuals by this many cm (root of the sum of
    squares). Near 0 when the tip's path leaves a direction of the cube undetermined; an error
    of e in the rewards then moves the fit by about e / sensitivity."""

    def positions(self, steps: int) -> FloatArray:
        """The fitted (x, y) at steps 0 .. ``steps`` - 1 of the stretch, (steps, 2)."""
        return self.start[None, :] + np.arange(steps)[:, None] * self.velocity[None, :]


def _residuals(
    theta: FloatArray, tips: FloatArray, returns: FloatArray, plane_z: float, prior: float, success: float | None
) -> tuple[FloatArray, FloatArray]:
    """Residuals and their Jacobians of n candidate tracks at once: theta (n, 4) -> (n, rows) and
    (n, rows, 4) (rows: steps 1..T, then the prior's two, then success's one)."""
    n = len(theta)
    steps = np.arange(len(tips))
    cube = np.empty((n, len(tips), 3))
    cube[:, :, 0] = theta[:, :1] + steps * theta[:, 2:3]
    cube[:, :, 1] = theta[:, 1:2] + steps * theta[:, 3:4]
    cube[:, :, 2] = plane_z
    offset = tips[None] - cube
    distance = np.linalg.norm(offset, axis=2)
    # d d_k / d(c, u): -(p_k - c_k)_xy / d_k, times 1 for c and k for u
    unit = -offset[:, :, :2] / np.maximum(distance, 1e-9)[:, :, None]
    grad = np.concatenate([unit, unit * steps[None, :, None]], axis=2)
    rows = [(distance[:, 1:] - distance[:, :1]) + returns[None, 1:]]
    jacobians = [grad[:, 1:] - grad[:, :1]]
    if prior > 0:  # the cube moves slowly: a velocity far from rest costs
        rows.append(prior * theta[:, 2:])
        jacobians.append(np.broadcast_to(np.hstack([np.zeros((2, 2)), prior * np.eye(2)]), (n, 2, 4)))
    if success is not None:  # the last step ended the episode: the tip was within the radius
        excess = distance[:, -1] - success
        rows.append(np.maximum(excess, 0.0)[:, None])
        jacobians.append(grad[:, -1:] * (excess > 0)[:, None, None])
    return np.concatenate(rows, axis=1), np.concatenate(jacobians, axis=1)


def fit_cube_track(
    tips: FloatArray,
    returns: FloatArray,
    *,
    plane_z: float,
    starts: FloatArray,
    velocity_prior: float = 1.0,
    success_radius: float | None = None,
    iterations: int = 40,
) -> HindsightFit:
    """The cube track that best explains ``returns`` along the tip path ``tips``.

    Levenberg-Marquardt from every start at once (the starts' iterations are independent; run
    side by side as arrays, they cost about what one start costs in Python's overhead), and the
    track of least cost wins.

    Args:
        tips: (T + 1, 3) tip positions at steps 0 .. T of the stretch (m).
        returns: (T + 1,) rewards summed from the stretch's start: R_0 = 0, R_k = r_1 + ... + r_k.
        plane_z: height of the cube's centre (it stays on the table).
        starts: (n, 2) starting guesses for the cube's (x, y), e.g. a grid over the workspace.
        velocity_prior: weight of the pull of the per-step velocity towards 0 (per metre per step).
        success_radius: the success radius when the stretch ended in success, else None.
    """
    tips = np.asarray(tips, dtype=np.float64)
    returns = np.asarray(returns, dtype=np.float64)
    if tips.ndim != 2 or tips.shape[1] != 3 or len(tips) < 3 or returns.shape != (len(tips),):
        raise ValueError(
            f"fit_cube_track needs tips (T + 1, 3) with T >= 2 and returns (T + 1,), got {tips.shape}, {returns.shape}"
        )
    guesses = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
    if len(guesses) == 0:
        raise ValueError("fit_cube_track needs at least one starting guess")
    theta = np.hstack([guesses, np.zeros_like(guesses)])
    damping = np.full(len(theta), 1e-3)
    residual, jacobian = _residuals(theta, tips, returns, plane_z, velocity_prior, success_radius)
    cost = np.sum(residual**2, axis=1)
    active = np.ones(len(theta), dtype=bool)
    for _ in range(iterations):
        if not active.any():
            break
        normal = np.einsum("nri,nrj->nij", jacobian, jacobian)
        diagonal = np.einsum("nii->ni", normal)
        damped = normal + (damping[:, None] * (diagonal + 1e-9))[:, :, None] * np.eye(4)
        step = np.linalg.solve(damped, -np.einsum("nri,nr->ni", jacobian, residual)[:, :, None])[:, :, 0]
        trial = theta + step
        trial_residual, trial_jacobian = _residuals(trial, tips, returns, plane_z, velocity_prior, success_radius)
        trial_cost = np.sum(trial_residual**2, axis=1)
        accepted = active & (trial_cost < cost)
        rejected = active & ~accepted
        # an accepted step's residuals and Jacobian are the next step's
        theta[accepted], residual[accepted], jacobian[accepted] = (
            trial[accepted],
            trial_residual[accepted],
            trial_jacobian[accepted],
        )
        cost[accepted] = trial_cost[accepted]
        damping[accepted] *= 0.3
        damping[rejected] *= 10.0
        active &= ~(accepted & (np.max(np.abs(step), axis=1) < 1e-7)) & ~(rejected & (damping > 1e8))
    best = theta[int(np.argmin(cost))]
    residual, jacobian = _residuals(best[None], tips, returns, plane_z, 0.0, None)
    singular = np.linalg.svd(jacobian[0, :, :2], compute_uv=False)
    return HindsightFit(
        start=best[:2].copy(),
        velocity=best[2:].copy(),
        residual=float(np.sqrt(np.mean(residual**2))),
        sensitivity=float(singular[-1]),
    )


def label_episode(
    tips: FloatArray,
    rewards: FloatArray,
    *,
    window: int,
    plane_z: float,
    starts: FloatArray,
    max_residual: float,
    success_radius: float | None = None,
    velocity_prior: float = 1.0,
    bounds: tuple[FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """Hindsight labels of one finished episode: the fitted cube (x, y) at each of its steps.

    The episode's points 0 .. T (tips ``(T + 1, 3)``, rewards ``(T,)``, reward k earned between
    points k - 1 and k) are cut into consecutive blocks of ``window`` points, the last block
    taking the remainder (a remainder of fewer than half a window, which would fit poorly, joins
    the block before it), and each block is fitted on its own (``fit_cube_track``): one fit per block
    rather than one per step keeps the cost a few fits per episode. A block whose fit leaves a
    root-mean-square residual above ``max_residual`` (m) is not trusted: its points get NaN, no
    label. ``success_radius``: the episode ended in success, which the last block's fit uses.
    ``bounds``: the (low, high) corners of the area the cube stays in (the task's workspace);
    a block whose track leaves it gets no label either. A tip path that moves along a line
    leaves a cube far away along it almost as consistent with the rewards as the right one,
    and such fits land metres off the table with a small residual.

    Returns (T + 1, 2), NaN where no label.
    """
    tips = np.asarray(tips, dtype=np.float64)
    rewards = np.asarray(rewards, dtype=np.float64)
    points = len(tips)
    if tips.ndim != 2 or tips.shape[1] != 3 or rewards.shape != (points - 1,):
        raise ValueError(f"label_episode needs tips (T + 1, 3) and rewards (T,), got {tips.shape}, {rewards.shape}")
    if not (isinstance(window, int) and window >= 3):
        raise ValueError(f"label_episode needs a window of at least 3 points, got {window!r}")
    labels = np.full((points, 2), np.nan)
    cuts = [*range(0, points, window), points]
    if len(cuts) > 2 and cuts[-1] - cuts[-2] < max(3, window // 2):
        del cuts[-2]
    for first, end in itertools.pairwise(cuts):
        if end - first < 3:  # a whole episode of fewer than 3 points: nothing to fit
            continue
        returns = np.concatenate([[0.0], np.cumsum(rewards[first : end - 1])])
        fit = fit_cube_track(
            tips[first:end],
            returns,
            plane_z=plane_z,
            starts=starts,
            velocity_prior=velocity_prior,
            success_radius=success_radius if end == points else None,
        )
        track = fit.positions(end - first)
        inside = bounds is None or bool(np.all((track >= bounds[0]) & (track <= bounds[1])))
        if fit.residual <= max_residual and inside:
            labels[first:end] = track
    return labels
