"""``marl-switch diagnose``: reference controllers over the same episodes, their table and figure."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

from marl_switch.cli import main
from marl_switch.control.controllers import CONTROLLERS, CameraEstimate, make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import task_preset
from marl_switch.experiments.diagnose import comparisons, intervals, run_diagnosis, target_checks, visibility
from marl_switch.sim.cube_motion import CubeMotionConfig

STATIC = dict(max_cycles=25, cube=CubeMotionConfig(model="static"))


@pytest.fixture(scope="module")
def rows():
    config = task_preset("default", **STATIC)
    return run_diagnosis(config, episodes=4, seed=3, progress=False)


def test_every_controller_runs_the_same_seeded_episodes(rows):
    by_controller = {name: [r["seed"] for r in rows if r["controller"] == name] for name in CONTROLLERS}
    assert all(seeds == [3, 4, 5, 6] for seeds in by_controller.values())


def test_oracle_reaches_a_static_cube_and_blind_ends_further_away(rows):
    table = intervals(rows)
    assert table["oracle"]["success"].mean == 1.0
    assert table["oracle"]["final_distance"].mean < table["blind"]["final_distance"].mean


def test_single_camera_controllers_look_only_through_their_camera(rows):
    for row in rows:
        if row["controller"] == "head":
            assert row["hand_fraction"] == 0.0
        if row["controller"] == "hand":  # the first observation comes from the initial (head) camera
            assert row["hand_fraction"] == 1.0


def test_perception_uses_only_the_observed_camera_centroid():
    config = task_preset("published_mount", **STATIC)  # its wrist camera looks down at the start pose
    model = ArmModel(config)
    controller = make_controller("hand", config, model)
    source = controller.source
    assert isinstance(source, CameraEstimate)
    height, width = config.image_size
    shaded = (np.add.outer(np.arange(height), np.arange(width)) % 256).astype(np.uint8)[..., None]  # a live view
    observation = {"joints": np.array(config.start_pose), "image": shaded}
    info = {"camera": "head", "cube_centroid": {"head": (40.0, 40.0)}, "step": 0}
    controller.decide(observation, info)
    np.testing.assert_allclose(source.estimate, source.prior)  # a head sighting is not the hand's
    assert source.sightings == 0
    hand_info = {"camera": "hand", "cube_centroid": {"hand": (40.0, 40.0)}, "step": 1}
    controller.decide(observation, hand_info)
    assert source.sightings == 1 and source.estimate[0] != source.prior[0]  # its own camera's is
    model.close()


def test_diagnosis_is_deterministic(rows):
    config = task_preset("default", **STATIC)
    again = run_diagnosis(config, episodes=4, seed=3, controllers=("oracle", "switching"), progress=False)
    first = [r for r in rows if r["controller"] in ("oracle", "switching")]
    assert again == first


def test_tables_compare_every_pair_and_check_the_targets(rows):
    pairs = comparisons(rows)
    assert len(pairs) == len(CONTROLLERS) * (len(CONTROLLERS) - 1) // 2
    statements = [statement for statement, _, _ in target_checks(rows)]
    assert len(statements) == 7 and statements[0].startswith("oracle success")


def episodes_of(out, controller: str) -> list[dict[str, str]]:
    with (out / "episodes.csv").open() as file:
        return [row for row in csv.DictReader(file) if row["controller"] == controller]


def test_visibility_counts_each_band_by_hand():
    steps = [
        {"distance": 0.05, "head_visible": 1, "hand_visible": 0},
        {"distance": 0.09, "head_visible": 0, "hand_visible": 1},
        {"distance": 0.1, "head_visible": 0, "hand_visible": 0},  # a band's lower edge belongs to it
        {"distance": 0.2, "head_visible": 1, "hand_visible": 1},
        {"distance": 0.5, "head_visible": 1, "hand_visible": 0},
    ]
    rows = {row["band"]: row for row in visibility(steps)}
    assert rows["0-0.1 m"] == {"band": "0-0.1 m", "steps": 2, "head": 0.5, "hand": 0.5, "either": 1.0, "neither": 0.0}
    assert (
        rows["0.1-0.3 m"]["steps"] == 2 and rows["0.1-0.3 m"]["neither"] == 0.5 and rows["0.1-0.3 m"]["either"] == 0.5
    )
    assert rows[">= 0.3 m"] == {"band": ">= 0.3 m", "steps": 1, "head": 1.0, "hand": 0.0, "either": 1.0, "neither": 0.0}


def test_cli_writes_table_csv_and_figure(tmp_path, capsys):
    out = tmp_path / "diag"
    code = main(
        [
            "diagnose",
            "--episodes", "2",
            "--controllers", "oracle,blind",
            "--out", str(out),
            "--no-progress",
            "--preset", "v0",
            "--env.max_cycles", "5",
            "--env.sim.control", "kinematic",
        ]
    )  # fmt: skip
    assert code == 0
    assert {p.name for p in out.iterdir()} == {
        "episodes.csv",
        "sensor_value.csv",
        "sensor_value.md",
        "sensor_value.png",
        "visibility.csv",
    }
    with (out / "visibility.csv").open() as file:
        bands = list(csv.DictReader(file))
    assert [row["band"] for row in bands] == ["0-0.1 m", "0.1-0.3 m", ">= 0.3 m"]
    assert sum(int(row["steps"]) for row in bands) == sum(float(row["steps"]) for row in episodes_of(out, "oracle"))
    assert "Where each camera sees the cube" in (out / "sensor_value.md").read_text()
    with (out / "episodes.csv").open() as file:
        episodes = list(csv.DictReader(file))
    assert [row["controller"] for row in episodes] == ["oracle", "oracle", "blind", "blind"]
    assert all(float(row["steps"]) <= 5 for row in episodes)
    assert "oracle - blind" in (out / "sensor_value.md").read_text()
    assert "oracle (true cube position)" in capsys.readouterr().out


def test_bad_requests_are_refused():
    config = SawyerSwitchConfig()
    with pytest.raises(ValueError, match="at least 2 episodes"):
        run_diagnosis(config, episodes=1, progress=False)
    with pytest.raises(ValueError, match="unknown controller"):
        run_diagnosis(config, episodes=2, controllers=("psychic",), progress=False)
    with pytest.raises(ValueError, match="obs_layout"):
        run_diagnosis(dataclasses.replace(config, obs_layout="flat"), episodes=2, progress=False)
    with pytest.raises(ValueError, match="info_format"):
        run_diagnosis(dataclasses.replace(config, info_format="numeric"), episodes=2, progress=False)
    with pytest.raises(ValueError, match="controller needs cameras"):
        run_diagnosis(dataclasses.replace(config, cameras="head"), episodes=2, progress=False)


def synthetic_rows(success: dict[str, list[float]], distance: dict[str, float]) -> list[dict[str, float | str]]:
    rng = np.random.default_rng(0)
    return [
        {
            "controller": name,
            "episode": index,
            "success": value,
            "reward": 0.3,
            "tracking_error": 0.01,
            "final_distance": distance[name] + rng.normal(0, 0.005),
        }
        for name, values in success.items()
        for index, value in enumerate(values)
    ]


def test_targets_want_each_camera_short_and_switching_ahead_by_the_margin():
    n = 100
    met = synthetic_rows(
        {
            "oracle": [1.0] * n,
            "head": [1.0] * 80 + [0.0] * 20,
            "hand": [1.0] * 40 + [0.0] * 60,
            "switching": [1.0] * 98 + [0.0] * 2,
        },
        {"oracle": 0.04, "head": 0.05, "hand": 0.15, "switching": 0.041},
    )
    assert all(ok for _, ok, _ in target_checks(met))
    # switching ahead of head by 0.06 only (significant, but short of the 0.1 margin): not met
    short = synthetic_rows(
        {
            "oracle": [1.0] * n,
            "head": [1.0] * 80 + [0.0] * 20,
            "hand": [1.0] * 40 + [0.0] * 60,
            "switching": [1.0] * 86 + [0.0] * 14,
        },
        {"oracle": 0.04, "head": 0.05, "hand": 0.15, "switching": 0.045},
    )
    verdicts = {statement.split(" by ")[0]: ok for statement, ok, _ in target_checks(short)}
    assert verdicts["switching beats head-perception"] is False
    assert verdicts["switching beats hand-perception"] is True
    # a camera within 0.1 of the oracle fails its own bar
    close = synthetic_rows(
        {"oracle": [1.0] * n, "head": [1.0] * 95 + [0.0] * 5, "switching": [1.0] * n},
        {"oracle": 0.04, "head": 0.045, "switching": 0.04},
    )
    checks = {statement: ok for statement, ok, _ in target_checks(close)}
    assert checks["head-perception success at least 0.1 below the oracle's"] is False
