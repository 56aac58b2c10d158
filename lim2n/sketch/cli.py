"""The handler of ``lim2n sketch`` (the parser in lim2n.cli stays import-light)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def sketch_command(args: argparse.Namespace) -> int:
    """``lim2n sketch --map MAP.yaml --json STROKES.json``: print ``{"items": [...]}``.

    Bad input raises an InputError (a ValueError) with a one-line message naming the file,
    the stroke or the click; ``lim2n.cli.main`` prints it on stderr and exits non-zero.
    """
    from lim2n.envs.static_map import StaticMap
    from lim2n.sketch.strokes import interpret

    smap = StaticMap.load(args.map)
    data = read_json(args.json)
    result = interpret(data, smap)
    print(json.dumps(result.to_dict()))
    return 0


def read_json(source: str) -> Any:
    """JSON from a file, or from stdin for ``-``, through the package's guarded reader (a
    byte cap, UTF-8, a depth limit); a ConfigError names the file, or ``-`` for stdin."""
    from lim2n.config import MAX_FILE_BYTES, ConfigError, parse_json, read_text

    if source != "-":
        return parse_json(read_text(source, "sketch JSON file"), source)
    # One byte over the cap tells an over-long stdin from one that just fits. A stdin
    # replaced by a text stream (tests, embedding) has no bytes to read: its text is used.
    binary = getattr(sys.stdin, "buffer", None)
    raw: bytes | str = (binary or sys.stdin).read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(
            f"-: stdin holds more than the {MAX_FILE_BYTES:,} bytes a sketch JSON file may have"
        )
    if isinstance(raw, str):
        return parse_json(raw, "-")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"-: stdin is not UTF-8 text (byte {exc.start}); send the sketch JSON as UTF-8"
        ) from None
    return parse_json(text, "-")
