"""The handler of ``lim2n ui`` (the parser in lim2n.cli stays import-light)."""

from __future__ import annotations

import argparse


def ui_command(args: argparse.Namespace) -> int:
    """``lim2n ui``: serve the browser UI on ``args.host:args.port`` until interrupted."""
    from lim2n.ui.app import serve
    from lim2n.ui.config import UIConfig

    config = UIConfig(
        map=args.map,
        policy=args.policy,
        backend=args.backend,
    )
    serve(config, host=args.host, port=args.port)
    return 0
