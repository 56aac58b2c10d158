"""The openai backend's schema dialects against a running LLM server, next to the rules backend.

    .venv/bin/python scripts/llm_server.py start          # prints the base URL
    .venv/bin/python benchmarks/bench_llm_server.py --base-url http://127.0.0.1:PORT/v1
    .venv/bin/python scripts/llm_server.py stop

Runs a fixed set of instructions (every third case of ``tests/data/instructions.yaml``, 31
of them, on the apartment map) through each dialect and prints, per dialect: how many got
an HTTP answer at all (HTTP OK), how many came out as a schema-valid plan (after the one
repair round), how many are correct (the plan the table expects: task, VIP, goal, via,
constraints, or the question it expects), and the latency per instruction (median, p95).
The rules backend runs the same cases. Nothing is cached.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).parent))
from bench_parse import TABLE, correct  # the table's one notion of correct

from lim2n.llm import parse_instruction
from lim2n.llm.openai_backend import LLMError
from lim2n.llm.semantic_map import SemanticMap

DIALECTS = ("openai", "llama.cpp", "none")
NO_HTTP = ("answered HTTP", "cannot reach", "closed the connection", "did not answer within")
"""Words of an LLMError that means no HTTP 200 came back (else the answer was invalid)."""


def cases(step: int = 3) -> list[dict[str, Any]]:
    """The fixed benchmark cases: every ``step``-th case of the instruction table."""
    table: list[dict[str, Any]] = yaml.safe_load(TABLE.read_text())
    return table[::step]


def run(
    backend: str, items: list[dict[str, Any]], smap: SemanticMap, **opts: Any
) -> dict[str, Any]:
    """Counts and latencies of one backend (or dialect) over ``items``."""
    http = valid = right = 0
    times: list[float] = []
    errors: dict[str, int] = {}
    for case in items:
        t0 = time.perf_counter()
        try:
            plan = parse_instruction(case["text"], smap, backend=backend, **opts)
        except LLMError as exc:
            times.append(time.perf_counter() - t0)
            text = str(exc)
            if not any(w in text for w in NO_HTTP):
                http += 1
            key = text[:90]
            errors[key] = errors.get(key, 0) + 1
            continue
        times.append(time.perf_counter() - t0)
        http += 1
        valid += 1
        right += correct(case, plan)
    times.sort()
    return {
        "http": http,
        "valid": valid,
        "right": right,
        "median": statistics.median(times),
        "p95": times[min(len(times) - 1, round(0.95 * (len(times) - 1)))],
        "errors": errors,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base-url", required=True, help="e.g. http://127.0.0.1:8000/v1")
    ap.add_argument("--model", default="smollm2-135m", help="model name the server serves")
    ap.add_argument("--dialects", default=",".join(DIALECTS), help="comma-separated")
    ap.add_argument("--limit", type=int, default=0, help="only the first N cases (0: all)")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per request")
    ap.add_argument("--max-tokens", type=int, default=400, help="answer length bound")
    args = ap.parse_args()
    items = cases()
    if args.limit:
        items = items[: args.limit]
    smap = SemanticMap.load("apartment")
    rows = [("rules", run("rules", items, smap))]
    for dialect in args.dialects.split(","):
        result = run(
            "openai",
            items,
            smap,
            base_url=args.base_url,
            model=args.model,
            schema_dialect=dialect,
            timeout=args.timeout,
            max_tokens=args.max_tokens,
        )
        rows.append((dialect, result))
        print(f"{dialect}: done", file=sys.stderr, flush=True)
    n = len(items)
    print(f"{n} instructions, model {args.model} at {args.base_url}")
    head = f"{'HTTP OK':>8} {'valid':>8} {'correct':>8} {'median s':>9} {'p95 s':>8}"
    print(f"{'backend':<17} {head}")
    for name, r in rows:
        label = name if name == "rules" else f"openai/{name}"
        print(
            f"{label:<17} {r['http']:>4}/{n:<3} {r['valid']:>4}/{n:<3} {r['right']:>4}/{n:<3} "
            f"{r['median']:>9.3f} {r['p95']:>8.3f}"
        )
    for name, r in rows:
        for message, count in sorted(r["errors"].items(), key=lambda kv: -kv[1])[:3]:
            print(f"  {name}: {count} x {message}")


if __name__ == "__main__":
    main()
