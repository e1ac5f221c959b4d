"""The electric gripper and the scene layouts: where their bodies are, and what they change."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.sim.bullet import BulletSim
from marl_switch.sim.cameras import CAMERA_NAMES, CameraPose, camera_specs, capture
from marl_switch.sim.sawyer import ARM_JOINT_LIMITS, GRIPPER_TIP_OFFSET, NAMED_POSES, SawyerArm
from marl_switch.sim.scene import (
    FLOOR_HALF_EXTENTS,
    FLOOR_POSITION,
    LAYOUT_FIXTURES,
    SCENE_LAYOUTS,
    SHELF_HEIGHT,
    TABLE_CENTER_XY,
    TABLE_SIZE,
    TABLE_TOP_Z,
    Scene,
    SceneColors,
)
from marl_switch.sim.types import Light
from marl_switch.sim.world import SawyerWorld, SimConfig

PP_START = np.array([-0.041663, -1.025829, 0.029368, 2.175182, -0.067030, 0.396837, 1.765965])
"""The Sawyer pick-and-place demo's start angles (facts sheet section 5)."""


@pytest.fixture(scope="module")
def gripper_arm():
    sim = BulletSim(timestep=1 / 240)
    yield SawyerArm(sim, position_gain=0.3, head_pan=0.0, gripper=True, end_effector="gripper_tip"), sim
    sim.close()


def test_gripper_tip_matches_the_facts_sheet_at_the_pick_and_place_start(gripper_arm):
    robot, _ = gripper_arm
    robot.reset(PP_START)
    np.testing.assert_allclose(robot.end_effector_position(), (0.4579, 0.1479, 0.0199), atol=1e-3)
    _, rotation = robot.link_frame("right_gripper_tip")
    np.testing.assert_allclose(rotation[:, 2], (0.025, -0.011, -0.9996), atol=2e-3)  # tip axis, facts section 7


def test_gripper_tip_is_the_flange_plus_its_offset_along_the_flange_axis(gripper_arm):
    robot, _ = gripper_arm
    rng = np.random.default_rng(3)
    limits = np.array(ARM_JOINT_LIMITS)
    for angles in [np.array(NAMED_POSES["neutral"]), *rng.uniform(limits[:, 0], limits[:, 1], size=(10, 7))]:
        robot.reset(angles)
        flange, rotation = robot.link_frame("right_hand")
        np.testing.assert_allclose(
            robot.end_effector_position(), flange + GRIPPER_TIP_OFFSET * rotation[:, 2], atol=1e-6
        )


def test_gripper_leaves_the_arm_and_camera_frames_where_they_were(gripper_arm):
    robot, _ = gripper_arm
    bare_sim = BulletSim(timestep=1 / 240)
    bare = SawyerArm(bare_sim, position_gain=0.3, head_pan=0.0)
    for pose in ("neutral", "camera_down", "zero"):
        for arm in (robot, bare):
            arm.reset(np.array(NAMED_POSES[pose]))
        for link in ("right_hand", "head_camera", "right_hand_camera"):
            for a, b in zip(robot.link_frame(link), bare.link_frame(link), strict=True):
                np.testing.assert_allclose(a, b, atol=1e-9)
    bare_sim.close()


def test_gripper_is_rendered_in_the_head_camera():
    """The gripper body occludes: at the start pose the head camera sees it below the wrist."""
    pixels = {}
    for gripper in (False, True):
        world = SawyerWorld(
            SimConfig(
                gripper=gripper,
                end_effector="gripper_tip" if gripper else "flange",
                scene="open_table",
                hand_camera_mount="published",
            )
        )
        world.reset(np.array(NAMED_POSES["camera_down"]), np.array([0.6, 0.0]))
        pixels[gripper] = world.capture("head", height=320, width=320).gray
        world.close()
    assert np.count_nonzero(pixels[True] != pixels[False]) > 60


def test_end_effector_gripper_tip_needs_the_gripper():
    with pytest.raises(ValueError, match="gripper"):
        SimConfig(gripper=False, end_effector="gripper_tip")
    with pytest.raises(ValueError, match="scene must be one of"):
        SimConfig(scene="kitchen")  # type: ignore[arg-type]


@pytest.mark.parametrize("layout", SCENE_LAYOUTS)
def test_fixtures_stand_on_the_table_where_declared(layout):
    sim = BulletSim(timestep=1 / 240)
    scene = Scene(sim, SceneColors(), layout)
    half = TABLE_SIZE / 2
    for fixture in scene.fixtures:
        np.testing.assert_allclose(sim.base_position(fixture.name), fixture.position, atol=1e-9)
        low = np.subtract(fixture.position, fixture.half_extents)
        high = np.add(fixture.position, fixture.half_extents)
        assert low[2] >= TABLE_TOP_Z - 1e-9  # nothing sinks into the table
        assert TABLE_CENTER_XY[0] - half - 1e-9 <= low[0] and high[0] <= TABLE_CENTER_XY[0] + half + 1e-9
        assert TABLE_CENTER_XY[1] - half - 1e-9 <= low[1] and high[1] <= TABLE_CENTER_XY[1] + half + 1e-9
    sim.close()
    assert (len(scene.fixtures) == 0) == (layout == "open_table")


def test_shelf_hides_a_cube_under_it_from_the_head_camera_only_by_its_board():
    board = LAYOUT_FIXTURES["shelf"][0]
    under = np.array(board.position[:2])
    seen = {}
    for layout in ("open_table", "shelf"):
        world = SawyerWorld(SimConfig(scene=layout))
        world.reset(np.array(NAMED_POSES["camera_down"]), under)
        seen[layout] = world.capture("head", height=160, width=160).target_pixels
        world.close()
    assert seen["open_table"] > 0 and seen["shelf"] == 0
    assert board.position[2] - board.half_extents[2] == pytest.approx(TABLE_TOP_Z + SHELF_HEIGHT)


def _shots(sim: BulletSim, arm: SawyerArm, cube: int) -> list[tuple[np.ndarray, int]]:
    shots = []
    for name in CAMERA_NAMES:
        spec = camera_specs("published")[name]
        assert spec.link is not None  # the head and wrist cameras sit on links
        eye, rotation = arm.link_frame(spec.link)
        shot = capture(
            sim,
            spec,
            CameraPose(eye=eye, rotation=rotation),
            height=80,
            width=80,
            light=Light(),
            aspect=spec.projection_aspect("full", height=80, width=80),
            target_body=cube,
        )
        shots.append((shot.gray, shot.target_pixels))
    return shots


def test_creating_the_scene_nearest_first_changes_no_pixel():
    """The scene is built cube, table, floor so that TinyRenderer depth-rejects the hidden floor
    instead of shading it; a world whose floor is drawn first, as it was, renders the same."""
    worlds = []
    for floor_first in (False, True):
        sim = BulletSim(timestep=1 / 240)
        arm = SawyerArm(sim, position_gain=0.3, head_pan=0.0, gripper=True, end_effector="gripper_tip")
        if floor_first:  # drawn before everything; the scene's own floor then coincides with it
            sim.create_box(
                "first_floor", half_extents=FLOOR_HALF_EXTENTS, position=FLOOR_POSITION, rgba=SceneColors().floor
            )
        worlds.append((sim, arm, Scene(sim, SceneColors())))
    rng = np.random.default_rng(3)
    for _ in range(4):
        joints = np.array(NAMED_POSES["camera_down"]) + rng.uniform(-0.3, 0.3, size=7)
        cube_xy = np.array(TABLE_CENTER_XY) + rng.uniform(-0.3, 0.3, size=2)
        shots = []
        for sim, arm, scene in worlds:
            arm.teleport(joints)
            scene.place_cube(cube_xy)
            shots.append(_shots(sim, arm, scene.cube_body_id()))
        for (gray, pixels), (old_gray, old_pixels) in zip(*shots, strict=True):
            np.testing.assert_array_equal(gray, old_gray)
            assert pixels == old_pixels
    for sim, _, _ in worlds:
        sim.close()
