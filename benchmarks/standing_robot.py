"""Do the benchmark's walkers hit a robot that stands still? A check of the scenarios.

Walkers that do not give way should still not walk into a robot that does not move, or a
collision with a person would say more about the simulated people than about the robot. Runs
every numbered test of a map in the Pedestrian and Crowd scenarios with the robot standing
(v = 0, w = 0) for ``--seconds`` and counts the episodes in which a walker touched it.
Run: ``python benchmarks/standing_robot.py [--map apartment] [--seeds 8] [--seconds 15]``.
With ``--generated N`` instead: N episodes in held-out generated homes (seeds 2000000..)
with the walkers of ``configs/sac_general.yaml`` (0-10, half plain RVO2), for the robot
standing, and the count per walker setting: all of them, SFM only, RVO2 only, and RVO2 with
the polite 0.3 m margin.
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
    parser.add_argument("--generated", type=int, default=0, metavar="N")
    args = parser.parse_args()
    if args.generated:
        generated(args.generated, args.seconds)
        return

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


def generated(episodes: int, seconds: float) -> None:
    """Standing in generated homes, with the training config's walkers and variants."""
    from lim2n.config import deep_update
    from lim2n.envs import NavEnv
    from lim2n.metrics import run_episode
    from lim2n.policies.sac import TrainConfig

    env_cfg = TrainConfig.load("configs/sac_general.yaml").env.to_dict()
    variants = {
        "as trained (half RVO2, margin 0)": {},
        "SFM only": {"orca_fraction": 0.0},
        "RVO2 only, margin 0": {"orca_fraction": 1.0},
        "half RVO2, margin 0.3": {"orca_robot_margin": 0.3},
    }
    for name, walkers in variants.items():
        changes = {
            "world": {"generated_share": 1.0, "generated_seeds": [2_000_000, 2_001_000]},
            "pedestrians": walkers,
            "constraints": {"probability": 0.0},
            "task": {"follow_share": 0.0, "guide_share": 0.0},
            "max_steps": max(1, round(seconds / env_cfg["dt"])),
        }
        env = NavEnv(deep_update(env_cfg, changes))
        still = np.array([-1.0] + [0.0] * (env.action_space.shape[0] - 1))

        def stand(obs: object, action: np.ndarray = still) -> np.ndarray:
            return action

        hit = sum(run_episode(env, stand, seed)["collision_pedestrian"] for seed in range(episodes))
        print(
            f"generated homes, {name}: a walker touched the standing robot in {hit} of "
            f"{episodes} episodes of {seconds:g} s"
        )


if __name__ == "__main__":
    main()
