"""Train SAC on lim2n/Nav-v0: ``python train.py --config configs/sac.yaml [--total-steps N]``."""

from __future__ import annotations

import argparse

from lim2n.policies.sac import TrainConfig, train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default="configs/sac.yaml", help="training config YAML")
    parser.add_argument("--total-steps", type=int, help="override total_steps")
    parser.add_argument("--n-envs", type=int, help="override n_envs")
    parser.add_argument("--seed", type=int, help="override seed")
    parser.add_argument("--run-name", help="override run_name (folder under out_dir)")
    parser.add_argument("--out-dir", help="override out_dir")
    parser.add_argument("--resume", help="checkpoint .zip in a run folder to continue from")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args()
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
    run_dir = train(cfg, resume=args.resume, progress_bar=not args.no_progress)
    print(f"run folder: {run_dir}")


if __name__ == "__main__":
    main()
