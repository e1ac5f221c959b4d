"""The static scene around the arm: floor, the pick-and-place cafe table, the cube.

Positions are in the robot base frame, which is also the world frame here. The table and
cube follow the Sawyer Gazebo pick-and-place demo (facts sheet section 5): the table top
is a 0.913 m square centred at x = 0.75 with its surface at z = -0.155, the floor is
0.93 m below the base, and the cube is a 4.5 cm block resting on the table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from marl_switch.sim.types import FloatArray

if TYPE_CHECKING:  # the simulator is passed in; importing this module does not load pybullet
    from marl_switch.sim.bullet import BulletSim

TABLE_TOP_Z = -0.155
"""Height of the table surface in the base frame (m)."""
TABLE_CENTER_XY = (0.75, 0.0)
TABLE_SIZE = 0.913
TABLE_THICKNESS = 0.04
FLOOR_Z = -0.93
CUBE_SIZE = 0.045
CUBE_CENTER_Z = TABLE_TOP_Z + CUBE_SIZE / 2

Rgba = tuple[float, float, float, float]


@dataclass(frozen=True, kw_only=True)
class SceneColors:
    """Colours of the scene's bodies (RGBA in [0, 1])."""

    table: Rgba = (0.45, 0.42, 0.38, 1.0)
    """Table top (a warm grey-brown, as the Gazebo cafe table)."""
    cube: Rgba = (0.85, 0.55, 0.2, 1.0)
    """The tracked cube (orange: it stands out in the grayscale images)."""
    floor: Rgba = (0.75, 0.75, 0.75, 1.0)
    """The floor under the table."""

    def __post_init__(self) -> None:
        for name in ("table", "cube", "floor"):
            rgba = getattr(self, name)
            if len(rgba) != 4 or not all(0.0 <= c <= 1.0 for c in rgba):
                raise ValueError(f"SceneColors.{name} must be 4 values in [0, 1], got {rgba}")


class Scene:
    """Creates the floor, table and cube in ``sim``; moves the cube."""

    TABLE = "table"
    CUBE = "cube"
    FLOOR = "floor"

    def __init__(self, sim: BulletSim, colors: SceneColors) -> None:
        self._sim = sim
        half_table = TABLE_SIZE / 2
        sim.create_box(
            self.FLOOR,
            half_extents=(3.0, 3.0, 0.01),
            position=(0.0, 0.0, FLOOR_Z - 0.01),
            rgba=colors.floor,
        )
        sim.create_box(
            self.TABLE,
            half_extents=(half_table, half_table, TABLE_THICKNESS / 2),
            position=(*TABLE_CENTER_XY, TABLE_TOP_Z - TABLE_THICKNESS / 2),
            rgba=colors.table,
        )
        column_height = TABLE_TOP_Z - TABLE_THICKNESS - FLOOR_Z
        sim.create_box(
            "table_column",
            half_extents=(0.021, 0.021, column_height / 2),
            position=(*TABLE_CENTER_XY, FLOOR_Z + column_height / 2),
            rgba=colors.table,
        )
        sim.create_box(
            self.CUBE,
            half_extents=(CUBE_SIZE / 2,) * 3,
            position=(*TABLE_CENTER_XY, CUBE_CENTER_Z),
            rgba=colors.cube,
        )

    def place_cube(self, xy: FloatArray) -> None:
        self._sim.set_base_position(self.CUBE, np.array([xy[0], xy[1], CUBE_CENTER_Z]))

    def cube_position(self) -> FloatArray:
        return self._sim.base_position(self.CUBE)

    def cube_body_id(self) -> int:
        return self._sim.body_id(self.CUBE)


_CORNER_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


def cube_corners(center: FloatArray, inset: float = 0.9) -> FloatArray:
    """The cube centre and its 8 corners pulled ``inset`` of the way in: (9, 3)."""
    points = np.empty((9, 3))
    points[0] = center
    points[1:] = center + _CORNER_SIGNS * (CUBE_SIZE / 2 * inset)
    return points
