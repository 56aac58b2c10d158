"""Score checkpoints on held-out generated homes, per task: the pick of issue 20.

Run: ``python benchmarks/score_checkpoints.py CKPT [CKPT ...] [--episodes 100]
[--seed 200000] [--homes-from 2000000] [--episodes-of configs/sac_general.yaml]
[--set KEY=VALUE ...] [--tasks goto ...] [--out scores.json]``. Each checkpoint drives
``--episodes`` episodes of each task (goto, follow, guide) in generated homes of seeds
``--homes-from``.. (a range neither training, 0..999999, nor the periodic evaluation,
1000000.., draws from), and the mix of the three in that config's shares. The episodes
(walkers, constraints, clutter) are those of the env of ``--episodes-of``, the same for
every checkpoint; the policy's own run config gives only what a policy is bound to
(control period, robot, lidar, observation), as in the benchmark. ``--set
pedestrians.count_max=0`` changes those episodes (here: no walkers), for diagnosis; ``--set
shield.enabled=true`` runs the people monitor. ``--homes-from 1000000 --seed 100000`` plays
the periodic evaluation's homes instead, for tuning without touching the pick's. A built-in
policy name (``planner``) scores the same episodes, as a reference. Printed: success,
collisions (with people) per task; the JSON keeps the summaries. The benchmark's held-out
maps are not used: a pick by them would tune on the test.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from lim2n.bench.policy_eval import evaluate
from lim2n.bench.runner import policy_view
from lim2n.config import apply_settings, deep_update
from lim2n.envs.config import EnvConfig
from lim2n.policies.sac import TrainConfig, run_env_config

TASKS: dict[str, dict[str, float] | None] = {
    "goto": {"follow_share": 0.0, "guide_share": 0.0},
    "follow": {"follow_share": 1.0, "guide_share": 0.0},
    "guide": {"follow_share": 0.0, "guide_share": 1.0},
    "mix": None,  # the run config's own shares
}


def task_env(trained: EnvConfig, task: str, homes_from: int) -> EnvConfig:
    """The episodes of ``task`` (``mix``: the config's shares) in generated homes of seeds
    ``homes_from``.., for a policy whose view of ``base`` is ``trained``."""
    shares = TASKS[task]
    changes: dict[str, Any] = {
        "world": {"generated_share": 1.0, "generated_seeds": [homes_from, homes_from + 1000]}
    }
    if shares is not None:
        changes["task"] = shares
    return EnvConfig.load(deep_update(trained.to_dict(), changes))


def score(
    checkpoint: str,
    episodes: int,
    seed: int,
    homes_from: int,
    base: EnvConfig,
    tasks: tuple[str, ...] = tuple(TASKS),
) -> dict[str, Any]:
    """The summaries of ``checkpoint`` per task of ``tasks`` (``mix``: the config's shares)
    in held-out generated homes, on the episodes of ``base``."""
    trained = policy_view(run_env_config(checkpoint) or EnvConfig(), base)
    out: dict[str, Any] = {}
    for task in tasks:
        env = task_env(trained, task, homes_from)
        result = evaluate(checkpoint, env, episodes=episodes, seed=seed)
        result.pop("runs")
        out[task] = result
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=200_000)
    parser.add_argument("--homes-from", type=int, default=2_000_000)
    parser.add_argument("--episodes-of", default="configs/sac_general.yaml")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change the episodes' env setting (repeatable), e.g. pedestrians.count_max=0",
    )
    parser.add_argument(
        "--tasks", nargs="+", choices=list(TASKS), default=list(TASKS), help="tasks to score"
    )
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    base = apply_settings(TrainConfig.load(args.episodes_of).env, args.set)
    scores: dict[str, Any] = {}
    for ckpt in args.checkpoints:
        t0 = time.perf_counter()
        scores[ckpt] = score(
            ckpt, args.episodes, args.seed, args.homes_from, base, tuple(args.tasks)
        )
        cells = "  ".join(
            f"{task} {100 * s['success_rate']:3.0f}% ({100 * s['collision']:.0f}% coll, "
            f"{100 * s.get('collision_pedestrian', 0.0):.0f}% people)"
            for task, s in scores[ckpt].items()
        )
        print(f"{ckpt}: {cells}  [{time.perf_counter() - t0:.0f} s]", flush=True)
    if args.out:
        args.out.write_text(json.dumps(scores, indent=2) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
