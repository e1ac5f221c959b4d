"""Back-projection of the cube's pixel centroid: a perfect detector with a calibrated camera
finds the cube within a few mm where the camera sees all of it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from marl_switch.control.reaching import ArmModel
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.cameras import CameraPose, back_project, camera_specs, pixel_ray

PUBLISHED = camera_specs("published")  # written for the published wrist camera


def test_pixel_ray_through_the_image_centre_is_the_optical_axis_and_corners_span_the_fov():
    pose = CameraPose(eye=np.zeros(3), rotation=np.eye(3))
    spec = PUBLISHED["head"]
    aspect = spec.sensor_aspect
    assert aspect == pytest.approx(1280 / 800, rel=2e-3)  # the full sensor's shape
    np.testing.assert_allclose(pixel_ray(spec, pose, (40.0, 40.0), height=80, width=80, aspect=aspect), (0, 0, 1))
    corner = pixel_ray(spec, pose, (0.0, 80.0), height=80, width=80, aspect=aspect)  # top right edge
    assert np.degrees(np.arctan(corner[0])) == pytest.approx(115.04 / 2, abs=0.01)
    assert np.degrees(np.arctan(-corner[1])) == pytest.approx(88.95 / 2, abs=0.01)


def test_back_project_meets_the_plane_or_refuses():
    pose = CameraPose(eye=np.array([0.0, 0.0, 1.0]), rotation=np.diag([1.0, -1.0, -1.0]))  # looking down
    spec = PUBLISHED["hand"]
    point = back_project(spec, pose, (40.0, 40.0), plane_z=0.2, height=80, width=80, aspect=1.0)
    assert point is not None
    np.testing.assert_allclose(point, np.array([0.0, 0.0, 0.2]))
    assert back_project(spec, pose, (40.0, 40.0), plane_z=1.5, height=80, width=80, aspect=1.0) is None


HAND_VIEW = [(0.45, 0.13), (0.5, 0.1), (0.42, 0.16), (0.48, 0.2), (0.4, 0.08)]
HEAD_VIEW = [(0.55, 0.0), (0.7, 0.2), (0.85, -0.15), (0.6, 0.3)]
CASES = [
    # (camera, image size, tolerance in m, cube positions with the arm at the start pose, where
    # the camera sees the whole cube). At the env's 80 x 80 the pixels are 4-5 mm (wrist, at
    # 0.44 m) and 2-3 cm (head) on the table, so the centroid is coarser there.
    ("hand", 160, 0.004, HAND_VIEW),
    ("hand", 80, 0.008, HAND_VIEW),
    ("head", 320, 0.008, HEAD_VIEW),
    ("head", 80, 0.04, HEAD_VIEW),
]


@pytest.mark.parametrize(("camera", "size", "tolerance", "positions"), CASES)
@pytest.mark.parametrize("field_of_view", ["full", "vertical_crop"])
def test_estimate_from_rendered_scene_is_within_a_few_mm(camera, size, tolerance, positions, field_of_view):
    base = SawyerSwitchConfig(image_size=size, render_all_cameras=True)
    config = dataclasses.replace(
        base,
        sim=dataclasses.replace(
            base.sim, field_of_view=field_of_view, scene="open_table", hand_camera_mount="published"
        ),
    )
    env, model = SawyerSwitchEnv(config), ArmModel(config)
    for xy in positions:
        observations, infos = env.reset(seed=0, options={"cube_position": xy, "joint_angles": config.start_pose})
        info = infos["joint_0"]
        pixel = info["cube_centroid"][camera]
        assert pixel is not None, f"the {camera} camera should see the cube at {xy}"
        estimate = model.estimate_cube(np.asarray(observations["joint_0"]["joints"], float), camera, pixel)
        assert estimate is not None
        assert np.linalg.norm(estimate - info["cube"]) < tolerance, (camera, xy, estimate, info["cube"])
    model.close()
    env.close()
