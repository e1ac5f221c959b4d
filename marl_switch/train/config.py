"""What a training run is: the variant, its budget, the env, network and learner configs."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.choices import check_choice
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.train.variants import VARIANT_SPECS, VARIANTS, Variant, VariantSpec

__all__ = ["EVALUATION_SEED", "TWIN_SEED", "VARIANTS", "TrainConfig", "Variant", "learner_env"]

EVALUATION_SEED = 1_000_000
"""Run seed of the held-out evaluation episodes, shared by every run so that agents are
compared on the same episodes; training run seeds are kept below it."""

TWIN_SEED = 2_000_000
"""Run seed of the twins of the evaluation episodes (same start pose, another cube) that the
closed-loop check plays."""

LEARNER_ENV_FORMAT: dict[str, object] = {
    "obs_layout": "dict",
    "channels_first": False,
    "float_images": False,
    "switcher_actions": "binary",
    "agent_id": False,
}
"""The env settings the trainer reads: dict observations with uint8 channels-last images,
the binary switcher (the camera of the next observation, the switcher head's 2 outputs)
and no agent id (every head already knows its agent). Other values are refused."""


def learner_env() -> SawyerSwitchConfig:
    """The default env of a training run: the env's defaults in the learner's format."""
    return SawyerSwitchConfig(**LEARNER_ENV_FORMAT)  # type: ignore[arg-type]


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """A training run. Saved as ``config.json`` beside its results."""

    RENAMED_FIELDS: ClassVar[dict[str, str]] = {"agent": "variant"}
    """Fields renamed since 0.1 (old name -> new), so older ``config.json`` files and checkpoints load."""

    variant: Variant = "switching"
    """``switching``: Algorithm 1 with head and hand networks and a switcher; ``random-switch``: the
    same learner with the camera chosen uniformly at random every step; ``extrinsic-switch``: the
    same with the switcher trained on r_ext (its ``learner.switcher_reward`` follows); ``head`` / ``hand``:
    one network on that camera only (the paper's baselines); ``both``: one network seeing both
    images; ``blind``: the same learner and network without the image input (joint angles only),
    the baseline a camera-using variant must beat for its cameras to count; ``random``: uniform
    random actions, no learning."""
    episodes: int = 150
    """Training episodes (150 x 50 steps: about a minute and a half on 2 CPU cores)."""
    seed: int = 0
    """Seeds the networks, exploration, replay sampling and each episode's env reset."""
    env: SawyerSwitchConfig = field(default_factory=learner_env)
    """The env, exactly as it runs: its ``cameras`` follows ``variant`` (a config given
    ``switch`` for another variant holds that kind's mode once built), and the observation
    format is the learner's (``LEARNER_ENV_FORMAT``; other values are refused)."""
    network: NetworkConfig = field(default_factory=NetworkConfig)
    """Shape of each mode's Q-network."""
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    """Constants of Algorithm 1."""
    checkpoint_every: int = 25
    """Episodes between checkpoints (one is always written at the end)."""
    tensorboard: bool = True
    """Also write the per-episode metrics as TensorBoard scalars."""

    def __post_init__(self) -> None:
        check_choice("TrainConfig.variant", self.variant, Variant)
        for name in ("episodes", "checkpoint_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"TrainConfig.{name} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.seed, int) and 0 <= self.seed < EVALUATION_SEED):
            raise ValueError(
                f"TrainConfig.seed must be an integer in [0, {EVALUATION_SEED}) (above are evaluation seeds), "
                f"got {self.seed!r}"
            )
        env = self.env
        cameras = self.variant_spec.cameras
        if env.cameras not in ("switch", cameras):
            raise ValueError(
                f"TrainConfig.env.cameras={env.cameras!r} conflicts with variant={self.variant!r}; "
                "choose the variant instead (it sets the camera setup)"
            )
        for name, wanted in LEARNER_ENV_FORMAT.items():
            if getattr(env, name) != wanted:
                raise ValueError(
                    f"TrainConfig.env.{name}={getattr(env, name)!r}: the learner reads the {wanted!r} format"
                )
        if env.cameras != cameras:  # record the env that runs, not the default asked for
            object.__setattr__(self, "env", dataclasses.replace(env, cameras=cameras))
        switcher_reward = self.variant_spec.switcher_reward
        if self.learner.switcher_reward not in ("intrinsic", switcher_reward):
            raise ValueError(
                f"TrainConfig.learner.switcher_reward={self.learner.switcher_reward!r} conflicts with "
                f"variant={self.variant!r}; choose the variant instead (extrinsic-switch trains the switcher on r_ext)"
            )
        if self.learner.switcher_reward != switcher_reward:  # the learner that runs, as for the sensor mode
            object.__setattr__(self, "learner", dataclasses.replace(self.learner, switcher_reward=switcher_reward))

    def for_variant(self, variant: Variant, **changes: object) -> TrainConfig:
        """This run for another variant (its env's camera setup follows), other fields changed too."""
        env = changes.pop("env", self.env)
        assert isinstance(env, SawyerSwitchConfig)
        changes["env"] = dataclasses.replace(env, cameras="switch")
        learner = changes.pop("learner", self.learner)
        assert isinstance(learner, LearnerConfig)
        changes["learner"] = dataclasses.replace(learner, switcher_reward="intrinsic")
        return dataclasses.replace(self, variant=variant, **changes)  # type: ignore[arg-type]

    @property
    def variant_spec(self) -> VariantSpec:
        """The variant's record: camera setup, network modes, label, colour."""
        return VARIANT_SPECS[self.variant]

    @property
    def modes(self) -> tuple[str, ...]:
        return self.variant_spec.modes

    @property
    def image_input(self) -> bool:
        """Whether the variant's networks read the image (all learning agents but ``blind``)."""
        return self.variant_spec.image_input
