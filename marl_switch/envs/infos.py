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

import functools
from typing import Any

import numpy as np

from marl_switch.envs.faults import FAULT_KINDS
from marl_switch.sim.cameras import CAMERA_NAMES, CameraName

BOTH = "both"
"""The rich info's ``camera`` in ``both`` mode."""


@functools.cache
def camera_codes(cameras: tuple[CameraName, ...]) -> dict[str, int]:
    """Numeric ``camera`` codes: the observed camera's index, or one past the last (K) in ``both`` mode."""
    return {**{name: index for index, name in enumerate(cameras)}, BOTH: len(cameras)}


CAMERA_CODES: dict[str, int] = camera_codes(CAMERA_NAMES)
"""The default cameras' codes: 0 head, 1 hand, 2 both."""


def numeric_info(rich: dict[str, Any], cameras: tuple[CameraName, ...] = CAMERA_NAMES) -> dict[str, Any]:
    """The rich info of one agent as flat numbers (same meaning, fixed keys), for the cameras ``cameras``.

    Per-camera keys come in camera order (``cube_visible_<camera>`` for every camera, then
    ``camera_fault_<camera>``)."""
    codes = camera_codes(cameras)  # cached: one dict per camera set
    return {
        "distance": float(rich["distance"]),
        "end_effector": np.asarray(rich["end_effector"], dtype=np.float64),
        "cube": np.asarray(rich["cube"], dtype=np.float64),
        "camera": codes[rich["camera"]],
        **{f"cube_visible_{name}": bool(rich["cube_visible"][name]) for name in cameras},
        "cube_pixels": int(sum(count for count in rich["cube_pixels"].values() if count > 0)),
        **{f"camera_fault_{name}": FAULT_KINDS.index(rich["camera_fault"][name]) for name in cameras},
        "is_success": bool(rich["is_success"]),
        "step": int(rich["step"]),
        "action": int(rich["action"]),
        "tracking_error": float(rich["tracking_error"]),  # -1 until the last step, as in the rich infos: never NaN
    }
