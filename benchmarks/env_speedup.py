"""Env steps per second against an earlier commit, and cube visibility against its renders.

Both trees are measured in one run on the same machine: the base commit is checked out
into a temporary folder (``git archive``, benchmarks/runner.py), and every measurement runs in a fresh subprocess that
imports ``marl_switch`` from one tree (checked), so neither tree's import state or
caches leak into the other's. Repetitions alternate between the trees (and which goes
first), so machine noise hits both alike; the speed-up is the ratio of the medians.

Each measurement steps the default env (``SawyerSwitchConfig()``) with the same seeded
random actions and reports wall-clock steps/s, steps per CPU second of its process
(less sensitive to other people's load on a shared machine), and where the time went: the TinyRenderer
images (``BulletSim.render``), the physics substeps (``BulletSim.step``) and the rest
(the env's Python: actions, cube motion, rewards, observations, infos, ray tests).

Visibility: the base tree renders both cameras every step (``render_all_cameras=True``,
its full-detail segmentation masks); this tree runs the same episodes with its default
config and reports ``infos["cube_visible"]`` (the rendered camera from its mask, the other
from the ray test). The trajectories must match (checked); the share of (state, camera)
pairs on which the two agree is printed, and how many observed images are bit-identical.

    python -m benchmarks.env_speedup --base c73c28b [--steps 1500] [--repeats 5] [--episodes 8]
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

from benchmarks.runner import REPOSITORY, code_of, machine_line, python_on, trees_line

SPEED_WORKER = r"""
import json, sys, time
import numpy as np
import marl_switch
from pathlib import Path
tree, steps, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
assert Path(marl_switch.__file__).resolve().is_relative_to(Path(tree).resolve()), marl_switch.__file__
from marl_switch.envs import sawyer_switch_v0
from marl_switch.sim.bullet import BulletSim
spent = {"render": 0.0, "physics": 0.0}
def timed(method, part):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            spent[part] += time.perf_counter() - start
    return wrapper
BulletSim.render = timed(BulletSim.render, "render")
BulletSim.step = timed(BulletSim.step, "physics")
env = sawyer_switch_v0.parallel_env()
env.reset(seed=seed)
agents = list(env.possible_agents)
plan = np.random.default_rng(seed).integers(0, 3, size=(steps, len(agents))).tolist()
spent.update(render=0.0, physics=0.0)
start, cpu_start = time.perf_counter(), time.process_time()
for row in plan:
    if not env.agents:
        env.reset()
    env.step(dict(zip(agents, row)))
elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu_start
env.close()
print(json.dumps({"steps_per_s": steps / elapsed, "steps_per_cpu_s": steps / cpu, "elapsed": elapsed, **spent}))
"""

VISIBILITY_WORKER = r"""
import hashlib, json, sys
import numpy as np
import marl_switch
from pathlib import Path
tree, episodes, render_all = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
assert Path(marl_switch.__file__).resolve().is_relative_to(Path(tree).resolve()), marl_switch.__file__
from marl_switch.envs import sawyer_switch_v0
env = sawyer_switch_v0.parallel_env(render_all_cameras=render_all)
agents = list(env.possible_agents)
rows = []
for episode in range(episodes):
    rng = np.random.default_rng(1000 + episode)
    observations, infos = env.reset(seed=episode)
    while True:
        info = infos[agents[0]]
        image = observations[agents[0]]["image"]
        rows.append({
            "image": hashlib.sha256(image.tobytes()).hexdigest(),
            "head": bool(info["cube_visible"]["head"]),
            "hand": bool(info["cube_visible"]["hand"]),
            "camera": info["camera"],
            "end_effector": [float(v) for v in info["end_effector"]],
            "cube": [float(v) for v in info["cube"]],
        })
        if not env.agents:
            break
        observations, _, _, _, infos = env.step({agent: int(rng.integers(0, 3)) for agent in agents})
env.close()
print(json.dumps(rows))
"""


def run_worker(tree: Path, code: str, *args: object) -> Any:
    """Run ``code`` in a fresh interpreter that imports marl_switch from ``tree``; parse its JSON."""
    result = python_on(tree, ["-c", code, str(tree), *map(str, args)], cwd=tree, capture_output=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"worker in {tree} failed:\n{result.stderr}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def describe(label: str, runs: list[dict[str, float]]) -> tuple[float, float]:
    rates = [run["steps_per_s"] for run in runs]
    cpu_rates = [run["steps_per_cpu_s"] for run in runs]
    median, cpu_median = statistics.median(rates), statistics.median(cpu_rates)
    shares = {part: statistics.median(run[part] / run["elapsed"] for run in runs) for part in ("render", "physics")}
    per_step_ms = 1000.0 / median
    print(
        f"{label:5s} median {median:7.1f} steps/s ({per_step_ms:.2f} ms/step: "
        f"render {shares['render']:.0%}, physics {shares['physics']:.0%}, "
        f"other {1 - shares['render'] - shares['physics']:.0%})   runs: {', '.join(f'{r:.0f}' for r in rates)}"
    )
    print(f"      median {cpu_median:7.1f} steps per CPU second   runs: {', '.join(f'{r:.0f}' for r in cpu_rates)}")
    return median, cpu_median


def speed(trees: dict[str, Path], steps: int, repeats: int) -> None:
    runs: dict[str, list[dict[str, float]]] = {label: [] for label in trees}
    for repeat in range(repeats):
        order = list(trees) if repeat % 2 == 0 else list(reversed(trees))
        for label in order:
            runs[label].append(run_worker(trees[label], SPEED_WORKER, steps, repeat))
        base_run, this_run = runs["base"][-1], runs["this"][-1]
        print(
            f"  rep {repeat}: steps/s base {base_run['steps_per_s']:6.1f} this {this_run['steps_per_s']:6.1f} "
            f"ratio {this_run['steps_per_s'] / base_run['steps_per_s']:.3f};  per CPU second base "
            f"{base_run['steps_per_cpu_s']:6.1f} this {this_run['steps_per_cpu_s']:6.1f} "
            f"ratio {this_run['steps_per_cpu_s'] / base_run['steps_per_cpu_s']:.3f}"
        )
    (base, base_cpu), (this, this_cpu) = describe("base", runs["base"]), describe("this", runs["this"])
    for key, ratio in (("steps_per_s", this / base), ("steps_per_cpu_s", this_cpu / base_cpu)):
        paired = sorted(t[key] / b[key] for b, t in zip(runs["base"], runs["this"], strict=True))
        unit = "wall clock" if key == "steps_per_s" else "CPU time"
        print(f"speed-up, {unit} (median over median): {ratio:.3f}   paired: {', '.join(f'{r:.3f}' for r in paired)}")


def visibility(trees: dict[str, Path], episodes: int) -> None:
    reference = run_worker(trees["base"], VISIBILITY_WORKER, episodes, 1)
    ours = run_worker(trees["this"], VISIBILITY_WORKER, episodes, 0)
    if len(reference) != len(ours):
        raise RuntimeError(f"the trees ran different episodes: {len(reference)} vs {len(ours)} states")
    drift = max(
        abs(a - b)
        for ref, row in zip(reference, ours, strict=True)
        for key in ("end_effector", "cube")
        for a, b in zip(ref[key], row[key], strict=True)
    )
    print(f"visibility: {len(ours)} states over {episodes} seeded episodes; largest position difference {drift:.2e} m")
    same = sum(ref["image"] == row["image"] for ref, row in zip(reference, ours, strict=True))
    print(f"  observed images bit-identical to the base tree's: {same}/{len(ours)}")
    for camera in ("head", "hand"):
        agree = sum(ref[camera] == row[camera] for ref, row in zip(reference, ours, strict=True))
        rendered = [(ref, row) for ref, row in zip(reference, ours, strict=True) if row["camera"] == camera]
        agree_rendered = sum(ref[camera] == row[camera] for ref, row in rendered)
        unrendered = [(ref, row) for ref, row in zip(reference, ours, strict=True) if row["camera"] != camera]
        agree_unrendered = sum(ref[camera] == row[camera] for ref, row in unrendered)
        seen = sum(ref[camera] for ref in reference)
        print(
            f"  {camera}: agreement {agree / len(ours):.3f} (cube visible in {seen} reference states); "
            f"observed camera (mask) {agree_rendered}/{len(rendered)}, "
            f"other camera (ray test) {agree_unrendered}/{len(unrendered)}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", default="main", help="git revision to compare with (e.g. the commit before a change)")
    parser.add_argument("--steps", type=int, default=1500, help="env steps per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="measurements per tree, interleaved")
    parser.add_argument("--episodes", type=int, default=8, help="seeded episodes of the visibility check (0: skip)")
    args = parser.parse_args()
    print(trees_line(args.base))
    print(
        f"settings: default env config, random actions, {args.steps} steps per measurement, "
        f"{args.repeats} interleaved measurements per tree, each in a fresh process; {machine_line()}"
    )
    with code_of(args.base) as base_tree:
        trees = {"base": base_tree, "this": REPOSITORY}
        speed(trees, args.steps, args.repeats)
        if args.episodes > 0:
            visibility(trees, args.episodes)


if __name__ == "__main__":
    main()
