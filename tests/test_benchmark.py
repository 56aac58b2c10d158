"""Scenarios and ``lim2n/Benchmark-v0``: every file loads, every test resets and runs."""

from dataclasses import replace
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
    assert builtin_scenarios() == ["crowd", "pedestrian", "pedestrian_polite", "static"]
    # configs/scenarios is the same folder the package ships.
    assert (ROOT / "configs" / "scenarios" / "static.yaml").is_file()
    assert (ROOT / "configs" / "maps" / "apartment.yaml").is_file()


@pytest.mark.parametrize("scenario", ["static", "pedestrian", "crowd"])
def test_every_scenario_loads_and_every_test_resets(scenario: str) -> None:
    sc = Scenario.load(scenario)
    assert [t.id for t in sc.tests] == TEST_IDS
    assert len(sc.pedestrians) == (0 if scenario == "static" else 3)
    assert sc.count == {"static": 0, "pedestrian": 3, "crowd": 8}[scenario]
    for t in sc.tests:
        env = gym.make("lim2n/Benchmark-v0", scenario=scenario, test=t.id)
        obs, info = env.reset(seed=0)
        u = env.unwrapped
        assert env.observation_space.contains(obs)
        assert u.mission == t.expected
        assert u.hazards == t.hazards and u.checkpoints == t.checkpoints
        assert len(u.crowd) == len(t.pedestrians) + max(sc.count, len(sc.pedestrians))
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
    spread = env.unwrapped.test.start_spread
    assert spread == 0.4
    assert np.hypot(a[0] - 0.9, a[1] - 4.2) <= spread + 1e-9
    assert abs(np.remainder(a[2] - 0.0 + np.pi, 2 * np.pi) - np.pi) <= 0.4 + 1e-9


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
    with pytest.raises(ConfigError, match="built-in: crowd, pedestrian, pedestrian_polite, static"):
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


# -- Benchmark v2: varied episodes, walkers, maps --------------------------------------------
def test_walkers_vary_with_the_seed_and_every_method_meets_the_same() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="pedestrian", test=1)
    u = env.unwrapped
    env.reset(seed=3)
    first = (u.robot.pose, u.crowd.positions.copy(), u.crowd.speeds.copy())
    # Told something else (rl_without_ci is told no constraints): the same episode.
    env.reset(seed=3, options={"constraints": []})
    assert u.robot.pose == first[0]
    np.testing.assert_array_equal(u.crowd.positions, first[1])
    np.testing.assert_array_equal(u.crowd.speeds, first[2])
    env.reset(seed=4)
    assert not np.array_equal(u.crowd.positions, first[1])
    written = {p["id"]: p["position"] for p in Scenario.load("pedestrian").pedestrians}
    policies = set()
    for seed in range(6):
        env.reset(seed=seed)
        for pid, w in written.items():
            slot = u.crowd.index_of(pid)
            assert np.abs(u.crowd.positions[slot] - np.asarray(w)).max() <= 0.3 + 1e-9
        policies.add(u.crowd.n_sfm)
    assert len(policies) > 1  # the walkers' policies are drawn per seed
    fixed = gym.make("lim2n/Benchmark-v0", scenario="pedestrian", test=1)
    fixed.unwrapped.scenario = replace(fixed.unwrapped.scenario, vary=False)
    fixed.reset(seed=1)
    c = fixed.unwrapped.crowd
    for pid, w in written.items():
        np.testing.assert_allclose(c.positions[c.index_of(pid)], w)


def test_crowd_brings_random_walkers_up_to_the_head_count() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="crowd", test=2)
    env.reset(seed=0)
    u = env.unwrapped
    assert len(u.crowd) == 8
    assert u.config.pedestrians.orca_robot_margin == 0.0  # plain RVO2 walkers
    more = gym.make(
        "lim2n/Benchmark-v0", scenario="pedestrian", test=2, settings=["pedestrians.count=6"]
    )
    more.reset(seed=0)
    assert len(more.unwrapped.crowd) == 6
    # Static has no walkers: the head count does not apply; the follow VIP still walks.
    none = gym.make(
        "lim2n/Benchmark-v0", scenario="static", test="follow", settings=["pedestrians.count=6"]
    )
    none.reset(seed=0)
    assert len(none.unwrapped.crowd) == 1
    polite = gym.make("lim2n/Benchmark-v0", scenario="pedestrian_polite", test=1)
    assert polite.unwrapped.config.pedestrians.orca_robot_margin == 0.3
    with pytest.raises(ConfigError, match="takes a whole number"):
        gym.make("lim2n/Benchmark-v0", scenario="crowd", settings=["pedestrians.count=lots"])


def test_held_out_maps_have_their_own_tests() -> None:
    from lim2n.envs.scenarios import maps_with_tests

    maps = maps_with_tests()
    assert maps[0] == "apartment" and {"doorway_flat", "l_flat", "studio"} <= set(maps)
    seen = set()
    for name in maps:
        sc = Scenario.load("pedestrian", map=name)
        assert sc.map == name and [t.id for t in sc.tests] == TEST_IDS
        assert len(sc.pedestrians) == 3
        seen.add(tuple(t.instruction for t in sc.tests))
        env = gym.make("lim2n/Benchmark-v0", scenario="crowd", test="guide", map=name)
        env.reset(seed=0)
        assert env.unwrapped.world.map.name == name and len(env.unwrapped.crowd) == 9
    assert len(seen) == len(maps)  # instructions written for each map
    with pytest.raises(ConfigError, match="has no benchmark tests"):
        Scenario.load("static", map="nowhere")


def test_shortest_path_is_a_fair_reference_for_spl() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test=1)
    env.reset(seed=0)
    u = env.unwrapped
    straight = float(np.hypot(*(u.goal - u.robot.position)))
    length = u.shortest_path_length()
    assert length is not None
    # No shorter than the straight line less the goal tolerance, and not much longer here
    # (the fridge is round the kitchen counter).
    assert straight - u.config.goal_tolerance - 1e-6 <= length <= 1.5 * straight
    follow = gym.make("lim2n/Benchmark-v0", scenario="static", test="follow")
    follow.reset(seed=0)
    assert follow.unwrapped.shortest_path_length() is None


def test_bad_test_sets_and_scenarios_are_clear(tmp_path: Path) -> None:
    one = "{id: 1, start: [1, 1, 0], expected: {task: goto, goal: {xy: [2, 2]}}"
    cases = [
        (f"walkers: [{{id: 3}}]\ntests: [{one}}}]\n", r"walkers\[0\]: expected a person"),
        (f"tests: [{one}, start_region: [[0, 0], [1, 1]]}}]\n", "start_region: expected a polygon"),
        (f"tests: [{one}, start_spread: wide}}]\n", "start_spread: expected a number"),
        ("map: apartment\n", "expected a list of tests"),
    ]
    for body, match in cases:
        (tmp_path / "tests.yaml").write_text(body)
        (tmp_path / "s.yaml").write_text("name: s\n")
        with pytest.raises(ConfigError, match=match):
            Scenario.load(tmp_path / "s.yaml")
    (tmp_path / "tests.yaml").write_text(f"tests: [{one}}}]\n")
    for line, match in (
        ("walkers: some", "walkers: expected none or scripted"),
        ("env: [lidar.num_beams=90, 3]", "env: expected a list of KEY=VALUE"),
        ("vary: sometimes", "vary: expected true or false"),
    ):
        (tmp_path / "s.yaml").write_text(f"name: s\n{line}\n")
        with pytest.raises(ConfigError, match=match):
            Scenario.load(tmp_path / "s.yaml")
