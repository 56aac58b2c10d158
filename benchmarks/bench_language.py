"""Score a language backend on the corpus: accuracy per split and per role, and latency.

    .venv/bin/python benchmarks/bench_language.py [--backend rules] [--misses 10] [--json OUT]
    .venv/bin/python benchmarks/bench_language.py --backend openai \\
        --base-url http://127.0.0.1:8080/v1 [--model NAME] [--schema-dialect llama.cpp]

Each corpus line (``tests/data/language/*.jsonl``) is parsed with
:func:`lim2n.llm.parse_instruction` and its plan compared with the gold labels, role by role:

* task, VIP, goal, ordered via, constraint set (kind + name), margins (each within 5 cm):
  scored on the lines where no question is expected;
* pick-up: on lines with a pick-up place (and no question expected), that the plan asks
  nothing and the pick-up place is neither its goal nor a via point;
* clarification: asked exactly when expected (on every line);
* fully right: the expected question is asked, or none is and every role is right.

``--limit N`` scores only the first N lines of each split (a quick look); ``--split`` picks
splits. Nothing here tunes anything: the held-out splits are only measured.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from language_corpus import OUT, load_jsonl, map_ref_path

from lim2n.errors import InputError
from lim2n.llm import BACKENDS, parse_instruction
from lim2n.llm.semantic_map import SemanticMap

SPLITS = ("dev", "heldout_templates", "heldout_map", "heldout_handwritten")
ROLES = (
    "task",
    "vip",
    "goal",
    "via",
    "constraints",
    "margins",
    "pickup",
    "clarification",
    "fully_right",
)
MARGIN_TOLERANCE = 0.05
"""Metres a margin may differ from the gold one."""


def score_line(gold: dict[str, Any], plan: dict[str, Any]) -> dict[str, bool | None]:
    """Per role: right (True), wrong (False) or not scored on this line (None)."""
    asked = bool(plan.get("clarify"))
    expect = bool(gold["clarify"])
    out: dict[str, bool | None] = dict.fromkeys(ROLES)
    out["clarification"] = asked == expect
    goal = (plan.get("goal") or {}).get("name")
    via = [v.get("name") for v in plan.get("via") or []]
    if gold.get("pickup") and not expect:
        out["pickup"] = not asked and gold["pickup"] not in [goal, *via]
    if expect:
        out["fully_right"] = asked
        return out
    got = {(c.get("kind"), c.get("name")): c.get("margin") for c in plan.get("constraints") or []}
    want = {(c["kind"], c["name"]): c["margin"] for c in gold["constraints"]}
    out["task"] = plan.get("task") == gold["task"]
    out["vip"] = plan.get("vip") == gold["vip"]
    out["goal"] = goal == gold["goal"]
    out["via"] = via == gold["via"]
    out["constraints"] = set(got) == set(want)
    if want:
        out["margins"] = all(
            k in got
            and isinstance(got[k], int | float)
            and math.isfinite(got[k])
            and abs(got[k] - m) <= MARGIN_TOLERANCE
            for k, m in want.items()
        )
    out["fully_right"] = not asked and all(
        out[r] is not False for r in ROLES if r not in ("clarification", "fully_right")
    )
    return out


def run_split(
    lines: Sequence[dict[str, Any]], backend: str, options: dict[str, Any]
) -> dict[str, Any]:
    """Parse and score every line; per-role counts, latencies and the misses."""
    right = dict.fromkeys(ROLES, 0)
    scored = dict.fromkeys(ROLES, 0)
    times: list[float] = []
    misses: list[dict[str, Any]] = []
    maps: dict[str, SemanticMap] = {}
    for line in lines:
        ref = line["map"]
        if ref not in maps:
            maps[ref] = SemanticMap.load(map_ref_path(ref))
            parse_instruction("go", maps[ref], backend, **options)  # warm the map's raster
        t0 = time.perf_counter()
        try:
            plan = parse_instruction(line["text"], maps[ref], backend, **options)
            error = None
        except Exception as exc:  # a backend failure is a miss on every role, not a stop
            plan, error = {}, f"{type(exc).__name__}: {exc}"
        times.append(time.perf_counter() - t0)
        roles = score_line(line["gold"], plan)
        for r, ok in roles.items():
            if ok is not None:
                scored[r] += 1
                right[r] += bool(ok)
        if not roles["fully_right"]:
            wrong = [r for r, ok in roles.items() if ok is False and r != "fully_right"]
            misses.append(
                {
                    "id": line.get("id"),
                    "text": line["text"],
                    "map": ref,
                    "wrong": wrong,
                    "gold": line["gold"],
                    "plan": _brief(plan),
                    "error": error,
                }
            )
    return {
        "n": len(lines),
        "accuracy": {r: (right[r] / scored[r] if scored[r] else None) for r in ROLES},
        "scored": scored,
        "latency_ms": {
            "median": 1000 * statistics.median(times) if times else None,
            "p95": 1000 * _p95(times) if times else None,
        },
        "misses": misses,
    }


def _p95(times: list[float]) -> float:
    s = sorted(times)
    return s[min(len(s) - 1, math.ceil(0.95 * len(s)) - 1)]


def _brief(plan: dict[str, Any]) -> dict[str, Any]:
    if not plan:
        return {}
    return {
        "task": plan.get("task"),
        "vip": plan.get("vip"),
        "goal": (plan.get("goal") or {}).get("name"),
        "via": [v.get("name") for v in plan.get("via") or []],
        "constraints": [
            [c.get("kind"), c.get("name"), c.get("margin")] for c in plan.get("constraints") or []
        ],
        "clarify": plan.get("clarify"),
    }


def report(results: dict[str, dict[str, Any]], misses: int) -> str:
    """The printed table: one line per role, one column per split, then latency and misses."""
    names = list(results)
    width = max(12, *(len(n) for n in names))
    rows = [f"{'role':<14}" + "".join(f"{n:>{width + 2}}" for n in names)]
    rows.append(f"{'instructions':<14}" + "".join(f"{results[n]['n']:>{width + 2}}" for n in names))
    for r in ROLES:
        cells = []
        for n in names:
            acc, k = results[n]["accuracy"][r], results[n]["scored"][r]
            cells.append(f"{'-' if acc is None else f'{100 * acc:.1f}% ({k})':>{width + 2}}")
        rows.append(f"{r:<14}" + "".join(cells))
    for stat in ("median", "p95"):
        cells = []
        for n in names:
            ms = results[n]["latency_ms"][stat]
            cells.append(f"{'-' if ms is None else f'{ms:.2f} ms':>{width + 2}}")
        rows.append(f"{'latency ' + stat:<14}" + "".join(cells))
    if misses:
        for n in names:
            shown = results[n]["misses"][:misses]
            rows.append(f"\nfirst {len(shown)} misses in {n}:")
            for m in shown:
                rows.append(f"  [{m['id']}] {m['text']}  ({m['map']})")
                rows.append(
                    f"      wrong: {', '.join(m['wrong']) or '-'}; got {json.dumps(m['plan'])}"
                )
                if m["error"]:
                    rows.append(f"      error: {m['error']}")
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="rules", help="rules (default) or openai")
    ap.add_argument("--base-url", help="openai backend: the server, e.g. http://127.0.0.1:8080/v1")
    ap.add_argument("--model", help="openai backend: the model name")
    ap.add_argument("--schema-dialect", help="openai backend: how the server takes the schema")
    ap.add_argument("--corpus", type=Path, default=OUT, help="folder of the JSONL files")
    ap.add_argument("--split", action="append", choices=SPLITS, help="only these splits")
    ap.add_argument("--limit", type=int, default=0, help="only the first N lines of each split")
    ap.add_argument("--misses", type=int, default=0, help="list the first N misses per split")
    ap.add_argument("--json", dest="json_out", help="write the figures to this file ('-': stdout)")
    args = ap.parse_args(argv)
    if args.backend not in BACKENDS:
        ap.error(f"--backend must be one of {', '.join(BACKENDS)}, got {args.backend!r}")
    options: dict[str, Any] = {}
    for key in ("base_url", "model", "schema_dialect"):
        if getattr(args, key):
            if args.backend == "rules":
                ap.error(f"--{key.replace('_', '-')} is an option of the openai backend")
            options[key] = getattr(args, key)
    if args.limit < 0 or args.misses < 0:
        ap.error("--limit and --misses must be >= 0")
    results: dict[str, dict[str, Any]] = {}
    t0 = time.perf_counter()
    for split in args.split or SPLITS:
        path = args.corpus / f"{split}.jsonl"
        if not path.is_file():
            print(f"{path}: missing, skipped", file=sys.stderr)
            continue
        try:
            lines = load_jsonl(path)
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            ap.error(str(exc))
        if args.limit:
            lines = lines[: args.limit]
        try:
            results[split] = run_split(lines, args.backend, options)
        except InputError as exc:  # a map that does not load, a bad backend option
            ap.error(f"{split}: {exc}")
    if not results:
        ap.error(f"no corpus files in {args.corpus}")
    print(f"backend {args.backend}, corpus {args.corpus}, {time.perf_counter() - t0:.1f} s")
    print(report(results, args.misses))
    if args.json_out:
        figures = {"backend": args.backend, "options": options, "splits": results}
        text = json.dumps(figures, indent=1)
        if args.json_out == "-":
            print(text)
        else:
            Path(args.json_out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
