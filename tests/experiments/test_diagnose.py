"""``marl-switch diagnose``: reference controllers over the same episodes, their table and figure."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

from marl_switch.cli import main
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import task_preset
from marl_switch.experiments.controllers import CONTROLLERS, CameraEstimate, make_controller
from marl_switch.experiments.diagnose import comparisons, intervals, run_diagnosis, target_checks
from marl_switch.experiments.reaching import ArmModel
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
    config = task_preset("default", **STATIC)
    model = ArmModel(config)
    controller = make_controller("hand", config, model)
    source = controller.source
    assert isinstance(source, CameraEstimate)
    observation = {"joints": np.array(config.start_pose)}
    info = {"camera": "head", "cube_centroid": {"head": (40.0, 40.0)}, "step": 0}
    controller.act(observation, info, 0.0)
    np.testing.assert_allclose(source.estimate, source.prior)  # a head sighting is not the hand's
    assert source.sightings == 0
    hand_info = {"camera": "hand", "cube_centroid": {"hand": (40.0, 40.0)}, "step": 1}
    controller.act(observation, hand_info, 0.0)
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
    }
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
        run_diagnosis(config, episodes=2, controllers=("psychic",), progress=False)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="obs_layout"):
        run_diagnosis(dataclasses.replace(config, obs_layout="flat"), episodes=2, progress=False)
    with pytest.raises(ValueError, match="info_format"):
        run_diagnosis(dataclasses.replace(config, info_format="numeric"), episodes=2, progress=False)
    with pytest.raises(ValueError, match="controller needs cameras"):
        run_diagnosis(dataclasses.replace(config, cameras="head"), episodes=2, progress=False)
