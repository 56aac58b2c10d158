"""Do the benchmark's walkers hit a robot that stands still? A check of the scenarios.

Walkers that do not give way should still not walk into a robot that does not move, or a
collision with a person would say more about the simulated people than about the robot. Runs
every numbered test of a map in the Pedestrian and Crowd scenarios with the robot standing
(v = 0, w = 0) for ``--seconds`` and counts the episodes in which a walker touched it.
Run: ``python benchmarks/standing_robot.py [--map apartment] [--seeds 8] [--seconds 15]``.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="apartment")
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=15.0)
    args = parser.parse_args()

    import gymnasium as gym

    import lim2n  # noqa: F401  (registers the envs)
    from lim2n.envs.config import EnvConfig
    from lim2n.envs.scenarios import Scenario
    from lim2n.metrics import run_episode

    cfg = EnvConfig()
    steps = max(1, round(args.seconds / cfg.dt))
    for scenario in ("pedestrian", "crowd"):
        sc = Scenario.load(scenario, args.map)
        hit = total = 0
        for t in sc.tests:
            if not t.id.isdigit():
                continue
            env = gym.make(
                "lim2n/Benchmark-v0",
                scenario=scenario,
                test=t.id,
                map=args.map,
                config=replace(cfg, max_steps=steps),
            )
            # Action -1 is v = 0 (the forward range starts at 0), 0 is w = 0.
            still = np.array([-1.0] + [0.0] * (env.action_space.shape[0] - 1))

            def stand(obs: object, action: np.ndarray = still) -> np.ndarray:
                return action

            for seed in range(args.seeds):
                hit += run_episode(env, stand, seed)["collision_pedestrian"]
                total += 1
            env.close()
        print(f"{args.map} {scenario}: a walker touched the standing robot in {hit} of {total}")


if __name__ == "__main__":
    main()
