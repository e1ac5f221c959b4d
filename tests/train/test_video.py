"""Videos of evaluation and diagnose episodes: they show the episodes, and recording changes none."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from marl_switch.cli import main
from marl_switch.envs.presets import task_preset
from marl_switch.experiments.diagnose import run_diagnosis
from marl_switch.sim.cube_motion import CubeMotionConfig
from marl_switch.train import evaluate, train
from marl_switch.train.trainer import CHECKPOINT
from marl_switch.train.video import TEXT_BAND, EpisodeRecorder, annotate, write_video
from tests.train.helpers import fast


def frame_count(path) -> int:
    with Image.open(path) as image:
        return int(getattr(image, "n_frames", 1))


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    train(fast(episodes=2), folder, progress=False)
    return folder / CHECKPOINT


def test_recording_changes_no_evaluation_and_shows_the_chosen_episodes(checkpoint, tmp_path):
    plain = evaluate(checkpoint, episodes=3, progress=False)
    video = EpisodeRecorder(scale=0.5)
    recorded = evaluate(checkpoint, episodes=3, progress=False, video=video, video_episodes=[0, 2])
    assert recorded.rows == plain.rows  # closed-loop twins included
    steps = [row["steps"] for row in plain.rows]
    assert len(video.frames) == (steps[0] + 1) + (steps[2] + 1)  # the reset and every step, of episodes 0 and 2
    height, width = video.frames[0].shape[:2]
    assert height == 180 + TEXT_BAND and width == 330  # the 660 x 360 frame at half size, with the text band
    assert video.fps == pytest.approx(10.0)  # real time: the env's 10 Hz control rate
    gif = video.save(tmp_path / "eval.gif", progress=False)
    assert frame_count(gif) == len(video.frames)
    mp4 = video.save(tmp_path / "eval.mp4", progress=False)
    assert mp4.stat().st_size > 1000
    assert not list(tmp_path.glob(".*partial*"))  # written atomically


def test_the_text_band_carries_the_numbers():
    frame = np.full((40, 60, 3), 200, np.uint8)
    annotated = annotate(frame, ["episode 0   step 3", "camera: hand"])
    assert annotated.shape == (40 + TEXT_BAND, 60, 3)
    assert np.array_equal(annotated[:40], frame)
    band = annotated[40:]
    assert band.min() < 40 and band.max() > 200  # white text on the dark band


def test_recording_changes_no_diagnose_episode():
    config = task_preset("default", max_cycles=8, cube=CubeMotionConfig(model="static"))
    plain = run_diagnosis(config, episodes=2, controllers=["oracle", "switching"], progress=False)
    videos = {"switching": EpisodeRecorder(scale=0.25)}
    recorded = run_diagnosis(
        config, episodes=2, controllers=["oracle", "switching"], progress=False, videos=videos, video_episode=1
    )
    assert recorded == plain
    steps = next(row["steps"] for row in plain if row["controller"] == "switching" and row["episode"] == 1)
    assert len(videos["switching"].frames) == steps + 1


def test_bad_video_requests_are_refused_by_name(checkpoint, tmp_path, capsys):
    with pytest.raises(ValueError, match=r"'\.gif', '\.mp4'\), got '.*clip\.avi'"):
        write_video([np.zeros((4, 4, 3), np.uint8)], tmp_path / "clip.avi", fps=10)
    with pytest.raises(ValueError, match="scale must be in"):
        EpisodeRecorder(scale=0.0)
    code = main(
        ["evaluate", str(checkpoint), "--episodes", "2", "--video", str(tmp_path / "v.gif"), "--video-episodes", "5"]
    )
    assert code == 2 and "--video-episodes [5] are not among the 2 evaluation episodes" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["evaluate", str(checkpoint), "--video", str(tmp_path / "v.webm")])
    assert "a video path ends in one of .gif, .mp4" in capsys.readouterr().err


def test_evaluate_and_diagnose_write_videos_from_the_command_line(checkpoint, tmp_path, capsys):
    code = main(
        [
            "evaluate",
            str(checkpoint),
            "--episodes",
            "1",
            "--no-closed-loop",
            "--no-progress",
            "--video",
            str(tmp_path / "e.gif"),
        ]
    )
    assert code == 0 and frame_count(tmp_path / "e.gif") > 1
    code = main(
        [
            "diagnose", "--episodes", "2", "--controllers", "oracle,head", "--out", str(tmp_path / "d"),
            "--no-progress", "--env.max_cycles", "4", "--video", str(tmp_path / "d.gif"), "--video-scale", "0.25",
        ]
    )  # fmt: skip
    assert code == 0
    for name in ("oracle", "head"):
        frames = frame_count(tmp_path / f"d-{name}.gif")
        assert 2 <= frames <= 5
    assert capsys.readouterr().out.count(".gif (") == 3  # "wrote PATH (N frames)" per video
