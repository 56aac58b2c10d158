"""Train SAC on lim2n/Nav-v0: ``python train.py --config configs/sac.yaml [--map MAP]``.

``python train.py --resume RUN/checkpoints/model_N_steps.zip`` goes on with the run's own
config. Ctrl-C (or SIGTERM) stops a run after its step, saves it and prints the command that
resumes it. ``--seeds 0 1 2 [--ray ADDRESS]`` trains one run per seed
(:mod:`lim2n.policies.seeds`). A bad argument or config is one line, ``train.py: error:
...``, exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any, NoReturn

from lim2n.cli import MAP_HELP, map_reference
from lim2n.config import ConfigError, Range, apply_settings, with_overrides
from lim2n.errors import InputError
from lim2n.policies.sac import TrainConfig, read_meta, run_folder, train
from lim2n.policies.sb3 import model_zip_data

PROG = "train.py"
DEFAULT_CONFIG = "configs/sac.yaml"


class _Refused(Exception):
    """A bad argument, worded for the one-line error."""


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block) and reach :func:`main`."""

    def error(self, message: str) -> NoReturn:
        raise _Refused(message)


def _count(name: str) -> Callable[[str], int]:
    """An argparse type: an integer in the range of the TrainConfig field ``name``."""
    rng: Range = next(f for f in fields(TrainConfig) if f.name == name).metadata["range"]

    def parse(text: str) -> int:
        digits = text.strip().lstrip("+-")
        if len(digits) > 18 and digits.isdigit():
            raise argparse.ArgumentTypeError(f"{text} is out of range; it must be {rng.describe()}")
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if rng.problem(float(value)) is not None:
            raise argparse.ArgumentTypeError(
                f"{value} is out of range; it must be {rng.describe()}"
            )
        return value

    parse.__name__ = name  # what argparse calls the type in its own messages
    return parse


def build_parser() -> argparse.ArgumentParser:
    """The arguments of ``train.py``."""
    parser = _Parser(prog=PROG, description=__doc__)
    parser.add_argument(
        "--config",
        help=f"training config YAML (default: {DEFAULT_CONFIG}; with --resume: the run's own)",
    )
    parser.add_argument("--total-steps", type=_count("total_steps"), help="override total_steps")
    parser.add_argument("--n-envs", type=_count("n_envs"), help="override n_envs")
    parser.add_argument("--seed", type=_count("seed"), help="override seed")
    parser.add_argument("--run-name", help="override run_name (folder under out_dir)")
    parser.add_argument("--out-dir", help="override out_dir")
    parser.add_argument("--resume", help="checkpoint .zip in a run folder to continue from")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--seeds", nargs="+", type=_count("seed"), metavar="K", help="one run per seed, in "
        "OUT_DIR/RUN_NAME/seed-K/, and OUT_DIR/RUN_NAME/seeds.json with their held-out success",
    )  # fmt: skip
    parser.add_argument(
        "--ray", metavar="ADDRESS", help="with --seeds: the runs as Ray tasks, on 'local' (a "
        "Ray runtime here), 'auto', HOST:PORT or ray://HOST:PORT; pip install 'lim2n[ray]'",
    )  # fmt: skip
    parser.add_argument("--map", help=f"override env.world.map: {MAP_HELP}")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any config key, dotted, the value in YAML (e.g. sac.algo=sbx or "
        "env.pedestrians.count_max=6); repeatable",
    )
    return parser


def _configs(args: argparse.Namespace) -> tuple[TrainConfig, TrainConfig]:
    """The run's config and the file's it came from (before the command line's changes);
    everything checked that can be without building an env."""
    overrides: dict[str, Any] = {
        "total_steps": args.total_steps,
        "n_envs": args.n_envs,
        "seed": args.seed,
    }
    if args.resume:
        model_zip_data(args.resume, "--resume")
        run_dir = run_folder(args.resume, "--resume")
        for flag, given, moved in (
            ("--run-name", args.run_name, args.run_name not in (None, run_dir.name)),
            (
                "--out-dir",
                args.out_dir,
                Path(args.out_dir or run_dir.parent).resolve() != run_dir.parent.resolve(),
            ),
        ):
            if moved:
                raise _Refused(
                    f"{flag} {given}: --resume continues the run in its own folder "
                    f"{run_dir}; leave {flag} out"
                )
        path = args.config or run_dir / "config.yaml"
    else:
        overrides.update(run_name=args.run_name, out_dir=args.out_dir)
        path = args.config or DEFAULT_CONFIG
    base = TrainConfig.load(path)
    cfg = with_overrides(base, overrides)
    if args.map:
        # A file goes in as its absolute path: the run folder's config must find it.
        cfg = apply_settings(cfg, [f"env.world.map={json.dumps(map_reference(args.map))}"])
    if args.set:
        try:
            cfg = apply_settings(cfg, args.set, "setting", "env.pedestrians.count=2")
        except ConfigError as exc:
            # An env key without its env. prefix is the likely slip: name the fix.
            from lim2n.envs.config import SECTIONS

            heads = {item.partition("=")[0].split(".")[0] for item in args.set}
            hint = sorted(h for h in heads if h in SECTIONS)
            extra = f" (env settings go under env.: env.{hint[0]}...)" if hint else ""
            raise _Refused(f"--set: {exc}{extra}") from None
    return cfg, base


def _resume_command(
    args: argparse.Namespace, cfg: TrainConfig, base: TrainConfig, checkpoint: str
) -> str:
    """The command line that goes on with the run as this one trained it."""
    script = os.path.relpath(__file__)
    cmd = ["python", script if not script.startswith("..") else __file__, "--resume", checkpoint]
    # A fresh run's config.yaml is what it trained with; a resumed one's is its start.
    reference = base if args.resume else cfg
    if args.resume and args.config:
        cmd += ["--config", args.config]
    if args.resume and args.map:
        cmd += ["--map", args.map]
    if args.resume:
        for item in args.set:
            cmd += ["--set", item]
    for flag, key in (("--total-steps", "total_steps"), ("--n-envs", "n_envs"), ("--seed", "seed")):
        if getattr(cfg, key) != getattr(reference, key):
            cmd += [flag, str(getattr(cfg, key))]
    if args.no_progress:
        cmd.append("--no-progress")
    return shlex.join(cmd)


def _refuse(exc: BaseException) -> int:
    message = " ".join(str(exc).split())  # one line, whatever the error's own layout
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def _train_seeds(args: argparse.Namespace, cfg: TrainConfig) -> int:
    """``--seeds``: one run per seed (:mod:`lim2n.policies.seeds`), and their summary."""
    import time

    from lim2n.policies.seeds import SUMMARY, train_seeds

    name = cfg.run_name or f"seeds-{time.strftime('%Y%m%d-%H%M%S')}"
    parent = Path(cfg.out_dir) / name
    try:
        summary = train_seeds(cfg, list(args.seeds), name, args.ray or "", not args.no_progress)
    except (InputError, OSError, ImportError) as exc:
        return _refuse(exc)
    except KeyboardInterrupt:
        print(
            f"{PROG}: interrupted; the seeds that had finished are in {parent}/seed-K",
            file=sys.stderr,
        )
        return 130
    for seed, run in summary["seeds"].items():
        if run.get("failed"):
            print(f"seed {seed}: failed on Ray: {run['failed']}")
            continue
        if run.get("stopped"):
            meta = read_meta(parent / f"seed-{seed}")
            print(
                f"seed {seed}: stopped at {meta.get('num_timesteps')} steps; resume with: "
                f"python train.py --resume {meta.get('resume_from')}"
            )
        if run["evaluations"]:
            print(
                f"seed {seed}: held-out success {run['last_success']:.0%} at "
                f"{run['last_steps']} steps (best {run['best_success']:.0%} at "
                f"{run['best_steps']})"
            )
        else:
            print(f"seed {seed}: no held-out evaluation (eval_every: 0, or a short run)")
    for what in ("last_success", "best_success"):
        if what in summary:
            s = summary[what]
            print(f"{what.replace('_', ' ')}: {s['mean']:.1%} ± {s['sd']:.1%} over {s['n']} seeds")
    print(f"runs: {parent}/seed-K, summary: {parent / SUMMARY}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Train (or resume) one run; 0 when it finished or was stopped and saved, 2 on a bad
    argument or config, 130 on a Ctrl-C before training began."""
    try:
        try:
            args = build_parser().parse_args(argv)
            if args.ray and not args.seeds:
                raise _Refused("--ray trains several seeds at once: give --seeds K [K ...]")
            if args.seeds and (args.resume or args.seed is not None):
                raise _Refused("--seeds starts new runs: leave out --resume and --seed")
            cfg, base = _configs(args)
        except (_Refused, InputError, OSError) as exc:
            return _refuse(exc)
        if args.seeds:
            return _train_seeds(args, cfg)
        try:
            run_dir = train(cfg, resume=args.resume, progress_bar=not args.no_progress)
        except InputError as exc:
            return _refuse(exc)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted before training began; nothing was saved", file=sys.stderr)
        return 130
    meta = read_meta(run_dir)
    if meta.get("stopped_by"):
        checkpoint = str(meta["resume_from"])
        print(
            f"{PROG}: stopped by {meta['stopped_by']} at {meta['num_timesteps']} of "
            f"{cfg.total_steps} steps; saved {run_dir} (model.zip, meta.json, {checkpoint} "
            f"with its replay buffer); resume with: {_resume_command(args, cfg, base, checkpoint)}"
        )
        return 0
    print(f"run folder: {run_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
