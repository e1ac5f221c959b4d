"""The two shapes of ``infos``: rich (nested, readable) and numeric (flat, fixed keys).

Both have one structure from reset to the last step (the env's docstring lists each key,
its unit and its "not yet" value), and neither holds NaN: a value that does not exist yet is
-1, so that two runs of the same seed compare equal value by value (PettingZoo's
``parallel_seed_test``; NaN != NaN) and Tianshou's buffers take them. Rich infos suit people
and libraries that stack infos into arrays (Tianshou's buffers, a DataFrame of steps): nested
per-camera dicts, the camera by name. Libraries that turn infos into tensors with a spec fixed at reset
(TorchRL, BenchMARL) need every value a number and no nesting: ``info_format="numeric"``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from marl_switch.envs.faults import FAULT_KINDS
from marl_switch.sim.cameras import CAMERA_NAMES

CAMERA_CODES: dict[str, int] = {**{name: index for index, name in enumerate(CAMERA_NAMES)}, "both": len(CAMERA_NAMES)}
"""Numeric ``camera`` codes: the observed camera's index, or 2 (one past the last) in ``both`` mode."""


def numeric_info(rich: dict[str, Any]) -> dict[str, Any]:
    """The rich info of one agent as flat numbers (same meaning, fixed keys)."""
    return {
        "distance": float(rich["distance"]),
        "end_effector": np.asarray(rich["end_effector"], dtype=np.float64),
        "cube": np.asarray(rich["cube"], dtype=np.float64),
        "camera": CAMERA_CODES[rich["camera"]],
        "cube_visible_head": bool(rich["cube_visible"]["head"]),
        "cube_visible_hand": bool(rich["cube_visible"]["hand"]),
        "cube_pixels": int(sum(count for count in rich["cube_pixels"].values() if count > 0)),
        "camera_fault_head": FAULT_KINDS.index(rich["camera_fault"]["head"]),
        "camera_fault_hand": FAULT_KINDS.index(rich["camera_fault"]["hand"]),
        "is_success": bool(rich["is_success"]),
        "step": int(rich["step"]),
        "action": int(rich["action"]),
        "tracking_error": float(rich["tracking_error"]),  # -1 until the last step, as in the rich infos: never NaN
    }
