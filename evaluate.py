"""The paper's benchmark: ``python evaluate.py --out results [--quick]``.

Runs Benchmark v2: on every map of the suite (the apartment and the held-out homes), the
six tests plus following and guiding, in the Static, Pedestrian and Crowd scenarios, for the
methods ``lim2n``, ``rl_without_ci`` and ``planner_with_ci``, and writes
``OUT/summary.json``, ``OUT/results.md`` and the figures. ``--policy`` instead evaluates one
policy (``planner``, ``gap``, ``random`` or a model ``.zip``) on random ``lim2n/Nav-v0`` episodes,
on ``--map MAP`` (a built-in name, a lim2n map YAML or a Nav2 map YAML) if given.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

PROG = "evaluate.py"


class _Refused(Exception):
    """A bad argument, worded for the one-line error."""


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block) and reach :func:`main`."""

    def error(self, message: str) -> NoReturn:
        raise _Refused(message)


def _int_from(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer from ``low`` to ``high``."""

    def parse(text: str) -> int:
        digits = text.strip().lstrip("+-")
        try:
            if len(digits) > 18 and digits.isdigit():
                raise ValueError("too many digits")
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not an integer from {low} to {high}"
            ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is out of range; it must be {low} to {high}")
        return value

    parse.__name__ = "integer"
    return parse


def _refuse(exc: BaseException) -> int:
    message = " ".join(str(exc).split())  # one line, whatever the error's own layout
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark or evaluate one policy; 2 with a one-line error on bad arguments."""
    try:
        return _main(argv)
    except _Refused as exc:
        return _refuse(exc)


def _main(argv: Sequence[str] | None) -> int:
    parser = _Parser(prog=PROG, description=__doc__)
    parser.add_argument("--out", help="output folder (default out/benchmark)")
    parser.add_argument(
        "--config", default=None, help="eval config (default configs/eval/default.yaml)"
    )
    parser.add_argument("--quick", action="store_true", help="smoke run: configs/eval/quick.yaml")
    parser.add_argument("--method", nargs="+", help="methods to run")
    parser.add_argument("--scenario", nargs="+", help="scenarios to run")
    parser.add_argument("--tests", nargs="+", help="test ids (1..6, follow, guide)")
    parser.add_argument("--episodes", type=_int_from(1, 1_000_000), help="episodes per test")
    parser.add_argument("--seed", type=_int_from(0, 2**31 - 1), help="first seed")
    parser.add_argument("--model", help="SAC model .zip for lim2n and rl_without_ci")
    parser.add_argument("--told", choices=["parsed", "expected"], help="what the robot is told")
    parser.add_argument("--workers", type=_int_from(1, 256), help="parallel processes")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--report-only", action="store_true", help="run nothing: rewrite OUT's summary, "
        "results.md and figures from OUT/episodes.json (e.g. after a change to the report)",
    )  # fmt: skip
    parser.add_argument(
        "--ray", metavar="ADDRESS", help="run the episodes as Ray tasks: 'local' (a Ray runtime "
        "on this machine, --workers CPUs), 'auto', HOST:PORT or ray://HOST:PORT (a cluster); "
        "needs pip install 'lim2n[ray]'",
    )  # fmt: skip
    parser.add_argument(
        "--resume", metavar="DIR", help="go on with the stopped run in DIR (its --out): its "
        "settings from DIR/episodes.jsonl, only the missing episodes run",
    )  # fmt: skip
    parser.add_argument("--policy", help="instead: evaluate one policy on random Nav-v0 episodes")
    parser.add_argument(
        "--map", nargs="+", help="the benchmark's maps (built-in maps with a test set); with "
        "--policy: the one map of the episodes (env world.map), a built-in map name, lim2n "
        "map YAML or Nav2 map_server YAML",
    )  # fmt: skip
    parser.add_argument(
        "--env",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change one env setting, e.g. --env pedestrians.orca_robot_margin=0; repeatable. "
        "With --policy: of the model's run config (or the defaults); else: of the benchmark's "
        "env, for every method",
    )
    args = parser.parse_args(argv)
    if args.map and args.policy and len(args.map) > 1:
        raise _Refused("--policy takes one --map (random episodes on that map)")
    if args.policy and (args.ray or args.resume):
        raise _Refused("--ray and --resume are for the benchmark, not for --policy")
    if args.resume and args.report_only:
        raise _Refused("--resume runs the missing episodes; --report-only runs none: give one")
    if args.resume and args.out:
        raise _Refused("--resume DIR writes to DIR; leave out --out")
    if args.resume and (args.config or args.quick):
        raise _Refused("--resume DIR runs DIR's own settings; leave out --config and --quick")
    if args.report_only and args.ray:
        raise _Refused("--report-only runs nothing; leave out --ray")
    if args.policy:
        from lim2n.bench import evaluate, policy_env_config
        from lim2n.cli import map_reference
        from lim2n.envs import ResetError

        try:
            settings = list(args.env)
            if args.map:
                settings.append(f"world.map={json.dumps(map_reference(args.map[0]))}")
            env_cfg = policy_env_config(args.policy, settings)
            result = evaluate(
                args.policy, env_cfg, args.episodes or 20, 1000 if args.seed is None else args.seed
            )
        except (ValueError, OSError, ImportError, ResetError) as exc:
            return _refuse(exc)
        print(json.dumps({k: v for k, v in result.items() if k != "runs"}, indent=2))
        return 0
    from lim2n.bench import EvalConfig, run_benchmark, write_report

    root = Path(__file__).parent
    path = args.config or root / "configs" / "eval" / (
        "quick.yaml" if args.quick else "default.yaml"
    )
    extra = None
    if args.tests:
        six = [t for t in args.tests if t.isdigit()]
        extra = [t for t in args.tests if not t.isdigit()]
    try:
        overrides = {
            "methods": args.method,
            "scenarios": args.scenario,
            "maps": args.map,
            "tests": six if args.tests else None,
            "extra_tests": extra,
            "episodes": args.episodes,
            "seed": args.seed,
            "model": args.model,
            "told": args.told,
            "workers": args.workers,
            "env": tuple(args.env) or None,
        }
        if args.resume:
            from lim2n.bench.journal import header
            from lim2n.config import from_dict, with_overrides

            # The stopped run's settings (how it was spread out is not among them) and model.
            head = header(Path(args.resume))
            run = {k: v for k, v in head["run"].items() if k != "model_sha256"}
            run["model"] = str(head.get("model") or EvalConfig().model)
            cfg = with_overrides(from_dict(EvalConfig, run), overrides)
        else:
            cfg = EvalConfig.load(path, overrides)
        out = Path(args.resume or args.out or "out/benchmark")
        if args.report_only:
            results = _episodes(out / "episodes.json")
        else:
            from lim2n.cluster import RemoteError

            try:
                results = run_benchmark(
                    cfg,
                    progress=not args.no_progress,
                    out=out,
                    resume=bool(args.resume),
                    ray=args.ray or "",
                )
            except (KeyboardInterrupt, RemoteError) as exc:
                why = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"failed: {exc}"
                print(
                    f"{PROG}: {why}; the finished episodes are kept in {out / 'episodes.jsonl'}: "
                    f"go on with: python evaluate.py --resume {out}",
                    file=sys.stderr,
                )
                return 130 if isinstance(exc, KeyboardInterrupt) else 1
    except (ValueError, OSError, ImportError) as exc:
        return _refuse(exc)
    summary = write_report(cfg, results, out)
    for scenario, methods in summary.items():
        if scenario == "per_map":
            continue
        for method, s in methods.items():
            lo, hi = s["success_rate_ci95"]
            print(
                f"{scenario:10s} {method:16s} success {s['success_rate']:.0%}"
                f" [{lo:.0%}, {hi:.0%}]  alpha {s['alpha']:.0%}  beta {s['beta']:.0%}"
                f"  gamma {s['gamma']:.0%}  collision {s['collision']:.0%}"
            )
    print(f"wrote {out / 'summary.json'}, {out / 'results.md'} and figures")
    return 0


def _episodes(path: Path) -> list[dict[str, Any]]:
    """The episodes of an earlier run (its ``episodes.json``)."""
    if not path.is_file():
        raise _Refused(f"--report-only: {path}: no such file; run the benchmark into that --out")
    try:
        # Not the 16 MiB guarded reader: a full run's episodes (with trails) are larger.
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _Refused(f"--report-only: {path}: not JSON ({exc})") from None
    if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
        raise _Refused(f"--report-only: {path}: not a benchmark's episodes.json (a list)")
    return data


if __name__ == "__main__":
    raise SystemExit(main())
