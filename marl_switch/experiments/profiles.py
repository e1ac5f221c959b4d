"""Experiment budgets: ``quick`` for the committed results, ``paper`` for the paper's scale."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class Profile:
    name: str
    episodes: int
    """Training episodes of every comparison run."""
    seeds: int
    evaluation_episodes: int
    """Greedy held-out episodes per run for the summary table (>= 2: the reference rows give
    intervals over episodes)."""
    transfer_episodes: int
    """Episodes of fine-tuning (and of training from scratch) in the shifted domain."""
    checkpoint_every: int
    target_seeds: int | None = None
    """Seeds per variant the power analysis asks for (``power.py``), reached by adding seeds to one
    results folder over several calls (``compare --seeds``); None: the profile's seeds are all."""

    def __post_init__(self) -> None:
        if self.target_seeds is not None and not (isinstance(self.target_seeds, int) and self.target_seeds >= 2):
            raise ValueError(f"Profile.target_seeds must be None or an integer >= 2, got {self.target_seeds!r}")
        for name in ("episodes", "seeds", "evaluation_episodes", "transfer_episodes", "checkpoint_every"):
            value = getattr(self, name)
            least = 2 if name == "evaluation_episodes" else 1
            if not (isinstance(value, int) and value >= least):
                raise ValueError(f"Profile.{name} must be an integer >= {least}, got {value!r}")


MEDIUM_TARGET_SEEDS = 11
"""Seeds per variant for a 0.05 m reward difference at p < 0.05 with 80 % power: ``power.plan`` on
the committed quick runs' seed-level spread of switching, head and hand (0.038 m; those runs are
of the old v0 task) and the headroom of docs/sensor-value (0.011 m, so delta = 0.05 m). A test
recomputes it from those files."""

PROFILES: dict[str, Profile] = {
    "quick": Profile(
        name="quick", episodes=600, seeds=3, evaluation_episodes=20, transfer_episodes=300, checkpoint_every=50
    ),
    "medium": Profile(
        name="medium",
        episodes=600,
        seeds=2,
        evaluation_episodes=100,
        transfer_episodes=300,
        checkpoint_every=50,
        target_seeds=MEDIUM_TARGET_SEEDS,
    ),
    "first-look": Profile(
        name="first-look",
        episodes=1000,
        seeds=3,
        evaluation_episodes=100,
        transfer_episodes=300,
        checkpoint_every=50,
    ),
    "long": Profile(
        name="long", episodes=2000, seeds=3, evaluation_episodes=100, transfer_episodes=300, checkpoint_every=50
    ),
    "paper": Profile(
        name="paper", episodes=18000, seeds=3, evaluation_episodes=100, transfer_episodes=6000, checkpoint_every=250
    ),
    "tiny": Profile(name="tiny", episodes=2, seeds=2, evaluation_episodes=2, transfer_episodes=2, checkpoint_every=1),
}
"""``medium``: one call (2 seeds of every variant, the transfer of those seeds, the reference rows)
sized to fit a working session on a 2-core machine (results/medium/timing.md has the measured
time per episode); later calls with ``--seeds`` add seeds to the same folder until
``target_seeds``. Evaluation on 100 held-out episodes (each with its twin). ``paper``: 18000
simulated episodes as the paper (section 4) and 6000 of fine-tuning, as its real-robot phase;
``long``: 2000 episodes, 3 seeds, for the learner's budget question (docs/learning.md section 9),
evaluated as ``medium`` is (the same 100 held-out episodes) and checkpointed as often, so that a
``medium`` run's folder copied into a ``long`` results folder is extended from its 600-episode
checkpoint, the same run as one trained to 2000 episodes from the start (epsilon's ``episode``
schedule does not depend on the budget); ``first-look``: 1000 episodes, 3 seeds, evaluated and
checkpointed as ``long`` is, for a first look at a new task (the three-camera task,
results/three-cameras), half of ``long``'s budget and extendable to it the same way; ``tiny``:
the smallest end-to-end run, for tests."""
