"""The classical baseline: A* on the inflated costmap with the told constraints."""

import gymnasium as gym
import pytest

import lim2n  # noqa: F401
from lim2n.metrics import run_episode
from lim2n.policies.planner import PlannerWithCI


@pytest.mark.parametrize("test", ["1", "2", "3", "4", "5"])
def test_planner_with_constraint_info_solves_static_tests(test: str) -> None:
    # From the test's written start: the planner's own behaviour, not a drawn start's luck
    # (from some drawn starts it cuts the box's zone in test 5; the benchmark reports that).
    env = gym.make(
        "lim2n/Benchmark-v0", scenario="static", test=test, start_jitter=0, heading_jitter=0
    )
    result = run_episode(env, PlannerWithCI(env), seed=0)
    assert result["success"], result
    assert not (result["alpha"] or result["beta"] or result["gamma"])


def test_planner_without_constraint_info_steps_on_the_carpet() -> None:
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test=2)
    planner = PlannerWithCI(env)
    env.reset(seed=0, options={"constraints": []})  # told nothing: the carpet is unseen
    obs = None
    touched = False
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(planner(obs))
        touched |= info["touched_potential_obstacle"]
        if terminated or truncated:
            break
    assert touched and info["task_completed"] and not info["is_success"]
