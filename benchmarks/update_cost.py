"""What one learner update and one acting forward pass cost, per learner setting, side by side.

The cheap screen for a change to the network or its arithmetic before it gets a training run:
a ``SwitchingDQN`` with the default network on the default image size, its buffer filled with
random transitions, then, interleaved over ``--repeats`` rounds so that a noisy machine slows
every setting alike, ``--updates`` gradient steps (``update``: forward, backward, RMSprop,
soft target update, on a minibatch of D) and ``--acts`` batched acting passes for ``--envs``
envs (``q_values_batch``). Prints the median ms of each and its ratio to the first setting,
with the torch CPU capability (bfloat16 is only fast where the CPU has AVX512-BF16 or AMX):

    python benchmarks/update_cost.py [--settings precision=float32 precision=bfloat16]
        [--updates 20] [--acts 50] [--repeats 3] [--envs 4] [--threads 1]

A setting is a comma-separated list of ``LearnerConfig`` fields (``field=value``), parsed as
the ``--learner.*`` flags are (e.g. ``precision=bfloat16,augment_shift=4``).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from typing import Any

import numpy as np
import torch

from marl_switch.agents import LearnerConfig, NetworkConfig, SwitchingDQN
from marl_switch.agents.networks import HeadLayout
from marl_switch.agents.replay import Transition
from marl_switch.envs.config import SawyerSwitchConfig


def parse_setting(text: str) -> dict[str, Any]:
    """``field=value,...`` -> LearnerConfig fields, each value converted to the type of the field's default."""
    defaults = LearnerConfig()
    fields: dict[str, Any] = {}
    for item in filter(None, text.split(",")):
        name, _, value = item.partition("=")
        if not hasattr(defaults, name):
            raise SystemExit(f"unknown LearnerConfig field {name!r} in setting {text!r}")
        kind = type(getattr(defaults, name))
        fields[name] = (value.lower() in ("1", "true", "yes")) if kind is bool else kind(value)
    return fields


def build(fields: dict[str, Any], layout: HeadLayout, network: NetworkConfig) -> SwitchingDQN:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the emulated-bfloat16 warning: measured here
        dqn = SwitchingDQN(
            layout,
            ("head", "hand"),
            switcher_head=layout.n_heads - 1,
            network=network,
            learner=LearnerConfig(**fields),
            seed=0,
        )
    rng = np.random.default_rng(0)
    height, width, channels = layout.image_shape
    for _ in range(dqn.config.buffer_capacity):
        dqn.buffers["head"].add(
            Transition(
                image=rng.integers(0, 256, (height, width, channels), dtype=np.uint8),
                joints=rng.uniform(-1, 1, 7).astype(np.float32),
                actions=np.array([int(rng.integers(n)) for n in layout.head_actions]),
                reward=float(rng.normal(0, 0.01)),
                intrinsic=float(rng.uniform()),
                next_image=rng.integers(0, 256, (height, width, channels), dtype=np.uint8),
                next_joints=rng.uniform(-1, 1, 7).astype(np.float32),
                terminated=False,
                next_mode=int(rng.integers(2)),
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
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    env = SawyerSwitchConfig()
    height, width = env.image_size
    joint = (-3.0,) * 7, (3.0,) * 7
    layout = HeadLayout(
        image_shape=(height, width, 1),
        joint_low=joint[0],
        joint_high=joint[1],
        head_actions=(3,) * 8,
        sigmoid_heads=(False,) * 7 + (True,),
        sigmoid_scale=10.0,
    )
    network = NetworkConfig()
    learners = {setting: build(parse_setting(setting), layout, network) for setting in args.settings}
    rng = np.random.default_rng(1)
    images = rng.integers(0, 256, (args.envs, height, width, 1), dtype=np.uint8)
    joints = rng.uniform(-1, 1, (args.envs, 7)).astype(np.float32)

    update_ms: dict[str, list[float]] = {setting: [] for setting in args.settings}
    act_ms: dict[str, list[float]] = {setting: [] for setting in args.settings}
    for _ in range(args.repeats):
        for setting, dqn in learners.items():
            update_ms[setting].append(per_call_ms(lambda d=dqn: d.update("head", d._sample("head")), args.updates))
            act_ms[setting].append(per_call_ms(lambda d=dqn: d.q_values_batch("head", images, joints), args.acts))

    print(
        f"torch {torch.__version__}, CPU capability {torch.backends.cpu.get_cpu_capability()}, "
        f"{args.threads} thread(s); "
        f"images {height}x{width}, conv {network.conv_channels}, heads {network.head_hidden}, batch "
        f"{LearnerConfig().batch_size}; acting for {args.envs} envs; median of {args.repeats} interleaved rounds"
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
