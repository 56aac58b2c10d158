"""Rules-backend latency per instruction and accuracy on the instruction table.

    .venv/bin/python benchmarks/bench_parse.py [--repeat 20]

Latency is per ``parse_instruction`` call on a warm map (the free-side points are cached
per map, as in a long-running UI or robot node); the first call, which builds the map's
raster, is reported separately.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import yaml

from lim2n.llm import parse_instruction
from lim2n.llm.semantic_map import SemanticMap

TABLE = Path(__file__).parents[1] / "tests" / "data" / "instructions.yaml"
KINDS = {"po": "potential_obstacle", "sz": "safety_zone"}


def correct(case: dict[str, Any], plan: dict[str, Any]) -> bool:
    """Whether a plan says what the table case expects (see the table's header)."""
    if case.get("clarify"):
        q = (plan["clarify"] or "").lower()
        return bool(q) and all(w.lower() in q for w in case["clarify"])
    return plan["clarify"] is None and {
        "task": plan["task"],
        "vip": plan["vip"],
        "goal": plan["goal"]["name"],
        "via": [v["name"] for v in plan["via"]],
        "constraints": [[c["name"], c["kind"], c["margin"]] for c in plan["constraints"]],
    } == {
        "task": case.get("task", "goto"),
        "vip": case.get("vip"),
        "goal": case.get("goal"),
        "via": case.get("via", []),
        "constraints": [[n, KINDS[k], m] for n, k, m in case.get("constraints", [])],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="timed passes over the table")
    args = ap.parse_args()
    cases = yaml.safe_load(TABLE.read_text())
    t0 = time.perf_counter()
    smap = SemanticMap.load("apartment")
    parse_instruction(cases[0]["text"], smap)
    cold = time.perf_counter() - t0
    for c in cases:  # warm every object's free-side point once
        parse_instruction(c["text"], smap)
    times = []
    for _ in range(args.repeat):
        for c in cases:
            t = time.perf_counter()
            parse_instruction(c["text"], smap)
            times.append(time.perf_counter() - t)
    right = sum(correct(c, parse_instruction(c["text"], smap)) for c in cases)
    times.sort()
    print(f"instructions: {len(cases)} ({args.repeat} passes, {len(times)} calls)")
    print(f"first call (loads map, builds raster): {cold * 1e3:.1f} ms")
    print(f"latency median: {statistics.median(times) * 1e3:.3f} ms  (target < 5 ms)")
    print(f"latency p95:    {times[int(0.95 * (len(times) - 1))] * 1e3:.3f} ms")
    print(f"latency max:    {times[-1] * 1e3:.3f} ms")
    print(f"accuracy: {right}/{len(cases)} = {right / len(cases):.1%}")


if __name__ == "__main__":
    main()
