"""The ``lim2n`` command line: ``lim2n demo`` (and the parse, sketch and UI commands later)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path


def _demo(args: argparse.Namespace) -> int:
    from lim2n.demo import run_demo

    summary = run_demo(
        out=Path(args.out),
        seed=args.seed,
        policy=args.policy,
        config=args.config,
        max_steps=args.max_steps,
        frame_stride=args.frame_stride,
    )
    print(summary)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``lim2n``."""
    parser = argparse.ArgumentParser(prog="lim2n", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run one episode and write it as a GIF (or PNG)")
    demo.add_argument("--out", default="out/demo.gif", help="output .gif or .png path")
    demo.add_argument("--seed", type=int, default=1, help="episode seed")
    demo.add_argument(
        "--policy", choices=["gap", "random"], default="gap", help="who drives (default: gap)"
    )
    demo.add_argument("--config", default=None, help="env config YAML (default: built-in)")
    demo.add_argument("--max-steps", type=int, default=400, help="episode step limit")
    demo.add_argument("--frame-stride", type=int, default=2, help="keep every n-th frame")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``lim2n`` console script."""
    args = build_parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"lim2n {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":
    raise SystemExit(main())
