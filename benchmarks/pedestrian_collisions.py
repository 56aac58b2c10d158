"""Who hits whom: ``python benchmarks/pedestrian_collisions.py MODEL [--episodes N] [--seed S]``.

Runs a trained policy on seeded random ``lim2n/Nav-v0`` episodes (its run config) and, for
every collision with a pedestrian, prints that pedestrian's motion model (``sfm`` or
``orca``), where it was relative to the robot's heading (0° ahead, ±180° behind), and both
speeds. Then the counts per model, and how many came from the side or behind (|bearing| >
90°).
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=200_000)
    args = parser.parse_args()

    import gymnasium as gym
    import torch

    from lim2n.policies.registry import load_policy
    from lim2n.policies.sac import run_env_config

    torch.set_num_threads(1)
    cfg = run_env_config(Path(args.model))
    env = gym.make("lim2n/Nav-v0", config=cfg)
    act = load_policy(args.model, env)
    u = env.unwrapped
    hits: list[tuple[str, float, float, float]] = []
    for ep in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + ep)
        while True:
            obs, _, terminated, truncated, info = env.step(act(obs))
            if terminated or truncated:
                break
        if info["collision_pedestrian"]:
            x, y, theta = u.robot.pose
            gaps = np.hypot(*(u.crowd.positions - (x, y)).T) - u.crowd.radii
            k = int(np.argmin(gaps))
            px, py = u.crowd.positions[k]
            bearing = math.degrees(math.remainder(math.atan2(py - y, px - x) - theta, math.tau))
            model = "orca" if k >= u.crowd.n_sfm else "sfm"
            speed = float(np.hypot(*u.crowd.velocities[k]))
            hits.append((model, bearing, float(np.hypot(*u.robot.world_velocity)), speed))
            print(
                f"episode {ep:3d}: {model:4s} pedestrian at {bearing:+6.0f} deg, "
                f"robot {hits[-1][2]:.2f} m/s, pedestrian {speed:.2f} m/s"
            )
    by_model = Counter(h[0] for h in hits)
    behind = sum(abs(h[1]) > 90 for h in hits)
    print(
        f"{len(hits)} pedestrian collisions in {args.episodes} episodes: "
        f"{by_model.get('orca', 0)} with ORCA, {by_model.get('sfm', 0)} with SFM pedestrians; "
        f"{behind} from the side or behind (|bearing| > 90 deg)"
    )


if __name__ == "__main__":
    main()
