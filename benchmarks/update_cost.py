"""What one learner update and one acting forward pass cost, per learner setting, side by side.

The cheap screen for a change to the network or its arithmetic before it gets a training run:
a ``SwitchingDQN`` with the default network on the default image size, its buffer filled with
random transitions, then, interleaved over ``--repeats`` rounds so that a noisy machine slows
every setting alike, ``--updates`` gradient steps (``update``: forward, backward, RMSprop,
soft target update, on a minibatch of D) and ``--acts`` batched acting passes for ``--envs``
envs (``q_values_batch``). Prints the median ms of each and its ratio to the first setting,
with the torch CPU capability (bfloat16 is only fast where the CPU has AVX512-BF16 or AMX):

    python benchmarks/update_cost.py [--settings precision=float32 precision=bfloat16]
        [--updates 20] [--acts 50] [--repeats 3] [--envs 4]

A setting is a comma-separated list of ``LearnerConfig`` fields and ``network.``-prefixed
``NetworkConfig`` fields (``field=value``, e.g. ``precision=bfloat16,augment_shift=4``,
``network.coordinate_channels=true`` or ``network.conv_channels=[16,32,16]``), checked as a
config file's sections are. The learner is built as ``train`` builds it for the default
switching run (``build_learner``: the heads and shapes read off the env's spaces), with one
torch thread (``threads`` changes it).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import time
import warnings
from typing import Any

import numpy as np
import torch

from marl_switch.agents import LearnerConfig, NetworkConfig, SwitchingDQN
from marl_switch.agents.replay import Transition
from marl_switch.train import TrainConfig, config_io
from marl_switch.train.config_io import ConfigError
from marl_switch.train.trainer import build_env, build_learner


def parse_setting(text: str) -> dict[str, Any]:
    """``field=value,...`` -> LearnerConfig fields; a value is read as JSON (4, true, 0.5, a list
    such as [16,32,16], whose commas do not split the setting) or else as a string."""
    fields: dict[str, Any] = {}
    for item in filter(None, re.split(r",(?![^\[]*\])", text)):
        name, _, value = item.partition("=")
        try:
            fields[name] = json.loads(value)
        except json.JSONDecodeError:
            fields[name] = value
    return fields


def build(setting: str) -> SwitchingDQN:
    """The default switching run's learner with ``setting`` (checked as a config file's learner section
    is: unknown fields and bad values are refused by name), its head buffer filled with random transitions."""
    fields = parse_setting(setting)
    network = {name.removeprefix("network."): value for name, value in fields.items() if name.startswith("network.")}
    learner = {name: value for name, value in fields.items() if not name.startswith("network.")}
    config = TrainConfig(
        learner=config_io.from_dict(LearnerConfig, learner, "learner."),
        network=config_io.from_dict(NetworkConfig, network, "network."),
    )
    env = build_env(config)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the emulated-bfloat16 warning: measured here
        dqn = build_learner(config, env)
    env.close()
    layout, rng = dqn.layout, np.random.default_rng(0)
    n_joints = len(layout.joint_low)
    for _ in range(dqn.config.buffer_capacity):
        dqn.buffers["head"].add(
            Transition(
                image=rng.integers(0, 256, layout.image_shape, dtype=np.uint8),
                joints=rng.uniform(-1, 1, n_joints).astype(np.float32),
                actions=np.array([int(rng.integers(n)) for n in layout.head_actions]),
                reward=float(rng.normal(0, 0.01)),
                intrinsic=float(rng.uniform()),
                next_image=rng.integers(0, 256, layout.image_shape, dtype=np.uint8),
                next_joints=rng.uniform(-1, 1, n_joints).astype(np.float32),
                terminated=False,
                next_mode=int(rng.integers(len(dqn.modes))),
                privileged=rng.uniform(-1, 1, layout.privileged_size).astype(np.float32),
            )
        )
    return dqn


def per_call_ms(call: Any, count: int) -> float:
    call()  # warm-up: the first call allocates and picks kernels
    start = time.perf_counter()
    for _ in range(count):
        call()
    return (time.perf_counter() - start) / count * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", nargs="+", default=["precision=float32", "precision=bfloat16"])
    parser.add_argument("--updates", type=int, default=20)
    parser.add_argument("--acts", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--envs", type=int, default=4)
    args = parser.parse_args()

    try:
        learners = {setting: build(setting) for setting in args.settings}
    except ConfigError as error:
        raise SystemExit(f"update_cost.py: bad --settings: {error}") from error
    first = learners[args.settings[0]]
    rng = np.random.default_rng(1)
    images = rng.integers(0, 256, (args.envs, *first.layout.image_shape), dtype=np.uint8)
    joints = rng.uniform(-1, 1, (args.envs, len(first.layout.joint_low))).astype(np.float32)

    update_ms: dict[str, list[float]] = {setting: [] for setting in args.settings}
    act_ms: dict[str, list[float]] = {setting: [] for setting in args.settings}
    for _ in range(args.repeats):
        for setting, dqn in learners.items():
            # _sample: the minibatch as the learner draws it (with augment_shift when a setting asks for it)
            update_ms[setting].append(per_call_ms(lambda d=dqn: d.update("head", d._sample("head")), args.updates))
            act_ms[setting].append(per_call_ms(lambda d=dqn: d.q_values_batch("head", images, joints), args.acts))

    height, width, _ = first.layout.image_shape
    network = TrainConfig().network
    print(
        f"torch {torch.__version__}, CPU capability {torch.backends.cpu.get_cpu_capability()}, "
        f"{torch.get_num_threads()} thread(s) (LearnerConfig.threads); the default switching run's learner: "
        f"images {height}x{width}, conv {network.conv_channels}, heads {network.head_hidden}, batch "
        f"{first.config.batch_size}; acting for {args.envs} envs; median of {args.repeats} interleaved rounds"
    )
    base = args.settings[0]
    base_update, base_act = statistics.median(update_ms[base]), statistics.median(act_ms[base])
    print(f"| setting | ms per update | x {base} | ms per acting pass | x {base} |")
    print("|---|---|---|---|---|")
    for setting in args.settings:
        update, act = statistics.median(update_ms[setting]), statistics.median(act_ms[setting])
        print(f"| {setting} | {update:.1f} | {update / base_update:.2f} | {act:.2f} | {act / base_act:.2f} |")


if __name__ == "__main__":
    main()
