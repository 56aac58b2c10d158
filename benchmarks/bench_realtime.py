"""Real-time budget on the robot: observation from a LaserScan-shaped message plus SAC inference.

Times one control step as the ROS 2 node runs it: resample a recorded-size scan (an RPLIDAR
A1 driver publishes about 1150 beams per turn) to the policy's 360, merge three told
constraints as virtual obstacles, build the observation (with the path subgoal on the
map) and run an SB3 SAC ``MultiInputPolicy`` with [256, 256] layers on one torch thread.
The target is under 10 ms at 10 Hz. Run: ``python benchmarks/bench_realtime.py [--steps 2000]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="timed control steps")
    parser.add_argument("--beams", type=int, default=1147, help="beams in the incoming scan")
    args = parser.parse_args()

    import torch
    from stable_baselines3 import SAC

    from lim2n.envs import NavEnv
    from lim2n.hw import BridgeController, LaserScanData, NavEnvAdapter, Odometry, Persons

    torch.set_num_threads(1)
    types = {"scan": {}, "goal": {}, "path": {}, "velocity": {}, "pedestrians": {"k": 4}}
    env = NavEnv({"observation": {"types": types}})
    model = SAC("MultiInputPolicy", env, policy_kwargs={"net_arch": [256, 256]}, device="cpu")

    def act(obs: object) -> np.ndarray:
        action, _ = model.predict(obs, deterministic=True)
        return np.asarray(action)

    # The path subgoal descends a distance field on the robot's map: the env's own.
    adapter = NavEnvAdapter(env.config, map=env.config.world.map)
    ctl = BridgeController(adapter, act)
    box = [[2.0, -0.5], [2.5, -0.5], [2.5, 0.5], [2.0, 0.5]]
    plan = {
        "task": "goto",
        "goal": {"xy": [6.0, 1.0]},
        "constraints": [
            {"kind": "potential_obstacle", "name": "carpet", "polygon": box},
            {"kind": "safety_zone", "name": "cabinet", "margin": 0.5,
             "polygon": [[4.0, 2.0], [5.0, 2.0], [5.0, 2.6], [4.0, 2.6]]},
            {"kind": "potential_obstacle", "name": "puddle",
             "polygon": [[1.0, -2.0], [1.6, -2.0], [1.3, -1.4]]},
        ],
    }  # fmt: skip
    assert ctl.on_mission(plan) == ""
    rng = np.random.default_rng(0)
    inc = 2 * math.pi / args.beams
    persons = Persons(rng.uniform(-3, 3, (5, 2)), rng.uniform(-1, 1, (5, 2)), np.arange(5))

    times = []
    for k in range(args.steps + 50):
        ranges = rng.uniform(0.3, 8.0, args.beams)
        ranges[rng.random(args.beams) < 0.05] = np.inf
        now = 0.1 * k
        t0 = time.perf_counter()
        ctl.on_scan(LaserScanData(ranges, -math.pi, inc, 0.15, 12.0), now)
        ctl.on_odometry(Odometry(0.01 * k, 0.0, 0.0, 0.3, 0.0), now)
        ctl.on_persons(persons, now)
        cmd = ctl.tick(now)
        dt = time.perf_counter() - t0
        if cmd.stopped:
            raise SystemExit(f"the controller stopped: {cmd.reason}")
        if k >= 50:  # warm-up: numba compilation, torch first calls
            times.append(dt * 1e3)
    ms = np.array(times)
    print(
        f"control step ({args.beams}-beam scan -> 360, 3 constraints, 5 persons, "
        f"SAC [256, 256], 1 thread): median {np.median(ms):.2f} ms, "
        f"p99 {np.percentile(ms, 99):.2f} ms, max {ms.max():.2f} ms over {len(ms)} steps "
        f"(budget 100 ms at 10 Hz, target < 10 ms)"
    )


if __name__ == "__main__":
    main()
