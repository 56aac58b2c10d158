"""Scenarios and ``lim2n/Benchmark-v0``: every file loads, every test resets and runs."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lim2n  # noqa: F401
from lim2n.config import ConfigError
from lim2n.envs.scenarios import Scenario, builtin_scenarios

ROOT = Path(__file__).parent.parent
TEST_IDS = ["1", "2", "3", "4", "5", "6", "follow", "guide"]


def test_builtin_scenarios_and_configs_dir() -> None:
    assert builtin_scenarios() == ["pedestrian", "static"]
    # configs/scenarios is the same folder the package ships.
    assert (ROOT / "configs" / "scenarios" / "static.yaml").is_file()
    assert (ROOT / "configs" / "maps" / "apartment.yaml").is_file()


@pytest.mark.parametrize("scenario", ["static", "pedestrian"])
def test_every_scenario_loads_and_every_test_resets(scenario: str) -> None:
    sc = Scenario.load(scenario)
    assert [t.id for t in sc.tests] == TEST_IDS
    assert len(sc.pedestrians) == (3 if scenario == "pedestrian" else 0)
    for t in sc.tests:
        env = gym.make("lim2n/Benchmark-v0", scenario=scenario, test=t.id)
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        assert env.observation_space.contains(obs)
        assert u.mission == t.expected
        assert u.hazards == t.hazards and u.checkpoints == t.checkpoints
        assert len(u.crowd) == len(t.pedestrians) + len(sc.pedestrians)
        assert info["clearance"] > 0 and info["pedestrian_distance"] > 0
        for _ in range(5):
            obs, _, terminated, _, info = env.step(np.array([-1.0, 0.0]))
            assert not terminated


def test_six_tests_rise_in_what_they_demand() -> None:
    sc = Scenario.load("static")
    kinds = {t.id: {c.kind for c in t.hazards} for t in sc.tests}
    assert kinds["1"] == set() and not sc.test(1).checkpoints
    assert kinds["2"] == {"potential_obstacle"}
    assert kinds["3"] == {"safety_zone"}
    assert sc.test(4).checkpoints and kinds["4"] == set()
    assert kinds["5"] == {"potential_obstacle", "safety_zone"} and sc.test(5).checkpoints
    assert sc.test(6).sketch["strokes"] and sc.test(6).obstacles
    assert sc.test("follow").expected.task == "follow"
    assert sc.test("guide").expected.task == "guide"


def test_benchmark_env_passes_check_env() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="pedestrian", test=5)
    check_env(env.unwrapped)


def test_episodes_jitter_the_start_with_the_seed() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test=2)
    env.reset(seed=1)
    a = env.unwrapped.robot.pose
    env.reset(seed=1)
    assert env.unwrapped.robot.pose == a
    env.reset(seed=2)
    b = env.unwrapped.robot.pose
    assert a != b
    assert np.hypot(a[0] - 0.9, a[1] - 4.2) <= 0.1 * np.sqrt(2) + 1e-9


def test_told_constraints_can_be_replaced_truth_stays() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test=2)
    _, _ = env.reset(seed=0, options={"constraints": []})
    u = env.unwrapped
    assert u.constraints == () and len(u.hazards) == 1
    np.testing.assert_array_equal(u.scan, u.real_scan)  # nothing merged
    _, _ = env.reset(seed=0)
    assert len(u.constraints) == 1
    assert np.any(u.scan < u.real_scan)  # the carpet is a virtual obstacle now
    with pytest.raises(ValueError, match="takes reset options 'mission' and 'constraints'"):
        env.reset(options={"start": [1, 1, 0]})


def test_bad_scenario_and_test_are_clear(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="built-in: pedestrian, static"):
        Scenario.load("nowhere")
    with pytest.raises(ConfigError, match="has no test 9; tests: 1, 2"):
        gym.make("lim2n/Benchmark-v0", scenario="static", test=9)
    (tmp_path / "tests.yaml").write_text(
        "- {id: 1, start: [1, 1, 0], expected: {task: goto, goal: {xy: [2, 2]}}, colour: red}\n"
    )
    (tmp_path / "s.yaml").write_text("name: s\nmap: apartment\n")
    with pytest.raises(ConfigError, match=r"test\[0\]: unknown key 'colour'"):
        Scenario.load(tmp_path / "s.yaml")
    (tmp_path / "tests.yaml").write_text("- {id: 1, start: [1, 1, 0], expected: {task: follow}}\n")
    with pytest.raises(ConfigError, match="follow mission needs the VIP"):
        Scenario.load(tmp_path / "s.yaml")
