"""The static scene around the arm: floor, the pick-and-place cafe table, the cube, and
the furniture of a named layout.

Positions are in the robot base frame, which is also the world frame here. The table and
cube follow the Sawyer Gazebo pick-and-place demo (facts sheet section 5): the table top
is a 0.913 m square centred at x = 0.75 with its surface at z = -0.155, the floor is
0.93 m below the base, and the cube is a 4.5 cm block resting on the table.

Layouts (``SceneLayout``) add what a real cell has around such a table, as static boxes
that render, occlude and collide with the arm (the cube, a tracked target, passes
through them as it passes through the arm): ``open_table`` has nothing (marl-switch v0);
``shelf`` a board on two posts above the table's right-hand part, under which the cube can
wander out of the head camera's sight; ``clutter`` a few boxes standing on the table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, get_args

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
FLOOR_HALF_EXTENTS = (3.0, 3.0, 0.01)
"""The floor: a 6 m square slab whose top is at ``FLOOR_Z``."""
FLOOR_POSITION = (0.0, 0.0, FLOOR_Z - FLOOR_HALF_EXTENTS[2])
CUBE_SIZE = 0.045
CUBE_CENTER_Z = TABLE_TOP_Z + CUBE_SIZE / 2

Rgba = tuple[float, float, float, float]

SceneLayout = Literal["open_table", "shelf", "clutter"]
SCENE_LAYOUTS: tuple[SceneLayout, ...] = get_args(SceneLayout)


@dataclass(frozen=True, kw_only=True)
class Fixture:
    """One static box of a layout: a board, a post, a crate (base frame, m)."""

    name: str
    half_extents: tuple[float, float, float]
    position: tuple[float, float, float]
    """Centre of the box."""


SHELF_HEIGHT = 0.14
"""Clearance (m) from the table top to the underside of the shelf board."""
SHELF_THICKNESS = 0.02
SHELF_X = (0.55, 1.2)
"""Near and far edges (x, m) of the shelf board."""
SHELF_Y = (-0.456, -0.1)
"""Right and left edges (y, m) of the shelf board: the robot's right-hand part of the table."""
POST_HALF = 0.015
CRATE_SIZE = (0.06, 0.3, 0.22)
"""A tall crate (x, y, z sizes, m) standing left of centre, its long side facing the robot."""
CRATE_XY = (0.47, 0.25)


def _shelf() -> tuple[Fixture, ...]:
    board_z = TABLE_TOP_Z + SHELF_HEIGHT + SHELF_THICKNESS / 2
    board = Fixture(
        name="shelf_board",
        half_extents=((SHELF_X[1] - SHELF_X[0]) / 2, (SHELF_Y[1] - SHELF_Y[0]) / 2, SHELF_THICKNESS / 2),
        position=((SHELF_X[0] + SHELF_X[1]) / 2, (SHELF_Y[0] + SHELF_Y[1]) / 2, board_z),
    )
    posts = tuple(
        Fixture(
            name=f"shelf_post_{index}",
            half_extents=(POST_HALF, POST_HALF, SHELF_HEIGHT / 2),
            position=(SHELF_X[1] - POST_HALF, y, TABLE_TOP_Z + SHELF_HEIGHT / 2),
        )
        for index, y in enumerate((SHELF_Y[0] + POST_HALF, SHELF_Y[1] - POST_HALF))
    )
    return (board, *posts)


def _on_table(name: str, size: tuple[float, float, float], xy: tuple[float, float]) -> Fixture:
    return Fixture(
        name=name,
        half_extents=(size[0] / 2, size[1] / 2, size[2] / 2),
        position=(xy[0], xy[1], TABLE_TOP_Z + size[2] / 2),
    )


LAYOUT_FIXTURES: dict[str, tuple[Fixture, ...]] = {
    "open_table": (),
    "shelf": _shelf(),
    "clutter": (
        _on_table("crate", CRATE_SIZE, CRATE_XY),
        _on_table("tray", (0.2, 0.14, 0.04), (1.0, -0.3)),
    ),
}
"""The static boxes each layout adds to the table."""


@dataclass(frozen=True, kw_only=True)
class SceneColors:
    """Colours of the scene's bodies (RGBA in [0, 1])."""

    table: Rgba = (0.45, 0.42, 0.38, 1.0)
    """Table top (a warm grey-brown, as the Gazebo cafe table)."""
    cube: Rgba = (0.85, 0.55, 0.2, 1.0)
    """The tracked cube (orange: it stands out in the grayscale images)."""
    floor: Rgba = (0.75, 0.75, 0.75, 1.0)
    """The floor under the table."""
    fixtures: Rgba = (0.62, 0.5, 0.36, 1.0)
    """Shelf boards, posts and clutter boxes."""

    def __post_init__(self) -> None:
        for name in ("table", "cube", "floor", "fixtures"):
            rgba = getattr(self, name)
            if len(rgba) != 4 or not all(0.0 <= c <= 1.0 for c in rgba):
                raise ValueError(f"SceneColors.{name} must be 4 values in [0, 1], got {rgba}")


class Scene:
    """Creates the floor, table and cube in ``sim``; moves the cube."""

    TABLE = "table"
    CUBE = "cube"
    FLOOR = "floor"

    def __init__(self, sim: BulletSim, colors: SceneColors, layout: SceneLayout = "open_table") -> None:
        if layout not in LAYOUT_FIXTURES:
            raise ValueError(f"scene layout must be one of {SCENE_LAYOUTS}, got {layout!r}")
        self._sim = sim
        self.fixtures = LAYOUT_FIXTURES[layout]
        half_table = TABLE_SIZE / 2
        # Created nearest-first, as the cameras see them (cube and furniture on the table, the
        # table, then the floor below it): TinyRenderer draws bodies in creation order and
        # depth-tests before shading, so the floor's pixels hidden by the table are rejected
        # instead of shaded and then overdrawn. The images are the same; the renders cheaper.
        sim.create_box(
            self.CUBE,
            half_extents=(CUBE_SIZE / 2,) * 3,
            position=(*TABLE_CENTER_XY, CUBE_CENTER_Z),
            rgba=colors.cube,
        )
        for fixture in self.fixtures:
            sim.create_box(
                fixture.name, half_extents=fixture.half_extents, position=fixture.position, rgba=colors.fixtures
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
            self.FLOOR,
            half_extents=FLOOR_HALF_EXTENTS,
            position=FLOOR_POSITION,
            rgba=colors.floor,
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
