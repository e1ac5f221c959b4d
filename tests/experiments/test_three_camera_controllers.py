"""The reference controllers over three cameras: one perception controller per camera, the
switching rule over all K, and diagnose's tables per camera. The two-camera rule is checked
against a transcription of the rule as it was written for head and hand alone."""

from __future__ import annotations

import dataclasses
import itertools
from types import SimpleNamespace

import pytest

from marl_switch.cli import main
from marl_switch.control.controllers import controllers_for, switch_on_loss
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.diagnose import run_diagnosis, target_checks, visibility, write_report
from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera
from marl_switch.sim.cube_motion import CubeMotionConfig
from tests.envs.camera_sets import THREE_CAMERAS
from tests.test_cli import THREE_CAMERAS_FLAG


class StubEstimate:
    """What the rule reads of a camera estimate: the last step's outcome, which cameras hold the
    estimate in view, and which were found faulty lately."""

    def __init__(self, *, saw: bool, faulty: bool, in_view: set[str], recently_faulty: set[str]) -> None:
        self.saw_last_step, self.faulty_last_step = saw, faulty
        self.estimate = None
        self.model = SimpleNamespace(in_view=lambda joints, camera, point: camera in in_view)
        self._recent = recently_faulty

    def recently_faulty(self, camera: str, step: int) -> bool:
        return camera in self._recent


def two_camera_rule(estimate: StubEstimate, current: str) -> int | None:
    """The switching rule as written for (head, hand) before K cameras, index 0 head, 1 hand."""
    head, hand = 0, 1
    index = {"head": head, "hand": hand}[current]
    other = hand if index == head else head
    if estimate.faulty_last_step:
        return other
    if estimate.saw_last_step:
        return None
    names = ("head", "hand")
    wanted = other if estimate.model.in_view(None, names[other], None) else head
    if wanted != index and estimate.recently_faulty(names[wanted], 0):
        return None
    return wanted


CAMERA_SUBSETS = [set(s) for r in range(3) for s in itertools.combinations(("head", "hand"), r)]


@pytest.mark.parametrize(
    ("current", "saw", "faulty", "in_view", "recent"),
    [
        (current, saw, faulty, in_view, recent)
        for current in ("head", "hand")
        for saw, faulty in ((True, False), (False, True), (False, False))
        for in_view in CAMERA_SUBSETS
        for recent in CAMERA_SUBSETS
    ],
)
def test_with_two_cameras_the_rule_is_the_one_written_for_head_and_hand(current, saw, faulty, in_view, recent):
    estimate = StubEstimate(saw=saw, faulty=faulty, in_view=in_view, recently_faulty=recent)
    rule = switch_on_loss(estimate, ("head", "hand"))  # type: ignore[arg-type]
    assert rule(None, {"camera": current, "step": 9}) == two_camera_rule(estimate, current)  # type: ignore[arg-type]


CAMERAS = ("head", "hand", "front")


@pytest.mark.parametrize(
    ("current", "saw", "faulty", "in_view", "recent", "expected"),
    [
        ("front", True, False, set(), set(), None),  # it sees the cube: keep it
        ("head", False, False, {"front"}, set(), 2),  # lost: the next camera holding the estimate, skipping hand
        ("head", False, False, {"hand", "front"}, set(), 1),  # the nearest next one first
        ("front", False, False, {"hand"}, set(), 1),  # wrapping round past head
        ("hand", False, False, {"head", "front"}, {"front"}, 0),  # front found faulty lately: the next in view
        ("hand", False, False, {"front"}, {"front"}, None),  # the only camera in view is faulty: keep
        ("front", False, False, set(), set(), 0),  # none holds it: back to the first camera
        ("front", False, False, set(), {"head"}, None),  # ... unless the first camera was faulty lately
        ("head", False, False, set(), set(), 0),  # already there: stay
        ("head", False, True, set(), {"hand"}, 2),  # a faulty image: the next camera not found faulty lately
        ("head", False, True, set(), {"hand", "front"}, 1),  # all found faulty: simply the next
    ],
)
def test_over_three_cameras_the_rule_looks_through_the_next_camera_in_view(
    current, saw, faulty, in_view, recent, expected
):
    estimate = StubEstimate(saw=saw, faulty=faulty, in_view=in_view, recently_faulty=recent)
    rule = switch_on_loss(estimate, CAMERAS)  # type: ignore[arg-type]
    assert rule(None, {"camera": current, "step": 9}) == expected  # type: ignore[arg-type]


SHORT = SawyerSwitchConfig(max_cycles=12, image_size=(48, 48), cube=CubeMotionConfig(model="static"))


@pytest.fixture(scope="module")
def three_camera_rows():
    config = SHORT.replace(sim=THREE_CAMERAS, switcher_actions="cycle")
    logs: dict[str, list] = {"oracle": []}
    return config, run_diagnosis(config, episodes=3, seed=0, progress=False, step_logs=logs), logs["oracle"]


def test_diagnose_runs_a_perception_controller_per_camera(three_camera_rows):
    config, rows, _ = three_camera_rows
    assert controllers_for(config) == ("oracle", "blind", "head", "hand", "front", "switching")
    assert [row["controller"] for row in rows[::3]] == list(controllers_for(config))
    for row in rows:
        assert {"hand_fraction", "front_fraction"} <= set(row)
        if row["controller"] == "front":  # every observation a step led to came through the front camera
            assert row["front_fraction"] == 1.0 and row["hand_fraction"] == 0.0
        if row["controller"] == "head":
            assert row["front_fraction"] == 0.0 and row["hand_fraction"] == 0.0
        assert 0.0 <= row["hand_fraction"] + row["front_fraction"] <= 1.0


def test_diagnose_tables_name_every_camera(three_camera_rows, tmp_path):
    config, rows, oracle_steps = three_camera_rows
    seen = visibility(oracle_steps)
    assert {"head", "hand", "front", "either", "neither"} <= set(seen[0])
    for band in seen:  # "either" is any of the three; each camera's share is at most that
        if band["steps"]:
            assert max(band["head"], band["hand"], band["front"]) <= band["either"] + 1e-12
            assert band["either"] + band["neither"] == pytest.approx(1.0)
    report = write_report(rows, tmp_path, None, seen, config=config)
    assert "| front-perception |" in report.table
    assert "| controller | wrist camera | front camera | cube shown | faulty camera |" in report.table
    assert "front sees it" in report.table
    header = (tmp_path / "episodes.csv").read_text().splitlines()[0]
    assert header.endswith("seen_fraction,hand_fraction,front_fraction,faulty_fraction")
    assert (tmp_path / "visibility.csv").read_text().splitlines()[0] == "band,steps,head,hand,front,either,neither"
    statements = [statement for statement, _, _ in target_checks(rows)]
    assert "switching beats front-perception by at least 0.1 in success (p < 0.01), with a smaller final distance" in (
        statements
    )


def test_a_camera_named_like_a_controller_is_refused():
    oracle = FixedCamera(name="oracle", eye=(1.65, 0.0, 0.35), target=(0.7, 0.0, -0.15))
    config = SawyerSwitchConfig(
        sim=dataclasses.replace(THREE_CAMERAS, cameras=(HeadCamera(), WristCamera(), oracle)), switcher_actions="cycle"
    )
    with pytest.raises(ValueError, match=r"camera\(s\) \['oracle'\] share their name with a reference controller"):
        controllers_for(config)


def test_diagnose_on_three_cameras_from_the_command_line(tmp_path, capsys):
    args = ["diagnose", "--episodes", "2", "--out", str(tmp_path), "--no-progress", "--env.switcher-actions", "cycle"]
    args += ["--env.max-cycles", "6", "--env.image-size", "32,32", "--controllers", "front,switching"]
    assert main([*args, "--env.sim.cameras", THREE_CAMERAS_FLAG]) == 0
    assert "| front-perception |" in (tmp_path / "sensor_value.md").read_text()
