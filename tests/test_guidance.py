"""The geodesic distance field, the path observation and the geodesic progress reward."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from shapely.geometry import box

import lim2n  # noqa: F401
from lim2n.config import ConfigError
from lim2n.envs.constraints import PotentialObstacle
from lim2n.envs.guidance import Guidance

RES = 0.05
HEIGHT = 5.0


def _room_with_wall() -> np.ndarray:
    """A 5 x 5 m room; a wall at x = 2.5 m from the top down to y = 1.0 m (a gap below)."""
    occ = np.zeros((100, 100), np.uint8)
    occ[:80, 50] = 255
    return occ


def test_field_goes_around_a_wall() -> None:
    g = Guidance(_room_with_wall(), RES, HEIGHT, robot_radius=0.2)
    g.set_target(np.array([1.5, 4.0]))
    here = np.array([3.5, 4.0])
    straight = 2.0
    # Down to the gap below y = 1 m and back up: at least 2 * 3 m + 2 m.
    assert g.distance(here) > 3 * straight
    assert g.distance(np.array([1.5, 4.0])) < 0.1
    sub = g.lookahead(here, 0.6)
    # The subgoal heads down toward the gap, not left into the wall.
    assert sub[1] < here[1] - 0.3
    assert abs(sub[0] - here[0]) < 0.4
    assert g.distance(sub) < g.distance(here)


def test_line_of_sight_subgoal_does_not_cut_the_wall_end() -> None:
    from shapely.geometry import LineString

    g = Guidance(_room_with_wall(), RES, HEIGHT, robot_radius=0.2)
    g.set_target(np.array([1.5, 4.0]))
    wall = box(2.5, 1.0, 2.55, 5.0)
    for here in (np.array([2.85, 1.3]), np.array([2.75, 0.8])):  # coming round its end
        plain, seen = g.lookahead(here, 0.6), g.lookahead(here, 0.6, line_of_sight=True)
        # Driving straight at the plain subgoal would put the robot's radius on the wall.
        assert LineString([here, plain]).distance(wall) < 0.2
        assert LineString([here, seen]).distance(wall) >= 0.2
        assert g.distance(seen) < g.distance(here) - 0.5  # still well down the path
    open_floor = np.array([3.5, 4.0])
    assert np.array_equal(g.lookahead(open_floor, 0.6), g.lookahead(open_floor, 0.6, True))


def test_told_constraint_costs_a_detour() -> None:
    occ = np.zeros((100, 100), np.uint8)
    carpet = PotentialObstacle("carpet", box(2.0, 1.0, 3.0, 4.0))
    free = Guidance(occ, RES, HEIGHT)
    told = Guidance(occ, RES, HEIGHT, constraints=[carpet])
    for g in (free, told):
        g.set_target(np.array([4.0, 2.5]))
    start = np.array([1.0, 2.5])
    assert free.distance(start) == pytest.approx(3.0, abs=0.2)
    assert told.distance(start) > free.distance(start) + 0.5
    # The subgoal chain steers round the carpet, never across it.
    p = start
    for _ in range(40):
        p = told.lookahead(p, 0.3)
        assert not (2.0 < p[0] < 3.0 and 1.0 < p[1] < 4.0)
    assert math.dist(p, (4.0, 2.5)) < 0.2


def test_field_follows_a_moving_target() -> None:
    g = Guidance(np.zeros((100, 100), np.uint8), RES, HEIGHT)
    g.set_target(np.array([1.0, 1.0]))
    before = g.distance(np.array([4.0, 4.0]))
    g.set_target(np.array([3.0, 3.0]))
    assert g.distance(np.array([4.0, 4.0])) < before


def _path_env(**reward: object) -> gym.Env:
    return gym.make(
        "lim2n/Nav-v0",
        config={
            "reward": {"progress_metric": "geodesic", **reward},
            "pedestrians": {"count": 0},
            "observation": {"types": {"scan": {"sectors": 90}, "goal": {}, "path": {}}},
        },
    )


def test_env_path_observation_and_geodesic_progress() -> None:
    env = _path_env()
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    base = env.unwrapped
    assert base.guidance is not None
    before = base.guidance.distance(base.robot.position)
    # Turn toward the subgoal and drive: the progress term pays the field's decrease.
    s, c, _ = obs["path"]
    for _ in range(20):
        obs, _, term, trunc, info = env.step(np.array([1.0, np.clip(2 * math.atan2(s, c), -1, 1)]))
        s, c, _ = obs["path"]
        if term or trunc:
            break
    after = base.guidance.distance(base.robot.position)
    assert after < before
    assert env.observation_space.contains(obs)
    assert math.isfinite(info["reward_terms"]["progress"])


def test_geodesic_progress_sums_to_the_field_decrease() -> None:
    env = _path_env(step=0.0)
    env.reset(seed=5)
    base = env.unwrapped
    start = base.guidance.distance(base.robot.position)
    total = 0.0
    for _ in range(15):
        _, _, term, trunc, info = env.step(np.array([0.5, 0.2]))
        total += info["reward_terms"]["progress"]
        if term or trunc:
            break
    assert total == pytest.approx(start - base.guidance.distance(base.robot.position), abs=1e-6)


def test_bad_progress_metric_is_named() -> None:
    with pytest.raises(ConfigError, match="progress_metric"):
        gym.make("lim2n/Nav-v0", config={"reward": {"progress_metric": "manhattan"}})


def test_bad_path_params_are_named() -> None:
    with pytest.raises(ConfigError, match="lookahead"):
        gym.make("lim2n/Nav-v0", config={"observation": {"types": {"path": {"lookahead": 0}}}})


def test_adapter_gives_the_path_observation() -> None:
    from lim2n.envs.config import EnvConfig
    from lim2n.hw.observation import LaserScanData, NavEnvAdapter

    cfg = EnvConfig.load({"observation": {"types": {"scan": {}, "goal": {}, "path": {}}}})
    adapter = NavEnvAdapter(cfg, map="config")  # the robot is in the config's apartment
    adapter.set_mission({"task": "goto", "goal": {"xy": [9.35, 6.45]}})
    adapter.update_scan(LaserScanData(np.full(720, 3.0), -math.pi, math.pi / 360))
    adapter.update_odometry(4.5, 2.0, 1.57)
    obs = adapter.observe()
    assert adapter.observation_space.contains(obs)
    s, c, d = obs["path"]
    assert s * s + c * c == pytest.approx(1.0, abs=1e-5)
    assert 0.0 < d < 1.0
