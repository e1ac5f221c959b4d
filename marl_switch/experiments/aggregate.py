"""The field's aggregate reporting, from ``rliable`` (Agarwal et al. 2021), seeded.

- the interquartile mean over seeds with a stratified-bootstrap 95 % interval;
- the probability of improvement P(X > Y) of one arm over another, with its bootstrap interval;
- performance profiles: the share of seeds whose score exceeds each threshold tau, with bands.

rliable is used as it is, not rewritten. Its bootstrap (``StratifiedBootstrap.update_indices``)
draws from NumPy's *global* generator whatever ``random_state`` it is given, so every call here
seeds that generator with the protocol's ``bootstrap_seed`` and restores the caller's state after:
a page regenerates byte for byte, and nothing else a process draws is disturbed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

TAUS = 101
"""Thresholds a performance profile is evaluated at, evenly over the range of the scores shown."""


@dataclass(frozen=True, kw_only=True)
class Estimate:
    """A point estimate and its stratified-bootstrap 95 % interval."""

    point: float
    low: float
    high: float

    def text(self, spec: str) -> str:
        return f"{self.point:{spec}} [{self.low:{spec}}, {self.high:{spec}}]"


@contextmanager
def seeded(seed: int) -> Iterator[None]:
    """NumPy's global generator seeded for the block, the caller's state restored after."""
    state = np.random.get_state()  # noqa: NPY002 (rliable draws from the legacy global generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _interval(
    scores: np.ndarray | list[np.ndarray], function: Callable[..., np.ndarray], reps: int, seed: int
) -> Estimate:
    from rliable import library  # on first use: only the pages need rliable

    with seeded(seed):
        points, intervals = library.get_interval_estimates({"x": scores}, function, reps=reps)
    return Estimate(point=float(points["x"][0]), low=float(intervals["x"][0][0]), high=float(intervals["x"][1][0]))


def _column(values: Sequence[float]) -> np.ndarray:
    """rliable's layout: runs x tasks (here one task)."""
    return np.asarray(values, dtype=np.float64).reshape(-1, 1)


def iqm(values: Sequence[float], *, reps: int, seed: int) -> Estimate:
    """The interquartile mean over seeds (rliable's ``aggregate_iqm``: the mean of the middle 50 %,
    a plain mean below four seeds) with its stratified-bootstrap 95 % interval."""
    return _iqm(tuple(float(v) for v in values), reps, seed)


def probability_of_improvement(first: Sequence[float], second: Sequence[float], *, reps: int, seed: int) -> Estimate:
    """P(X > Y) for a seed X of ``first`` and a seed Y of ``second`` (ties count half: rliable's
    Mann-Whitney form), with its stratified-bootstrap 95 % interval (each arm resampled on its own)."""
    return _improvement(tuple(float(v) for v in first), tuple(float(v) for v in second), reps, seed)


# The bootstrap costs about a second per estimate (rliable calls SciPy once per resample), and a study
# page shows the same arms as its task pages: each estimate is computed once per process.
@lru_cache(maxsize=1024)
def _iqm(values: tuple[float, ...], reps: int, seed: int) -> Estimate:
    from rliable import metrics

    return _interval(_column(values), lambda x: np.array([metrics.aggregate_iqm(x)]), reps, seed)


@lru_cache(maxsize=1024)
def _improvement(first: tuple[float, ...], second: tuple[float, ...], reps: int, seed: int) -> Estimate:
    from rliable import metrics

    return _interval(
        [_column(first), _column(second)],
        lambda x, y: np.array([metrics.probability_of_improvement(x, y)]),
        reps,
        seed,
    )


def thresholds(scores: Mapping[str, Sequence[float]]) -> np.ndarray:
    """TAUS thresholds from just below the lowest score to just above the highest."""
    values = np.concatenate([np.asarray(v, dtype=np.float64) for v in scores.values()])
    low, high = float(values.min()), float(values.max())
    pad = 0.05 * (high - low or 1.0)
    return np.linspace(low - pad, high + pad, TAUS)


def performance_profiles(
    scores: Mapping[str, Sequence[float]], taus: np.ndarray, *, reps: int, seed: int
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per arm, the share of its seeds scoring above each tau, and its 95 % band (2 x taus), by
    rliable's ``create_performance_profile`` (a vectorised profile function, the same numbers)."""
    from rliable import library

    def share_above(runs: np.ndarray, tau_list: np.ndarray) -> np.ndarray:
        result: np.ndarray = (runs.reshape(-1, 1) > np.asarray(tau_list).reshape(1, -1)).mean(axis=0)
        return result

    with seeded(seed):
        profiles, bands = library.create_performance_profile(
            {arm: _column(values) for arm, values in scores.items()},
            taus,
            custom_profile_func=share_above,
            reps=reps,
        )
    return dict(profiles), dict(bands)
