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
    """Greedy held-out episodes per run for the summary table."""
    transfer_episodes: int
    """Episodes of fine-tuning (and of training from scratch) in the shifted domain."""
    checkpoint_every: int

    def __post_init__(self) -> None:
        for name in ("episodes", "seeds", "evaluation_episodes", "transfer_episodes", "checkpoint_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"Profile.{name} must be an integer >= 1, got {value!r}")


PROFILES: dict[str, Profile] = {
    "quick": Profile(
        name="quick", episodes=600, seeds=3, evaluation_episodes=20, transfer_episodes=300, checkpoint_every=50
    ),
    "paper": Profile(
        name="paper", episodes=18000, seeds=3, evaluation_episodes=100, transfer_episodes=6000, checkpoint_every=250
    ),
    "tiny": Profile(name="tiny", episodes=2, seeds=2, evaluation_episodes=2, transfer_episodes=2, checkpoint_every=1),
}
"""``paper``: 18000 simulated episodes as the paper (section 4) and 6000 of fine-tuning, as its
real-robot phase; ``tiny``: the smallest end-to-end run, for tests."""
