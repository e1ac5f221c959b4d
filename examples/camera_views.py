"""Save what the robot sees over one episode: third-person view beside the camera images.

Writes a PNG with a few moments of the episode stacked top to bottom, and an animated
GIF of every step. A camera column shows the head (top) and wrist (bottom) images as
the agents receive them (grayscale); a green border marks the camera being observed.
The switcher alternates cameras every few steps; the joints reach for the cube (the
oracle reference controller of ``marl-switch diagnose``) or act randomly (``--policy``).
``--mount both`` (the default) plays the episode with each wrist camera mount and adds
a second column: the eye-in-hand wrist camera (the default) in the first, the published
one in the second.

    python examples/camera_views.py --seed 0 --out out/camera_views.png
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import JOINT_AGENTS, SWITCH_TO_HAND, SWITCH_TO_HEAD, SWITCHER
from marl_switch.envs.rendering import camera_column_width
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.cameras import HandCameraMount
from marl_switch.sim.world import SimConfig

MOUNTS: tuple[HandCameraMount, ...] = ("eye_in_hand", "published")


def record(
    seed: int,
    switch_every: int = 5,
    cube: tuple[float, float] | None = None,
    policy: str = "oracle",
    mount: HandCameraMount = "eye_in_hand",
    **overrides: Any,
) -> list[np.ndarray]:
    """Frames of one episode with the wrist camera at ``mount``; ``cube`` places the cube at reset
    (x, y in m); ``overrides`` are other env config fields."""
    sim = dataclasses.replace(overrides.pop("sim", SimConfig()), hand_camera_mount=mount)
    env = sawyer_switch_v0.parallel_env(render_mode="rgb_array", sim=sim, **overrides)
    rng = np.random.default_rng(seed)
    observations, infos = env.reset(seed=seed, options={"cube_position": cube} if cube is not None else None)
    reach = oracle(env) if policy == "oracle" else None
    frames = [render(env)]
    step = 0
    while env.agents:
        if reach is not None:
            chosen = reach.decide(observations["joint_0"], infos["joint_0"])
            actions = {agent: int(chosen[index]) for index, agent in enumerate(JOINT_AGENTS)}
        else:
            actions = {agent: int(rng.integers(3)) for agent in JOINT_AGENTS}
        actions[SWITCHER] = SWITCH_TO_HAND if (step // switch_every) % 2 == 0 else SWITCH_TO_HEAD
        observations, _, _, _, infos = env.step(actions)
        frames.append(render(env))
        step += 1
    env.close()
    return frames


def oracle(env: SawyerSwitchEnv) -> Any:
    """The reference controller that knows where the cube is (it reaches greedily for it)."""
    from marl_switch.control.controllers import make_controller
    from marl_switch.control.reaching import ArmModel

    return make_controller("oracle", env.config, ArmModel(env.config))


def side_by_side(first: list[np.ndarray], second: list[np.ndarray]) -> list[np.ndarray]:
    """``first``'s frames with ``second``'s camera column added on the right (the same episode)."""
    column = camera_column_width(first[0].shape[0])
    return [np.concatenate([a, b[:, -column:]], axis=1) for a, b in zip(first, second, strict=True)]


def render(env: SawyerSwitchEnv) -> np.ndarray:
    frame = env.render()
    assert frame is not None, "the env was built with render_mode='rgb_array'"
    return frame


def save(frames: list[np.ndarray], png: Path, moments: int) -> Path:
    png.parent.mkdir(parents=True, exist_ok=True)
    picks = np.linspace(0, len(frames) - 1, moments).round().astype(int)
    Image.fromarray(np.concatenate([frames[i] for i in picks], axis=0)).save(png)
    gif = png.with_suffix(".gif")
    images = [Image.fromarray(frame) for frame in frames]
    images[0].save(gif, save_all=True, append_images=images[1:], duration=100, loop=0)
    return gif


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--moments", type=int, default=3, help="moments of the episode in the PNG")
    parser.add_argument("--cube", type=float, nargs=2, metavar=("X", "Y"), help="cube start (m), default: drawn")
    parser.add_argument("--policy", choices=("oracle", "random"), default="oracle", help="how the joints act")
    parser.add_argument(
        "--mount", choices=(*MOUNTS, "both"), default="both", help="wrist camera mount(s) (default: both, side by side)"
    )
    parser.add_argument("--out", type=Path, default=Path("out/camera_views.png"))
    args = parser.parse_args()
    cube = tuple(args.cube) if args.cube else None
    mounts = MOUNTS if args.mount == "both" else (args.mount,)
    episodes = [record(args.seed, cube=cube, policy=args.policy, mount=mount) for mount in mounts]
    frames = side_by_side(*episodes) if len(episodes) == 2 else episodes[0]
    gif = save(frames, args.out, args.moments)
    print(f"saved {args.moments} moments to {args.out} and {len(frames)} frames to {gif}")


if __name__ == "__main__":
    main()
