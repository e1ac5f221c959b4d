"""Smoke runs of the examples with tiny budgets, checking what they produce."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from examples import camera_views, custom_cameras, fault_views, random_rollout, scripted_reach

ROOT = Path(__file__).resolve().parents[1]


def test_random_rollout_prints_statistics_and_saves_a_picture(tmp_path):
    out = tmp_path / "rollout.png"
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "random_rollout.py"), "--episodes", "2", "--out", str(out)],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    )
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["episode", *random_rollout.COLUMNS]
    assert lines[3].split()[0] == "mean"
    picture = np.asarray(Image.open(out))
    assert picture.ndim == 3 and picture.shape[2] == 3 and picture.std() > 10


def test_random_rollout_statistics_are_consistent():
    rows, frames = random_rollout.rollout(episodes=2, seed=1)
    for row in rows:
        assert row["return"] == pytest.approx(row["start_m"] - row["final_m"], abs=1e-9)  # telescoping
        assert 0 <= row["hand_used"] <= 1 and 0 <= row["head_sees"] <= 1
    assert len(frames) == 4


def test_camera_views_writes_png_and_gif(tmp_path):
    frames = camera_views.record(seed=0, max_cycles=6)
    assert len(frames) == 7
    published = camera_views.record(seed=0, max_cycles=6, mount="published")
    both = camera_views.side_by_side(frames, published)
    column = frames[0].shape[0] // 2
    assert both[0].shape[1] == frames[0].shape[1] + column  # a second camera column
    assert np.array_equal(both[0][:, -column:], published[0][:, -column:])
    assert not np.array_equal(frames[0][column:, -column:], published[0][column:, -column:])  # the wrist views differ
    gif = camera_views.save(frames, tmp_path / "views.png", moments=2)
    png = Image.open(tmp_path / "views.png")
    assert png.size == (frames[0].shape[1], 2 * frames[0].shape[0])
    animation = Image.open(gif)
    assert getattr(animation, "n_frames", 1) == 7


def test_scripted_reach_shows_the_task_can_be_done():
    results = scripted_reach.run(episodes=3, seed=0)
    assert np.mean([r["success"] for r in results]) >= 2 / 3
    assert all(r["tracking_error"] < 0.01 for r in results if r["success"])


def test_fault_views_shows_each_kind_as_the_agents_get_it():
    shots = {kind: fault_views.images(kind, seed=0, moments=(0, 4)) for kind in ("none", "blackout", "freeze", "noise")}
    live, dead, frozen, noisy = (shots[kind] for kind in ("none", "blackout", "freeze", "noise"))
    assert not np.array_equal(live[0][..., 0], live[4][..., 0])  # the head view changes as the arm moves
    assert not dead[0].any() and not dead[4].any()
    assert np.array_equal(frozen[0], frozen[4]) and np.array_equal(frozen[0], live[0])
    assert np.abs(noisy[4].astype(int) - live[4].astype(int)).mean() > 10
    picture = fault_views.picture(seed=0, moments=(0, 4), scale=1)
    assert picture.size[0] == 4 * 80


def test_custom_cameras_builds_three_cameras_and_shows_them_all(tmp_path):
    shares, frames = custom_cameras.play(seed=0, steps=6, every=2)
    assert tuple(shares) == ("head", "hand", "front")
    assert all(0 <= share <= 1 for share in shares.values())
    assert shares["front"] > 0  # the fixed camera faces the table: it sees the cube
    assert len(frames) == 7 and frames[0].shape[1] == frames[0].shape[0] * 4 // 3 + frames[0].shape[0] // 3
    out = tmp_path / "cameras.png"
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "custom_cameras.py"), "--steps", "4", "--out", str(out)],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    )
    assert "cameras: ('head', 'hand', 'front')" in result.stdout and "switcher: Discrete(3)" in result.stdout
    assert Image.open(out).size[1] == 3 * frames[0].shape[0]
