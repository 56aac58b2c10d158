"""The handler of ``lim2n ui`` (the parser in lim2n.cli stays import-light)."""

from __future__ import annotations

import argparse

from lim2n.errors import InputError


class StartError(InputError):
    """``lim2n ui`` cannot start: an option names a map, policy or setting that does not work.
    The message is one line naming the option and its value."""


def one_line(message: str) -> str:
    """An error message on one line: the lines that say something (a YAML error's quoted
    source lines and caret are dropped), joined."""
    lines = [ln.strip() for ln in message.splitlines() if ln.strip() and not ln[:1].isspace()]
    return "; ".join(lines) or message.strip()


def ui_command(args: argparse.Namespace) -> int:
    """``lim2n ui``: check the map, the policy and the backend, then serve the browser UI on
    ``args.host:args.port`` until interrupted. A bad option is a StartError (one line, the
    option named) before anything is served."""
    from lim2n.ui.app import MAP_KINDS, check_backend, check_map, check_policy, serve
    from lim2n.ui.config import UIConfig

    hosts = tuple(getattr(args, "allow_host", None) or ())
    try:
        config = UIConfig(
            map=args.map,
            policy=args.policy,
            backend=args.backend,
            allowed_hosts=hosts,
            people_monitor=bool(getattr(args, "people_monitor", True)),
        )
    except InputError as exc:
        message = one_line(str(exc)).replace("UIConfig.allowed_hosts", "--allow-host")
        raise StartError(message) from None
    for option, value, check in (
        ("--map", args.map, lambda: check_map(args.map, config)),
        ("--policy", args.policy, lambda: check_policy(args.policy)),
        ("--backend", args.backend, lambda: check_backend(args.backend)),
    ):
        try:
            check()
        except (InputError, ValueError, OSError) as exc:
            what = f"; {MAP_KINDS}" if option == "--map" else ""
            message = one_line(str(exc)).removeprefix(f"UIConfig.{option[2:]}: ")
            message = message.removeprefix(f"{value}: ")
            raise StartError(f"{option} {value}: {message}{what}") from None
    if isinstance(args.port, bool) or not 0 < args.port < 65536:
        raise StartError(f"--port {args.port}: a port is 1..65535")
    try:
        serve(config, host=args.host, port=args.port)
    except InputError as exc:
        raise StartError(one_line(str(exc))) from None
    return 0
