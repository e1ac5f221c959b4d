"""What a training run is: the variant, its budget, the env, network and learner configs."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.agents.presets import DEFAULT_PRESET, learner_preset
from marl_switch.envs.actions import per_camera_switcher
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train.config_io import to_dict
from marl_switch.train.variants import VARIANT_SPECS, VARIANTS, Variant, VariantSpec, clashing_cameras, variant_spec

__all__ = ["EVALUATION_SEED", "SET_BY_THE_RUN", "TWIN_SEED", "VARIANTS", "TrainConfig", "Variant"]

EVALUATION_SEED = 1_000_000
"""Run seed of the held-out evaluation episodes, shared by every run so that agents are
compared on the same episodes; training run seeds are kept below it."""

TWIN_SEED = 2_000_000
"""Run seed of the twins of the evaluation episodes (same start pose, another cube) that the
closed-loop check plays."""

DEFAULT_ENVS = 4
"""``TrainConfig.envs`` by default: on this project's 2-core machine, 4 envs per learner run the
default ``train`` fastest of 1, 2, 4 and 8 (docs/speed.md, ``benchmarks/envs_scaling.py``)."""

MAX_ENVS = 256
"""The most envs one learner takes in any config; a run also refuses more than
``train.trainer.max_envs()`` for the machine it runs on."""

LEARNER_ENV_FORMAT: dict[str, object] = {
    "obs_layout": "dict",
    "channels_first": False,
    "float_images": False,
    "switcher_actions": "binary",
    "agent_id": False,
}
"""The env settings the trainer reads: dict observations with uint8 channels-last images,
the switcher that names the camera of the next observation (the switcher head's one output per
camera: ``binary`` for two cameras, ``direct`` for more, ``run_env``) and no agent id (every
head already knows its agent)."""

SET_BY_THE_RUN: dict[str, str] = {
    "env.cameras": "the variant (--variant)",
    **{f"env.{name}": "the learner, which reads one observation format" for name in LEARNER_ENV_FORMAT},
    "env.switcher_reward": "nothing in training: the learner takes the joints' r_ext and computes r_int itself",
    "env.missing_actions": "nothing in training: the learner acts for every agent every step",
    "env.info_format": "the learner, which reads the rich infos",
    "learner.switcher_reward": "the variant (extrinsic-switch trains the switcher on r_ext)",
}
"""Fields of the env and learner configs that a run sets itself (dotted name -> who sets it):
no flag sets them, a config file may only give their defaults, and ``run_env`` /
``run_learner`` hold the values that run."""
TASK_MAY_GIVE = ("env.switcher_actions",)
"""Fields of ``SET_BY_THE_RUN`` that a task (a preset, a config file) may give another value,
which the run replaces all the same: a task of more than two cameras needs a switcher defined
for them (the ``three_cameras`` preset's ``cycle``), and the run's is ``direct``."""


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """A training run: the user's choices. ``run_env`` and ``run_learner`` are what runs;
    ``config.json`` holds both (``record``)."""

    RENAMED_FIELDS: ClassVar[dict[str, str]] = {"agent": "variant"}
    ADDED_FIELDS: ClassVar[dict[str, Any]] = {"envs": 1}
    """Fields added since 0.1 (field -> the value runs had before): older ``config.json`` files load as they ran."""
    """Fields renamed since 0.1 (old name -> new), so older ``config.json`` files and checkpoints load."""
    FIELDS_SET_BY_THE_RUN: ClassVar[dict[str, str]] = SET_BY_THE_RUN
    """Dotted fields no flag sets (``config_io.add_config_flags`` refuses them, naming who sets them)."""

    variant: str = "switching"
    """``switching``: Algorithm 1 with one network per camera and a switcher; ``random-switch``: the
    same learner with the camera chosen uniformly at random every step; ``rule-switch``: the same
    with the camera chosen by diagnose's switching rule (a diagnostic: the rule reads the
    segmentation mask); ``shared-switch``: one network for every camera, the camera a one-hot
    input; ``extrinsic-switch``: the same with the switcher trained on r_ext; ``head`` / ``hand``:
    one network on that camera only (the paper's baselines), and so for any camera of
    ``env.sim.cameras`` by its name (a fixed camera ``front``: ``--variant front``); ``both``: one
    network seeing every image stacked; ``blind``: the same learner and network without the image
    input (joint angles only), the baseline a camera-using variant must beat for its cameras to
    count; ``random``: uniform random actions, no learning."""
    episodes: int = 150
    """Training episodes, of at most ``env.max_cycles`` steps each."""
    seed: int = 0
    """Seeds the networks, exploration, replay sampling and each episode's env reset."""
    envs: int = DEFAULT_ENVS
    """Envs stepping in parallel for the one learner (``--envs``), each playing its own episodes
    (episode k's seed and epsilon follow from k, whichever env plays it); the learner acts for
    all envs in one camera mode with one forward pass. 1 reproduces the runs made before this
    option existed; the default is the fastest measured on 2 cores (docs/speed.md). Each env
    runs in a process of its own unless the run steps them in-process (``--inline-env``)."""
    env: SawyerSwitchConfig = field(default_factory=SawyerSwitchConfig)
    """The task. Its camera setup follows ``variant`` and its observation format is the
    learner's (``SET_BY_THE_RUN``); ``run_env`` is the env that runs."""
    network: NetworkConfig = field(default_factory=NetworkConfig)
    """Shape of each mode's Q-network."""
    learner: LearnerConfig = field(default_factory=lambda: learner_preset(DEFAULT_PRESET))
    """Constants of Algorithm 1 (its switcher reward follows ``variant``: ``run_learner``). By default
    the ``hindsight`` preset (``agents.presets``: 8 updates per trigger, an auxiliary head trained on
    cube positions fitted to each episode's rewards and tip path, policy averaging), the best
    learner without position labels; ``--learner.preset privileged-averaged`` trains with the
    cube's position, ``--learner.preset paper`` is the paper's."""
    checkpoint_every: int = 25
    """Episodes between checkpoints (one is always written at the end)."""
    tensorboard: bool = True
    """Also write the per-episode metrics as TensorBoard scalars."""

    def __post_init__(self) -> None:
        try:
            _ = self.variant_spec
        except ValueError as error:
            raise ValueError(f"TrainConfig.variant: {error}") from None
        if not (isinstance(self.envs, int) and 1 <= self.envs <= MAX_ENVS):
            raise ValueError(
                f"TrainConfig.envs (--envs) must be an integer in [1, {MAX_ENVS}] (envs per learner), got {self.envs!r}"
            )
        for name in ("episodes", "checkpoint_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"TrainConfig.{name} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.seed, int) and 0 <= self.seed < EVALUATION_SEED):
            raise ValueError(
                f"TrainConfig.seed must be an integer in [0, {EVALUATION_SEED}) (above are evaluation seeds), "
                f"got {self.seed!r}"
            )
        defaults = {"env": SawyerSwitchConfig(), "learner": LearnerConfig()}
        for dotted, setter in SET_BY_THE_RUN.items():
            if dotted in TASK_MAY_GIVE:
                continue
            section, name = dotted.split(".")
            value, default = getattr(getattr(self, section), name), getattr(defaults[section], name)
            if value != default:
                raise ValueError(
                    f"TrainConfig.{dotted}={value!r}: a run sets this field itself (it follows {setter}); "
                    f"leave it at its default {default!r}"
                )
        clashing = clashing_cameras(self.env.camera_names)
        if clashing:
            raise ValueError(
                f"TrainConfig.env.sim.cameras: camera(s) {clashing} share their name with a variant of another kind "
                f"(a camera's name is its single-camera variant's); rename them"
            )
        spec = self.variant_spec
        if self.learner.reconstruction_weight > 0 and not (spec.image_input and spec.learns):
            raise ValueError(
                f"TrainConfig.learner.reconstruction_weight={self.learner.reconstruction_weight} trains an image "
                f"trunk, and variant {self.variant!r} has none; use 0 or a variant that reads images"
            )
        if self.learner.reconstruction_weight > 0 and self.network.spatial_softmax:
            raise ValueError(
                f"TrainConfig.learner.reconstruction_weight={self.learner.reconstruction_weight} needs "
                "network.spatial_softmax false: the image decoder mirrors the trunk's pooled feature maps, and a "
                "spatial softmax leaves only keypoint positions"
            )
        unused_auxiliary = self.network.auxiliary_hidden != NetworkConfig().auxiliary_hidden
        if not self.learner.auxiliary_heads and unused_auxiliary:
            raise ValueError(
                f"TrainConfig.network.auxiliary_hidden={self.network.auxiliary_hidden} shapes the auxiliary heads, "
                "which exist only with learner.privileged_auxiliary_weight, hindsight_auxiliary_weight, "
                "reward_prediction_weight or distance_to_go_weight > 0 (all are 0)"
            )
        try:  # the learner that runs takes the variant's switcher reward: it must be valid too
            _ = self.run_learner
        except ValueError as error:
            raise ValueError(f"TrainConfig(variant={self.variant!r}): {error}") from error

    @property
    def run_env(self) -> SawyerSwitchConfig:
        """The env that runs: the task in the variant's camera setup and the learner's format, with
        the switcher that names the next camera (``binary`` for two cameras, ``direct`` for more)."""
        names = self.env.camera_names
        return self.env.replace(
            cameras=self.variant_spec.camera_setup(names),
            **{**LEARNER_ENV_FORMAT, "switcher_actions": per_camera_switcher(len(names))},
        )

    @property
    def run_learner(self) -> LearnerConfig:
        """The learner that runs: its switcher reward is the variant's, and its auxiliary losses only
        where the variant has an image trunk that learns. They teach that trunk where the cube is;
        ``blind``, ``state`` and ``random`` have none, so the default learner (which trains with
        hindsight labels) runs them without, and ``config.json``'s ``run`` says so."""
        spec = self.variant_spec
        trains_a_trunk = spec.image_input and spec.learns
        return dataclasses.replace(
            self.learner,
            switcher_reward=spec.switcher_reward,
            privileged_auxiliary_weight=self.learner.privileged_auxiliary_weight if trains_a_trunk else 0.0,
            hindsight_auxiliary_weight=self.learner.hindsight_auxiliary_weight if trains_a_trunk else 0.0,
            reward_prediction_weight=self.learner.reward_prediction_weight if trains_a_trunk else 0.0,
            distance_to_go_weight=self.learner.distance_to_go_weight if trains_a_trunk else 0.0,
        )

    def record(self) -> dict[str, Any]:
        """What ``config.json`` holds: the choices, and (under ``run``) the env and learner that ran."""
        return {**to_dict(self), "run": {"env": to_dict(self.run_env), "learner": to_dict(self.run_learner)}}

    @classmethod
    def upgrade(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        """A config dict as this version reads it: ``run`` (derived) dropped, and the run-set fields
        of files that recorded the env as it ran in ``env`` (before ``run`` existed) given back to
        their defaults where they hold the value the run sets."""
        upgraded = {key: value for key, value in data.items() if key != "run"}
        variant = upgraded.get("variant", upgraded.get("agent", cls.variant))
        spec = VARIANT_SPECS.get(variant)
        if spec is None:
            return upgraded  # a camera's own variant (no older files), or refused by name when built
        ran: dict[str, dict[str, object]] = {  # files before run existed had the default cameras only
            "env": {"cameras": spec.camera_setup(CAMERA_NAMES), **LEARNER_ENV_FORMAT},
            "learner": {"switcher_reward": spec.switcher_reward},
        }
        renamed = {"env": SawyerSwitchConfig.RENAMED_FIELDS, "learner": {}}
        defaults = {"env": to_dict(SawyerSwitchConfig()), "learner": to_dict(LearnerConfig())}
        for section, values in ran.items():
            given = upgraded.get(section)
            if isinstance(given, Mapping):
                given = {  # old names first (env.sensor_mode is env.cameras), unless both are given
                    renamed[section].get(key, key) if renamed[section].get(key) not in given else key: value
                    for key, value in given.items()
                }
                # the default in place of the value the run set, not a missing field: the section stays
                # whole, so the fields added since load as the file's version ran (ADDED_FIELDS), not as
                # today's default learner
                upgraded[section] = {
                    key: defaults[section][key] if values.get(key, object()) == value else value
                    for key, value in given.items()
                }
        return upgraded

    @property
    def variant_spec(self) -> VariantSpec:
        """The variant's record: camera setup, how its networks follow the cameras, label, colour."""
        return variant_spec(self.variant, self.env.camera_names)

    @property
    def network_modes(self) -> dict[str, str]:
        """The learner mode of each camera the run's env reports (``VariantSpec.network_modes``)."""
        return self.variant_spec.network_modes(self.env.camera_names)

    @property
    def modes(self) -> tuple[str, ...]:
        """The learner's modes in order: one network, target and buffer each."""
        return self.variant_spec.modes(self.env.camera_names)

    @property
    def image_input(self) -> bool:
        """Whether the variant's networks read the image (all learning agents but ``blind``)."""
        return self.variant_spec.image_input
