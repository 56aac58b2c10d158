"""``lim2n parse`` and ``lim2n listen``: instructions (text or a WAV) to plan JSON lines."""
# ``parse --explain TEXT`` also prints which words gave which role (rules backend).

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
    what = parse.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--json",
        metavar="TEXT",
        help="the instruction; - reads one per line from stdin and prints one JSON per line "
        '(a line that fails prints {"error": ...} and the rest go on; exit 1 if any failed)',
    )
    what.add_argument(
        "--explain",
        metavar="TEXT",
        help="print the plan and a table of which words gave which role (rules backend)",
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
    if args.explain is not None and args.backend != "rules":
        raise ValueError("--explain needs --backend rules (an LLM gives no word-level reasons)")
    smap = SemanticMap.load(args.map)
    if args.explain is not None:
        return _explain(args.explain, smap)
    if args.json != "-":
        print(json.dumps(parse_instruction(args.json, smap, args.backend, **opts)))
        return 0
    code = 0
    for n, line in enumerate(_lines(), start=1):
        if not line.strip():
            continue
        try:
            if isinstance(line, bytes):
                line = line.decode("utf-8")  # a line that is not UTF-8 fails alone
            plan = parse_instruction(line.strip(), smap, args.backend, **opts)
        except Exception as exc:  # one bad line, whatever its error, must not lose the rest
            print(json.dumps({"error": f"line {n}: {_message(exc)}"}), flush=True)
            code = 1
            continue
        print(json.dumps(plan), flush=True)
    return code


def _lines() -> Any:
    """Lines of stdin, as bytes where it has them (so one undecodable line fails alone)."""
    return getattr(sys.stdin, "buffer", sys.stdin)


def _explain(text: str, smap: Any) -> int:
    """Print the plan, then one row per role: role, the words that gave it, the map name."""
    from lim2n.llm import parse_instruction
    from lim2n.llm.rules import RulesBackend

    plan = parse_instruction(text, smap, "rules")
    print(json.dumps(plan))
    rows = [("role", "words", "map name")]
    for ev in RulesBackend(smap).explain(text):
        name = ev.name or "-"
        if ev.margin is not None:
            name += f" ({ev.margin:g} m)"
        rows.append((ev.role, ev.words or "-", name))
    widths = [max(len(r[k]) for r in rows) for k in range(2)]
    for r in rows:
        print(f"{r[0]:<{widths[0]}}  {r[1]:<{widths[1]}}  {r[2]}".rstrip())
    return 0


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
