"""Random training episodes mix goto, follow and guide tasks (``task.follow_share``,
``task.guide_share``): the env draws the task, places the VIP and, for following, its walk."""

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from lim2n.config import ConfigError
from lim2n.envs import NavEnv
from lim2n.envs.generator import home_dict

STILL = np.array([-1.0, 0.0])  # zero forward speed, zero turn


def make_env(follow: float = 0.0, guide: float = 0.0, **cfg: Any) -> NavEnv:
    task = {"follow_share": follow, "guide_share": guide, **cfg.pop("task", {})}
    return NavEnv({"task": task, **cfg})


def vip_slot(env: NavEnv) -> int:
    assert env.mission.vip is not None
    return env.crowd.index_of(env.mission.vip)


def obs_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_follow_share_one_gives_follow_episodes_with_a_walking_vip() -> None:
    env = make_env(follow=1.0)
    body = env.config.pedestrians.radius
    for seed in range(8):
        _, info = env.reset(seed=seed)
        assert info["task"] == "follow" and env.mission.task == "follow"
        assert env.mission.goal is None and env.mission.via == ()
        i = vip_slot(env)
        vip = env.crowd.positions[i].copy()
        robot = env.robot.position
        assert 1.0 <= math.dist(vip, robot) <= 2.0
        assert env.world.is_free(vip, body)
        assert info["vip_distance"] == pytest.approx(math.dist(vip, robot))
        # Walks a route, once, to where the episode ends, 4 m or more away.
        route = env.crowd.routes[i]
        assert route and not env.crowd.loops[i]
        assert np.allclose(route[-1], env.goal)
        assert math.dist(route[-1], vip) >= 4.0
        assert 0.4 <= env.crowd.speeds[i] <= 0.85 * env.config.robot.v_max  # keepable
        # Random walkers come after it, with other ids.
        assert len(env.crowd) == 1 + env.config.pedestrians.count
        assert len(set(env.crowd.ids.tolist())) == len(env.crowd)
        # The robot faces about toward the VIP.
        bearing = math.atan2(vip[1] - robot[1], vip[0] - robot[0])
        assert abs(math.remainder(bearing - env.robot.theta, math.tau)) <= 0.5 + 1e-9
        walked, last = 0.0, vip
        for _ in range(60):
            _, _, terminated, _, _ = env.step(STILL)
            here = env.crowd.positions[vip_slot(env)].copy()
            walked, last = walked + math.dist(here, last), here
            if terminated:  # a walker bumped into the standing robot
                break
        # Walked, if not always ahead: another walker may push it back a step.
        assert walked >= 1.0, seed


def test_guide_share_one_gives_guide_episodes_with_a_reachable_goal() -> None:
    env = make_env(guide=1.0)
    body = env.config.pedestrians.radius
    for seed in range(8):
        _, info = env.reset(seed=seed)
        assert info["task"] == "guide" and env.mission.task == "guide"
        assert env.mission.goal is not None and env.mission.via == ()
        vip = env.crowd.positions[vip_slot(env)]
        robot = env.robot.position
        assert 0.8 <= math.dist(vip, robot) <= 1.5
        assert env.world.is_free(vip, body)
        assert np.allclose(env.goal, env.mission.goal)
        assert math.dist(env.goal, robot) >= 3.0
        assert math.dist(env.goal, vip) >= 3.0
        assert env.world.is_free(env.goal, env.robot.radius)
        # Through the VIP, past any hazard, to the goal.
        assert env.shortest_path_length() is not None
        assert env.world.connected([vip, env.goal], body, [])


def test_shares_mix_the_three_tasks() -> None:
    env = make_env(follow=0.3, guide=0.3, pedestrians={"count": 0})
    counts = {"goto": 0, "follow": 0, "guide": 0}
    for seed in range(60):
        _, info = env.reset(seed=seed)
        counts[info["task"]] += 1
        assert env.mission.task == info["task"]
        assert len(env.crowd) == (info["task"] != "goto")
    assert sum(counts.values()) == 60
    # 18, 18 and 24 expected; binomial spread about 3.5.
    assert 8 <= counts["follow"] <= 28, counts
    assert 8 <= counts["guide"] <= 28, counts
    assert 12 <= counts["goto"] <= 36, counts


def test_same_seed_same_episode() -> None:
    a, b = make_env(follow=0.4, guide=0.4), make_env(follow=0.4, guide=0.4)
    for seed in range(6):
        obs_a, info_a = a.reset(seed=seed)
        obs_b, info_b = b.reset(seed=seed)
        assert obs_equal(obs_a, obs_b)
        assert a.mission == b.mission and info_a["task"] == info_b["task"]
        assert np.array_equal(a.crowd.positions, b.crowd.positions)
        assert np.array_equal(a.goal, b.goal)
        assert a.constraints == b.constraints


def test_zero_shares_leave_episodes_as_they_were() -> None:
    mixed, plain = make_env(follow=0.0, guide=0.0), NavEnv()
    for seed in range(5):
        obs_m, info_m = mixed.reset(seed=seed)
        obs_p, _ = plain.reset(seed=seed)
        assert obs_equal(obs_m, obs_p)
        assert mixed.mission == plain.mission and info_m["task"] == "goto"
        assert np.array_equal(mixed.crowd.positions, plain.crowd.positions)
        action = np.array([0.5, 0.2])
        for _ in range(5):
            obs_m = mixed.step(action)[0]
            obs_p = plain.step(action)[0]
        assert obs_equal(obs_m, obs_p)


def test_shares_over_one_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"follow_share and task\.guide_share.*at most 1"):
        make_env(follow=0.6, guide=0.5)
    with pytest.raises(ConfigError, match="follow_share"):
        make_env(follow=1.5)
    make_env(follow=0.5, guide=0.5)  # exactly 1 is fine


def test_pinned_episodes_ignore_the_shares() -> None:
    env = make_env(follow=0.5, guide=0.5)
    for seed in range(4):
        _, info = env.reset(seed=seed, options={"goal": [5.0, 1.5]})
        assert info["task"] == "goto" and env.mission.goal == (5.0, 1.5)
        _, info = env.reset(seed=seed, options={"mission": {"task": "goto", "goal": [5.0, 1.5]}})
        assert info["task"] == "goto"
        assert len(env.crowd) == env.config.pedestrians.count
    follow = {
        "start": [0.9, 2.2, 0.0],
        "mission": {"task": "follow", "vip": 7},
        "pedestrians": [{"id": 7, "position": [2.1, 2.2], "route": [[5.5, 2.4]], "loop": False}],
    }
    _, info = env.reset(seed=0, options=follow)
    assert info["task"] == "follow" and env.mission.vip == 7
    assert len(env.crowd) == 1 + env.config.pedestrians.count
    assert env.robot.theta == 0.0


def test_a_pinned_start_keeps_its_heading_and_option_people_their_ids() -> None:
    env = make_env(follow=0.5, guide=0.5, pedestrians={"count": 2})
    people = [{"id": 5, "position": [8.6, 5.0]}]
    for seed in range(6):
        _, info = env.reset(seed=seed, options={"start": [4.5, 2.0, 1.0], "pedestrians": people})
        assert env.robot.theta == 1.0
        if info["task"] != "goto":
            assert env.mission.vip == 6
            assert sorted(env.crowd.ids.tolist()) == [5, 6, 7, 8]


def test_random_constraints_apply_and_via_points_only_to_goto() -> None:
    env = make_env(follow=0.5, guide=0.5, constraints={"probability": 1.0, "via_points": [1, 2]})
    told = {"follow": 0, "guide": 0}
    for seed in range(16):
        _, info = env.reset(seed=seed)
        task = info["task"]
        if task == "goto":
            continue
        assert env.mission.via == () and env.checkpoints == ()
        told[task] += bool(env.constraints)
        assert env.hazards == env.constraints
        if task == "guide":
            assert env.shortest_path_length() is not None
    assert told["follow"] and told["guide"], told


def test_a_cramped_map_falls_back_to_goto(tmp_path: Path) -> None:
    # A 4 x 3 m room: no spot 1.5 m off every wall for a VIP of radius 1.5 m.
    path = tmp_path / "box.yaml"
    path.write_text("name: box\nsize: [4.0, 3.0]\n")
    env = make_env(
        follow=0.5,
        guide=0.5,
        world={"map": str(path), "start_goal_min_distance": 1.0},
        pedestrians={"count": 0, "radius": 1.5},
    )
    for seed in range(6):
        _, info = env.reset(seed=seed)
        assert info["task"] == "goto" and len(env.crowd) == 0


def run_random(env: NavEnv, seed: int, steps: int) -> None:
    env.action_space.seed(seed)
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert set(info) >= {"task", "vip_distance", "follow_band_fraction", "guide_leading"}
        if terminated or truncated:
            break


def test_random_actions_in_follow_and_guide_episodes() -> None:
    env = make_env(follow=0.5, guide=0.5)
    seen = set()
    for seed in range(6):
        _, info = env.reset(seed=seed)
        seen.add(info["task"])
        run_random(env, seed, 300)
    assert seen == {"follow", "guide"}


def test_generated_home(tmp_path: Path) -> None:
    seen = set()
    for home in (3, 11):
        path = tmp_path / f"home_{home}.yaml"
        path.write_text(yaml.safe_dump(home_dict(home)))
        env = make_env(follow=0.5, guide=0.5, world={"map": str(path)})
        for seed in range(4):
            _, info = env.reset(seed=seed)
            seen.add(info["task"])
            if info["task"] == "follow":
                i = vip_slot(env)
                assert 1.0 <= math.dist(env.crowd.positions[i], env.robot.position) <= 2.0
                assert math.dist(env.crowd.routes[i][-1], env.crowd.positions[i]) >= 4.0
            elif info["task"] == "guide":
                assert math.dist(env.goal, env.robot.position) >= 3.0
                assert env.shortest_path_length() is not None
            run_random(env, seed, 100)
    assert seen >= {"follow", "guide"}, seen
