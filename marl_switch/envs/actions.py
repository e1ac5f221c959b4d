"""Agents as a split of one action vector (the MaMuJoCo shape), as pure functions.

The env's eight agents jointly choose one system action: seven joint increments and the
camera of the next observation. These functions map between the per-agent integers and
that (joint deltas, camera) pair, and check the integers agents send.

Cameras are indices into the env's camera names (``SimConfig.cameras``), ``cameras`` of them.
The switcher's action sets (``SwitcherActions``):

| name      | space         | actions                                          | cameras |
|-----------|---------------|--------------------------------------------------|---------|
| `ternary` | Discrete(3)   | 0 the first camera, 1 keep, 2 the second         | 2       |
| `binary`  | Discrete(2)   | the camera of the next observation               | 2       |
| `cycle`   | Discrete(3)   | 0 previous camera, 1 keep, 2 next (wrapping)     | any     |
| `direct`  | Discrete(K)   | the camera of the next observation               | any     |

``ternary`` and ``cycle`` give the switcher the joints' Discrete(3), as SuperSuit, SB3 and
Tianshou need identical spaces; ``direct`` is ``binary``'s rule for K cameras (and at K = 3
also a Discrete(3)).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Integral, Real
from typing import Any

import numpy as np
from gymnasium.spaces import Discrete

from marl_switch.envs.config import CameraSetup, SwitcherActions, make_config
from marl_switch.envs.errors import InvalidActionError
from marl_switch.sim.cameras import CAMERA_NAMES, CameraName
from marl_switch.sim.sawyer import N_ARM_JOINTS
from marl_switch.sim.types import FloatArray

JOINT_AGENTS: tuple[str, ...] = tuple(f"joint_{i}" for i in range(N_ARM_JOINTS))
SWITCHER = "switcher"

DECREASE, KEEP, INCREASE = 0, 1, 2
"""Joint agent actions: turn the joint by -joint_step, 0 or +joint_step."""
SWITCH_TO_HEAD, SWITCH_KEEP, SWITCH_TO_HAND = 0, 1, 2
"""Ternary switcher actions (the first camera, keep, the second: head and hand by default)."""
SWITCH_PREVIOUS, SWITCH_NEXT = 0, 2
"""Cycle switcher actions besides ``SWITCH_KEEP``: the previous and the next camera in index order."""
HEAD, HAND = CAMERA_NAMES.index("head"), CAMERA_NAMES.index("hand")
"""The default cameras' indices (positions in ``CAMERA_NAMES``), also the binary switcher's actions
(the camera of the next observation)."""

JOINT_MEANINGS = ("decrease", "keep", "increase")


def switcher_meanings(switcher_actions: SwitcherActions, cameras: tuple[CameraName, ...]) -> tuple[str, ...]:
    """What each switcher action does, in action order, for the cameras ``cameras``."""
    if switcher_actions == "ternary":
        return (cameras[0], "keep", cameras[1])
    if switcher_actions == "cycle":
        return ("previous", "keep", "next")
    return cameras


def per_camera_switcher(cameras: int) -> SwitcherActions:
    """The switcher action set with one action per camera (the camera of the next observation):
    ``binary``, the paper's, for two cameras; ``direct`` for any other number. Libraries with a
    space per agent group (TorchRL, RLlib, BenchMARL, AgileRL) can give the switcher this one."""
    return "binary" if cameras == 2 else "direct"


def with_per_camera_switcher(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Env overrides (``SawyerSwitchConfig`` fields, and ``config``: the base) with the switcher
    given one action per camera (``per_camera_switcher``), unless they choose its action set."""
    if "switcher_actions" in overrides:
        return dict(overrides)
    fields = {name: value for name, value in overrides.items() if name != "config"}
    cameras = make_config(overrides.get("config"), **fields).camera_names
    return {**overrides, "switcher_actions": per_camera_switcher(len(cameras))}


def switcher_size(switcher_actions: SwitcherActions, cameras: int) -> int:
    """The number of switcher actions for ``cameras`` cameras."""
    return 3 if switcher_actions in ("ternary", "cycle") else cameras


def agent_names(cameras: CameraSetup) -> tuple[str, ...]:
    """The env's possible agents: the joints, plus the switcher in ``switch`` mode."""
    return (*JOINT_AGENTS, SWITCHER) if cameras == "switch" else JOINT_AGENTS


def action_space(agent: str, switcher_actions: SwitcherActions, cameras: int = len(CAMERA_NAMES)) -> Discrete:
    if agent == SWITCHER:
        return Discrete(switcher_size(switcher_actions, cameras))
    return Discrete(len(JOINT_MEANINGS))


def describe_space(
    agent: str, switcher_actions: SwitcherActions, cameras: tuple[CameraName, ...] = CAMERA_NAMES
) -> str:
    meanings = switcher_meanings(switcher_actions, cameras) if agent == SWITCHER else JOINT_MEANINGS
    listed = ", ".join(f"{i} {m}" for i, m in enumerate(meanings))
    return f"Discrete({len(meanings)}) ({listed})"


def parse_action(
    agent: str, value: object, switcher_actions: SwitcherActions, cameras: tuple[CameraName, ...] = CAMERA_NAMES
) -> int:
    """The action as an int, or an ``InvalidActionError`` naming agent, value and space.

    Accepted: Python and numpy integers, integral floats (2.0), and one-element arrays of
    those. Refused: NaN, infinities, fractions, booleans, strings, other shapes, values
    outside the space.
    """
    size = switcher_size(switcher_actions, len(cameras)) if agent == SWITCHER else len(JOINT_MEANINGS)
    if type(value) is int and 0 <= value < size:  # the common case, checked cheaply
        return value
    expected = describe_space(agent, switcher_actions, cameras)
    raw = value
    if isinstance(value, np.ndarray):
        if value.size != 1:
            raise InvalidActionError(
                f"action for agent {agent!r} must be one integer in {expected}; got an array of shape {value.shape}"
            )
        value = value.reshape(()).item()
    if isinstance(value, bool | np.bool_) or not isinstance(value, Real):
        raise InvalidActionError(
            f"action for agent {agent!r} must be an integer in {expected}; got {raw!r} ({type(raw).__name__})"
        )
    if isinstance(value, Integral):
        action = int(value)
    else:
        number = float(value)
        if not math.isfinite(number) or not number.is_integer():
            raise InvalidActionError(f"action for agent {agent!r} must be an integer in {expected}; got {raw!r}")
        action = int(number)
    if not 0 <= action < size:
        raise InvalidActionError(f"action for agent {agent!r} must be in {expected}; got {raw!r}")
    return action


def noop_action(agent: str, switcher_actions: SwitcherActions, camera: int) -> int:
    """The action that changes nothing: keep the joint, keep the current camera."""
    if agent != SWITCHER:
        return KEEP
    return SWITCH_KEEP if switcher_actions in ("ternary", "cycle") else camera


def joint_deltas(joint_actions: Sequence[int], joint_step: float) -> FloatArray:
    """Per-joint increments in rad: (action - 1) * joint_step."""
    return (np.asarray(joint_actions, dtype=np.float64) - KEEP) * joint_step


def joint_actions_from_deltas(deltas: FloatArray, joint_step: float) -> list[int]:
    """The inverse of ``joint_deltas`` for deltas in {-step, 0, +step} (by sign)."""
    return [int(KEEP + np.sign(d)) if abs(d) > joint_step / 2 else KEEP for d in deltas]


def next_camera(
    camera: int, switcher_action: int, switcher_actions: SwitcherActions, cameras: int = len(CAMERA_NAMES)
) -> int:
    """Camera index of the next observation, given the current one and the switcher's action."""
    if switcher_actions in ("binary", "direct"):
        return switcher_action
    if switcher_action == SWITCH_KEEP:
        return camera
    if switcher_actions == "cycle":
        return (camera + (1 if switcher_action == SWITCH_NEXT else -1)) % cameras
    return 0 if switcher_action == SWITCH_TO_HEAD else 1


def switcher_action_for(
    camera: int, wanted: int, switcher_actions: SwitcherActions, cameras: int = len(CAMERA_NAMES)
) -> int:
    """A switcher action that leads from ``camera`` to ``wanted`` (inverse of ``next_camera``).

    ``cycle`` reaches only a neighbour in one step: towards a camera further away it takes the
    shorter way round (the next camera on a tie), and the camera is ``wanted`` some steps later."""
    if switcher_actions in ("binary", "direct"):
        return wanted
    if wanted == camera:
        return SWITCH_KEEP
    if switcher_actions == "cycle":
        ahead = (wanted - camera) % cameras
        return SWITCH_NEXT if ahead <= cameras - ahead else SWITCH_PREVIOUS
    return SWITCH_TO_HEAD if wanted == 0 else SWITCH_TO_HAND


def split_actions(
    actions: Mapping[str, int],
    camera: int,
    switcher_actions: SwitcherActions,
    joint_step: float,
    cameras: int = len(CAMERA_NAMES),
) -> tuple[FloatArray, int]:
    """Validated per-agent actions -> (joint deltas (7,), next camera index)."""
    deltas = joint_deltas([actions[agent] for agent in JOINT_AGENTS], joint_step)
    if SWITCHER in actions:
        camera = next_camera(camera, actions[SWITCHER], switcher_actions, cameras)
    return deltas, camera
