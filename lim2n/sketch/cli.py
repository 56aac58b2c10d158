"""The handler of ``lim2n sketch`` (the parser in lim2n.cli stays import-light)."""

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
    data = read_json(args.json)
    result = interpret(data, smap)
    print(json.dumps(result.to_dict()))
    return 0


def read_json(source: str) -> Any:
    """JSON from a file, or from stdin for ``-``; a ValueError names the source."""
    text = sys.stdin.read() if source == "-" else Path(source).read_text(encoding="utf-8")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno})") from exc
