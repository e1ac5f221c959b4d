"""# Sawyer camera switching

| Import               | `from marl_switch.envs import sawyer_switch_v0`                           |
|----------------------|---------------------------------------------------------------------------|
| Actions              | Discrete                                                                  |
| Parallel API         | Yes (AEC through `sawyer_switch_v0.env()`)                                |
| Manual Control       | No                                                                        |
| Agents               | `agents= ['joint_0', ..., 'joint_6', 'switcher']`                         |
| Agents               | 8 (`switch` mode), 7 (`head`, `hand`, `both`)                             |
| Action Shape         | ()                                                                        |
| Action Values        | Discrete(3); the switcher's Discrete(2) with `switcher_actions="binary"`  |
| Cameras              | `sim.cameras`: head and hand by default; any number (`sim.camera_set`)    |
| Observation Shape    | Dict(image (80, 80, 1), joints (7,), camera (), agent_id (8,))            |
| Observation Values   | image uint8 [0, 255]; joints within the joint limits; camera {0, .., K-1} |
| State Shape          | (14,): joint angles, end point xyz, cube xyz, camera (13 in `both` mode)  |
| State Values         | joint limits; +-1.5 m; the cube's workspace; {0, 1}                       |

A simulated Rethink Sawyer arm with its electric gripper must bring the gripper tip
(`right_gripper_tip`, 0.13562 m beyond the `right_hand` flange; `sim.end_effector="flange"`
for the flange) to a 4.5 cm cube that moves randomly on a table. Seven agents each
control one joint (decrease, keep or increase its angle by `joint_step`); an eighth, the
`switcher`, picks which camera, head or wrist, gives the next observation. This is the
task of "Learning State Switching for Improved Exploration in Multi-sensor Environments",
section 3. The cameras are data (`sim.cameras`): the head and the wrist camera by default,
or any set of them and of cameras fixed in the world, in index order (`marl_switch.sim.camera_set`).

## Observations
Every agent observes the image of the active camera (grayscale, from the camera chosen
by the switcher's previous action), the seven joint angles, the active camera index
(0 head, 1 hand; with other cameras, the index in `sim.cameras`) and, by default, a one-hot
id of itself. Options: `obs_layout="flat"`
(one float32 Box) or `"image"` (the image alone), `channels_first`, `float_images`
(float32 in [0, 1]), `frame_stack`, `agent_id=False`. In `both` mode the image has one
channel per camera per frame (head, hand) and there is no `camera` entry. The image array is shared
by all agents' observations and is read-only.

## Actions
Joint agents: 0 decrease, 1 keep, 2 increase. Switcher (ternary, the default): 0 head,
1 keep, 2 hand, so every agent has the same Discrete(3) (what SuperSuit, SB3 and
Tianshou need); binary: 0 head, 1 hand. Both are for two cameras; for any number K,
`cycle` is Discrete(3) (0 previous camera, 1 keep, 2 next, wrapping round) and `direct` is
Discrete(K), the camera of the next observation. In the fixed modes (`head`, `hand`, or any
one camera's name, and `both`) there is no switcher agent. Actions may be Python or numpy integers, integral floats or
one-element arrays; anything else raises `InvalidActionError` naming the agent, the value
and the space. Every live agent must act (`MissingActionError`) unless
`missing_actions="noop"`, which gives a missing agent its no-op (keep).

## Rewards
Every joint agent receives r_ext = d_k - d_(k+1), the decrease of the end-point-to-cube
distance in metres; over an episode these sum to d_0 - d_final. The switcher receives the
same r_ext (or 0 with `switcher_reward="none"`): the paper's intrinsic switching reward
depends on the learner's Q-values and is computed by the learner, not the env.

## Episodes
Reset puts the arm in `start_pose` (the wrist camera looking down at the table), each
joint moved by up to `start_joint_noise`, and draws the cube's start by `cube.start`
(default: towards the left or the right of the robot; `normal`: one normal with 3 sigma at
the workspace edges)
(`reset(options={"cube_position": (x, y), "joint_angles": [...], "camera": "hand"})`
overrides each). The cube then moves by `cube.model` (default: a bounded random walk
with momentum). An episode terminates when the end point is within `success_radius` of the
cube centre and truncates after `max_cycles` steps.

`infos[agent]` has the same keys, types and shapes at reset and at every step, in every
camera setup (libraries that stack infos into arrays, such as Tianshou's buffers, need
that); a value that does not exist yet is -1 (never NaN: Tianshou's collectors refuse NaN
in the buffer, infos included), where the value itself is never negative:

| key              | type                 | meaning (unit)                                      | not yet       |
|------------------|----------------------|-----------------------------------------------------|---------------|
| `distance`       | float                | end point to cube centre (m)                        |               |
| `end_effector`   | float64 (3,)         | end point position (m, world frame)                 |               |
| `cube`           | float64 (3,)         | cube centre (m, world frame)                        |               |
| `camera`         | str                  | this observation's camera: head, hand or both       |               |
| `cube_visible`   | {camera: bool}       | in view and unoccluded (mask, else a ray test)      |               |
| `cube_rendered`  | {camera: bool}       | the camera was rendered this step                   |               |
| `cube_pixels`    | {camera: int}        | pixels the cube covers in the camera's image        | -1            |
| `cube_centroid`  | {camera: float (2,)} | the cube's mean pixel (row, column)                 | (-1, -1)      |
| `camera_fault`   | {camera: str}        | fault now: none, blackout, freeze or noise          |               |
| `is_success`     | bool                 | within `success_radius` of the cube                 |               |
| `step`           | int                  | env steps taken this episode                        |               |
| `action`         | int                  | the agent's applied action                          | -1 at reset   |
| `tracking_error` | float                | the paper's eq. 15 over the episode                 | -1 before end |

`{camera: ...}` holds every camera, always. `cube_visible` (the truth, faults or not) comes
from the segmentation mask of a camera rendered this step (the observed one; both with
`render_all_cameras` or in `both` mode), else from a render-free ray test. `cube_pixels`
and `cube_centroid` are a perfect detector's output on the image the camera delivered
this step: -1 for a camera that delivered none (not observed), the centroid also where the
image shows no cube; a blacked-out image shows none (0 pixels), a frozen one shows the cube
where it was when the camera froze.

## Camera faults
`faults=FaultConfig(head=CameraFaults(...), hand=CameraFaults(...))` (any other camera:
`by_name=(NamedCameraFaults(camera=..., ...),)`) gives each camera a seeded fault process
(`marl_switch.envs.faults`): a working camera fails once every `mean_steps_between` steps
on average and stays failed `mean_outage` steps on average
(`inf`: always failed, a constant corruption); a failure blacks the image out, freezes it
on its last frame, or adds pixel noise of `noise_level` gray levels. A fault shows only
in the image (no observation entry says so); `camera_fault` in the infos reports it. The
faults depend on the reset seed alone, never on the actions, and leave the world, the
rewards and the cube's motion as they are without them. A blacked-out or frozen camera is
not rendered (the step is cheaper).

`info_format="numeric"` flattens these into fixed numeric keys with no nesting and no
strings (`camera` as an index, K (2 by default) for "both"; one `cube_visible_<camera>` and one
`camera_fault_<camera>` (an index into `envs.faults.FAULT_KINDS`, 0 for none) per camera;
`cube_pixels` summed over the rendered cameras; no centroids; `tracking_error` -1 until
the last step, as in the rich infos), for libraries that turn infos into tensors with a
spec (TorchRL, BenchMARL).

## Saved state
`state = env.save_state()` / `env.restore_state(state)`: joint positions and velocities,
motor targets, the cube and its motion, the RNG, step counter, active camera, frame stack,
actuation delay queue and camera faults (their state, frozen frames and generators), as
one picklable `EnvState`; the same actions after a restore
give bit-identical observations, rewards and infos. `copy.deepcopy` and `pickle` of a
running env (parallel or AEC) go through it, so a copy carries on mid-episode and then
branches independently of the original (planning, replay checks, debugging).

## Rendering
`render_mode="rgb_array"` returns the third-person view with every camera's image beside
it, in camera order from the top; `"human"` shows it in a window, or, with no display, warns once and draws nothing.
`render()` ignores a positional mode (the mode is fixed at construction).

## Arguments
`sawyer_switch_v0.parallel_env(config=None, render_mode=None, **overrides)`: `config` is
a `SawyerSwitchConfig`; keyword overrides replace its fields (see that class for all of
them, e.g. `cameras`, `switcher_actions`, `max_cycles`, `obs_layout`, `cube`).

## Version history
* v0: initial release. Its task is the `v0` preset (`marl_switch.envs.presets`); the
  default task since adds the gripper, full-field-of-view images, start-pose noise and
  left / right cube starts, and the eye-in-hand wrist camera on the gripper
  (`sim.hand_camera_mount`; the `published_mount` preset keeps Rethink's wrist camera;
  docs/sensor-value.md, docs/cameras.md). Infos keep one structure from reset to the last
  step (every camera's entries always; -1 where a value does not exist yet). Camera
  faults (`faults`, off by default) and the `camera_fault` info entry. Any number of
  cameras (`sim.cameras`, fixed cameras in the world among them) and the `cycle` and
  `direct` switchers for them; the default two cameras are unchanged.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from marl_switch.envs import actions as act
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.domain import Actuation, add_pixel_noise, degrade_image
from marl_switch.envs.errors import EpisodeStateError, MissingActionError, UnknownAgentError
from marl_switch.envs.faults import CameraFaultProcesses, blackout_image
from marl_switch.envs.infos import BOTH, numeric_info
from marl_switch.envs.observations import Observation, ObservationBuilder, has_camera_field
from marl_switch.envs.rendering import HEADLESS_HUMAN_WARNING, HumanViewer, compose_frame, display_available
from marl_switch.envs.saved_state import EnvState, frozen_copy
from marl_switch.envs.task import distance, extrinsic_reward, is_success, tracking_error
from marl_switch.sim.cameras import CameraName, Capture
from marl_switch.sim.cube_motion import CubeMotion, sample_start
from marl_switch.sim.scene import CUBE_SIZE, TABLE_TOP_Z
from marl_switch.sim.types import FloatArray
from marl_switch.sim.world import SawyerWorld

RENDER_HEIGHT = 360
"""Height of the ``rgb_array`` frame; the third-person view is 4:3, the camera column H/2 wide."""
END_EFFECTOR_BOUND = 1.5
"""|x|, |y|, |z| bound (m) of the end point in ``state()``: the flange reaches 1.356 m from
the base, the gripper tip 0.136 m further (1.492 m)."""
RESET_OPTIONS = ("cube_position", "joint_angles", "camera")
NOT_YET = -1
"""A rich info's value that does not exist (yet): ``action`` after reset, ``tracking_error``
before the last step, ``cube_pixels`` and ``cube_centroid`` of a camera that was not rendered
or (centroid) does not see the cube. Every such value is otherwise >= 0. Not NaN: Tianshou's
collectors refuse NaN anywhere in the buffer, infos included (``raise_on_nan_in_buffer``)."""


def _centroid_array(shot: Capture | None) -> FloatArray:
    """The cube's pixel centroid (row, column) as a (2,) array; ``NOT_YET`` where unseen or not rendered."""
    if shot is None or shot.target_centroid is None:
        return np.full(2, float(NOT_YET))
    return np.array(shot.target_centroid, dtype=np.float64)


class SawyerSwitchEnv(ParallelEnv[str, Observation, int]):
    """The Sawyer camera-switching task as a PettingZoo ``ParallelEnv`` (see module docs)."""

    metadata: dict[str, Any] = {  # noqa: RUF012 (PettingZoo's attribute; never mutated)
        "name": "sawyer_switch_v0",
        "render_modes": ["human", "rgb_array"],
        "is_parallelizable": True,
        "render_fps": 10,
    }

    def __init__(self, config: SawyerSwitchConfig | None = None, render_mode: str | None = None) -> None:
        config = config if config is not None else SawyerSwitchConfig()
        if not isinstance(config, SawyerSwitchConfig):
            raise TypeError(f"config must be a SawyerSwitchConfig, got {type(config).__name__}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        config.check_switcher_actions()
        self.config = config
        self.render_mode = render_mode
        self._headless = render_mode == "human" and not display_available()
        if self._headless:  # as matplotlib does on a non-interactive backend: say so once, draw nothing
            warnings.warn(HEADLESS_HUMAN_WARNING, UserWarning, stacklevel=2)
        # Instance copy: the class-level metadata is shared and never written to.
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / config.sim.control_period, 6)}
        self.possible_agents: list[str] = list(act.agent_names(config.cameras))
        self.agents: list[str] = []
        self._world = SawyerWorld(config.sim)
        self._builder = ObservationBuilder(
            config, tuple(self.possible_agents), self._world.joint_lower, self._world.joint_upper
        )
        self._cameras: tuple[CameraName, ...] = config.camera_names
        """The cameras' names in index order (``sim.cameras``)."""
        self._action_spaces = {
            agent: act.action_space(agent, config.switcher_actions, len(self._cameras))
            for agent in self.possible_agents
        }
        self.state_space = self._make_state_space()
        self._cube_motion = CubeMotion(config.cube, config.workspace)
        self._actuation = Actuation(config.domain, len(self._world.joint_lower))
        self._faults = CameraFaultProcesses(config.faults, self._cameras)
        self._rng = np.random.default_rng()
        self._viewer: HumanViewer | None = None
        self._started = False
        self._camera = self._fixed_camera()
        self._steps = 0
        self._distances: list[float] = []
        self._initial_distance = 0.0
        self._last_distance = 0.0

    # -- spaces ------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self._builder.spaces[self._known(agent)]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[self._known(agent)]

    def _known(self, agent: str) -> str:
        if agent not in self._action_spaces:
            raise UnknownAgentError(f"unknown agent {agent!r}; this env's agents are {self.possible_agents}")
        return agent

    def _make_state_space(self) -> spaces.Box:
        workspace = self.config.workspace
        low = [*self._world.joint_lower, *([-END_EFFECTOR_BOUND] * 3), *workspace.low, TABLE_TOP_Z]
        high = [*self._world.joint_upper, *([END_EFFECTOR_BOUND] * 3), *workspace.high, TABLE_TOP_Z + CUBE_SIZE]
        if has_camera_field(self.config):
            low.append(0.0)
            high.append(float(len(self._cameras) - 1))
        return spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)

    # -- episode -----------------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Observation], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        joints, cube_xy, camera = self._start_from(options or {})
        self._world.reset(joints, cube_xy)
        self._cube_motion.reset(self._rng, cube_xy)
        self._faults.reset(seed)
        self._actuation.reset()
        self._camera = camera
        self._steps = 0
        self._distances = []
        end_effector, cube = self._world.end_effector_position(), self._world.cube_position()
        self._last_distance = self._initial_distance = distance(end_effector, cube)
        self.agents = list(self.possible_agents)
        self._started = True
        frame, delivered, shots = self._capture()
        observations = self._builder.reset(frame, self._world.joint_angles(), self._camera)
        info = self._info(delivered, shots, end_effector, cube)
        return observations, {agent: self._format_info({**info}) for agent in self.agents}

    def _start_from(self, options: Mapping[str, Any]) -> tuple[FloatArray, FloatArray, int]:
        config = self.config
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:  # ignored, as Gymnasium envs do, but said out loud
            gymnasium.logger.warn(
                f"ignoring unknown reset option(s) {unknown}; valid options are {list(RESET_OPTIONS)}"
            )
        if "joint_angles" in options:
            joints = np.asarray(options["joint_angles"], dtype=np.float64)
            low, high = self._world.joint_lower, self._world.joint_upper
            if joints.shape != low.shape or not np.all((joints >= low) & (joints <= high)):
                raise ValueError(
                    f"reset option joint_angles must be {low.size} angles within the joint limits "
                    f"{np.round(low, 4).tolist()} .. {np.round(high, 4).tolist()}; got {options['joint_angles']!r}"
                )
        else:
            noise = config.start_joint_noise
            joints = np.asarray(config.start_pose, dtype=np.float64)
            if noise > 0:
                joints = joints + self._rng.uniform(-noise, noise, size=joints.shape)
        if "cube_position" in options:
            cube_xy = np.asarray(options["cube_position"], dtype=np.float64)[:2]
            if cube_xy.shape != (2,) or not config.workspace.contains(cube_xy):
                raise ValueError(
                    f"reset option cube_position must be (x, y) inside the workspace "
                    f"{config.workspace.low.tolist()} .. {config.workspace.high.tolist()} m; "
                    f"got {options['cube_position']!r}"
                )
        else:
            cube_xy = sample_start(self._rng, config.workspace, config.cube.start)
        camera = self._fixed_camera()
        if "camera" in options:
            if not config.has_switcher:
                raise ValueError(f"reset option camera needs cameras='switch'; this env's is {config.cameras!r}")
            if options["camera"] not in self._cameras:
                raise ValueError(f"reset option camera must be one of {self._cameras}; got {options['camera']!r}")
            camera = self._cameras.index(options["camera"])
        return joints, cube_xy, camera

    def _fixed_camera(self) -> int:
        """The camera index an episode starts with: the setup's one camera, else ``initial_camera``."""
        setup = self.config.cameras
        name: CameraName = setup if setup in self._cameras else self.config.initial_camera
        return self._cameras.index(name)

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, Observation],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        parsed = self._parse(actions)
        deltas, next_camera = act.split_actions(
            parsed, self._camera, self.config.switcher_actions, self.config.joint_step, len(self._cameras)
        )
        cube_xy = self._cube_motion.step(self._rng, self.config.sim.control_period)
        self._world.advance(self._actuation(deltas, self._rng), cube_xy)
        self._faults.step()
        self._camera = next_camera
        self._steps += 1

        end_effector, cube = self._world.end_effector_position(), self._world.cube_position()
        new_distance = distance(end_effector, cube)
        reward = extrinsic_reward(self._last_distance, new_distance)
        self._last_distance = new_distance
        self._distances.append(new_distance)
        terminated = is_success(new_distance, self.config.success_radius)
        truncated = not terminated and self._steps >= self.config.max_cycles

        frame, delivered, shots = self._capture()
        observations = self._builder.step(frame, self._world.joint_angles(), self._camera)
        info = self._info(delivered, shots, end_effector, cube)
        if terminated or truncated:
            info["tracking_error"] = tracking_error(self._distances, self._initial_distance)
        agents = self.agents
        switcher_reward = reward if self.config.switcher_reward == "extrinsic" else 0.0
        rewards = {agent: switcher_reward if agent == act.SWITCHER else reward for agent in agents}
        infos = {agent: self._format_info({**info, "action": parsed[agent]}) for agent in agents}
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated)
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _parse(self, actions: Mapping[str, Any]) -> dict[str, int]:
        if not self.agents:
            raise EpisodeStateError(
                "step() called before reset()"
                if not self._started
                else "step() called after the episode ended; call reset()"
            )
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict of agent name -> action, got {type(actions).__name__}")
        unknown = [agent for agent in actions if agent not in self.agents]
        if unknown:
            raise UnknownAgentError(f"actions for unknown agent(s) {unknown}; live agents are {self.agents}")
        config = self.config
        missing = [agent for agent in self.agents if agent not in actions]
        if missing and config.missing_actions == "error":
            raise MissingActionError(
                f"no action for agent(s) {missing}; every live agent must act "
                "(or build the env with missing_actions='noop' to give them their no-op)"
            )
        return {
            agent: act.parse_action(agent, actions[agent], config.switcher_actions, self._cameras)
            if agent in actions
            else act.noop_action(agent, config.switcher_actions, self._camera)
            for agent in self.agents
        }

    # -- what the world looks like now --------------------------------------------------------
    def _rendered_cameras(self) -> tuple[CameraName, ...]:
        if self.config.cameras == "both" or self.config.render_all_cameras:
            return self._cameras
        return (self._cameras[self._camera],)

    def _capture(self) -> tuple[NDArray[np.uint8], dict[CameraName, Capture], dict[CameraName, Capture]]:
        """The observed frame (H, W, c); what each camera delivered this step, with the cube's
        pixels and centroid in that image (a perfect detector on it: a blacked-out image shows
        no cube, a frozen one the cube where it was); and the true renders, for visibility.

        A camera is rendered when it is observed (all with ``render_all_cameras`` or in
        ``both`` mode) and its true image is needed: not while it is blacked out or frozen,
        except on the step a freeze begins, whose frame it then repeats.
        """
        height, width = self.config.image_size
        faults = self._faults
        both = self.config.cameras == "both"
        observed: tuple[CameraName, ...] = self._cameras if both else (self._cameras[self._camera],)
        wanted = self._rendered_cameras()
        shots = {
            name: self._world.capture(name, height=height, width=width)
            for name in self._cameras
            if faults.needs_render(name) and (name in wanted or faults.freeze_onset(name))
        }
        images = {name: self._degraded(shots[name].gray, self._rng) for name in observed if name in shots}
        for name in observed:
            if name not in shots:  # the same draws as a rendered image, so faults never move the cube
                self._skip_degradation()
        delivered: dict[CameraName, Capture] = {}
        for name in self._cameras:
            kind = faults.kind_now(name)
            if faults.freeze_onset(name):
                image = images[name] if name in images else self._degraded(shots[name].gray, faults.pixel_stream)
                faults.hold(name, dataclasses.replace(shots[name], gray=image))
            if name not in wanted:
                continue
            if kind == "blackout":
                delivered[name] = Capture(gray=blackout_image((height, width)), target_pixels=0, target_centroid=None)
            elif kind == "freeze":
                delivered[name] = faults.frozen(name)
            else:
                gray = images.get(name, shots[name].gray)
                if kind == "noise" and name in observed:
                    gray = faults.corrupt(name, gray)
                delivered[name] = dataclasses.replace(shots[name], gray=gray)
        frame = np.stack([delivered[name].gray for name in observed], axis=-1)
        return frame, delivered, shots

    def _degraded(self, image: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
        return degrade_image(image, self.config.domain, rng) if self.config.domain.touches_images else image

    def _skip_degradation(self) -> None:
        """Draw the sensor noise an image would have had (a faulty camera delivered none)."""
        if self.config.domain.image_noise > 0:
            self._rng.normal(0.0, self.config.domain.image_noise, size=self.config.image_size)

    def _info(
        self,
        delivered: dict[CameraName, Capture],
        shots: dict[CameraName, Capture],
        end_effector: FloatArray,
        cube: FloatArray,
    ) -> dict[str, Any]:
        """The info every agent gets: the same keys, types and shapes at reset and at every step.

        Per-camera entries hold every camera, rendered this step or not (``cube_rendered``
        says which); a value that does not exist (yet) is ``NOT_YET``, so that libraries
        which stack infos into arrays see one structure all episode.
        """
        height, width = self.config.image_size
        visible = {
            name: shots[name].target_pixels > 0
            if name in shots
            else self._world.cube_in_line_of_sight(name, height=height, width=width, cube=cube)
            for name in self._cameras
        }
        current = self._last_distance
        return {
            "distance": current,
            "end_effector": end_effector,
            "cube": cube,
            "camera": BOTH if self.config.cameras == "both" else self._cameras[self._camera],
            "cube_visible": visible,
            "cube_rendered": {name: name in shots for name in self._cameras},
            "cube_pixels": {
                name: delivered[name].target_pixels if name in delivered else NOT_YET for name in self._cameras
            },
            "cube_centroid": {name: _centroid_array(delivered.get(name)) for name in self._cameras},
            "camera_fault": self._faults.kinds_now(),
            "is_success": is_success(current, self.config.success_radius),
            "step": self._steps,
            "action": NOT_YET,
            "tracking_error": float(NOT_YET),
        }

    def _format_info(self, info: dict[str, Any]) -> dict[str, Any]:
        return numeric_info(info, self._cameras) if self.config.info_format == "numeric" else info

    def state(self) -> NDArray[np.float32]:
        if not self._started:
            raise EpisodeStateError("state() called before reset()")
        parts = [
            np.clip(self._world.joint_angles(), self._world.joint_lower, self._world.joint_upper),
            np.clip(self._world.end_effector_position(), -END_EFFECTOR_BOUND, END_EFFECTOR_BOUND),
            self._world.cube_position(),
        ]
        if has_camera_field(self.config):
            parts.append(np.array([self._camera], dtype=np.float64))
        return np.concatenate(parts).astype(np.float32)

    # -- saved state ------------------------------------------------------------------------------
    def save_state(self) -> EnvState:
        """Everything that changes while the env runs, as one picklable value (see ``restore_state``)."""
        if self._world.closed:
            raise EpisodeStateError("save_state() called on a closed env")
        return EnvState(
            config=self.config,
            started=self._started,
            agents=tuple(self.agents),
            world=self._world.save_state(),
            rng=copy.deepcopy(self._rng),
            steps=self._steps,
            camera=self._camera,
            distances=tuple(self._distances),
            initial_distance=self._initial_distance,
            last_distance=self._last_distance,
            cube_position=(float(self._cube_motion.position[0]), float(self._cube_motion.position[1])),
            cube_velocity=(float(self._cube_motion.velocity[0]), float(self._cube_motion.velocity[1])),
            actuation_queue=self._actuation.pending(),
            frames=tuple(frozen_copy(frame) for frame in self._builder.frames()),
            faults=self._faults.save(),
        )

    def restore_state(self, state: EnvState) -> None:
        """Put back a state from ``save_state`` of this env or one built with the same config.

        The same actions then give bit-identical observations, rewards and infos. A state can
        be restored any number of times; restoring does not change it.
        """
        if not isinstance(state, EnvState):
            raise TypeError(f"restore_state() takes an EnvState from save_state(), got {type(state).__name__}")
        if state.config != self.config:
            raise ValueError(
                "restore_state() needs a state saved by an env with the same config; "
                f"this env's config is {self.config!r}, the state's is {state.config!r}"
            )
        if self._world.closed:
            raise EpisodeStateError("restore_state() called on a closed env")
        self._world.restore_state(state.world)
        self._rng = copy.deepcopy(state.rng)
        self._cube_motion.position = np.array(state.cube_position, dtype=np.float64)
        self._cube_motion.velocity = np.array(state.cube_velocity, dtype=np.float64)
        self._actuation.restore(state.actuation_queue)
        self._builder.restore_frames(state.frames)
        self._faults.restore(state.faults)
        self._started = state.started
        self.agents = list(state.agents)
        self._steps = state.steps
        self._camera = state.camera
        self._distances = list(state.distances)
        self._initial_distance = state.initial_distance
        self._last_distance = state.last_distance

    # -- rendering and lifecycle ----------------------------------------------------------------
    def render(self, mode: str | None = None) -> NDArray[np.uint8] | None:
        """The frame in ``rgb_array`` mode; the window in ``human`` mode (nothing when headless).

        ``mode`` is accepted and ignored (the mode is fixed at construction, as in Gymnasium):
        RLlib's ``ParallelPettingZooEnv.render()`` still passes one.
        """
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; build the env with render_mode='rgb_array'")
            return None
        if not self._started:
            raise EpisodeStateError("render() called before reset()")
        if self._headless:
            return None
        height, width = self.config.image_size
        third = self._world.third_person_rgb(height=RENDER_HEIGHT, width=RENDER_HEIGHT * 4 // 3)
        views = [self._camera_view(name, height, width) for name in self._cameras]
        both = self.config.cameras == "both"
        active = [both or self._camera == index for index in range(len(self._cameras))]
        frame = compose_frame(third, views, active)
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(str(self.metadata["name"]), float(self.metadata["render_fps"]))
        self._viewer.show(frame)
        return None

    def _camera_view(self, camera: CameraName, height: int, width: int) -> NDArray[np.uint8]:
        """What ``camera`` shows now, for the rendered frame: its fault's look (black, the frozen
        frame, noise drawn from a generator of its own, so that rendering changes no episode)."""
        kind = self._faults.kind_now(camera)
        if kind == "blackout":
            return blackout_image((height, width))
        if kind == "freeze":
            return self._faults.frozen(camera).gray
        gray = self._world.capture(camera, height=height, width=width).gray
        if kind == "noise":
            level = self.config.faults.of(camera).noise_level
            gray = add_pixel_noise(gray, level, np.random.default_rng(self._steps))
        return gray

    def close(self) -> None:
        """Release the physics client (and window). Safe to call more than once."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        self._world.close()
        self.agents = []

    def __getstate__(self) -> dict[str, Any]:
        """Pickle (and deepcopy) the recipe and the saved state, never the physics client.

        The copy builds its own PyBullet client and restores the state into it, so a copy of a
        running env carries on where the original was, and then independently of it.
        """
        state = None if self._world.closed else self.save_state()
        return {"config": self.config, "render_mode": self.render_mode, "state": state}

    def __setstate__(self, state: dict[str, Any]) -> None:
        with warnings.catch_warnings():  # the original already said it is headless
            warnings.simplefilter("ignore", UserWarning)
            self.__init__(state["config"], state["render_mode"])  # type: ignore[misc]
        if state.get("state") is not None:
            self.restore_state(state["state"])

    def __del__(self) -> None:
        world = getattr(self, "_world", None)
        if world is not None:
            world.close()
