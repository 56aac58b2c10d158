"""Traces of one task on the evaluation homes: how each episode ended and what the monitor did.

Run: ``python benchmarks/monitor_traces.py [MODEL] --task guide [--episodes 50] [--set
KEY=VALUE ...]``. The episodes are those of ``benchmarks/score_checkpoints.py --homes-from
1000000 --seed 100000`` (generated homes of the periodic evaluation, the walkers and clutter
of ``configs/sac_general.yaml``, the people monitor on), so a tuning run and its traces see
the same episodes; the benchmark's maps are not used. Printed per episode: the outcome
(success, people, wall, timeout, failed), what the monitor did in each of the last 30 steps
(``-`` let through, ``s`` slowed, ``t`` turned, ``b`` backed), and for following the share of
steps the robot was farther from the VIP than the band (``far``) or nearer (``near``); then
the tallies, with the wall collisions that came within 15 steps of the monitor acting.

``--benchmark SCENARIO MAP TEST --seed K`` instead traces one episode of Benchmark v2 as
``evaluate.py`` runs it for ``lim2n`` (what the parser makes of the test, the monitor on
unless ``--set shield.enabled=false``), every ``--every`` steps: the robot's pose and speed,
the VIP's position and distance (in following and guiding), g^t, the nearest other person's
position, speed and body-to-body gap, the action and what the monitor did. For reading a
failure after a benchmark run, not for choosing settings.
"""

from __future__ import annotations

import argparse
from collections import Counter
from typing import Any

import gymnasium as gym
import numpy as np
from score_checkpoints import TASKS, task_env  # beside this script: the same episodes

import lim2n  # noqa: F401  (registers the envs)
from lim2n.bench.runner import policy_view
from lim2n.config import apply_settings
from lim2n.envs.config import EnvConfig
from lim2n.policies.registry import PolicyRef
from lim2n.policies.sac import TrainConfig, run_env_config


def outcome(info: dict, truncated: bool) -> str:
    """How an episode ended, in one word."""
    if info["is_success"]:
        return "success"
    if info.get("collision_pedestrian"):
        return "people"
    if info.get("collision"):
        return "wall"
    return "timeout" if truncated else "failed"


def nearest(u: Any) -> str:
    """The person nearest the robot of env ``u`` but the VIP (printed apart): position,
    speed and body-to-body gap."""
    people = np.asarray(u.crowd.positions, np.float64).reshape(-1, 2)
    d = np.hypot(*(people - np.asarray(u.robot.pose[:2])).T)
    if u.task.vip_slot >= 0:
        d[u.task.vip_slot] = np.inf
    if not np.isfinite(d).any():
        return ""
    i = int(np.argmin(d))
    gap = d[i] - u.robot.config.radius - float(np.asarray(u.crowd.radii)[i])
    speed = float(np.hypot(*np.asarray(u.crowd.velocities)[i]))
    return f"nearest ({people[i, 0]:5.2f}, {people[i, 1]:5.2f}) {speed:4.2f} m/s gap {gap:5.2f}  "


def benchmark_episode(
    model: str, scenario: str, map_name: str, test_id: str, settings: list[str]
) -> tuple[Any, Any, dict[str, Any]]:
    """The env, the ``lim2n`` driver and the reset options of a Benchmark v2 test, exactly
    as a benchmark worker builds them (what the parser makes of the test; the env with
    ``settings``)."""
    from lim2n.bench.runner import _episode_env, method_policy, told_options
    from lim2n.envs.scenarios import Scenario

    sc = Scenario.load(scenario, map_name)
    test = sc.test(test_id)
    options = told_options("lim2n", test, sc.map, "parsed", "rules")
    job = {"scenario": scenario, "map": sc.map, "test": test.id, "method": "lim2n",
           "model": model, "env": list(settings)}  # fmt: skip
    env, act = _episode_env(job, method_policy("lim2n", model))
    return env, act, options


def benchmark_trace(
    model: str,
    scenario: str,
    map_name: str,
    test_id: str,
    seed: int,
    settings: list[str],
    every: int,
) -> None:
    """Step by step, one episode of a Benchmark v2 test driven by ``lim2n``."""
    env, act, options = benchmark_episode(
        model, scenario, map_name, test_id, ["shield.enabled=true", *settings]
    )
    obs, info = env.reset(seed=seed, options=options)
    u = env.unwrapped
    k = 0
    while True:
        action = act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if k % every == 0 or terminated or truncated:
            x, y, theta = u.robot.pose
            tx, ty = u.task.target
            where = f"robot ({x:5.2f}, {y:5.2f}, {theta:+5.2f}) v {u.robot.v:4.2f}  "
            if u.task.vip_slot >= 0:
                vip = u.task.vip_position()
                where += f"vip ({vip[0]:5.2f}, {vip[1]:5.2f}) d {info['vip_distance']:4.2f}  "
            where += f"g^t ({tx:5.2f}, {ty:5.2f})  "
            print(
                f"{k:4d} {where}{nearest(u)}action [{', '.join(f'{a:+.2f}' for a in action)}]  "
                f"{info.get('shield') or '-'}",
                flush=True,
            )
        k += 1
        if terminated or truncated:
            break
    band = info.get("follow_band_fraction", 0.0)
    print(outcome(info, truncated) + (f" (in the band {band:.0%} of the time)" if band else ""))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?", default="models/sac_lim2n.zip")
    parser.add_argument("--task", choices=[t for t in TASKS if t != "mix"], default="guide")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--benchmark", nargs=3, metavar=("SCENARIO", "MAP", "TEST"))
    parser.add_argument("--seed", type=int, default=0, help="with --benchmark")
    parser.add_argument("--every", type=int, default=10, help="with --benchmark: steps a line")
    args = parser.parse_args()
    if args.benchmark:
        benchmark_trace(args.model, *args.benchmark, args.seed, args.set, max(1, args.every))
        return
    base = apply_settings(
        TrainConfig.load("configs/sac_general.yaml").env, ["shield.enabled=true", *args.set]
    )
    trained = policy_view(run_env_config(args.model) or EnvConfig(), base)
    env = gym.make("lim2n/Nav-v0", config=task_env(trained, args.task, 1_000_000))
    act = PolicyRef(args.model).make(env)
    lo, hi = env.unwrapped.config.task.follow_band
    tally: Counter[str] = Counter()
    for k in range(args.episodes):
        obs, info = env.reset(seed=100_000 + k)
        did, gaps = [], []
        while True:
            obs, _, terminated, truncated, info = env.step(act(obs))
            did.append((info.get("shield") or "-")[0])
            gaps.append(info["vip_distance"])
            if terminated or truncated:
                break
        end = outcome(info, truncated)
        tally[end] += 1
        if end == "wall":
            tally["wall within 15 steps of the monitor acting"] += any(d != "-" for d in did[-15:])
        line = f"{k:3d} {end:8s} {''.join(did[-30:]):30s}"
        if args.task == "follow":
            d = np.asarray(gaps)
            line += f"  far {np.mean(d > hi):.2f} near {np.mean(d < lo):.2f}"
        print(line, flush=True)
    print(", ".join(f"{key}: {n}" for key, n in tally.items()))


if __name__ == "__main__":
    main()
