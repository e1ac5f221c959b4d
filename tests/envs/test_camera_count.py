"""The env with three cameras: spaces, the K-camera switcher action sets, observations against
each camera's own image, infos over every camera, determinism and saved state."""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

from marl_switch.envs import actions as act
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig, NamedCameraFaults, fault_schedule
from marl_switch.envs.infos import numeric_info
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.camera_set import FixedCamera
from marl_switch.sim.world import SimConfig
from tests.conftest import random_actions
from tests.envs.camera_sets import FRONT, THREE_CAMERAS

NAMES = ("head", "hand", "front")


def three(make_env: Callable[..., SawyerSwitchEnv], **overrides: Any) -> SawyerSwitchEnv:
    return make_env(sim=THREE_CAMERAS, **{"switcher_actions": "cycle", **overrides})


@pytest.mark.parametrize("switcher_actions", ["cycle", "direct"])
def test_three_cameras_give_every_agent_discrete_3_and_a_camera_index_over_three(make_env, switcher_actions):
    env = three(make_env, switcher_actions=switcher_actions)
    assert env.possible_agents[-1] == act.SWITCHER
    assert {env.action_space(agent).n for agent in env.possible_agents} == {3}
    space = env.observation_space("joint_0")
    assert isinstance(space, spaces.Dict) and space["camera"] == spaces.Discrete(3)
    assert env.state_space.high[-1] == 2.0
    observations, infos = env.reset(seed=0)
    assert observations["joint_0"]["camera"] == 0 and infos["joint_0"]["camera"] == "head"


def test_cycle_walks_round_the_cameras_and_direct_jumps(make_env):
    for switcher_actions, moves, expected in (
        (
            "cycle",
            [act.SWITCH_NEXT, act.SWITCH_NEXT, act.SWITCH_NEXT, act.SWITCH_PREVIOUS, act.SWITCH_KEEP],
            [1, 2, 0, 2, 2],
        ),
        ("direct", [2, 2, 0, 1, 1], [2, 2, 0, 1, 1]),
    ):
        env = three(make_env, switcher_actions=switcher_actions)
        env.reset(seed=1)
        seen = []
        for move in moves:
            observations, _, _, _, infos = env.step({**dict.fromkeys(act.JOINT_AGENTS, act.KEEP), act.SWITCHER: move})
            seen.append(int(observations["joint_0"]["camera"]))
            assert infos["joint_0"]["camera"] == NAMES[seen[-1]]
        assert seen == expected, switcher_actions


@pytest.mark.parametrize("cameras", [2, 3, 4, 5])
@pytest.mark.parametrize("switcher_actions", ["cycle", "direct"])
def test_every_camera_is_reached_from_every_other(cameras, switcher_actions):
    for start in range(cameras):
        for wanted in range(cameras):
            camera, steps = start, 0
            while camera != wanted:
                action = act.switcher_action_for(camera, wanted, switcher_actions, cameras)
                camera = act.next_camera(camera, action, switcher_actions, cameras)
                steps += 1
                assert steps <= cameras // 2, "cycle goes the shorter way round; direct in one step"
            noop = act.noop_action(act.SWITCHER, switcher_actions, camera)
            assert act.next_camera(camera, noop, switcher_actions, cameras) == camera


def test_both_stacks_each_cameras_own_image_in_camera_order(make_env):
    both = three(make_env, cameras="both")
    observations, infos = both.reset(seed=4)
    image = observations["joint_0"]["image"]
    assert image.shape == (80, 80, 3)
    assert "camera" not in observations["joint_0"] and infos["joint_0"]["camera"] == "both"
    for index, name in enumerate(NAMES):
        alone = three(make_env, cameras=name)
        single, _ = alone.reset(seed=4)
        assert single["joint_0"]["camera"] == index
        np.testing.assert_array_equal(image[..., index], single["joint_0"]["image"][..., 0], err_msg=name)


def test_the_fixed_camera_alone_has_no_switcher_and_always_observes_it(make_env):
    env = three(make_env, cameras="front", switcher_actions="ternary")  # no switcher: its action set does not apply
    assert act.SWITCHER not in env.possible_agents
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    while env.agents:
        observations, _, _, _, infos = env.step(random_actions(env, rng))
        if env.agents:
            assert observations["joint_0"]["camera"] == 2 and infos["joint_0"]["camera"] == "front"
            assert infos["joint_0"]["cube_rendered"] == {"head": False, "hand": False, "front": True}


def test_infos_hold_every_camera_rich_and_numeric(make_env):
    faults = FaultConfig(head=CameraFaults(kind="blackout", mean_steps_between=2, mean_outage=2))
    rich = three(make_env, faults=faults, render_all_cameras=True)
    numeric = three(make_env, faults=faults, render_all_cameras=True, info_format="numeric")
    rich.reset(seed=3, options={"camera": "front"})
    numeric.reset(seed=3, options={"camera": "front"})
    rng = np.random.default_rng(5)
    for _ in range(6):
        actions = random_actions(rich, rng)
        _, _, _, _, rich_infos = rich.step(actions)
        _, _, _, _, numeric_infos = numeric.step(actions)
        info = rich_infos["joint_0"]
        for key in ("cube_visible", "cube_rendered", "cube_pixels", "cube_centroid", "camera_fault"):
            assert tuple(info[key]) == NAMES, key
        assert info["cube_rendered"] == dict.fromkeys(NAMES, True) | {"head": info["camera_fault"]["head"] == "none"}
        flat = numeric_infos["joint_0"]
        assert list(flat) == list(numeric_info(info, NAMES))
        assert flat["camera"] == NAMES.index(info["camera"])
        assert [flat[f"cube_visible_{name}"] for name in NAMES] == [info["cube_visible"][name] for name in NAMES]
        assert flat["camera_fault_head"] == (0 if info["camera_fault"]["head"] == "none" else 1)
        assert flat["camera_fault_front"] == 0  # only the head camera has faults


def episode_record(env, seed: int, actions_seed: int) -> list[bytes]:
    observations, infos = env.reset(seed=seed)
    record = [observations["joint_0"]["image"].tobytes(), repr(infos["joint_0"]).encode()]
    rng = np.random.default_rng(actions_seed)
    while env.agents:
        observations, rewards, _, _, infos = env.step(random_actions(env, rng))
        record += [observations["joint_0"]["image"].tobytes(), repr(rewards).encode(), repr(infos["joint_0"]).encode()]
    return record


def test_same_seed_and_actions_give_the_same_whole_episode(make_env):
    first, second = three(make_env, max_cycles=20), three(make_env, max_cycles=20)
    assert episode_record(first, 11, 0) == episode_record(second, 11, 0)
    assert episode_record(first, 11, 0) != episode_record(first, 12, 0)


def test_saved_state_and_pickle_carry_on_mid_episode(make_env):
    env = three(make_env, switcher_actions="direct", max_cycles=12)
    env.reset(seed=6)
    rng = np.random.default_rng(1)
    for _ in range(4):
        env.step(random_actions(env, rng))
    state = env.save_state()
    copy = pickle.loads(pickle.dumps(env))
    plan = [random_actions(env, np.random.default_rng(k)) for k in range(8)]

    def rest(target: SawyerSwitchEnv) -> list[tuple[bytes, str, str]]:
        out = []
        for actions in plan:
            if not target.agents:
                break
            observations, rewards, _, _, infos = target.step(actions)
            out.append((observations["joint_0"]["image"].tobytes(), repr(rewards), repr(infos["joint_0"])))
        return out

    original = rest(env)
    env.restore_state(state)
    assert rest(env) == original
    assert rest(copy) == original
    copy.close()


@pytest.mark.parametrize("switcher_actions", ["ternary", "binary"])
def test_the_two_camera_switchers_are_refused_over_three_cameras_when_the_env_is_built(switcher_actions):
    config = SawyerSwitchConfig(sim=THREE_CAMERAS, switcher_actions=switcher_actions)
    with pytest.raises(ValueError, match=rf"switcher_actions='{switcher_actions}' is defined for two cameras"):
        sawyer_switch_v0.parallel_env(config)
    sawyer_switch_v0.parallel_env(config.replace(cameras="front")).close()  # no switcher: no action set to refuse


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"cameras": "side"}, r"cameras must be one of \['switch', 'both', 'head', 'hand', 'front'\]"),
        (
            {"initial_camera": "side"},
            r"initial_camera must be one of the cameras \('head', 'hand', 'front'\), got 'side'",
        ),
    ],
)
def test_bad_three_camera_configs_are_refused_by_name(overrides, message):
    with pytest.raises(ValueError, match=message):
        SawyerSwitchConfig(sim=THREE_CAMERAS, **{"switcher_actions": "cycle", **overrides})


def test_faults_and_setups_must_name_a_camera_the_world_has():
    no_hand = SimConfig(cameras=(THREE_CAMERAS.cameras[0], FRONT))
    with pytest.raises(ValueError, match=r"faults.hand gives the camera 'hand' faults, but sim.cameras has no"):
        SawyerSwitchConfig(sim=no_hand, faults=FaultConfig(hand=CameraFaults(kind="blackout")))
    with pytest.raises(ValueError, match=r"'switch' needs two cameras or more"):
        SawyerSwitchConfig(sim=SimConfig(cameras=(FRONT,)), initial_camera="front")
    alone = SawyerSwitchConfig(sim=SimConfig(cameras=(FRONT,)), cameras="front", initial_camera="front")
    assert alone.camera_names == ("front",)


def test_reset_option_camera_takes_any_camera_by_name(make_env):
    env = three(make_env)
    observations, infos = env.reset(seed=0, options={"camera": "front"})
    assert observations["joint_0"]["camera"] == 2 and infos["joint_0"]["camera"] == "front"
    with pytest.raises(ValueError, match=r"reset option camera must be one of \('head', 'hand', 'front'\); got 'side'"):
        env.reset(seed=0, options={"camera": "side"})


def test_render_shows_every_camera_in_order_and_frames_the_observed_one(make_env):
    env = three(make_env, switcher_actions="direct", render_mode="rgb_array")
    env.reset(seed=0, options={"camera": "front"})
    frame = env.render()
    assert frame is not None
    height = frame.shape[0]
    tile = height // 3
    column = frame[:, -tile:]
    borders = [tuple(column[k * tile + 1, 1]) for k in range(3)]  # a pixel of each tile's border
    assert borders[2] == (40, 200, 60) and borders[0] == borders[1] == (90, 90, 90)
    # a fixed camera that looks elsewhere is its own picture: the front tile differs from the head tile
    assert not np.array_equal(column[5 : tile - 5], column[2 * tile + 5 : 3 * tile - 5])


def test_a_two_camera_world_of_head_and_a_fixed_camera_keeps_the_ternary_switcher(make_env):
    top = FixedCamera(name="top", eye=(0.75, 0.0, 0.8), target=(0.75, 0.0, -0.155), up=(1.0, 0.0, 0.0))
    env = make_env(sim=SimConfig(cameras=(THREE_CAMERAS.cameras[0], top)))
    assert env.action_space(act.SWITCHER).n == 3
    env.reset(seed=0)
    observations, _, _, _, infos = env.step(
        {**dict.fromkeys(act.JOINT_AGENTS, act.KEEP), act.SWITCHER: act.SWITCH_TO_HAND}
    )
    assert infos["joint_0"]["camera"] == "top" and observations["joint_0"]["camera"] == 1


def test_a_fixed_camera_fails_as_its_named_faults_say(make_env):
    """Faults by name reach any camera: the front camera blacks out on the steps the fault
    schedule (computed without an env) says, and only it."""
    faults = FaultConfig(
        by_name=(NamedCameraFaults(camera="front", kind="blackout", mean_steps_between=3, mean_outage=3),)
    )
    env = three(make_env, faults=faults, cameras="front", max_cycles=30)
    observations, infos = env.reset(seed=8)
    schedule = fault_schedule(faults, 8, 30, NAMES)
    assert schedule["head"] == schedule["hand"] == ["none"] * 31
    assert "blackout" in schedule["front"] and "none" in schedule["front"]
    rng = np.random.default_rng(0)
    for step in range(31):
        fault = infos["joint_0"]["camera_fault"]
        assert fault == {"head": "none", "hand": "none", "front": schedule["front"][step]}
        dark = not observations["joint_0"]["image"].any()
        assert dark == (schedule["front"][step] == "blackout"), step
        if not env.agents:
            break
        observations, _, _, _, infos = env.step(random_actions(env, rng))


def test_named_faults_are_refused_for_a_camera_the_world_lacks_or_twice():
    front = NamedCameraFaults(camera="front", kind="blackout")
    refused = r"faults.by_name names the camera\(s\) \['front'\], which sim.cameras does not have"
    with pytest.raises(ValueError, match=refused):
        SawyerSwitchConfig(faults=FaultConfig(by_name=(front,)))
    with pytest.raises(ValueError, match=r"by_name names each camera once; \['front'\] appear more than once"):
        FaultConfig(by_name=(front, front))
    with pytest.raises(ValueError, match=r"by_name names \['hand'\], which have fields of their own"):
        FaultConfig(by_name=(NamedCameraFaults(camera="hand", kind="blackout"),))
