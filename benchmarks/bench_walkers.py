"""Walkers in generated homes: how much of their time they stand stuck, before and after.

Run: ``python benchmarks/bench_walkers.py [--homes 8] [--seconds 60]``. In each of the first
N generated homes (no robot in the way), a crowd walks to random goals for the given time.
Printed per setting and head count: the share of walker-steps under 0.1 m/s ("stuck"), the
mean speed, and the 1st percentile of the gap between a body and the nearest obstacle.
Settings: the wall range of before (``sfm.obstacle_range`` 0.2 m) with walkers aimed straight
at their goals as before, the same with routed goals (``pedestrians.route_goals``), and
today's defaults (0.05 m, routed); SFM and ORCA walkers apart. Every row has today's wall
pooling (the nearest wall point per direction, not a sum over segments).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from lim2n.config import from_dict
from lim2n.envs.generator import generate_home
from lim2n.envs.pedestrians import Crowd, PedestrianConfig
from lim2n.envs.world import World, WorldConfig

FAR = np.array([-100.0, -100.0])

SETTINGS: dict[str, dict[str, Any]] = {
    "0.2 m walls, straight": {"route_goals": False, "sfm": {"obstacle_range": 0.2}},
    "0.2 m walls, routed": {"route_goals": True, "sfm": {"obstacle_range": 0.2}},
    "now (0.05 m walls, routed)": {},
}


def measure(setting: dict[str, Any], count: int, orca: float, homes: int, steps: int) -> str:
    stuck = total = 0
    speed_sum = 0.0
    gaps: list[float] = []
    for seed in range(homes):
        world = World(WorldConfig(num_squares=0, num_segments=0), generate_home(seed))
        rng = np.random.default_rng(seed)
        world.reset(rng)
        cfg = from_dict(PedestrianConfig, {**setting, "count": count, "orca_fraction": orca})
        crowd = Crowd(cfg)
        crowd.reset(rng, world, FAR)
        for k in range(steps):
            before = crowd.positions.copy()
            crowd.step(rng, world, 0.1, FAR, np.zeros(2), 0.2)
            speed = np.hypot(*(crowd.positions - before).T) / 0.1
            stuck += int((speed < 0.1).sum())
            total += speed.size
            speed_sum += float(speed.sum())
            if k % 5 == 0:
                gaps += [world.obstacle_distance(*p) - cfg.radius for p in crowd.positions]
    return (
        f"stuck {stuck / total:6.1%}   mean speed {speed_sum / total:.2f} m/s   "
        f"wall gap p1 {np.percentile(gaps, 1):+.3f} m"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--homes", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated s per home")
    args = parser.parse_args()
    steps = round(args.seconds / 0.1)
    t0 = time.perf_counter()
    print(f"{args.homes} generated homes, {args.seconds:g} s each, no robot")
    for policy, orca in (("SFM", 0.0), ("ORCA", 1.0)):
        for name, setting in SETTINGS.items():
            for count in (1, 4, 8):
                row = measure(setting, count, orca, args.homes, steps)
                print(f"{policy:4s}  {name:27s}  {count} walkers   {row}")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
