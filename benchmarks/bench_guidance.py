"""Path subgoal cost with and without line of sight, and how far round detour goals lie.

    .venv/bin/python benchmarks/bench_guidance.py [--calls 20000] [--resets 200]

Times ``Guidance.lookahead`` side by side, plain and with ``line_of_sight``, from a robot
coming round the kitchen wall end of the benchmark map (the case line of sight is for).
Then draws ``--resets`` default ``lim2n/Nav-v0`` resets with ``world.detour_goals`` 0 and 1
and prints the path length over straight distance from start to goal.
"""

from __future__ import annotations

import argparse
import math
import timeit

import gymnasium as gym
import numpy as np

import lim2n  # noqa: F401  (registers the envs)
from lim2n.envs import NavEnv
from lim2n.envs.guidance import Guidance


def lookahead_us(calls: int) -> dict[bool, float]:
    """Microseconds per subgoal, plain and with line of sight, best of three."""
    env = gym.make("lim2n/Benchmark-v0", scenario="static", test="3")
    u = env.unwrapped
    env.reset(seed=0)
    field = Guidance.for_world(u.world, (), u.robot.radius)
    field.set_target(np.array([9.35, 6.45]))  # the fridge, behind the wall end
    here = np.array([7.9, 5.3])
    out = {}
    for los in (False, True):

        def call(los: bool = los) -> None:
            field.lookahead(here, 0.6, los)

        call()  # compile
        runs = timeit.repeat(call, number=calls, repeat=3)
        out[los] = min(runs) / calls * 1e6
    return out


def detours(detour_goals: float, resets: int) -> np.ndarray:
    """Path over straight distance, start to goal, for ``resets`` seeded resets."""
    env = NavEnv({"world": {"detour_goals": detour_goals}})
    ratios = []
    for seed in range(resets):
        env.reset(seed=seed)
        field = Guidance.for_world(env.world, (), env.robot.radius)
        field.set_target(env.robot.position)
        ratios.append(field.distance(env.goal) / math.dist(env.goal, env.robot.position))
    return np.array(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000, help="lookahead calls per timing")
    parser.add_argument("--resets", type=int, default=200, help="resets per detour setting")
    args = parser.parse_args()
    us = lookahead_us(args.calls)
    print(
        f"lookahead at a wall end: plain {us[False]:.1f} us, line of sight {us[True]:.1f} us "
        f"(ratio {us[True] / us[False]:.2f})"
    )
    for frac in (0.0, 1.0):
        r = detours(frac, args.resets)
        print(
            f"detour_goals {frac}: path/straight median {np.median(r):.2f}, "
            f"share > 1.3 {np.mean(r > 1.3):.0%}, share > 1.6 {np.mean(r > 1.6):.0%} "
            f"({args.resets} resets)"
        )


if __name__ == "__main__":
    main()
