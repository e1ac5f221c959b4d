"""The camera-use figure's numbers (experiments/figures.py) against shares counted by hand: the
head-and-hand figure for the default cameras, and the per-camera figure for any other set."""

from __future__ import annotations

import csv

import pytest

from marl_switch.experiments.figures import plot_camera_usage


def step(camera: str, distance: float, **visible: int) -> dict[str, str]:
    row = {"episode": "0", "step": "0", "camera": camera, "distance": str(distance)}
    return row | {f"{name}_visible": str(value) for name, value in visible.items()}


def rows_of(path) -> list[dict[str, str]]:
    with open(path.with_suffix(".csv"), newline="") as file:
        return list(csv.DictReader(file))


def test_three_cameras_get_each_cameras_share_and_how_often_the_chosen_one_sees_the_cube(tmp_path):
    steps = [
        step("hand", 0.1, head=0, hand=1, front=1),  # sees it
        step("front", 0.1, head=1, hand=0, front=0),  # another camera would have
        step("hand", 0.1, head=0, hand=0, front=0),  # none sees it: not counted on the right
        step("head", 0.1, head=1, hand=0, front=0),  # sees it
    ]
    path = plot_camera_usage({"switching": steps}, tmp_path / "camera_usage.png")
    assert path is not None and path.is_file()
    rows = rows_of(path)
    shares = {row["group"]: float(row["share"]) for row in rows if row["by"] == "camera"}
    assert shares == pytest.approx({"head": 0.25, "hand": 0.5, "front": 0.25})
    seen = [row for row in rows if row["by"].startswith("distance")]
    counted = [row for row in seen if int(row["steps"]) > 0]  # one distance: every step in one bin
    assert len(counted) == 1
    assert float(counted[0]["share"]) == pytest.approx(2 / 3) and int(counted[0]["steps"]) == 3


def test_head_and_hand_get_the_hand_share_by_which_camera_sees_the_cube(tmp_path):
    steps = [
        step("hand", 0.1, head=1, hand=1),
        step("head", 0.1, head=1, hand=1),
        step("hand", 0.1, head=0, hand=1),
        step("head", 0.1, head=1, hand=0),
    ]
    rows = rows_of(plot_camera_usage({"switching": steps}, tmp_path / "camera_usage.png"))
    by_visibility = {row["group"]: row["hand_share"] for row in rows if row["by"] == "visible to"}
    assert by_visibility == {"neither": "nan", "head only": "0.0", "hand only": "1.0", "both": "0.5"}


def test_steps_without_line_of_sight_get_no_figure(tmp_path):
    steps = [{"episode": "0", "step": "0", "camera": "hand", "distance": "0.1"}]
    assert plot_camera_usage({"switching": steps}, tmp_path / "camera_usage.png") is None
    assert plot_camera_usage({}, tmp_path / "camera_usage.png") is None
