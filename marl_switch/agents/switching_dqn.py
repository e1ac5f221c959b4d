"""The state switching DQN learner (the paper's Algorithm 1).

One Q-network, target network, optimiser and replay buffer per camera mode. Acting uses
the network of the active mode; every agent takes the argmax of its own head, with
epsilon-greedy exploration. A transition is stored in the buffer of the mode it was
collected in; whenever that buffer has grown by D transitions, a minibatch of D is drawn
from it and that mode's network is updated with per-head targets

    y_h = r_h + gamma * max_a' Q_h(x', a'; phi_target[mode switched to])

(the same mode's target when the system did not switch), not bootstrapped at a
terminal state (success) but bootstrapped at a time-limit truncation. Joint heads learn
from the extrinsic reward, the switcher head from the intrinsic one. After each update
the target moves towards the network: phi_t <- w * phi + (1 - w) * phi_t.

The learner sees numpy arrays and mode names only; it knows nothing of PyBullet.
"""

from __future__ import annotations

import copy
import threading
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn
from torch.nn import functional

from marl_switch.agents.augment import augmented
from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.agents.exploration import epsilon_greedy
from marl_switch.agents.intrinsic import intrinsic_reward
from marl_switch.agents.networks import HeadLayout, QNetwork
from marl_switch.agents.replay import Batch, ReplayBuffer, Transition
from marl_switch.agents.rmsprop import RMSprop


def td_target(rewards: Tensor, next_values: Tensor, terminated: Tensor, gamma: float | Tensor) -> Tensor:
    """y = r + gamma * (1 - terminated) * max_a' Q_target(x', a'), per sample and head.

    ``rewards`` and ``next_values`` are (B, heads); ``terminated`` is (B,) bool; ``gamma`` is
    one discount or one per head.
    """
    keep = (~terminated).to(rewards.dtype).unsqueeze(1)
    return rewards + gamma * keep * next_values


def build_optimizer(net: nn.Module, learner: LearnerConfig) -> RMSprop | torch.optim.Adam:
    """The optimiser ``learner.optimizer`` names over ``net``'s parameters. RMSprop is the
    project's allocation-free copy of ``torch.optim.RMSprop``; Adam is PyTorch's own (building it
    imports ``torch._dynamo`` once, about 2 s, which only runs that choose it pay)."""
    if learner.optimizer == "adam":
        return torch.optim.Adam(net.parameters(), lr=learner.learning_rate)
    return RMSprop(net.parameters(), lr=learner.learning_rate, alpha=learner.rms_rho, eps=learner.rms_eps)


@torch.no_grad()
def soft_update(target: nn.Module, online: nn.Module, weight: float) -> None:
    """phi_t <- weight * phi + (1 - weight) * phi_t, for every parameter of the target.

    Parameters are matched by name: a target may hold fewer layers than its online network
    (``QNetwork.value_copy`` leaves out the auxiliary head and the decoder)."""
    online_params = dict(online.named_parameters())
    for name, target_param in target.named_parameters():
        target_param.lerp_(online_params[name], weight)


def value_layers(saved: Mapping[str, Tensor], target: nn.Module) -> dict[str, Tensor]:
    """A saved target network's weights without the layers a target no longer carries.

    Checkpoints written before ``QNetwork.value_copy`` hold the target's copies of the auxiliary
    head and the decoder, which were never used: they are dropped, and whatever the target does
    need must be there (``load_state_dict`` stays strict about missing weights)."""
    keep = target.state_dict().keys()
    return {name: value for name, value in saved.items() if name in keep}


def resolve_device(name: str) -> torch.device:
    """The torch device ``name``, or a ValueError saying why it cannot be used here."""
    try:
        device = torch.device(name)
    except RuntimeError as error:
        raise ValueError(f"LearnerConfig.device={name!r} is not a torch device ({error})") from error
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(
            f"LearnerConfig.device={name!r}, but this torch finds no CUDA GPU (torch.cuda.is_available() is False; "
            f"torch {torch.__version__}, CUDA build {torch.version.cuda}); use --learner.device cpu"
        )
    if device.type == "cuda" and device.index is not None and device.index >= torch.cuda.device_count():
        raise ValueError(f"LearnerConfig.device={name!r}, but only {torch.cuda.device_count()} CUDA devices exist")
    return device


def cpu_has_native_bfloat16() -> bool | None:
    """Whether this CPU computes bfloat16 in hardware (AVX512-BF16), or None when this torch cannot tell.

    Without it oneDNN emulates bfloat16, and a bfloat16 trunk is slower than a float32 one, not
    faster: about 10x slower per update on an AVX2-only AMD EPYC (docs/speed.md)."""
    check = getattr(torch.cpu, "_is_avx512_bf16_supported", None)  # torch has no public query
    return bool(check()) if callable(check) else None


def warn_if_bfloat16_is_emulated(precision: str, device: torch.device) -> None:
    if precision == "bfloat16" and device.type == "cpu" and cpu_has_native_bfloat16() is False:
        warnings.warn(
            "LearnerConfig.precision='bfloat16' on a CPU without AVX512-BF16 "
            f"(torch CPU capability {torch.backends.cpu.get_cpu_capability()}): bfloat16 is emulated here and the "
            "trunk runs several times slower than in float32; use --learner.precision float32",
            UserWarning,
            stacklevel=3,
        )


def labelled_mse(predicted: Tensor, labels: Tensor) -> Tensor:
    """Mean squared error over the rows whose label is finite (a hindsight label is NaN until its
    episode has ended, and stays NaN where the fit was not trusted); 0, with zero gradients, when
    no row of the batch has one."""
    rows = torch.isfinite(labels).all(dim=1)
    if not bool(rows.any()):
        return predicted.sum() * 0.0
    return functional.mse_loss(predicted[rows], labels[rows])


TargetScales = dict[str, tuple[float, float]]
"""Auxiliary target name (``reward``, ``to_go``) -> the (mean, standard deviation) it is standardised by."""


class AuxiliaryLosses(NamedTuple):
    """The mean squared error of each auxiliary output of one update (None: the network has none)."""

    position: Tensor | None = None
    reconstruction: Tensor | None = None
    reward: Tensor | None = None
    to_go: Tensor | None = None


AUXILIARY_WEIGHTS = {
    "position": "LearnerConfig.privileged_auxiliary_weight and hindsight_auxiliary_weight are 0",
    "reconstruction": "LearnerConfig.reconstruction_weight is 0",
    "reward": "LearnerConfig.reward_prediction_weight is 0",
    "to_go": "LearnerConfig.distance_to_go_weight is 0",
}
"""Why a learner lacks each auxiliary output: its weight in ``LearnerConfig`` is 0."""


class SwitchingDQN:
    """Per-mode networks, targets, optimisers and buffers, with Algorithm 1's update rule.

    Args:
        layout: heads and input shapes, derived from the env's spaces.
        modes: the camera modes, e.g. ("head", "hand"); one network each.
        switcher_head: index of the switcher's head (learns from r_int), or None.
        network, learner: configs.
        seed: seeds network initialisation, exploration and buffer sampling.
        device: where the networks live (default: ``learner.device``, checked by ``resolve_device``).
    """

    def __init__(
        self,
        layout: HeadLayout,
        modes: Sequence[str],
        *,
        switcher_head: int | None,
        network: NetworkConfig,
        learner: LearnerConfig,
        seed: int,
        device: torch.device | None = None,
    ) -> None:
        if (learner.position_auxiliary_weight > 0) != (layout.privileged_size > 0):
            raise ValueError(
                f"LearnerConfig.privileged_auxiliary_weight={learner.privileged_auxiliary_weight} and "
                f"hindsight_auxiliary_weight={learner.hindsight_auxiliary_weight}: an auxiliary head needs a layout "
                f"with an auxiliary target, and only then (HeadLayout.privileged_size={layout.privileged_size})"
            )
        self.layout = layout
        self.modes = tuple(modes)
        self.config = learner
        self.device = device or resolve_device(learner.device)
        warn_if_bfloat16_is_emulated(learner.precision, self.device)
        with torch.random.fork_rng(devices=[]):  # seeded init without touching the caller's torch RNG
            torch.manual_seed(seed)
            autocast = torch.bfloat16 if learner.precision == "bfloat16" else None
            heads = {
                "decoder": learner.reconstruction_weight > 0,
                "reward_head": learner.reward_prediction_weight > 0,
                "to_go_head": learner.distance_to_go_weight > 0,
            }
            self.online = {
                mode: QNetwork(layout, network, trunk_autocast=autocast, **heads).to(self.device) for mode in self.modes
            }
        self.target = {mode: net.value_copy() for mode, net in self.online.items()}
        self.averaged = (
            {mode: copy.deepcopy(net).requires_grad_(False) for mode, net in self.online.items()}
            if learner.policy_average > 0
            else None
        )
        """``LearnerConfig.policy_average``'s moving average of the online weights, which a checkpoint
        hands out as the learned policy (``load_weights``); it never acts while the run trains."""
        self.acting = (
            {mode: copy.deepcopy(net).requires_grad_(False) for mode, net in self.online.items()}
            if learner.background_updates
            else self.online
        )
        """The networks that act and give the intrinsic reward: the online ones, or with
        ``background_updates`` copies of them as the last finished update left them."""
        self._background: _BackgroundUpdates | None = None
        self.optimizers = {mode: build_optimizer(net, learner) for mode, net in self.online.items()}
        self.buffers = {
            mode: ReplayBuffer(
                learner.buffer_capacity,
                image_shape=layout.image_shape,
                n_joints=len(layout.joint_low),
                n_heads=layout.n_heads,
                seed=seed + 1 + index,
                privileged_size=layout.privileged_size,
            )
            for index, mode in enumerate(self.modes)
        }
        self.rng = np.random.default_rng(seed)
        self._augment_rng = np.random.default_rng([seed, 1])
        """Draws the image shifts of ``augment_shift`` (its own stream: acting's is unchanged)."""
        self.switcher_head = switcher_head
        intrinsic_rows = [switcher_head == head for head in range(layout.n_heads)]
        self._intrinsic_heads = torch.tensor(intrinsic_rows, device=self.device)
        self._gammas = torch.where(
            self._intrinsic_heads, torch.tensor(learner.switcher_gamma), torch.tensor(learner.gamma)
        ).to(self.device)
        self._loss_weights = torch.where(
            self._intrinsic_heads, torch.tensor(learner.switcher_loss_weight), torch.tensor(1.0)
        ).to(self.device)
        self._joint_heads = np.array([not row for row in intrinsic_rows])
        self._joint_actions = tuple(n for n, row in zip(layout.head_actions, intrinsic_rows, strict=True) if not row)
        self._valid = layout.valid_actions
        self.updates = 0
        self._pending = dict.fromkeys(self.modes, 0)
        self._due: list[str] = []
        """The modes whose updates deferred ``store`` calls made due, in the order they were made due."""

    # -- acting ------------------------------------------------------------------------------
    def q_values(self, mode: str, image: NDArray[np.uint8], joints: NDArray[np.floating]) -> NDArray[np.float32]:
        """Q-values of one observation under ``mode``'s network: (heads, max_actions), -inf padded."""
        q: NDArray[np.float32] = self.q_values_batch(mode, np.asarray(image)[None], np.asarray(joints)[None])[0]
        return q

    @torch.inference_mode()
    def q_values_batch(self, mode: str, images: NDArray[np.uint8], joints: NDArray[np.floating]) -> NDArray[np.float32]:
        """Q-values of a batch of observations under ``mode``'s network, one forward pass:
        (B, heads, max_actions). The trainer acts for all its envs in one mode this way."""
        # Copies of a few kB each: env observations are read-only, torch tensors want writable memory.
        image_tensor = torch.from_numpy(np.array(images, dtype=np.uint8)).to(self.device)
        joint_tensor = torch.from_numpy(np.array(joints, dtype=np.float32)).to(self.device)
        q: NDArray[np.float32] = self.acting[mode](image_tensor, joint_tensor).cpu().numpy()
        return q

    def act(self, q_values: NDArray[np.float32], epsilon: float) -> NDArray[np.int64]:
        """Each head's argmax, explored epsilon-greedily (one coin, or one per head)."""
        greedy = np.where(self._valid, q_values, -np.inf).argmax(axis=1).astype(np.int64)
        joint = self.config.exploration == "joint"
        return epsilon_greedy(greedy, self.layout.head_actions, epsilon, self.rng, joint=joint)

    def intrinsic(self, q_values: NDArray[np.float32]) -> float:
        """r_int from the joint heads' Q-values, each head over its own valid actions.

        Rows are padded to the widest head (-inf beyond a head's actions), so each joint head's
        gap is taken over its own ``layout.head_actions`` entries, never a width shared with the
        switcher (a binary switcher would otherwise cut every joint's third action)."""
        return intrinsic_reward(q_values[self._joint_heads], self.config.intrinsic_temperature, self._joint_actions)

    # -- learning ----------------------------------------------------------------------------
    def store(self, mode: str, transition: Transition, *, defer: bool = False) -> float | None:
        """Keep the transition in ``mode``'s buffer; update that mode after every D new ones
        (``updates_per_trigger`` times, each on its own minibatch).

        Returns the update's loss, or None when no update ran. ``defer`` only marks the update
        due, for ``learn_due`` to run later: the trainer sends the next actions to the envs
        first, so that the update runs while they step. With one env the result is the same
        bit for bit, as the next action is chosen from Q-values computed before this update
        either way; with several, each store of a round may make an update due, and all run
        in ``learn_due`` in that order.
        """
        self.buffers[mode].add(transition)
        self._pending[mode] += 1
        if self._pending[mode] < self.config.batch_size:
            return None
        self._pending[mode] -= self.config.batch_size
        self._due += [mode] * self.config.updates_per_trigger
        if defer:
            return None
        return self.learn_due()[-1]  # this store's update runs last (after any still due or running)

    @property
    def updates_due(self) -> int:
        """How many updates deferred stores have made due (``learn_due`` runs them)."""
        return len(self._due)

    def learn_due(self, *, wait: bool = True) -> list[float]:
        """Run the updates deferred ``store`` calls made due, in order; the losses of the updates
        that finished (empty when none did).

        With ``background_updates``, the due updates start in a background thread after the
        one still running has finished and its weights have been copied to the acting networks;
        their losses come with a later call. ``wait`` finishes every update first (the thread's
        and the due ones) and copies the weights: the loop asks for that when an episode ends.
        """
        due, self._due = self._due, []
        if not self.config.background_updates:
            return [self.update(mode, self._sample(mode)) for mode in due]
        losses = []
        if self._background is not None and (due or wait):
            losses += self._background.join()
            self._background = None
            self._publish()
        if not due:
            return losses
        # sampled here, in the loop's thread, so the replay RNG is drawn in a fixed order, and the
        # targets' scales are read while no store changes the buffer
        batches = []
        for mode in due:
            batch = self._sample(mode)
            batches.append((mode, batch, self.target_scales(mode)))
        if wait:
            losses += [self.update(mode, batch, scales) for mode, batch, scales in batches]
            self._publish()
        else:
            self._background = _BackgroundUpdates(self, batches)
        return losses

    def _sample(self, mode: str) -> Batch:
        """A minibatch of D from ``mode``'s buffer, augmented if configured."""
        batch = self.buffers[mode].sample(self.config.batch_size)
        return augmented(batch, self.config.augment_shift, self._augment_rng)

    def _publish(self) -> None:
        """Copy the online weights to the acting networks (with ``background_updates``)."""
        with torch.no_grad():
            for mode in self.modes:
                for acting, online in zip(self.acting[mode].parameters(), self.online[mode].parameters(), strict=True):
                    acting.copy_(online)

    def update(self, mode: str, batch: Batch, scales: TargetScales | None = None) -> float:
        """One gradient step of ``mode``'s network on ``batch``, then its soft target update.

        ``scales``: the reward and distance-to-go targets' standardisers (``target_scales``, read
        when the batch was drawn: a background update must not read a buffer the loop is filling);
        None reads them now.

        Returns the TD loss (the weighted mean of ``errors``), the same quantity with or without
        the auxiliary losses (position, reconstruction, reward, distance to go), which are added to
        what the step minimises only."""
        errors, auxiliary = self._losses(mode, batch, scales=scales)
        loss = (errors * self._loss_weights).mean()
        total = loss
        for weight, term in (
            (self.config.position_auxiliary_weight, auxiliary.position),
            (self.config.reconstruction_weight, auxiliary.reconstruction),
            (self.config.reward_prediction_weight, auxiliary.reward),
            (self.config.distance_to_go_weight, auxiliary.to_go),
        ):
            if term is not None:
                total = total + weight * term
        optimizer = self.optimizers[mode]
        optimizer.zero_grad()
        total.backward()  # type: ignore[no-untyped-call]
        optimizer.step()
        soft_update(self.target[mode], self.online[mode], self.config.target_update)
        if self.averaged is not None:
            soft_update(self.averaged[mode], self.online[mode], self.config.policy_average)
        self.updates += 1
        return float(loss.item())

    def errors(self, mode: str, batch: Batch) -> Tensor:
        """Huber loss of ``mode``'s online Q-values of the taken actions against the targets, per
        sample and head (B, heads), unweighted: the update's loss is their weighted mean."""
        return self._losses(mode, batch, auxiliary=False)[0]

    def auxiliary_error(self, mode: str, batch: Batch, term: str = "position") -> float:
        """Mean squared error of one of ``mode``'s auxiliary outputs on ``batch``: ``position``
        (scaled units; with hindsight labels, over the labelled rows), ``reconstruction`` (pixels in
        [0, 1]), ``reward`` or ``to_go`` (standardised units; to_go over the labelled rows)."""
        if term not in AuxiliaryLosses._fields:
            raise ValueError(f"auxiliary_error measures one of {list(AuxiliaryLosses._fields)}, got {term!r}")
        if not self._outputs()[term]:
            raise ValueError(f"this learner has no {term} output ({AUXILIARY_WEIGHTS[term]})")
        with torch.no_grad():
            value = getattr(self._losses(mode, batch)[1], term)
        assert value is not None
        return float(value.item())

    def reconstruction_error(self, mode: str, batch: Batch) -> float:
        """Mean squared error of ``mode``'s image decoder on ``batch``'s images x_k (pixels in [0, 1])."""
        if self.config.reconstruction_weight == 0:
            raise ValueError("this learner has no image decoder (LearnerConfig.reconstruction_weight is 0)")
        return self.auxiliary_error(mode, batch, "reconstruction")

    def target_scales(self, mode: str) -> TargetScales:
        """The (mean, standard deviation) of each standardised auxiliary target the learner has
        (``reward``, ``to_go``) over what ``mode``'s buffer holds now (``ReplayBuffer.standardiser``);
        empty without reward prediction and distance-to-go."""
        wanted = {"reward": self.config.reward_prediction_weight, "to_go": self.config.distance_to_go_weight}
        return {name: self.buffers[mode].standardiser(name) for name, weight in wanted.items() if weight > 0}

    def standardised(self, scales: TargetScales, name: str, values: NDArray[np.float32]) -> Tensor:
        """``values`` of field ``name`` (reward or to_go) standardised by ``scales[name]``, as the
        reward and distance-to-go heads regress them."""
        mean, scale = scales[name]
        return torch.from_numpy(((values.astype(np.float64) - mean) / scale).astype(np.float32)).to(self.device)

    def _losses(
        self, mode: str, batch: Batch, *, auxiliary: bool = True, scales: TargetScales | None = None
    ) -> tuple[Tensor, AuxiliaryLosses]:
        """``errors`` and the mean squared error of each auxiliary output the network has, from one
        forward pass (``auxiliary=False``: the Q-values' pass alone); ``scales`` as ``update``'s."""
        device = self.device
        images = torch.from_numpy(batch.image).to(device)
        joints = torch.from_numpy(batch.joints).to(device)
        actions = torch.from_numpy(batch.actions).to(device)
        network = self.online[mode]
        outputs = None
        if auxiliary and self._auxiliary_outputs:
            outputs = network.forward_for_training(images, joints, actions)
            q = outputs.q
        else:
            q = network(images, joints)
        q_taken = q.gather(2, actions.unsqueeze(2)).squeeze(2)
        errors = functional.huber_loss(q_taken, self.targets(batch), delta=self.config.huber_delta, reduction="none")
        if outputs is None:
            return errors, AuxiliaryLosses()
        scales = self.target_scales(mode) if scales is None else scales
        position = reconstruction = reward = to_go = None
        if outputs.position is not None:
            labels = torch.from_numpy(batch.privileged).to(device)
            if self.config.hindsight_auxiliary_weight > 0:  # transitions not (yet) labelled hold NaN
                position = labelled_mse(outputs.position, labels)
            else:
                position = functional.mse_loss(outputs.position, labels)
        if outputs.reconstruction is not None and network.decoder is not None:
            reconstruction = functional.mse_loss(outputs.reconstruction, network.decoder.target(images))
        if outputs.reward is not None:
            reward = functional.mse_loss(outputs.reward, self.standardised(scales, "reward", batch.reward))
        if outputs.to_go is not None:  # unlabelled rows hold NaN, and stay NaN standardised
            labels = self.standardised(scales, "to_go", batch.to_go).unsqueeze(1)
            to_go = labelled_mse(outputs.to_go.unsqueeze(1), labels)
        return errors, AuxiliaryLosses(position, reconstruction, reward, to_go)

    def _outputs(self) -> dict[str, bool]:
        """Which auxiliary outputs (``AuxiliaryLosses``' fields) the networks have."""
        config = self.config
        return {
            "position": self.layout.privileged_size > 0,
            "reconstruction": config.reconstruction_weight > 0,
            "reward": config.reward_prediction_weight > 0,
            "to_go": config.distance_to_go_weight > 0,
        }

    @property
    def _auxiliary_outputs(self) -> bool:
        """Whether an update needs ``forward_for_training`` (the networks have an auxiliary output)."""
        return any(self._outputs().values())

    @torch.no_grad()
    def targets(self, batch: Batch) -> Tensor:
        """y per sample and head: joint heads from r_ext, the switcher head from r_int (or from
        r_ext too, ``LearnerConfig.switcher_reward="extrinsic"``)."""
        device = self.device
        extrinsic = torch.from_numpy(batch.reward).to(device, torch.float32).unsqueeze(1)
        intrinsic = torch.from_numpy(batch.intrinsic).to(device, torch.float32).unsqueeze(1)
        switcher_rewards = extrinsic if self.config.switcher_reward == "extrinsic" else intrinsic
        rewards = torch.where(self._intrinsic_heads, switcher_rewards, extrinsic)
        terminated = torch.from_numpy(batch.terminated).to(device)
        if self.config.n_step == 1:
            return td_target(rewards, self.bootstrap_values(batch), terminated, self._gammas)
        steps = torch.from_numpy(batch.steps).to(device).unsqueeze(1)
        return td_target(rewards, self.bootstrap_values(batch), terminated, self._gammas**steps)

    @torch.no_grad()
    def bootstrap_values(self, batch: Batch) -> Tensor:
        """max_a' Q_target(x', a') per sample and head, each sample under the target network of
        the mode it switched to: every target network runs once, on its share of the batch.
        With ``double_dqn``, Q_target(x', argmax_a' Q_online(x', a')) of that mode instead."""
        next_mode = batch.next_mode
        values = torch.empty((len(next_mode), self.layout.n_heads), device=self.device)
        for index, mode in enumerate(self.modes):  # at most two modes, never a loop over agents
            rows = np.flatnonzero(next_mode == index)
            if rows.size == 0:
                continue
            images = torch.from_numpy(batch.next_image[rows]).to(self.device)
            joints = torch.from_numpy(batch.next_joints[rows]).to(self.device)
            target_q = self.target[mode](images, joints)
            if self.config.double_dqn:
                chosen = self.online[mode](images, joints).argmax(dim=2, keepdim=True)  # -inf padding never wins
                best = target_q.gather(2, chosen).squeeze(2)
            else:
                best = target_q.max(dim=2).values
            values[torch.from_numpy(rows).to(self.device)] = best
        return values

    # -- checkpointing ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        assert not self._due and self._background is None, "a checkpoint is taken between episodes, no update due"
        return {
            "modes": list(self.modes),
            "online": {mode: net.state_dict() for mode, net in self.online.items()},
            "target": {mode: net.state_dict() for mode, net in self.target.items()},
            **(
                {"averaged": {mode: net.state_dict() for mode, net in self.averaged.items()}}
                if self.averaged is not None
                else {}
            ),
            "optimizers": {mode: opt.state_dict() for mode, opt in self.optimizers.items()},
            "buffers": {mode: buffer.state_dict() for mode, buffer in self.buffers.items()},
            "rng": self.rng.bit_generator.state,
            "augment_rng": self._augment_rng.bit_generator.state,
            "updates": self.updates,
            "pending": dict(self._pending),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Everything ``state_dict`` saved, exactly (``--resume``): the online weights stay online."""
        self._load_networks(state, deployed=False)
        for mode in self.modes:
            self.optimizers[mode].load_state_dict(state["optimizers"][mode])
            self.buffers[mode].load_state_dict(state["buffers"][mode])
        self.rng.bit_generator.state = state["rng"]
        if "augment_rng" in state:  # saved before augmentation existed: its stream had not started
            self._augment_rng.bit_generator.state = state["augment_rng"]
        self._due = []
        self.updates = int(state["updates"])
        self._pending = {mode: int(state["pending"][mode]) for mode in self.modes}

    def load_weights(self, state: dict[str, Any]) -> None:
        """The learned policy only (evaluation, ``--init-from``): networks and targets; optimisers,
        buffers and counters start fresh. The policy a checkpoint delivers is its averaged networks
        where it has them (saved with ``policy_average``) and this learner averages too; a learner
        that averages and starts from a checkpoint without them starts its average at the saved
        online weights."""
        self._load_networks(state, deployed=self.averaged is not None and "averaged" in state)

    def _load_networks(self, state: dict[str, Any], *, deployed: bool) -> None:
        saved = list(state["modes"])
        if saved != list(self.modes):
            raise ValueError(f"checkpoint has networks for modes {saved}, this learner needs {list(self.modes)}")
        online = state["averaged" if deployed else "online"]
        for mode in self.modes:
            self.online[mode].load_state_dict(online[mode])
            self.target[mode].load_state_dict(value_layers(state["target"][mode], self.target[mode]))
            if self.averaged is not None:
                self.averaged[mode].load_state_dict(state.get("averaged", online)[mode])
        if self.config.background_updates:
            self._publish()


class _BackgroundUpdates:
    """Updates of a learner running in a thread of their own (``LearnerConfig.background_updates``).

    Torch releases the GIL in its kernels, so the thread's forward and backward passes run
    while the loop's thread acts on the acting networks, which the thread never touches. The
    batches (and their targets' scales) were drawn before it started; ``join`` waits for it and
    returns its losses (or raises its error)."""

    def __init__(self, learner: SwitchingDQN, batches: list[tuple[str, Batch, TargetScales]]) -> None:
        self._losses: list[float] = []
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(learner, batches), name="marl-switch-update")
        self._thread.start()

    def _run(self, learner: SwitchingDQN, batches: list[tuple[str, Batch, TargetScales]]) -> None:
        try:
            for mode, batch, scales in batches:
                self._losses.append(learner.update(mode, batch, scales))
        except BaseException as error:  # raised in the loop's thread by join()
            self._error = error

    def join(self) -> list[float]:
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._losses
