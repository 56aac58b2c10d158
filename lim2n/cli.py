"""The ``lim2n`` command line: demo, parse, listen, sketch, plan, ui and replay."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

MAP_HELP = "built-in map name, lim2n map YAML or Nav2 map_server YAML"
"""What every ``--map`` takes (:meth:`lim2n.envs.static_map.StaticMap.load` reads them all)."""


def map_reference(value: str) -> str:
    """A ``--map`` value, checked and made to last: a built-in map name as it is, a map file
    (a lim2n map YAML or a Nav2 map YAML) as its absolute path, so that a run folder's
    config finds it from anywhere. A map that does not load raises its own error (a
    ValueError naming the file, the entry and the field)."""
    from lim2n.envs.static_map import StaticMap, builtin_maps

    StaticMap.load(value)
    path = Path(value)
    if value in builtin_maps() and path.suffix not in (".yaml", ".yml"):
        return value
    return str(path.resolve())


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


def _sketch(args: argparse.Namespace) -> int:
    from lim2n.sketch.cli import sketch_command

    return sketch_command(args)


def _plan(args: argparse.Namespace) -> int:
    """``lim2n plan``: print the fused plan in the ``lim2n parse`` JSON shape."""
    import json

    from lim2n.plan import make_plan
    from lim2n.sketch.cli import read_json
    from lim2n.sketch.strokes import parse_sketch_json

    strokes, clicks = parse_sketch_json(read_json(args.sketch)) if args.sketch else ([], [])
    plan = make_plan(args.text, args.map, strokes, clicks, backend=args.backend)
    print(json.dumps(plan.to_json()))
    return 0


def _ui(args: argparse.Namespace) -> int:
    from lim2n.ui.cli import ui_command

    return ui_command(args)


def _add_sketch_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``lim2n sketch``, ``lim2n plan`` and ``lim2n ui``; their handlers import lazily."""
    sketch = sub.add_parser(
        "sketch", help="interpret sketch strokes and clicks (map metres) as constraints"
    )
    sketch.add_argument("--map", required=True, help=MAP_HELP)
    sketch.add_argument(
        "--json",
        required=True,
        help='STROKES.json {"strokes": [[[x, y], ...], ...], "clicks": [[x, y], ...]}; - is stdin',
    )
    sketch.set_defaults(func=_sketch)
    plan = sub.add_parser(
        "plan",
        help="fuse an instruction and a sketch into the plan the robot is told (parse JSON)",
    )
    plan.add_argument("--map", required=True, help=MAP_HELP)
    plan.add_argument("--text", default="", help="the instruction (may be empty with a sketch)")
    plan.add_argument("--sketch", default=None, help="STROKES.json as for lim2n sketch; - is stdin")
    plan.add_argument("--backend", default="rules", help="lim2n.llm parser backend (rules)")
    plan.set_defaults(func=_plan)
    ui = sub.add_parser("ui", help="serve the browser UI: sketch, type or speak, watch it run")
    ui.add_argument("--host", default="127.0.0.1", help="bind address (default: 127.0.0.1)")
    ui.add_argument("--port", type=int, default=8765, help="port (default: 8765)")
    ui.add_argument("--map", default="apartment", help=f"the map to show and run on: {MAP_HELP}")
    ui.add_argument(
        "--policy",
        default="planner",
        help="who drives: planner (A* with constraint info), gap, random, or an SB3 SAC .zip",
    )
    ui.add_argument("--backend", default="rules", help="lim2n.llm parser backend (default: rules)")
    ui.add_argument(
        "--people-monitor",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="slow, turn or back the policy's command before a person comes too close "
        "(default: on; --no-people-monitor leaves it to the policy's run config)",
    )
    ui.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME[:PORT]",
        help="another name the page may be opened by (Host/Origin check; repeatable)",
    )
    ui.set_defaults(func=_ui)


def _replay(args: argparse.Namespace) -> int:
    try:
        from lim2n.hw.replay import main as replay_main
    except ImportError as exc:
        raise RuntimeError(str(exc)) from exc
    return replay_main(args)


def _add_replay_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``lim2n replay`` (issue 9); its handler imports lazily (rosbags, matplotlib, torch)."""
    p = sub.add_parser("replay", help="run a trained policy on a recorded ROS 1 or ROS 2 bag")
    p.add_argument("bag", help="ROS 1 .bag file or ROS 2 bag folder")
    p.add_argument("--model", required=True, help="model.zip inside its training run folder")
    p.add_argument("--mission", default=None, help="lim2n parse plan: a JSON file or JSON text")
    p.add_argument(
        "--goal", nargs=2, type=float, default=None, metavar=("X", "Y"),
        help="goto goal in the map frame (m), instead of --mission",
    )  # fmt: skip
    p.add_argument(
        "--map", default=None,
        help="the robot's map (Nav2 map YAML, lim2n map YAML or built-in name) for the path "
        "subgoal; 'config': the map the model's run config names",
    )  # fmt: skip
    p.add_argument("--out", default="out/replay", help="output folder for commands.csv, replay.png")
    p.add_argument("--scan-topic", default=None, help="LaserScan topic (default: the only one)")
    p.add_argument("--odom-topic", default=None, help="Odometry topic (default: the only one)")
    p.add_argument("--persons-topic", default=None, help="TrackedPersons or PoseArray topic")
    p.add_argument(
        "--persons-frame", choices=["odom", "robot"], default="odom",
        help="frame of the recorded persons (default: odom, as SPENCER publishes them)",
    )  # fmt: skip
    p.add_argument(
        "--map-to-odom", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "YAW"),
        help="pose of the odom frame in the map frame (default: identity)",
    )  # fmt: skip
    p.add_argument("--laser-yaw", type=float, default=0.0, help="scanner yaw on the robot, rad")
    p.add_argument("--scan-timeout", type=float, default=0.5, help="stale scan after s")
    p.add_argument("--odom-timeout", type=float, default=0.5, help="stale odometry after s")
    p.add_argument("--rate-hz", type=float, default=None, help="nominal control rate (10)")
    p.add_argument("--no-plot", action="store_true", help="write the CSV only")
    p.add_argument(
        "--people-monitor", action=argparse.BooleanOptionalAction, default=True,
        help="run the people monitor on the recorded persons, as the robot does (default: on)",
    )  # fmt: skip
    p.set_defaults(func=_replay)


def _add_language_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``lim2n parse`` and ``lim2n listen`` (issue 5); their handlers import lazily."""
    from lim2n.llm.cli import add_commands

    add_commands(sub)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``lim2n``."""
    parser = argparse.ArgumentParser(prog="lim2n", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run one episode and write it as a GIF (or PNG)")
    demo.add_argument("--out", default="out/demo.gif", help="output .gif or .png path")
    demo.add_argument("--seed", type=int, default=5, help="episode seed")
    demo.add_argument(
        "--policy",
        default="gap",
        help="who drives: planner, gap, random or an SB3 SAC .zip (default: gap)",
    )
    demo.add_argument("--config", default=None, help="env config YAML (default: built-in)")
    demo.add_argument("--max-steps", type=int, default=400, help="episode step limit")
    demo.add_argument("--frame-stride", type=int, default=2, help="keep every n-th frame")
    demo.set_defaults(func=_demo)
    _add_sketch_commands(sub)
    _add_language_commands(sub)
    _add_replay_command(sub)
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
