"""NavEnv's step hooks and the info it reports: per-source costs, pose and path length."""

import math
from dataclasses import FrozenInstanceError
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import lim2n  # noqa: F401
from lim2n.envs import NavEnv
from lim2n.envs.nav_env import StepOutcome

FORWARD = np.array([1.0, 0.0])
# A straight, open stretch on the apartment map (see tests/test_constraints.py).
START = [4.5, 2.5, 0.0]
GOAL = {"task": "goto", "goal": {"xy": [7.5, 2.5]}}
PUDDLE = {
    "kind": "potential_obstacle",
    "name": "puddle",
    "polygon": [[5.5, 2.3], [6.0, 2.3], [6.0, 2.7], [5.5, 2.7]],
}
VASE = {  # footprint beside the path; its 0.3 m margin reaches over it
    "kind": "safety_zone",
    "name": "vase",
    "margin": 0.3,
    "polygon": [[5.5, 2.85], [6.0, 2.85], [6.0, 3.25], [5.5, 3.25]],
}
COSTS = ("cost_collision", "cost_potential_obstacle", "cost_safety_zone")


def make_env() -> NavEnv:
    return NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}})


def drive(env: NavEnv, options: dict[str, Any], steps: int = 200) -> list[dict[str, Any]]:
    _, info = env.reset(seed=0, options=options)
    infos = [info]
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(FORWARD)
        infos.append(info)
        if terminated or truncated:
            break
    return infos


def test_costs_are_zero_at_reset_and_on_clean_steps_without_hazards() -> None:
    infos = drive(make_env(), {"start": START, "mission": GOAL})
    assert infos[-1]["is_success"]
    for info in infos:
        assert [info[k] for k in ("cost", *COSTS)] == [0.0, 0.0, 0.0, 0.0]


def test_step_on_a_potential_obstacle_costs_that_source() -> None:
    infos = drive(make_env(), {"start": START, "mission": GOAL, "hazards": [PUDDLE]})
    on = [i for i in infos if i["cost_potential_obstacle"] == 1.0]
    off = [i for i in infos if i["cost_potential_obstacle"] == 0.0]
    assert on and off and len(on) + len(off) == len(infos)
    assert all(i["cost"] == 1.0 for i in on)
    assert all(i["cost"] == 0.0 and i["cost_safety_zone"] == 0.0 for i in off)
    assert all(i["cost_collision"] == 0.0 and i["cost_safety_zone"] == 0.0 for i in infos)
    assert infos[-1]["touched_potential_obstacle"] and infos[-1]["task_completed"]


def test_step_in_a_safety_zone_costs_that_source() -> None:
    infos = drive(make_env(), {"start": START, "mission": GOAL, "hazards": [VASE]})
    assert any(i["cost_safety_zone"] == 1.0 for i in infos)
    for i in infos:
        assert i["cost"] == i["cost_safety_zone"]
        assert i["cost_potential_obstacle"] == 0.0 and i["cost_collision"] == 0.0


def test_collision_costs_collision() -> None:
    # Facing the box (0.6 m square at 7.2, 3.8) from 1 m to its left.
    infos = drive(make_env(), {"start": [6.2, 3.8, 0.0], "goal": [5.0, 1.5]})
    last = infos[-1]
    assert last["collision"] and last["cost_collision"] == 1.0 and last["cost"] == 1.0
    assert all(i["cost_collision"] == 0.0 for i in infos[:-1])


def test_benchmark_env_has_the_cost_keys_at_reset_and_every_step() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test=1)
    _, info = env.reset(seed=0)
    assert all(info[k] == 0.0 for k in COSTS)
    for _ in range(5):
        *_, info = env.step(env.action_space.sample())
        assert all(k in info for k in COSTS)


def test_path_length_and_pose_match_what_a_runner_computes() -> None:
    env = gym.make("lim2n/Nav-v0")
    u = env.unwrapped
    assert isinstance(u, NavEnv)
    env.action_space.seed(3)
    _, info = env.reset(seed=3)
    assert info["path_length"] == 0.0
    assert info["pose"] == list(u.robot.pose)
    prev, path = u.robot.position, 0.0
    for _ in range(150):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        pos = u.robot.position
        path += math.dist(prev, pos)
        prev = pos
        assert info["path_length"] == path  # bit for bit
        pose = info["pose"]
        assert all(type(v) is float for v in pose) and len(pose) == 3
        assert pose == [u.robot.x, u.robot.y, u.robot.theta]
        assert pose[:2] == list(u.trail[-1])
        if terminated or truncated:
            break
    assert info["path_length"] > 0.0


def test_path_length_restarts_at_reset() -> None:
    env = make_env()
    drive(env, {"start": START, "mission": GOAL}, steps=20)
    _, info = env.reset(seed=1, options={"start": START, "mission": GOAL})
    assert info["path_length"] == 0.0 and env.path_length == 0.0


class _ShortEnv(NavEnv):
    """Truncates after three steps and reports what the outcome said."""

    def _is_truncated(self, outcome: StepOutcome) -> bool:
        return self.steps >= 3

    def _extra_info(self, outcome: StepOutcome) -> dict[str, Any]:
        return {"outcome_truncated": outcome.truncated, "outcome_progress": outcome.progress}


def test_subclass_hooks_take_the_step_outcome() -> None:
    env = _ShortEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}})
    _, info = env.reset(seed=0, options={"start": START, "mission": GOAL})
    assert info["outcome_truncated"] is False and info["outcome_progress"] == 0.0
    flags = []
    for _ in range(3):
        _, _, terminated, truncated, info = env.step(FORWARD)
        flags.append((terminated, truncated, info["outcome_truncated"]))
        assert info["outcome_progress"] > 0.0
    assert flags == [(False, False, False), (False, False, False), (False, True, True)]
    assert info["reward_terms"]["timeout"] == env.config.reward.timeout


def test_step_outcome_is_frozen_and_derives_collision_and_hazard() -> None:
    o = StepOutcome(collision_pedestrian=True, in_safety_zone=True)
    assert o.collision and o.in_hazard and not StepOutcome().collision
    with pytest.raises(FrozenInstanceError):
        o.completed = True  # type: ignore[misc]
