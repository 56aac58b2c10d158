"""Handlers of ``lim2n sketch`` and ``lim2n ui`` (the parser in lim2n.cli stays import-light)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def sketch_command(args: argparse.Namespace) -> int:
    """``lim2n sketch --map MAP.yaml --json STROKES.json``: print ``{"items": [...]}``.

    Bad input raises ValueError (or OSError) with a one-line message naming the stroke;
    ``lim2n.cli.main`` prints it on stderr and exits non-zero.
    """
    from lim2n.envs.static_map import StaticMap
    from lim2n.sketch.strokes import interpret

    smap = StaticMap.load(args.map)
    data = _read_json(args.json)
    result = interpret(data, smap)
    print(json.dumps(result.to_dict()))
    return 0


def _read_json(source: str) -> Any:
    text = sys.stdin.read() if source == "-" else Path(source).read_text(encoding="utf-8")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno})") from exc


def ui_command(args: argparse.Namespace) -> int:
    """``lim2n ui``: serve the browser UI on ``args.host:args.port`` until interrupted."""
    from lim2n.sketch.app import serve
    from lim2n.sketch.session import UIConfig

    config = UIConfig(
        map=args.map,
        policy=args.policy,
        backend=args.backend,
    )
    serve(config, host=args.host, port=args.port)
    return 0
