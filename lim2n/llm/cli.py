"""``lim2n parse`` and ``lim2n listen``: instructions (text or a WAV) to plan JSON lines."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

MAP_HELP = "built-in map name, lim2n map YAML or Nav2 map_server YAML (default: apartment)"


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``parse`` and ``listen`` on the ``lim2n`` parser (handlers import lazily)."""
    parse = sub.add_parser(
        "parse", help="turn an instruction into a plan (JSON): task, goal, via, constraints"
    )
    parse.add_argument("--map", default="apartment", help=MAP_HELP)
    parse.add_argument(
        "--json",
        required=True,
        metavar="TEXT",
        help="the instruction; - reads one per line from stdin and prints one JSON per line",
    )
    _backend_options(parse)
    parse.set_defaults(func=parse_command)
    listen = sub.add_parser("listen", help="speech to plan: transcribe a WAV file, then parse")
    listen.add_argument("wav", help="recording (WAV, mono; 16 kHz best)")
    listen.add_argument("--map", default="apartment", help=MAP_HELP)
    listen.add_argument(
        "--no-grammar", action="store_true", help="decode with the open language model only"
    )
    listen.add_argument(
        "--text-only", action="store_true", help="print the transcript, do not parse it"
    )
    _backend_options(listen)
    listen.set_defaults(func=listen_command)


def _backend_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=["rules", "openai"], default="rules", help="parser")
    p.add_argument("--base-url", default=None, help="OpenAI-compatible server, e.g. .../v1")
    p.add_argument("--model", default=None, help="model name for --backend openai")
    p.add_argument(
        "--schema-dialect",
        choices=["openai", "llama.cpp", "ollama", "none"],
        default=None,
        help="how the server takes the JSON schema (default: openai)",
    )
    p.add_argument("--timeout", type=float, default=None, help="seconds per LLM request")
    p.add_argument("--cache", default=None, help="folder to cache and replay LLM answers")


def _options(args: argparse.Namespace) -> dict[str, Any]:
    if args.backend != "openai":
        given = [
            f"--{k.replace('_', '-')}"
            for k in ("base_url", "model", "schema_dialect", "timeout", "cache")
            if getattr(args, k) is not None
        ]
        if given:
            raise ValueError(f"{', '.join(given)} only apply to --backend openai")
        return {}
    opts: dict[str, Any] = {
        "base_url": args.base_url,
        "model": args.model or "",
        "schema_dialect": args.schema_dialect,
        "cache_dir": args.cache,
    }
    if args.timeout is not None:
        opts["timeout"] = args.timeout
    return opts


def _errors() -> tuple[type[BaseException], ...]:
    from lim2n.config import ConfigError

    return (ValueError, OSError, RuntimeError, ImportError, ConfigError, KeyError)


def parse_command(args: argparse.Namespace) -> int:
    """``lim2n parse``: print the plan of one instruction, or of each stdin line."""
    return _guarded(_parse, args)


def listen_command(args: argparse.Namespace) -> int:
    """``lim2n listen``: transcribe a WAV file, print the plan (transcript on stderr)."""
    return _guarded(_listen, args)


def _guarded(run: Any, args: argparse.Namespace) -> int:
    # lim2n's main turns ValueError/OSError/RuntimeError into one line on stderr; a missing
    # extra (ImportError) or an unknown name (KeyError) must read the same, not a traceback.
    try:
        code: int = run(args)
    except (ImportError, KeyError) as exc:
        raise RuntimeError(_message(exc)) from exc
    return code


def _parse(args: argparse.Namespace) -> int:
    from lim2n.llm import parse_instruction
    from lim2n.llm.semantic_map import SemanticMap

    opts = _options(args)
    smap = SemanticMap.load(args.map)
    if args.json != "-":
        print(json.dumps(parse_instruction(args.json, smap, args.backend, **opts)))
        return 0
    code = 0
    for n, line in enumerate(sys.stdin, start=1):
        if not line.strip():
            continue
        try:
            plan = parse_instruction(line.strip(), smap, args.backend, **opts)
        except _errors() as exc:
            # One bad line must not lose the others: report it, keep going, exit non-zero.
            print(f"lim2n parse: error: line {n}: {_message(exc)}", file=sys.stderr)
            code = 2
            continue
        print(json.dumps(plan), flush=True)
    return code


def _listen(args: argparse.Namespace) -> int:
    from lim2n.llm import parse_instruction, transcribe
    from lim2n.llm.semantic_map import SemanticMap

    opts = _options(args)
    smap = SemanticMap.load(args.map)
    text = transcribe(args.wav, smap, grammar=not args.no_grammar)
    if args.text_only:
        print(text)
        return 0
    print(f"heard: {text}", file=sys.stderr)
    if not text.strip():
        raise ValueError(f"{args.wav}: no speech recognised")
    print(json.dumps(parse_instruction(text, smap, args.backend, **opts)))
    return 0


def _message(exc: BaseException) -> str:
    text = str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)
    return " ".join(text.split())
