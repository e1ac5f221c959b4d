"""Random agents in the Sawyer camera-switching env: episode statistics and a picture.

Every agent samples its action uniformly. For each episode this prints the return
(sum of r_ext, the same for every agent), start and final distance, the paper's
tracking error (eq. 15), success, how often the hand camera was active, and how often
each camera could see the cube. It saves the last episode as a strip of frames.

    python examples/random_rollout.py --episodes 5 --seed 0 --out out/random_rollout.png
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image
from tqdm import tqdm

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv

COLUMNS = ("return", "start_m", "final_m", "track_err", "success", "hand_used", "head_sees", "hand_sees")


def rollout(
    episodes: int, seed: int, frames_per_picture: int = 4, **overrides: Any
) -> tuple[list[dict[str, float]], list[np.ndarray]]:
    """Run random episodes; return per-episode statistics and frames of the last episode."""
    env = sawyer_switch_v0.parallel_env(render_mode="rgb_array", **overrides)
    rng = np.random.default_rng(seed)
    rows, frames = [], []
    for episode in tqdm(range(episodes), desc="random rollout", unit="episode"):
        _, infos = env.reset(seed=seed + episode)
        start = infos["joint_0"]["distance"]
        total, hand_steps, head_sees, hand_sees = 0.0, 0, 0, 0
        last = episode == episodes - 1  # only the last episode is pictured
        frames = [render(env)] if last else []
        while env.agents:
            actions = {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents}
            _, rewards, _, _, infos = env.step(actions)
            info = infos["joint_0"]
            total += rewards["joint_0"]
            hand_steps += info["camera"] == "hand"
            head_sees += info["cube_visible"]["head"]
            hand_sees += info["cube_visible"]["hand"]
            if last:
                frames.append(render(env))
        steps = info["step"]
        rows.append(
            {
                "return": total,
                "start_m": start,
                "final_m": info["distance"],
                "track_err": info["tracking_error"],
                "success": float(info["is_success"]),
                "hand_used": hand_steps / steps,
                "head_sees": head_sees / steps,
                "hand_sees": hand_sees / steps,
            }
        )
    env.close()
    picks = np.linspace(0, len(frames) - 1, frames_per_picture).round().astype(int)
    return rows, [frames[i] for i in picks]


def render(env: SawyerSwitchEnv) -> np.ndarray:
    frame = env.render()
    assert frame is not None, "the env was built with render_mode='rgb_array'"
    return frame


def print_table(rows: list[dict[str, float]]) -> None:
    print("episode " + " ".join(f"{name:>9}" for name in COLUMNS))
    for index, row in enumerate(rows):
        print(f"{index:>7} " + " ".join(f"{row[name]:>9.4f}" for name in COLUMNS))
    print("   mean " + " ".join(f"{statistics.fmean(r[name] for r in rows):>9.4f}" for name in COLUMNS))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out/random_rollout.png"))
    args = parser.parse_args()
    rows, frames = rollout(args.episodes, args.seed)
    print_table(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(frames, axis=0)).save(args.out)
    print(f"saved {len(frames)} frames of the last episode (top: start, bottom: end) to {args.out}")


if __name__ == "__main__":
    main()
