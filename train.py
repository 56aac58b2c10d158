"""Train SAC on lim2n/Nav-v0: ``python train.py --config configs/sac.yaml [--map MAP]``."""

from __future__ import annotations

import argparse
import json
import sys

from lim2n.cli import MAP_HELP, map_reference
from lim2n.config import ConfigError, apply_settings
from lim2n.policies.sac import TrainConfig, train


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default="configs/sac.yaml", help="training config YAML")
    parser.add_argument("--total-steps", type=int, help="override total_steps")
    parser.add_argument("--n-envs", type=int, help="override n_envs")
    parser.add_argument("--seed", type=int, help="override seed")
    parser.add_argument("--run-name", help="override run_name (folder under out_dir)")
    parser.add_argument("--out-dir", help="override out_dir")
    parser.add_argument("--resume", help="checkpoint .zip in a run folder to continue from")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--map", help=f"override env.world.map: {MAP_HELP}")
    args = parser.parse_args()
    try:
        cfg = TrainConfig.load(
            args.config,
            {
                "total_steps": args.total_steps,
                "n_envs": args.n_envs,
                "seed": args.seed,
                "run_name": args.run_name,
                "out_dir": args.out_dir,
            },
        )
        if args.map:
            # A file goes in as its absolute path: the run folder's config must find it.
            cfg = apply_settings(cfg, [f"env.world.map={json.dumps(map_reference(args.map))}"])
    except (ConfigError, ValueError, OSError) as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    run_dir = train(cfg, resume=args.resume, progress_bar=not args.no_progress)
    print(f"run folder: {run_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
