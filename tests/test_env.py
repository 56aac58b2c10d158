"""``lim2n/Nav-v0``: the Gymnasium contract, determinism, pickling, tasks and rewards."""

import math
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lim2n  # noqa: F401
from lim2n.config import ConfigError
from lim2n.envs import EnvConfig, NavEnv

INFO_KEYS = {
    "is_success",
    "task_completed",
    "touched_potential_obstacle",
    "entered_safety_zone",
    "missed_waypoint",
    "checkpoints_passed",
    "task",
    "waypoints_passed",
    "vip_distance",
    "in_follow_band",
    "follow_band_fraction",
    "guide_leading",
    "collision",
    "collision_obstacle",
    "collision_pedestrian",
    "pedestrian_distance",
    "personal_space_intrusion",
    "cost",
    "cost_collision",
    "cost_potential_obstacle",
    "cost_safety_zone",
    "distance_to_goal",
    "clearance",
    "pose",
    "path_length",
    "shield",
    "executed_action",
    "pedestrian_contact",
    "reward_terms",
    "steps",
}


def rollout(env: gym.Env[Any, Any], seed: int, steps: int = 200) -> list[Any]:
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out += [obs, reward, terminated, truncated, info["clearance"]]
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return out


def assert_same(a: Any, b: Any) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, dict):
            for k in x:
                np.testing.assert_array_equal(x[k], y[k])
        else:
            np.testing.assert_array_equal(x, y)


def test_check_env_passes() -> None:
    env = gym.make("lim2n/Nav-v0")
    check_env(env.unwrapped, skip_render_check=False)


def test_check_env_flat_and_noisy() -> None:
    cfg = {
        "observation": {"types": {"scan": {"sectors": 90}, "goal": {}}, "flatten": True},
        "lidar": {"noise_std": 0.02, "dropout": 0.01},
    }
    env = gym.make("lim2n/Nav-v0", config=cfg)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (93,)


def test_same_seed_same_rollout_bit_for_bit() -> None:
    cfg = {"lidar": {"noise_std": 0.03, "dropout": 0.02}}
    a = rollout(gym.make("lim2n/Nav-v0", config=cfg), seed=7)
    b = rollout(gym.make("lim2n/Nav-v0", config=cfg), seed=7)
    assert_same(a, b)
    c = rollout(gym.make("lim2n/Nav-v0", config=cfg), seed=8)
    assert not np.array_equal(a[0]["scan"], c[0]["scan"])


def test_pickle_round_trip_continues_identically() -> None:
    env = NavEnv()
    env.reset(seed=3)
    for _ in range(5):
        env.step(np.array([0.5, 0.1]))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        a = env.step(np.array([0.3, -0.2]))
        b = clone.step(np.array([0.3, -0.2]))
        np.testing.assert_array_equal(a[0]["scan"], b[0]["scan"])
        assert a[1] == b[1]


def test_runs_under_spawn_vector_env() -> None:
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("lim2n:lim2n/Nav-v0") for _ in range(2)], context="spawn"
    )
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs["scan"].shape == (2, 360)
        obs, reward, _, _, info = envs.step(envs.action_space.sample())
        assert reward.shape == (2,)
        assert "clearance" in info
    finally:
        envs.close()


def test_info_has_same_keys_every_step() -> None:
    env = NavEnv()
    _, info = env.reset(seed=0)
    assert set(info) == INFO_KEYS
    for _ in range(50):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert set(info) == INFO_KEYS
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        if terminated or truncated:
            break


def test_reaching_the_goal_terminates_with_success_bonus() -> None:
    env = NavEnv({"randomize_obstacles": False})
    env.reset(seed=0, options={"start": [5.0, 4.0, 0.0], "goal": [6.0, 4.0]})
    for _ in range(100):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert terminated and not truncated
    assert info["is_success"] and not info["collision"]
    assert info["reward_terms"]["success"] == env.config.reward.success
    assert info["distance_to_goal"] <= env.config.goal_tolerance


def test_driving_into_a_wall_is_a_collision() -> None:
    env = NavEnv({"randomize_obstacles": False})
    # Facing the box (0.6 m square at 7.2, 3.8) from 1 m to its left.
    env.reset(seed=0, options={"start": [6.2, 3.8, 0.0], "goal": [5.0, 1.5]})
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert info["collision"] and not info["is_success"]
    assert info["cost"] == 1.0
    assert info["reward_terms"]["collision"] == env.config.reward.collision
    assert env.robot.x == pytest.approx(6.9 - env.robot.radius, abs=0.07)


def test_truncates_at_step_limit() -> None:
    env = NavEnv({"max_steps": 10, "randomize_obstacles": False})
    env.reset(seed=0, options={"start": [5.0, 4.0, 0.0], "goal": [2.0, 2.5]})
    for i in range(10):
        _, _, terminated, truncated, _ = env.step(np.array([-1.0, 0.0]))  # stand still
        assert not terminated
        assert truncated == (i == 9)


def test_progress_reward_is_distance_gained() -> None:
    env = NavEnv({"randomize_obstacles": False})
    env.reset(seed=0, options={"start": [3.0, 4.0, 0.0], "goal": [8.0, 4.0]})
    before = env.unwrapped._target_distance()
    _, _, _, _, info = env.step(np.array([1.0, 0.0]))
    gained = before - env._target_distance()
    assert gained > 0
    assert info["reward_terms"]["progress"] == pytest.approx(env.config.reward.progress * gained)


def test_velocity_respects_limits_and_never_reverses() -> None:
    env = NavEnv({"randomize_obstacles": False})
    env.reset(seed=0, options={"start": [5.0, 4.0, 0.0], "goal": [2.0, 2.5]})
    env.step(np.array([1.0, 1.0]))
    cfg = env.config.robot
    assert env.robot.v == pytest.approx(cfg.a_max * env.config.dt)
    assert env.robot.w == pytest.approx(cfg.alpha_max * env.config.dt)
    for _ in range(30):
        env.step(np.array([-1.0, 1.0]))
        assert env.robot.v >= 0.0
        assert abs(env.robot.w) <= cfg.w_max + 1e-12


def test_goal_observation_in_robot_frame() -> None:
    env = NavEnv({"randomize_obstacles": False})
    obs, _ = env.reset(seed=0, options={"start": [3.0, 4.0, math.pi / 2], "goal": [5.0, 4.0]})
    d, s, c = obs["goal"]
    assert d == pytest.approx(2.0 / 12.0)
    # The goal is straight to the right of a robot facing +y.
    assert math.atan2(s, c) == pytest.approx(-math.pi / 2, abs=1e-6)


def test_random_obstacles_change_with_seed_and_keep_start_goal_apart() -> None:
    env = NavEnv()
    layouts = []
    for seed in range(20):
        _, info = env.reset(seed=seed)
        assert len(env.world.layout.random_squares) == 2
        assert env.world.layout.random_segments.shape == (4, 4)
        assert info["clearance"] >= env.config.world.spawn_clearance - 1e-9
        assert info["distance_to_goal"] >= env.config.world.start_goal_min_distance
        assert env.world.is_free(env.goal, env.robot.radius)
        layouts.append(env.world.layout.random_segments.copy())
    assert not np.array_equal(layouts[0], layouts[1])


def _detours(detour_goals: float, seeds: range) -> list[float]:
    """Path length over straight distance from start to goal, per seeded episode."""
    from lim2n.envs.guidance import Guidance

    env = NavEnv({"world": {"detour_goals": detour_goals}, "constraints": {"probability": 0}})
    out = []
    for seed in seeds:
        env.reset(seed=seed)
        field = Guidance.for_world(env.world, (), env.robot.radius)
        field.set_target(env.robot.position)
        out.append(field.distance(env.goal) / math.dist(env.goal, env.robot.position))
        assert env.world.is_free(env.goal, env.robot.radius)  # still a valid goal
    return out


def test_detour_goals_draw_longer_ways_round() -> None:
    plain, detour = _detours(0.0, range(40)), _detours(1.0, range(40))
    assert np.mean(detour) > np.mean(plain) + 0.1
    assert np.mean(np.array(detour) > 1.3) > 2 * np.mean(np.array(plain) > 1.3)
    with pytest.raises(ValueError, match="detour_goals must be in"):
        NavEnv({"world": {"detour_goals": 1.5}})


def test_render_rgb_array() -> None:
    env = gym.make("lim2n/Nav-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (400, 500, 3)
    assert frame.std() > 10  # something is drawn


def test_bad_reset_options_are_clear() -> None:
    env = NavEnv()
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": [1.0, float("nan"), 0.0]})
    with pytest.raises(ValueError, match="not free space"):
        env.reset(options={"goal": [7.2, 3.8]})  # inside the box
    with pytest.raises(ValueError, match="unknown reset option 'gaol'"):
        env.reset(options={"gaol": [1.0, 1.0]})
    with pytest.raises(ValueError, match="finite"):
        env.reset(seed=0)
        env.step(np.array([np.nan, 0.0]))


def test_bad_config_names_the_key(tmp_path: Any) -> None:
    with pytest.raises(ConfigError, match=r"unknown key lidar\.num_beam .*num_beams"):
        NavEnv({"lidar": {"num_beam": 10}})
    with pytest.raises(ConfigError, match=r"robot\.radius: expected a number"):
        NavEnv({"robot": {"radius": "big"}})
    with pytest.raises(ConfigError, match="unknown observation type 'lidar'"):
        NavEnv({"observation": {"types": {"lidar": {}}}})
    with pytest.raises(ConfigError, match="sectors=7 must divide"):
        NavEnv({"observation": {"types": {"scan": {"sectors": 7}}}})
    bad = tmp_path / "env.yaml"
    bad.write_text("dt: 0.1\nrewards: {success: 1}\n")
    with pytest.raises(ConfigError, match=r"env\.yaml: unknown key rewards"):
        NavEnv(str(bad))
    bad.write_text("dt: [oops\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        NavEnv(str(bad))


def test_config_round_trips_through_dict() -> None:
    cfg = EnvConfig.load({"lidar": {"num_beams": 180}, "world": {"square_size": [0.2, 0.4]}})
    again = EnvConfig.load(cfg.to_dict())
    assert again == cfg
    assert again.world.square_size == (0.2, 0.4)


def test_shipped_config_file_is_the_defaults() -> None:
    from pathlib import Path

    path = Path(__file__).parent.parent / "configs" / "env" / "nav.yaml"
    assert EnvConfig.load(path) == EnvConfig()


def test_proximity_and_discomfort_warn_before_contact() -> None:
    env = NavEnv(
        {
            "randomize_obstacles": False,
            "pedestrians": {"count": 0},
            "reward": {"proximity": -2.0, "proximity_margin": 0.3, "discomfort": -1.0},
        }
    )
    # 0.1 m of free space in front of the box (its left face at x = 6.9).
    env.reset(seed=0, options={"start": [6.6, 3.8, 0.0], "goal": [5.0, 1.5]})
    _, _, terminated, _, info = env.step(np.array([-1.0, 0.0]))  # stand still
    assert not terminated
    assert info["clearance"] < 0.3
    assert info["reward_terms"]["proximity"] == pytest.approx(-2.0 * (0.3 - info["clearance"]))
    assert info["reward_terms"]["discomfort"] == 0.0  # nobody about
    far = NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}})
    far.reset(seed=0, options={"start": [6.6, 3.8, 0.0], "goal": [5.0, 1.5]})
    _, _, _, _, info = far.step(np.array([-1.0, 0.0]))
    assert info["reward_terms"]["proximity"] == 0.0  # off by default
    crowd = NavEnv(
        {"randomize_obstacles": False, "pedestrians": {"count": 0}, "reward": {"discomfort": -1.0}}
    )
    crowd.reset(
        seed=0,
        options={
            "start": [3.0, 2.0, 0.0],
            "goal": [5.0, 1.5],
            "pedestrians": [{"id": 1, "position": [3.7, 2.0], "speed": 0.0}],
        },
    )
    _, _, _, _, info = crowd.step(np.array([-1.0, 0.0]))
    gap = info["pedestrian_distance"]
    assert 0.0 < gap < crowd.config.pedestrians.personal_space
    assert info["reward_terms"]["discomfort"] == pytest.approx(
        -(crowd.config.pedestrians.personal_space - gap)
    )
