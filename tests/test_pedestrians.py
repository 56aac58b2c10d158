"""Pedestrians in the env: ids and policies, the lidar sees them, collisions, observation."""

import math
from typing import Any

import numpy as np
import pytest

from lim2n.envs import NavEnv

STILL = np.array([-1.0, 0.0])  # zero forward speed, zero turn


def env_with(peds: list[dict[str, Any]], **cfg: Any) -> NavEnv:
    config: dict[str, Any] = {"randomize_obstacles": False, "pedestrians": {"count": 0}}
    config["pedestrians"].update(cfg.pop("pedestrians", {}))
    config.update(cfg)
    env = NavEnv(config)
    env.reset(
        seed=0,
        options={"start": [3.0, 4.0, 0.0], "goal": [8.5, 1.5], "pedestrians": peds},
    )
    return env


def test_default_env_has_four_mixed_pedestrians_with_ids() -> None:
    env = NavEnv()
    env.reset(seed=0)
    crowd = env.crowd
    assert len(crowd) == 4
    assert sorted(crowd.ids.tolist()) == [1, 2, 3, 4]
    assert crowd.is_orca.sum() == 2
    assert crowd.names[crowd.index_of(1)] == "Robin"  # from the map's people
    for p in crowd.positions:
        assert math.dist(p, env.robot.position) >= env.config.pedestrians.spawn_distance
    start = crowd.positions.copy()
    for _ in range(20):
        env.step(STILL)
    assert np.all(np.hypot(*(crowd.positions - start).T) > 0.3)  # they walk


def test_lidar_sees_a_pedestrian() -> None:
    env = env_with([{"id": 7, "position": [5.0, 4.0], "speed": 0.0}])
    ahead = env.lidar.num_beams // 2
    radius = env.config.pedestrians.radius
    assert env.scan[ahead] == pytest.approx(2.0 - radius)


def test_collision_with_pedestrian_is_its_own_kind() -> None:
    env = env_with([{"id": 7, "position": [4.5, 4.0], "speed": 0.0}])
    for _ in range(50):
        _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert info["collision"] and info["collision_pedestrian"] and not info["collision_obstacle"]
    assert reward < 0


def test_distance_and_personal_space() -> None:
    env = env_with([{"id": 7, "position": [3.9, 4.0], "speed": 0.0}])
    _, _, _, _, info = env.step(STILL)
    gap = 0.9 - env.robot.radius - env.config.pedestrians.radius
    assert info["pedestrian_distance"] == pytest.approx(gap)
    assert info["personal_space_intrusion"]  # 0.45 m < 0.5 m
    far = env_with([{"id": 7, "position": [5.0, 4.0], "speed": 0.0}])
    _, _, _, _, info = far.step(STILL)
    assert not info["personal_space_intrusion"]


@pytest.mark.parametrize("policy", ["sfm", "orca"])
def test_pedestrians_avoid_the_robot_only_when_they_see_it(policy: str) -> None:
    walker = {"id": 1, "position": [5.5, 4.0], "goal": [1.0, 4.0], "policy": policy, "speed": 0.8}
    gaps = {}
    for see in (True, False):
        env = env_with([walker], pedestrians={"see_robot": see})
        gap = math.inf
        for _ in range(80):
            _, _, terminated, _, info = env.step(STILL)
            gap = min(gap, info["pedestrian_distance"])
            if terminated:
                break
        gaps[see] = gap
    assert gaps[True] > 0.0  # walked around the robot
    assert gaps[False] < 0.0  # walked into it (CrowdNav's invisible robot)


def test_route_goals_are_renewed_in_order() -> None:
    route = [[5.0, 2.0], [5.0, 6.0]]
    env = env_with([{"id": 3, "position": [5.0, 4.0], "route": route, "speed": 1.0}])
    crowd = env.crowd
    seen = []
    for _ in range(200):
        env.step(STILL)
        goal = crowd.goals[0].tolist()
        if not seen or seen[-1] != goal:
            seen.append(goal)
    assert seen[:3] == [[5.0, 2.0], [5.0, 6.0], [5.0, 2.0]]


def test_pedestrian_observation_k_nearest_in_robot_frame() -> None:
    peds = [
        {"id": 1, "position": [5.0, 6.0], "speed": 0.0},  # 2 m to the left
        {"id": 2, "position": [6.0, 4.0], "speed": 0.0},  # 1 m ahead
        {"id": 3, "position": [5.0, 1.0], "speed": 0.0},  # 3 m to the right
        {"id": 4, "position": [9.3, 4.0], "speed": 0.0},  # 4.3 m: out of range
    ]
    cfg = {"observation": {"types": {"pedestrians": {"k": 5, "max_range": 4.0}}}}
    env = NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}, **cfg})
    start = {"goal": [8.5, 1.5], "pedestrians": peds}
    obs, _ = env.reset(seed=0, options={"start": [5.0, 4.0, 0.0], **start})
    rows = obs["pedestrians"]
    assert rows.shape == (5, 5)
    np.testing.assert_allclose(rows[:3, :2] * 4.0, [[1, 0], [0, 2], [0, -3]], atol=1e-6)
    np.testing.assert_array_equal(rows[:, 4], [1, 1, 1, 0, 0])
    np.testing.assert_array_equal(rows[3:], 0)
    # Turned to face +y, the pedestrian ahead in x is now on the right.
    obs, _ = env.reset(seed=0, options={"start": [5.0, 4.0, math.pi / 2], **start})
    np.testing.assert_allclose(obs["pedestrians"][0, :2] * 4.0, [0, -1], atol=1e-6)


def test_pedestrian_observation_velocities_and_misses() -> None:
    peds = [{"id": 1, "position": [4.0, 4.0], "goal": [4.0, 7.5], "speed": 1.0}]
    cfg = {"observation": {"types": {"pedestrians": {"k": 2, "miss_prob": 0.5}}}}
    env = env_with(peds, **cfg)
    present, lateral = [], []
    for _ in range(30):
        obs, *_ = env.step(STILL)
        row = obs["pedestrians"][0]
        present.append(row[4])
        if row[4]:
            lateral.append(row[3])
    assert 0.2 < np.mean(present) < 0.8
    # Walking to the robot's left (+y in the robot frame) at up to 1 m/s = 0.5 normalised.
    assert max(lateral) > 0.3 and max(lateral) <= 0.5 * 1.3 + 1e-6


def test_bad_pedestrian_options_are_clear() -> None:
    env = NavEnv({"randomize_obstacles": False})
    opts = {"start": [3.0, 4.0, 0.0], "goal": [8.5, 1.5]}
    with pytest.raises(ValueError, match=r"pedestrians\[0\]: missing position"):
        env.reset(options={**opts, "pedestrians": [{"id": 1}]})
    with pytest.raises(ValueError, match=r"pedestrians\[0\]\.policy: expected 'sfm' or 'orca'"):
        env.reset(options={**opts, "pedestrians": [{"id": 1, "position": [5, 5], "policy": "x"}]})
    with pytest.raises(ValueError, match="not free space for a pedestrian"):
        env.reset(options={**opts, "pedestrians": [{"id": 1, "position": [7.2, 3.8]}]})
    with pytest.raises(ValueError, match="ids must be unique"):
        env.reset(
            options={
                **opts,
                "pedestrians": [{"id": 1, "position": [5, 5]}, {"id": 1, "position": [5, 6]}],
            }
        )
    with pytest.raises(ValueError, match=r"position: expected two finite numbers"):
        env.reset(options={**opts, "pedestrians": [{"id": 1, "position": [5, float("nan")]}]})


def test_orca_robot_margin_gives_the_robot_more_room() -> None:
    def closest(margin: float) -> float:
        env = NavEnv(
            {
                "randomize_obstacles": False,
                "pedestrians": {"count": 0, "orca_robot_margin": margin},
            }
        )
        # An ORCA walker heads straight through a robot that stands still.
        env.reset(
            seed=0,
            options={
                "start": [5.0, 2.8, 0.0],
                "goal": [5.0, 1.2],
                "pedestrians": [
                    {"id": 1, "position": [7.5, 2.85], "route": [[2.5, 2.85]], "policy": "orca"}
                ],
            },
        )
        gaps = []
        for _ in range(80):
            _, _, terminated, _, info = env.step(np.array([-1.0, 0.0]))
            gaps.append(info["pedestrian_distance"])
            if terminated:
                break
        return min(gaps)

    plain, wide = closest(0.0), closest(0.3)
    assert wide > plain + 0.1
    assert wide > 0.2
    with pytest.raises(ValueError, match="orca_robot_margin"):
        NavEnv({"pedestrians": {"orca_robot_margin": -0.1}})
