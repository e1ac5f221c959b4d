"""Picture each camera fault kind as the agents see it.

One row per kind (none, blackout, freeze, noise): the head and wrist images the agents get at
two moments of the same seeded episode, with both cameras failed from reset on (``mean_outage
inf``) so every image of a row shows its kind. The arm reaches for the cube (the oracle
reference controller), so a live view changes between the moments and a frozen one does not.

    python examples/fault_views.py --seed 0 --out docs/images/fault_views.png
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from marl_switch.control.controllers import make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.faults import FAULT_KINDS, CameraFaults, FaultConfig, FaultKind
from marl_switch.sim.cameras import CAMERA_NAMES

NOISE_LEVEL = 40.0
"""Gray levels of the pictured noise fault."""
LABEL_HEIGHT = 16


def always(kind: FaultKind) -> CameraFaults:
    """A camera failed with ``kind`` from reset on (none: a working camera)."""
    if kind == "none":
        return CameraFaults()
    return CameraFaults(kind=kind, mean_outage=math.inf, noise_level=NOISE_LEVEL if kind == "noise" else 0.0)


def images(kind: FaultKind, seed: int, moments: tuple[int, ...]) -> dict[int, np.ndarray]:
    """Step -> the (H, W, 2) head and wrist images the agents got, with both cameras failed by ``kind``."""
    faults = FaultConfig(head=always(kind), hand=always(kind))
    env = sawyer_switch_v0.parallel_env(  # a tiny success radius: the episode lasts to the last moment
        cameras="both", faults=faults, max_cycles=max(moments) + 1, success_radius=0.001
    )
    model = ArmModel(env.config)
    oracle = make_controller("oracle", env.config, model)
    observations, infos = env.reset(seed=seed)
    seen = {0: np.asarray(observations["joint_0"]["image"])}
    step = 0
    while env.agents and step < max(moments):
        chosen = oracle.decide(observations["joint_0"], infos["joint_0"])
        observations, _, _, _, infos = env.step(dict(zip(env.agents, chosen.tolist(), strict=True)))
        step += 1
        seen[step] = np.asarray(observations["joint_0"]["image"])
    env.close()
    model.close()
    return {moment: seen[moment] for moment in moments if moment in seen}


def picture(seed: int = 0, moments: tuple[int, ...] = (0, 12), scale: int = 2) -> Image.Image:
    """The grid: a row per fault kind; per camera, one image per moment."""
    rows = []
    for kind in FAULT_KINDS:
        shots = images(kind, seed, moments)
        tiles = [shots[moment][..., CAMERA_NAMES.index(camera)] for camera in CAMERA_NAMES for moment in moments]
        rows.append((kind, np.concatenate(tiles, axis=1)))
    height, width = rows[0][1].shape
    canvas = Image.new("L", (width * scale, (height * scale + LABEL_HEIGHT) * len(rows) + LABEL_HEIGHT), 255)
    draw = ImageDraw.Draw(canvas)
    tile = width * scale // (len(CAMERA_NAMES) * len(moments))
    for index, (camera, moment) in enumerate((c, m) for c in CAMERA_NAMES for m in moments):
        draw.text((index * tile + 4, 2), f"{'wrist' if camera == 'hand' else camera}, step {moment}", fill=0)
    for row, (kind, strip) in enumerate(rows):
        top = LABEL_HEIGHT + row * (height * scale + LABEL_HEIGHT)
        label = kind if kind != "noise" else f"noise ({NOISE_LEVEL:g} gray levels)"
        draw.text((4, top + 2), "no fault" if kind == "none" else label, fill=0)
        enlarged = Image.fromarray(strip).resize((width * scale, height * scale), Image.Resampling.NEAREST)
        canvas.paste(enlarged, (0, top + LABEL_HEIGHT))
    return canvas


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--moments", type=int, nargs="+", default=[0, 12], help="steps to show")
    parser.add_argument("--scale", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("out/fault_views.png"))
    args = parser.parse_args()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    picture(args.seed, tuple(args.moments), args.scale).save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
