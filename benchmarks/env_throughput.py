"""Env steps per second against the bare PyBullet floor, measured side by side.

The floor is the simulator work one env step cannot avoid, done with raw pybullet
calls on the env's own scene (built by the same classes: the arm with its gripper, the
table, the cube and the layout's furniture) and nothing else: set the
joint targets with the same limits and gain, place the cube, run the same physics
substeps, and render one image of the same size and lighting from the camera the env
would show. The env adds action checks, the cube's motion,
rewards, observations for every agent and infos. Goal: env rate >= 0.85 x floor rate, with
faults off and on (the faults task preset); a third line shows both cameras blacked out,
which renders nothing (what a blackout saves).

    python benchmarks/env_throughput.py [--steps 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pybullet

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import agent_names, joint_deltas, next_camera
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.envs.presets import task_preset
from marl_switch.sim.bullet import BulletSim
from marl_switch.sim.cameras import CAMERA_NAMES, camera_specs
from marl_switch.sim.sawyer import SawyerArm
from marl_switch.sim.scene import CUBE_CENTER_Z, Scene


def env_rate(config: SawyerSwitchConfig, plan: np.ndarray, seed: int) -> float:
    """Env steps per second over ``plan`` (steps x agents of random actions)."""
    env = sawyer_switch_v0.parallel_env(config)
    env.reset(seed=seed)
    agents = list(env.possible_agents)
    start = time.perf_counter()
    for row in plan:
        if not env.agents:
            env.reset()
        env.step(dict(zip(agents, row.tolist(), strict=True)))
    elapsed = time.perf_counter() - start
    env.close()
    return len(plan) / elapsed


def floor_rate(config: SawyerSwitchConfig, plan: np.ndarray) -> float:
    """Raw pybullet calls on the env's own scene: joint commands, substeps, one render.

    It follows the same ``plan``: the same joint increments, the same camera each step
    (what the random switcher picks), the arm back at the start pose every max_cycles.
    """
    sim = BulletSim(timestep=config.sim.timestep)
    arm = SawyerArm(
        sim,
        position_gain=config.sim.position_gain,
        head_pan=config.sim.head_pan,
        gripper=config.sim.gripper,
        end_effector=config.sim.end_effector,
    )
    Scene(sim, config.sim.colors, config.sim.scene)  # the same bodies render, furniture included
    client = sim.client
    robot, cube = sim.body_id(SawyerArm.BODY), sim.body_id(Scene.CUBE)
    joints = [joint.index for joint in arm.joints]
    forces = [joint.max_force for joint in arm.joints]
    velocities = [joint.max_velocity for joint in arm.joints]
    specs = [camera_specs(config.sim.hand_camera_mount)[name] for name in CAMERA_NAMES]
    camera_links = [sim.link_index(SawyerArm.BODY, str(spec.link)) for spec in specs]  # both sit on links
    light = config.sim.light
    height, width = config.image_size
    aspects = [spec.projection_aspect(config.sim.field_of_view, height=height, width=width) for spec in specs]
    start_pose = np.array(config.start_pose)
    cube_position = (*config.workspace.center, CUBE_CENTER_Z)
    camera = CAMERA_NAMES.index(config.initial_camera)
    start = time.perf_counter()
    for step, row in enumerate(plan):
        if step % config.max_cycles == 0:
            arm.reset(start_pose)
            targets = start_pose.copy()
        targets = np.clip(targets + joint_deltas(row[:7], config.joint_step), arm.lower, arm.upper)
        camera = next_camera(camera, int(row[7]), config.switcher_actions)
        spec, camera_link = specs[camera], camera_links[camera]
        for index, target, force, velocity in zip(joints, targets.tolist(), forces, velocities, strict=True):
            client.setJointMotorControl2(
                robot,
                index,
                pybullet.POSITION_CONTROL,
                targetPosition=target,
                force=force,
                maxVelocity=velocity,
                positionGain=config.sim.position_gain,
            )
        client.resetBasePositionAndOrientation(cube, cube_position, (0, 0, 0, 1))
        for _ in range(config.sim.substeps):
            client.stepSimulation()
        state = client.getLinkState(robot, camera_link, computeForwardKinematics=True)
        pose = spec.optical_pose(
            np.asarray(state[4]), np.asarray(client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        )
        eye, rotation = pose.eye, pose.rotation
        view = client.computeViewMatrix(eye.tolist(), (eye + rotation[:, 2]).tolist(), (-rotation[:, 1]).tolist())
        projection = client.computeProjectionMatrixFOV(spec.vertical_fov_deg, aspects[camera], spec.near, spec.far)
        client.getCameraImage(
            width,
            height,
            view,
            projection,
            lightDirection=light.direction,
            lightColor=light.color,
            lightAmbientCoeff=light.ambient,
            lightDiffuseCoeff=light.diffuse,
            lightSpecularCoeff=light.specular,
            shadow=0,
            renderer=pybullet.ER_TINY_RENDERER,
        )
    elapsed = time.perf_counter() - start
    sim.close()
    return len(plan) / elapsed


def fault_configs() -> dict[str, SawyerSwitchConfig]:
    """The env rates measured beside the floor: faults off, the faults task, and both cameras
    always blacked out (nothing rendered: the time a blackout saves)."""
    dead = CameraFaults(kind="blackout", mean_outage=math.inf)
    return {
        "faults off (default task)": SawyerSwitchConfig(),
        "faults task preset": task_preset("faults"),
        "both cameras blacked out": SawyerSwitchConfig(faults=FaultConfig(head=dead, hand=dead)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=2000, help="env steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="alternating env / floor measurements")
    args = parser.parse_args()
    configs = fault_configs()
    config = configs["faults off (default task)"]
    floor_rates: list[float] = []
    env_rates: dict[str, list[float]] = {name: [] for name in configs}
    n_agents = len(agent_names(config.cameras))
    for repeat in range(args.repeats):  # interleaved, so machine noise hits all alike
        plan = np.random.default_rng(repeat).integers(0, 3, size=(args.steps, n_agents))
        floor_rates.append(floor_rate(config, plan))
        for name, variant in configs.items():
            env_rates[name].append(env_rate(variant, plan, repeat))
    floor_best = max(floor_rates)
    print(
        f"config: default ({config.sim.substeps} substeps, {config.image_size[0]}x{config.image_size[1]} image, "
        f"scene {config.sim.scene}, gripper {config.sim.gripper})"
    )
    print(f"floor (bare pybullet): {floor_best:8.1f} steps/s   runs: {', '.join(f'{r:.0f}' for r in floor_rates)}")
    for name, rates in env_rates.items():
        paired = sorted(e / f for e, f in zip(rates, floor_rates, strict=True))
        print(
            f"env, {name:27s} {max(rates):8.1f} steps/s   ratio to the floor {max(rates) / floor_best:.3f} "
            f"(best over best; goal >= 0.85)   paired: {', '.join(f'{r:.3f}' for r in paired)}"
        )


if __name__ == "__main__":
    main()
