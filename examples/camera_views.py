"""Save what the robot sees over one episode: third-person view beside both camera images.

Writes a PNG with a few moments of the episode stacked top to bottom, and an animated
GIF of every step. The camera column shows the head (top) and hand (bottom) images as
the agents receive them (grayscale); a green border marks the camera being observed.
The switcher here alternates cameras every few steps and the joints act randomly.

    python examples/camera_views.py --seed 0 --out out/camera_views.png
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import SWITCH_TO_HAND, SWITCH_TO_HEAD, SWITCHER
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv


def record(
    seed: int, switch_every: int = 5, cube: tuple[float, float] | None = None, **overrides: Any
) -> list[np.ndarray]:
    """Frames of one episode; ``cube`` places the cube at reset (x, y in m)."""
    env = sawyer_switch_v0.parallel_env(render_mode="rgb_array", **overrides)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed, options={"cube_position": cube} if cube is not None else None)
    frames = [render(env)]
    step = 0
    while env.agents:
        actions = {agent: int(rng.integers(3)) for agent in env.agents if agent != SWITCHER}
        if SWITCHER in env.agents:
            actions[SWITCHER] = SWITCH_TO_HAND if (step // switch_every) % 2 == 0 else SWITCH_TO_HEAD
        env.step(actions)
        frames.append(render(env))
        step += 1
    env.close()
    return frames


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
    parser.add_argument("--out", type=Path, default=Path("out/camera_views.png"))
    args = parser.parse_args()
    frames = record(args.seed, cube=tuple(args.cube) if args.cube else None)
    gif = save(frames, args.out, args.moments)
    print(f"saved {args.moments} moments to {args.out} and {len(frames)} frames to {gif}")


if __name__ == "__main__":
    main()
