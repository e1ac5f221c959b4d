"""Do targets made from the reward alone teach a trunk where the cube is? A probe screen (issue 42).

The localisation screen (``benchmarks/localisation.py``) trains a trunk on a position label. Reward
prediction and distance-to-go give no position, so they are screened by what they leave in the
trunk: for each camera and each pretraining target, the learner's own ``QNetwork`` (trunk, and
the auxiliary head of ``LearnerConfig.reward_prediction_weight`` / ``distance_to_go_weight`` /
the position label) is trained on that target alone for ``--updates`` minibatches of 32 (Adam
1e-3, targets standardised as the learner standardises them), on the localisation dataset's
images. Then the trunk is frozen and a fresh head (``NetworkConfig.head_hidden`` layers) is fitted
on the true tip-to-cube vector for ``--probe-updates``; the held-out error of that probe (cm,
mean Euclidean) says how much of the cube's place the target put into the features. Targets:

- ``none``: the trunk as initialised (the control: what a probe gets from untrained features);
- ``reward``: r_ext of ``--actions`` random joint actions, each one step from the sample's reset
  (reward prediction: the head also reads the one-hot action);
- ``to-go``: d_0 - d_T, the rewards of a whole episode from the reset, played by the oracle
  reacher: the behaviour of a learner that has learned to reach (the oracle reads the cube to
  act; the label is made from the rewards alone). Under random actions, as in a learner's first
  episodes, d_T is wherever the random walk ends; ``--random-episodes`` of those are played and
  the label's correlation with the true d_0 printed, to say what it carries there;
- ``truth``: the tip-to-cube vector itself (the localisation screen's label): the ceiling.

    python -m benchmarks.reward_targets [--train 5000] [--test 1000] [--updates 4000]
        [--probe-updates 2000] [--actions 4] [--out results/learning/reward-targets]

Results: ``probe.csv`` (one row per camera and target: the probe's error, the pretraining
loss's ms per update) and ``probe.png``, written atomically. Label caches go to
``out/localisation/`` (ignored by git).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.nn import functional
from tqdm import tqdm

from benchmarks.localisation import (
    CACHE,
    Dataset,
    JointRange,
    _starts,
    cached_dataset,
    joint_range,
    network_flags,
    network_of,
)
from marl_switch.agents.config import NetworkConfig
from marl_switch.agents.networks import HeadLayout, QNetwork
from marl_switch.control.controllers import make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.system import SystemView
from marl_switch.results import atomic_write_text, records_csv
from marl_switch.sim.cameras import CAMERA_NAMES

TARGETS = ("none", "reward", "to-go", "truth")
COLUMNS = ("camera", "target", "probe_error_cm", "pretrain_ms_per_update")
POSITION = 3
"""Outputs of the position head: the tip-to-cube vector (x, y, z)."""


@dataclasses.dataclass(frozen=True)
class RewardLabels:
    actions: NDArray[np.int64]
    """(N, K, joints): the random joint actions taken from each sample's reset."""
    rewards: NDArray[np.float32]
    """(N, K): r_ext of each."""


@dataclasses.dataclass(frozen=True)
class Point:
    camera: str
    target: str
    probe_error_cm: float
    pretrain_ms_per_update: float


def label_env() -> SystemView:
    """The default task as one system (which the oracle drives), without the images the labels do
    not need (an 8 x 8 head camera, no switcher: the joints' agents only)."""
    return SystemView(sawyer_switch_v0.parallel_env(cameras="head", image_size=(8, 8), start_joint_noise=0.0))


def reward_labels(samples: int, seed: int, pose_noise: float, actions: int) -> RewardLabels:
    """``actions`` random joint actions from each reset of ``cached_dataset(samples, seed, ...)``
    (the same poses and cubes, by the same seeds), each one step from the reset, and its r_ext."""
    system = label_env()
    env = system.env
    rng = np.random.default_rng(seed + 104_729)
    joints = len(env.possible_agents)
    taken = rng.integers(0, 3, (samples, actions, joints))
    rewards = np.zeros((samples, actions), np.float32)
    starts = list(_starts(env, samples, seed, pose_noise, None))
    for index, (pose, cube) in enumerate(tqdm(starts, desc="reward labels", unit="reset")):
        options = {"joint_angles": pose.tolist(), "cube_position": tuple(cube)}
        for k in range(actions):
            system.reset(seed=seed * 1_000_003 + index, options=options)
            rewards[index, k] = system.step(taken[index, k]).reward
    env.close()
    return RewardLabels(taken.astype(np.int64), rewards)


def to_go_labels(samples: int, seed: int, pose_noise: float, behaviour: str) -> NDArray[np.float32]:
    """d_0 - d_T (the sum of an episode's rewards) of an episode from each reset, played by the
    oracle reacher (``behaviour`` ``reach``) or by uniformly random joint actions (``random``)."""
    system = label_env()
    env = system.env
    oracle = make_controller("oracle", env.config, ArmModel(env.config))
    rng = np.random.default_rng(seed + 15_485_863)
    labels = np.zeros(samples, np.float32)
    starts = list(_starts(env, samples, seed, pose_noise, None))
    for index, (pose, cube) in enumerate(tqdm(starts, desc=f"to-go labels ({behaviour})", unit="episode")):
        options = {"joint_angles": pose.tolist(), "cube_position": tuple(cube)}
        observation, info = system.reset(seed=seed * 1_000_003 + index, options=options)
        total = np.float32(0.0)
        while True:
            if behaviour == "reach":
                action = oracle.decide(observation, info)
            else:
                action = rng.integers(0, 3, len(env.possible_agents))
            step = system.step(np.asarray(action, dtype=np.int64))
            total += np.float32(step.reward)  # as the buffer keeps the rewards, and as the learner sums them
            observation, info = step.observation, step.info
            if step.terminated or step.truncated:
                break
        labels[index] = total
    env.close()
    return labels


def cached(path: Path, make: Callable[[], dict[str, NDArray[Any]]]) -> dict[str, NDArray[Any]]:
    """``make()``'s arrays from ``path`` (an .npz), made and saved atomically the first time."""
    if path.exists():
        with np.load(path) as data:
            return {name: data[name] for name in data.files}
    arrays = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial.npz")
    np.savez_compressed(partial, allow_pickle=False, **arrays)
    partial.replace(path)
    return arrays


def layout(image_shape: tuple[int, int, int], joints: JointRange, n_joints: int) -> HeadLayout:
    """The learner's layout of a joint-only system (``n_joints`` heads of 3 actions, for the reward
    head's one-hot), with the position head's outputs."""
    low, high = joints
    return HeadLayout(
        image_shape=image_shape,
        joint_low=tuple(float(v) for v in low),
        joint_high=tuple(float(v) for v in high),
        head_actions=(3,) * n_joints,
        sigmoid_heads=(False,) * n_joints,
        privileged_size=POSITION,
    )


def standardise(values: NDArray[np.floating]) -> torch.Tensor:
    values = values.astype(np.float64)
    return torch.from_numpy(((values - values.mean(axis=0)) / values.std(axis=0)).astype(np.float32))


def pretrain(
    model: QNetwork,
    target: str,
    images: NDArray[np.uint8],
    train: Dataset,
    rewards: RewardLabels,
    to_go: NDArray[np.float32],
    updates: int,
    seed: int,
) -> float:
    """Train ``model`` on ``target`` for ``updates`` minibatches of 32; the ms per update."""
    if target == "none":
        return 0.0
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    rng = np.random.default_rng(seed)
    standardised = {
        "reward": standardise(rewards.rewards.reshape(-1)).view(rewards.rewards.shape),
        "to-go": standardise(to_go),
        "truth": standardise(train.vectors),
    }[target]
    start = time.perf_counter()
    for _ in range(updates):
        rows = rng.integers(0, len(images), 32)
        batch_images = torch.from_numpy(np.ascontiguousarray(images[rows]))
        batch_joints = torch.from_numpy(train.joints[rows])
        if target == "reward":
            k = rng.integers(0, rewards.actions.shape[1], 32)
            actions = torch.from_numpy(rewards.actions[rows, k])
            outputs = model.forward_for_training(batch_images, batch_joints, actions)
            assert outputs.reward is not None
            loss = functional.mse_loss(outputs.reward, standardised[rows, k])
        else:
            no_actions = torch.zeros((32, model.layout.n_heads), dtype=torch.int64)  # read by the reward head only
            outputs = model.forward_for_training(batch_images, batch_joints, no_actions)
            predicted = outputs.to_go if target == "to-go" else outputs.position
            assert predicted is not None
            loss = functional.mse_loss(predicted, standardised[rows])
        optimizer.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        optimizer.step()
    return (time.perf_counter() - start) / updates * 1000


@torch.inference_mode()
def features(model: QNetwork, images: NDArray[np.uint8], joints: NDArray[np.float32]) -> torch.Tensor:
    out = [
        model.head_inputs(
            torch.from_numpy(np.ascontiguousarray(images[i : i + 256])), torch.from_numpy(joints[i : i + 256])
        )
        for i in range(0, len(images), 256)
    ]
    return torch.cat(out)


def probe_error(
    train_features: torch.Tensor,
    train: Dataset,
    test_features: torch.Tensor,
    test: Dataset,
    network: NetworkConfig,
    updates: int,
    seed: int,
) -> float:
    """A fresh head (``head_hidden`` ReLU layers, then linear) fitted on frozen features to the true
    vector; its held-out mean Euclidean error (cm)."""
    torch.manual_seed(seed)
    widths = (train_features.shape[1], *network.head_hidden)
    layers: list[nn.Module] = []
    for a, b in itertools.pairwise(widths):
        layers += [nn.Linear(a, b), nn.ReLU()]
    head = nn.Sequential(*layers, nn.Linear(widths[-1], POSITION))
    optimizer = torch.optim.Adam(head.parameters(), lr=1e-3)
    mean, scale = train.vectors.mean(axis=0), train.vectors.std(axis=0)
    targets = torch.from_numpy((train.vectors - mean) / scale)
    rng = np.random.default_rng(seed)
    for _ in range(updates):
        rows = torch.from_numpy(rng.integers(0, len(train_features), 32))
        loss = functional.mse_loss(head(train_features[rows]), targets[rows])
        optimizer.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        optimizer.step()
    with torch.inference_mode():
        predicted = head(test_features).numpy() * scale + mean
    return float(np.linalg.norm(predicted - test.vectors, axis=1).mean() * 100)


def draw(points: list[Point], path: Path, title: str) -> None:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7, 3.6))
    axes = figure.subplots()
    cameras = list(dict.fromkeys(point.camera for point in points))
    width = 0.8 / len(TARGETS)
    for index, target in enumerate(TARGETS):
        found = {point.camera: point.probe_error_cm for point in points if point.target == target}
        xs = [c + (index - (len(TARGETS) - 1) / 2) * width for c in range(len(cameras))]
        axes.bar(xs, [found.get(camera, np.nan) for camera in cameras], width, label=target)
    axes.set_xticks(range(len(cameras)), [f"{camera} camera" for camera in cameras])
    axes.set_ylabel("probe's held-out error (cm)")
    axes.set_title(title, fontsize=8)
    axes.legend(fontsize=8, title="trunk trained on", title_fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=int, default=5000)
    parser.add_argument("--test", type=int, default=1000)
    parser.add_argument("--updates", type=int, default=4000, help="pretraining minibatches per target")
    parser.add_argument("--probe-updates", type=int, default=2000)
    parser.add_argument("--actions", type=int, default=4, help="random actions per reset for the reward labels")
    parser.add_argument("--random-episodes", type=int, default=300)
    parser.add_argument("--pose-noise", type=float, default=0.5)
    parser.add_argument("--cameras", nargs="+", choices=CAMERA_NAMES, default=list(CAMERA_NAMES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results/learning/reward-targets"))
    network_flags(parser)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    network = network_of(args)
    train = cached_dataset(args.train, args.seed, args.pose_noise, None)
    test = cached_dataset(args.test, args.seed + 1, args.pose_noise, None)
    stem = CACHE / f"dataset-n{args.train}-seed{args.seed}-noise{args.pose_noise}-anywhere"
    reward_arrays = cached(
        stem.with_name(stem.name + f"-reward{args.actions}.npz"),
        lambda: dataclasses.asdict(reward_labels(args.train, args.seed, args.pose_noise, args.actions)),
    )
    rewards = RewardLabels(reward_arrays["actions"], reward_arrays["rewards"])
    to_go = cached(
        stem.with_name(stem.name + "-to-go-reach.npz"),
        lambda: {"labels": to_go_labels(args.train, args.seed, args.pose_noise, "reach")},
    )["labels"]
    initial = np.linalg.norm(train.vectors, axis=1)
    print(f"to-go under the oracle reach: correlation with the true d_0 {np.corrcoef(to_go, initial)[0, 1]:.2f}")
    random_to_go = to_go_labels(args.random_episodes, args.seed, args.pose_noise, "random")
    print(
        f"to-go under random actions ({args.random_episodes} episodes): correlation with the true d_0 "
        f"{np.corrcoef(random_to_go, initial[: args.random_episodes])[0, 1]:.2f}"
    )
    env = sawyer_switch_v0.parallel_env()
    joints = joint_range(env)
    n_joints = len(joints[0])
    env.close()
    points = []
    for camera in args.cameras:
        channel = CAMERA_NAMES.index(camera)
        train_images = np.ascontiguousarray(train.images[:, :, :, channel : channel + 1])
        test_images = np.ascontiguousarray(test.images[:, :, :, channel : channel + 1])
        for target in TARGETS:
            torch.manual_seed(args.seed)  # the same initial trunk for every target
            model = QNetwork(
                layout(train_images.shape[1:], joints, n_joints), network, reward_head=True, to_go_head=True
            )
            ms = pretrain(model, target, train_images, train, rewards, to_go, args.updates, args.seed)
            error = probe_error(
                features(model, train_images, train.joints),
                train,
                features(model, test_images, test.joints),
                test,
                network,
                args.probe_updates,
                args.seed,
            )
            points.append(Point(camera, target, error, ms))
            print(f"{camera} camera, trunk trained on {target}: probe {error:.1f} cm ({ms:.1f} ms per update)")
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "probe.csv", records_csv(COLUMNS, [dataclasses.asdict(p) for p in points]))
    mean_error = float(np.linalg.norm(test.vectors - train.vectors.mean(axis=0), axis=1).mean() * 100)
    title = (
        f"probe of frozen trunks: {args.train} train / {args.test} held-out resets, trunk {args.updates} updates, "
        f"probe {args.probe_updates};\npredicting the training mean: {mean_error:.1f} cm"
    )
    draw(points, args.out / "probe.png", title)
    print(f"predicting the training mean: {mean_error:.1f} cm")


if __name__ == "__main__":
    main()
