"""The learned and random policies on the one interface of ``control.interface``: ``act``, ``observe``, ``state_dict``.

The learned agent (the state switching DQN and its single-camera baselines), the random
policy and any scripted or reference controller are driven by the same loop
(``episode.run_episodes``) through this interface, so they are measured identically and
any of them can be compared with any other on the same episodes.

A policy sees the system (``envs.system``): one observation and info per step, and
answers with one system action, an integer per env agent in agent order. It acts for a
batch of envs at once, each its own stream (its own episode, camera mode and state), keyed
by the env's index in the loop: the learner then chooses the actions of all its envs that
are in one camera mode with one forward pass, as SB3, RLlib and TorchRL collectors do. With
one env every batch has one entry, key 0.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marl_switch.agents.nstep import NStepWindow
from marl_switch.agents.replay import Transition
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.control.interface import Actions, Feedback
from marl_switch.envs.observations import Observation
from marl_switch.envs.system import SystemStep
from marl_switch.train.hindsight_labels import EpisodeRecord, HindsightSetup
from marl_switch.train.timing import LoopTimer


class RandomPolicy:
    """Every agent acts uniformly at random; nothing is learned."""

    def __init__(self, action_sizes: tuple[int, ...], rng: np.random.Generator) -> None:
        self.action_sizes = action_sizes
        self.rng = rng

    def act(
        self,
        observations: Mapping[int, Observation],
        infos: Mapping[int, Mapping[str, Any]],
        epsilon: Mapping[int, float],
    ) -> dict[int, Actions]:
        return {env: np.array([self.rng.integers(size) for size in self.action_sizes]) for env in observations}

    def observe(self, steps: Mapping[int, SystemStep], *, learn: bool) -> dict[int, Feedback]:
        return dict.fromkeys(steps, Feedback())

    def update(self, *, wait: bool = False) -> list[tuple[int, float]]:
        return []

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]

    def load_weights(self, state: dict[str, Any]) -> None:
        """Nothing to load: the random policy has no parameters."""


@dataclass(kw_only=True)
class _Stream:
    """One env's place in its episode, as the learned policy tracks it between act and observe."""

    mode: str = ""
    observation: Observation = None
    actions: Actions = field(default_factory=lambda: np.zeros(0, np.int64))
    q: NDArray[np.float32] | None = None
    """Q-values of the observation acted on next (computed when it arrived), None at an episode's start."""
    features: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, np.float32))
    """The non-image input of the observation acted on next (``LearnedPolicy.features``)."""
    window: NStepWindow | None = None
    """The episode's transitions waiting for their n-th reward (``LearnerConfig.n_step``)."""
    privileged: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, np.float32))
    """The privileged-training target of the observation acted on next (``LearnedPolicy.privileged``)."""
    record: EpisodeRecord | None = None
    """The episode's tips, rewards and stored transitions, for its hindsight labels (``LearnedPolicy.hindsight``)."""


class LearnedPolicy:
    """The state switching DQN acting and learning through the policy interface.

    ``network_modes`` maps each camera the env can report (``info["camera"]``: a camera's name,
    or ``both``) to the learner mode, one Q-network and buffer, that acts on it.
    Q-values are computed when an observation arrives (``observe``: the intrinsic reward needs
    them) and reused to act on it, one forward pass per mode over the batch's envs in that mode.
    """

    def __init__(
        self,
        learner: SwitchingDQN,
        network_modes: Mapping[str, str],
        *,
        cube_state: bool = False,
        camera_input: tuple[str, ...] = (),
        privileged_bounds: tuple[ArrayLike, ArrayLike] | None = None,
        hindsight: HindsightSetup | None = None,
        timer: LoopTimer | None = None,
    ) -> None:
        self.learner = learner
        self.network_modes = dict(network_modes)
        self.cube_state = cube_state
        """The privileged ``state`` variant: the true cube position (x, y, from the info) is read
        beside the joint angles."""
        self.camera_input = camera_input
        """One network for every camera (``shared-switch``): a one-hot of the observed camera over
        these cameras, in the env's order, is read beside the joint angles (empty: no one-hot)."""
        self.privileged_bounds = (
            None
            if privileged_bounds is None
            else (np.asarray(privileged_bounds[0], np.float32), np.asarray(privileged_bounds[1], np.float32))
        )
        """Privileged training (``LearnerConfig.privileged_auxiliary_weight``): the (low, high) of the
        cube's x, y, which each stored transition's auxiliary target is scaled by to [-1, 1]; None
        without an auxiliary head."""
        if hindsight is not None and privileged_bounds is not None:
            raise ValueError(
                "LearnedPolicy takes one label source for its auxiliary head: privileged_bounds or hindsight"
            )
        self.hindsight = hindsight
        """Hindsight labels (``LearnerConfig.hindsight_auxiliary_weight``): each transition is stored
        unlabelled and labelled when its episode ends (``train.hindsight_labels``); None: none."""
        self.distance_to_go = learner.config.distance_to_go_weight > 0
        """Distance-to-go labels (``LearnerConfig.distance_to_go_weight``): each transition is stored
        unlabelled and labelled with the sum of its episode's rewards from its step on, when the
        episode ends."""
        self.timer = timer or LoopTimer()
        self._streams: dict[int, _Stream] = {}
        self._due: list[int] = []
        """The env whose stored transition made each due update due, in the learner's order."""

    def features(self, observation: Observation, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The network's non-image input: the joint angles, with ``cube_state`` the cube's x, y, and
        with ``camera_input`` a one-hot of the observed camera."""
        parts = [np.asarray(observation["joints"], dtype=np.float32)]
        if self.cube_state:
            parts.append(np.asarray(info["cube"][:2], dtype=np.float32))
        if self.camera_input:
            observed = self.camera_input.index(info["camera"])
            parts.append((np.arange(len(self.camera_input)) == observed).astype(np.float32))
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def privileged(self, info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The auxiliary head's target for the observation of ``info``: the cube's x, y scaled to
        [-1, 1] by ``privileged_bounds`` (empty without them; NaN, not yet labelled, with
        ``hindsight``, which never reads the cube). Stored for learning only, never acted on."""
        if self.hindsight is not None:
            return self.hindsight.unlabelled
        if self.privileged_bounds is None:
            return np.zeros(0, np.float32)
        low, high = self.privileged_bounds
        cube = np.asarray(info["cube"][: len(low)], dtype=np.float32)
        return ((cube - (high + low) / 2) / ((high - low) / 2)).astype(np.float32)

    def _q_values(
        self,
        modes: Mapping[int, str],
        observations: Mapping[int, Observation],
        features: Mapping[int, NDArray[np.float32]],
    ) -> dict[int, NDArray[np.float32]]:
        """Q-values of each env's observation under its mode's network: one forward pass per mode."""
        q: dict[int, NDArray[np.float32]] = {}
        for mode in dict.fromkeys(modes.values()):  # modes in order of first appearance
            envs = [env for env, env_mode in modes.items() if env_mode == mode]
            images = np.stack([observations[env]["image"] for env in envs])
            vectors = np.stack([features[env] for env in envs])
            q.update(zip(envs, self.learner.q_values_batch(mode, images, vectors), strict=True))
        return q

    def act(
        self,
        observations: Mapping[int, Observation],
        infos: Mapping[int, Mapping[str, Any]],
        epsilon: Mapping[int, float],
    ) -> dict[int, Actions]:
        streams = {env: self._streams.setdefault(env, _Stream()) for env in observations}
        starting = {
            env: self.network_modes[infos[env]["camera"]] for env, stream in streams.items() if stream.q is None
        }
        features = {env: self.features(observations[env], infos[env]) for env in starting}
        for env, q in self._q_values(starting, observations, features).items():  # the first observations of episodes
            streams[env].mode, streams[env].q, streams[env].features = starting[env], q, features[env]
        actions = {}
        for env, stream in streams.items():
            assert stream.q is not None
            stream.observation = observations[env]
            stream.privileged = self.privileged(infos[env])
            if self.hindsight is not None or self.distance_to_go:
                stream.record = stream.record or EpisodeRecord()
                stream.record.see(infos[env])
            # stored as executed: a wrapper changing an entry (RandomCameras) changes it here
            stream.actions = actions[env] = self.learner.act(stream.q, epsilon[env])
        return actions

    def observe(self, steps: Mapping[int, SystemStep], *, learn: bool) -> dict[int, Feedback]:
        learner = self.learner
        config = learner.config
        next_modes = {env: self.network_modes[step.info["camera"]] for env, step in steps.items()}
        next_features = {env: self.features(step.observation, step.info) for env, step in steps.items()}
        next_q = self._q_values(next_modes, {env: step.observation for env, step in steps.items()}, next_features)
        feedback = {}
        for env, step in steps.items():
            stream = self._streams[env]
            assert stream.q is not None, "observe() follows act()"
            intrinsic = learner.intrinsic(next_q[env] if config.intrinsic_state == "next" else stream.q)
            feedback[env] = Feedback(intrinsic=intrinsic)
            ended = step.terminated or step.truncated
            if learn:
                if stream.window is None:
                    stream.window = NStepWindow(config.n_step, config.gamma, config.switcher_gamma)
                transition = Transition(
                    image=stream.observation["image"],
                    joints=stream.features,
                    actions=stream.actions,
                    reward=step.reward,
                    intrinsic=intrinsic,
                    next_image=step.observation["image"],
                    next_joints=next_features[env],
                    terminated=step.terminated,
                    next_mode=learner.modes.index(next_modes[env]),
                    privileged=stream.privileged,
                )
                record = stream.record
                if record is not None:
                    record.rewards.append(step.reward)
                for mode, ready in stream.window.push(stream.mode, transition, ended=ended):
                    due = learner.updates_due
                    learner.store(mode, ready, defer=True)
                    self._due += [env] * (learner.updates_due - due)
                    if record is not None:  # the serial add() gave it: the buffer's last
                        record.stored.append((mode, learner.buffers[mode].added - 1))
                if ended and record is not None:
                    record.see(step.info)
                    if self.hindsight is not None:
                        record.label(self.hindsight, learner.buffers, success=step.terminated)
                    if self.distance_to_go:
                        record.label_to_go(learner.buffers)
            if ended:
                stream.record = None
            stream.mode, stream.q, stream.features = next_modes[env], None if ended else next_q[env], next_features[env]
        self.timer.lap("act")
        return feedback

    def update(self, *, wait: bool = False) -> list[tuple[int, float]]:
        losses = self.learner.learn_due(wait=wait)
        credited, self._due = self._due[: len(losses)], self._due[len(losses) :]  # first made due, first done
        if losses:
            self.timer.lap("update")
        return list(zip(credited, losses, strict=True))

    def state_dict(self) -> dict[str, Any]:
        """A snapshot (copied: later learning does not change it)."""
        return copy.deepcopy(self.learner.state_dict())

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state)
        self._streams.clear()

    def load_weights(self, state: dict[str, Any]) -> None:
        self.learner.load_weights(state)


class CameraOverride(ABC):
    """A ``LearnedPolicy`` whose switcher action (the camera of the next observation) another
    source sets every step, while the joints act and learn as usual.

    The choice replaces the entry in the array the learned policy returned, which is the array it
    stores, so the replay buffer holds the camera that was used and the switcher head is trained
    on those switches (the shared trunk gets a switcher's gradients), but its own choice is never used.
    """

    def __init__(self, policy: LearnedPolicy) -> None:
        switcher = policy.learner.switcher_head
        if switcher is None:
            raise ValueError(f"{type(self).__name__} needs a learner with a switcher head (a switching variant)")
        self.policy = policy
        self.learner = policy.learner
        self._switcher = switcher

    @abstractmethod
    def camera(self, env: int, observation: Observation, info: Mapping[str, Any]) -> int:
        """The switcher action for env ``env``'s observation."""

    def act(
        self,
        observations: Mapping[int, Observation],
        infos: Mapping[int, Mapping[str, Any]],
        epsilon: Mapping[int, float],
    ) -> dict[int, Actions]:
        actions = self.policy.act(observations, infos, epsilon)
        for env, env_actions in actions.items():
            env_actions[self._switcher] = self.camera(env, observations[env], infos[env])
        return actions

    def observe(self, steps: Mapping[int, SystemStep], *, learn: bool) -> dict[int, Feedback]:
        return self.policy.observe(steps, learn=learn)

    def update(self, *, wait: bool = False) -> list[tuple[int, float]]:
        return self.policy.update(wait=wait)

    def state_dict(self) -> dict[str, Any]:
        return self.policy.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state)

    def load_weights(self, state: dict[str, Any]) -> None:
        self.policy.load_weights(state)


class RandomCameras(CameraOverride):
    """The random-switch control: the camera is drawn uniformly from ``rng`` every step instead of
    the learner's choice (its stream is saved in checkpoints)."""

    def __init__(self, policy: LearnedPolicy, rng: np.random.Generator) -> None:
        super().__init__(policy)
        self.rng = rng
        self._cameras = policy.learner.layout.head_actions[self._switcher]

    def camera(self, env: int, observation: Observation, info: Mapping[str, Any]) -> int:
        return int(self.rng.integers(self._cameras))

    def state_dict(self) -> dict[str, Any]:
        return {**self.policy.state_dict(), "camera_rng": copy.deepcopy(self.rng.bit_generator.state)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state)
        self.rng.bit_generator.state = state["camera_rng"]


class CameraChooser(Protocol):
    """What picks the camera for ``ControllerCameras``: a reference controller's camera rule."""

    def camera_action(self, observation: Observation, info: Mapping[str, Any]) -> int:
        """The switcher action for this observation."""
        ...


class ControllerCameras(CameraOverride):
    """The fixed-switcher diagnostic: the camera is a controller's choice every step.

    Each env gets its own chooser from ``make_chooser`` (a reference controller keeps an estimate
    over one env's episode and starts afresh at its first step; its estimate lasts one episode, and
    checkpoints fall between episodes, so nothing of it is saved). Only the camera is asked for, so
    the controller plans no joint moves. It may read more than the agents do (diagnose's switching
    rule reads the observed camera's segmentation mask): a run with it is a diagnostic, not a result.
    """

    def __init__(self, policy: LearnedPolicy, make_chooser: Callable[[], CameraChooser]) -> None:
        super().__init__(policy)
        self._make_chooser = make_chooser
        self._choosers: dict[int, CameraChooser] = {}

    def camera(self, env: int, observation: Observation, info: Mapping[str, Any]) -> int:
        if env not in self._choosers:
            self._choosers[env] = self._make_chooser()
        return self._choosers[env].camera_action(observation, info)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state)
        self._choosers.clear()
