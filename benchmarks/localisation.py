"""Can a trunk find the cube? Supervised localisation from one camera image, the screen before RL.

A representation that cannot learn where the cube is when it is told, within the updates a run
makes, will not learn it from a reward either. This benchmark draws a dataset of env resets
over varied arm poses and cube positions (each joint uniform within +-``--pose-noise`` rad of
the start pose; the cube uniform over the workspace, or with ``--near D`` within D m of the
tip's ground point, the states of an approach; either way the joint angles alone do not point
at the cube as they do along a reach) and renders both cameras at each (the env's
``cameras="both"`` mode). It then trains, for each input, the learner's own ``QNetwork`` (the
CNN trunk of ``NetworkConfig`` plus one head, 512-100 units) to regress the tip-to-cube vector
(cube centre minus gripper tip, world frame, standardised) with Adam and minibatches of 32, and
reports the held-out error (mean Euclidean distance, cm) after each of ``--checkpoints``
updates, beside the same head on the joint angles alone and the training mean (no input), and
the ms per update measured in the same run:

    python benchmarks/localisation.py [--train 5000] [--test 1000] [--checkpoints 250 1000 4000]
        [--pose-noise 0.5] [--near D] [--network.conv-channels 16 32 4 ...] [--reconstruction-weight W]
        [--labels hindsight] [--out results/localisation]

``--labels hindsight`` trains on the labels a learner without position labels has (issue 42):
each training sample's cube is the hindsight fit (``HindsightSetup.fit``, the learner's own:
its window, residual guard and workspace bound) of a labelling episode of random actions played from the
same reset (same pose and cube, no images needed), its first point's label; samples whose fit
is not trusted are left out of training, as the learner's loss leaves them out. The held-out
error is always against the true cube.

The dataset is cached under ``out/localisation/`` (ignored by git); results go to ``--out``
(``errors.csv``, one row per input and checkpoint; written atomically) and a figure of error
against updates. Every ``NetworkConfig`` field is a flag, so a new trunk is screened by naming it.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from tqdm import tqdm

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.agents.networks import HeadLayout, QNetwork
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.results import atomic_write_text, records_csv
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train.hindsight_labels import HindsightSetup

CACHE = Path("out/localisation")
COLUMNS = ("input", "updates", "error_cm", "ms_per_update")
INPUTS = (*CAMERA_NAMES, "joints only", "the mean")


@dataclasses.dataclass(frozen=True)
class Dataset:
    images: NDArray[np.uint8]
    """(N, H, W, cameras): both cameras' images of each sample, in ``CAMERA_NAMES`` order."""
    joints: NDArray[np.float32]
    vectors: NDArray[np.float32]
    """(N, 3): cube centre minus gripper tip (m), world frame."""
    targets: NDArray[np.float32] | None = None
    """(N, 3): what training regresses instead of ``vectors`` (``--labels hindsight``: the fitted
    cube minus the tip, NaN rows where the fit was not trusted); None: the true vectors."""


@dataclasses.dataclass(frozen=True)
class Point:
    """One input's held-out error after some updates (one row of errors.csv)."""

    input: str
    updates: int
    error_cm: float
    ms_per_update: float


JointRange = tuple[NDArray[np.float32], NDArray[np.float32]]


def joint_range(env: SawyerSwitchEnv) -> JointRange:
    """The joint angles' observation bounds (rad)."""
    space = env.observation_space(env.possible_agents[0])
    assert isinstance(space, spaces.Dict)
    joints = space["joints"]
    assert isinstance(joints, spaces.Box)
    return joints.low, joints.high


def _starts(
    env: SawyerSwitchEnv, samples: int, seed: int, pose_noise: float, near: float | None
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The (pose, cube) of each sample drawn from ``seed``: the same in any env of the default task."""
    low, high = joint_range(env)
    rng = np.random.default_rng(seed)
    observations, _ = env.reset(seed=seed)
    start = observations[env.possible_agents[0]]["joints"].astype(np.float64)
    workspace = env.config.workspace
    centre, half = np.array(workspace.center), np.array(workspace.half_extents)
    for _ in range(samples):
        pose = np.clip(start + rng.uniform(-pose_noise, pose_noise, start.shape), low, high)
        cube = centre + rng.uniform(-half, half)
        if near is not None:
            _, infos = env.reset(seed=seed, options={"joint_angles": pose.tolist(), "cube_position": tuple(cube)})
            tip = infos[env.possible_agents[0]]["end_effector"][:2]
            cube = np.clip(tip + rng.uniform(-near, near, 2), centre - half, centre + half)
        yield pose, cube


def draw_dataset(samples: int, seed: int, pose_noise: float, near: float | None) -> Dataset:
    """``samples`` resets of the default task in the ``both`` camera mode, with their images and targets.

    ``near``: the cube within +-``near`` m (x and y) of the gripper tip's ground point, kept on
    the workspace, instead of anywhere on it: the states of an approach, where the eye-in-hand
    camera can see the cube, without the joint angles of a reach pointing at it."""
    env = sawyer_switch_v0.parallel_env(cameras="both", start_joint_noise=0.0)
    images, joints, vectors = [], [], []
    starts = _starts(env, samples, seed, pose_noise, near)
    for index, (pose, cube) in enumerate(tqdm(starts, total=samples, desc=f"dataset (seed {seed})", unit="reset")):
        observations, infos = env.reset(
            seed=seed * 1_000_003 + index, options={"joint_angles": pose.tolist(), "cube_position": tuple(cube)}
        )
        agent = env.possible_agents[0]
        images.append(observations[agent]["image"])
        joints.append(observations[agent]["joints"])
        vectors.append(infos[agent]["cube"] - infos[agent]["end_effector"])
    env.close()
    return Dataset(np.stack(images), np.stack(joints).astype(np.float32), np.stack(vectors).astype(np.float32))


def hindsight_targets(dataset: Dataset, seed: int, pose_noise: float, near: float | None) -> NDArray[np.float32]:
    """The hindsight label of each sample of ``draw_dataset(samples, seed, pose_noise, near)``,
    as the fitted cube minus the tip: a labelling episode of random joint actions from the same
    reset (``draw_dataset`` draws the same poses and cubes again from its seed), fitted as the
    learner fits (``LearnerConfig``'s window and residual guard); NaN where no trusted label."""
    learner = LearnerConfig()
    env = sawyer_switch_v0.parallel_env(cameras="head", image_size=(8, 8), start_joint_noise=0.0)
    setup = HindsightSetup.for_task(learner, env.config)
    rng = np.random.default_rng(seed + 7_919)
    targets = np.full((len(dataset.vectors), 3), np.nan, np.float32)
    agent = env.possible_agents[0]
    starts = list(_starts(env, len(dataset.vectors), seed, pose_noise, near))
    for index, (pose, cube) in enumerate(tqdm(starts, desc="labels", unit="episode")):
        options = {"joint_angles": pose.tolist(), "cube_position": tuple(cube)}
        _, infos = env.reset(seed=seed * 1_000_003 + index, options=options)
        tips, rewards, success = [infos[agent]["end_effector"]], [], False
        while env.agents and len(tips) < learner.hindsight_window:
            actions = {name: int(rng.integers(int(env.action_space(name).n))) for name in env.agents}
            _, reward, terminations, _, infos = env.step(actions)
            tips.append(infos[agent]["end_effector"])
            rewards.append(np.float32(reward[agent]))
            success = bool(terminations[agent])
        if len(tips) < 3:
            continue
        fitted = setup.fit(np.array(tips), np.array(rewards, dtype=np.float64), success=success)[0]
        if np.isfinite(fitted).all():
            targets[index] = np.array([*fitted, setup.plane_z]) - tips[0]
    env.close()
    return targets


def cached_dataset(samples: int, seed: int, pose_noise: float, near: float | None, labels: str = "truth") -> Dataset:
    where = "anywhere" if near is None else f"near{near}"
    path = CACHE / f"dataset-n{samples}-seed{seed}-noise{pose_noise}-{where}.npz"
    if path.exists():
        with np.load(path) as data:
            dataset = Dataset(data["images"], data["joints"], data["vectors"])
    else:
        dataset = draw_dataset(samples, seed, pose_noise, near)
        CACHE.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(".partial.npz")
        np.savez_compressed(partial, images=dataset.images, joints=dataset.joints, vectors=dataset.vectors)
        partial.replace(path)
    if labels == "truth":
        return dataset
    labels_path = path.with_name(path.stem + f"-{labels}.npy")
    if labels_path.exists():
        targets = np.load(labels_path)
    else:
        targets = hindsight_targets(dataset, seed, pose_noise, near)
        partial = labels_path.with_suffix(".partial.npy")
        np.save(partial, targets)
        partial.replace(labels_path)
    return dataclasses.replace(dataset, targets=targets)


def layout_for(image_shape: tuple[int, int, int] | None, joints: JointRange) -> HeadLayout:
    """One linear head of 3 outputs (the vector) on the trunk (or on the joints alone: ``None``)."""
    low, high = joints
    return HeadLayout(
        image_shape=image_shape or (1, 1, 1),
        joint_low=tuple(float(v) for v in low),
        joint_high=tuple(float(v) for v in high),
        head_actions=(3,),
        sigmoid_heads=(False,),
        image_input=image_shape is not None,
    )


def fit(
    camera: int | None,
    train: Dataset,
    test: Dataset,
    network: NetworkConfig,
    checkpoints: list[int],
    seed: int,
    joints: JointRange,
    reconstruction_weight: float = 0.0,
) -> tuple[list[float], float]:
    """Held-out error (cm) after each checkpoint's updates, and the ms per update.

    ``reconstruction_weight`` > 0 (with a camera): the regression's loss plus that weight times the
    squared error of the learner's image decoder (``LearnerConfig.reconstruction_weight``), as an
    RL update adds it to the TD loss."""
    height, width = train.images.shape[1:3]
    torch.manual_seed(seed)
    decoder = reconstruction_weight > 0 and camera is not None
    model = QNetwork(layout_for((height, width, 1) if camera is not None else None, joints), network, decoder=decoder)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    vectors = train.vectors if train.targets is None else train.targets
    usable = np.flatnonzero(np.isfinite(vectors).all(axis=1))  # hindsight: the trusted labels only
    mean, scale = vectors[usable].mean(axis=0), vectors[usable].std(axis=0)
    targets = torch.from_numpy((vectors - mean) / scale)
    rng = np.random.default_rng(seed)
    channel = slice(camera, camera + 1) if camera is not None else slice(0, 1)

    def predict(data: Dataset) -> NDArray[np.float32]:
        with torch.inference_mode():
            out = [
                model(
                    torch.from_numpy(np.ascontiguousarray(data.images[i : i + 256, :, :, channel])),
                    torch.from_numpy(data.joints[i : i + 256]),
                )[:, 0]
                for i in range(0, len(data.vectors), 256)
            ]
        predicted: NDArray[np.float32] = torch.cat(out).numpy() * scale + mean
        return predicted

    errors, seconds, done = [], 0.0, 0
    for checkpoint in checkpoints:
        start = time.perf_counter()
        for _ in range(checkpoint - done):
            rows = usable[rng.integers(0, len(usable), 32)]
            images = torch.from_numpy(np.ascontiguousarray(train.images[rows][:, :, :, channel]))
            q, _, reconstructed, _, _ = model.forward_for_training(images, torch.from_numpy(train.joints[rows]))
            loss = torch.nn.functional.mse_loss(q[:, 0], targets[rows])
            if reconstructed is not None and model.decoder is not None:
                pixels = model.decoder.target(images)
                loss = loss + reconstruction_weight * torch.nn.functional.mse_loss(reconstructed, pixels)
            optimizer.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimizer.step()
        seconds += time.perf_counter() - start
        done = checkpoint
        errors.append(float(np.linalg.norm(predict(test) - test.vectors, axis=1).mean() * 100))
    return errors, seconds / done * 1000


def draw(points: list[Point], path: Path, title: str) -> None:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7, 4))
    axes = figure.subplots()
    for name in INPUTS:
        found = [point for point in points if point.input == name]
        if not found:
            continue
        if name == "the mean":
            axes.axhline(found[0].error_cm, color="gray", linestyle=":", label=name)
            continue
        axes.plot([p.updates for p in found], [p.error_cm for p in found], marker="o", label=name)
    axes.set_xscale("log")
    axes.set_xlabel("supervised updates (batch 32, Adam 1e-3)")
    axes.set_ylabel("held-out error (cm)")
    axes.set_title(title, fontsize=8)
    axes.legend(fontsize=8)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)


def table(points: list[Point], checkpoints: list[int]) -> str:
    lines = ["| input | " + " | ".join(f"after {n}" for n in checkpoints) + " | ms per update |"]
    lines.append("|---|" + "---|" * len(checkpoints) + "---|")
    for name in INPUTS:
        found = [point for point in points if point.input == name]
        if not found:
            continue
        if name == "the mean":
            lines.append(f"| {name} | " + " | ".join(f"{found[0].error_cm:.1f}" for _ in checkpoints) + " | |")
        else:
            cells = " | ".join(f"{point.error_cm:.1f}" for point in found)
            lines.append(f"| {name} | {cells} | {found[0].ms_per_update:.1f} |")
    return "\n".join(lines)


def network_flags(parser: argparse.ArgumentParser) -> None:
    """``--network.<field>`` for NetworkConfig's integer and integer-tuple fields (default: NetworkConfig's)."""
    for field in dataclasses.fields(NetworkConfig):
        default = getattr(NetworkConfig(), field.name)
        flag = f"--network.{field.name.replace('_', '-')}"
        if isinstance(default, tuple):
            parser.add_argument(flag, dest=field.name, type=int, nargs="+", default=list(default))
        elif isinstance(default, bool):
            parser.add_argument(flag, dest=field.name, choices=("true", "false"), default=str(default).lower())
        elif isinstance(default, int):
            parser.add_argument(flag, dest=field.name, type=int, default=default)


def network_of(args: argparse.Namespace) -> NetworkConfig:
    fields: dict[str, Any] = {}
    for field in dataclasses.fields(NetworkConfig):
        value = getattr(args, field.name, None)
        if value in ("true", "false"):
            value = value == "true"
        if value is not None:
            fields[field.name] = tuple(value) if isinstance(value, list) else value
    return NetworkConfig(**fields)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=int, default=5000)
    parser.add_argument("--test", type=int, default=1000)
    parser.add_argument("--checkpoints", type=int, nargs="+", default=[250, 1000, 4000])
    parser.add_argument("--pose-noise", type=float, default=0.5, help="rad about the start pose, each joint")
    parser.add_argument(
        "--near", type=float, default=None, help="cube within +-NEAR m of the tip's ground point (default: anywhere)"
    )
    parser.add_argument(
        "--inputs",
        nargs="+",
        choices=INPUTS[:-1],
        default=list(INPUTS[:-1]),
        help="what to regress from (default: all)",
    )
    parser.add_argument(
        "--reconstruction-weight",
        type=float,
        default=0.0,
        help="add the image decoder's squared error, times this, to each camera's loss (SAC-AE; default 0: none)",
    )
    parser.add_argument(
        "--labels",
        choices=("truth", "hindsight"),
        default="truth",
        help="what training regresses: the true cube (default) or its hindsight fit (issue 42)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results/localisation"))
    parser.add_argument("--figure", type=Path, default=None, help="default: OUT/localisation.png")
    network_flags(parser)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    network = network_of(args)
    checkpoints = sorted(set(args.checkpoints))

    train = cached_dataset(args.train, args.seed, args.pose_noise, args.near, args.labels)
    if train.targets is not None:
        labelled = np.isfinite(train.targets).all(axis=1)
        off = np.linalg.norm(train.targets[labelled] - train.vectors[labelled], axis=1) * 100
        print(
            f"{args.labels} labels: {labelled.mean():.2f} of the training samples labelled, "
            f"{np.median(off):.1f} cm median / {np.percentile(off, 90):.1f} cm 90th percentile from the truth"
        )
    test = cached_dataset(args.test, args.seed + 1, args.pose_noise, args.near)
    env = sawyer_switch_v0.parallel_env()
    joints = joint_range(env)
    env.close()

    mean_error = float(np.linalg.norm(test.vectors - train.vectors.mean(axis=0), axis=1).mean() * 100)
    # the mean row: the true training mean, so that it reads the same whatever the labels
    points = [Point("the mean", 0, mean_error, 0.0)]
    for name in args.inputs:
        camera = CAMERA_NAMES.index(name) if name in CAMERA_NAMES else None
        errors, ms = fit(camera, train, test, network, checkpoints, args.seed, joints, args.reconstruction_weight)
        points += [Point(name, n, error, ms) for n, error in zip(checkpoints, errors, strict=True)]
        print(f"{name}: " + ", ".join(f"{e:.1f} cm after {n}" for n, e in zip(checkpoints, errors, strict=True)))
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "errors.csv", records_csv(COLUMNS, [dataclasses.asdict(p) for p in points]))
    title = (
        f"tip-to-cube regression, {args.train} train / {args.test} held-out resets, joints +-{args.pose_noise} rad, "
        f"cube {'anywhere' if args.near is None else f'within {args.near} m of the tip'};\n"
        f"conv {network.conv_channels}, heads {network.head_hidden}"
        + (", coordinate channels" if network.coordinate_channels else "")
        + (", spatial softmax" if network.spatial_softmax else "")
        + (f", image reconstruction x {args.reconstruction_weight}" if args.reconstruction_weight else "")
        + (f", trained on {args.labels} labels" if args.labels != "truth" else "")
    )
    draw(points, args.figure or args.out / "localisation.png", title)
    print(table(points, checkpoints))


if __name__ == "__main__":
    main()
