"""Issue 20's targets on Benchmark v2, against what a method measured (``lim2n`` by default).

Run: ``python benchmarks/targets.py --static S --people P [--vip V]``, each a ``summary.json``
that ``python evaluate.py --out OUT`` wrote: S with the Static scenario, P with Pedestrian and
Crowd, and V (optional) a Static run of the following and guiding tests that replaces S's
for them (a run with the people monitor on, where S ran without it). The unseen maps are
every map but ``apartment`` (the one the policy trained on); their rates are pooled by
episode count. Prints a markdown table: each target, the figure, met or short by how much.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

TRAINED_ON = "apartment"


def pooled(cells: list[dict[str, Any]], key: str) -> float:
    """The rate ``key`` over ``cells`` (summaries with ``episodes``), weighted by episodes."""
    n = sum(c["episodes"] for c in cells)
    return sum(c[key] * c["episodes"] for c in cells) / n


def rows(static: dict, people: dict, vip: dict | None, method: str) -> list[tuple]:
    """(target, figure, goal, at least?) for each of issue 20's targets."""
    unseen = [m for m in static["per_map"] if m != TRAINED_ON]
    cells = [static["per_map"][m]["static"][method] for m in unseen]
    out: list[tuple] = [
        ("unseen maps, Static: success", pooled(cells, "success_rate"), 0.90, True),
        ("unseen maps, Static: collisions", pooled(cells, "collision"), 0.05, False),
    ]
    for key in ("alpha", "beta", "gamma"):
        out.append((f"unseen maps, Static: {key}", pooled(cells, key), 0.05, False))
    for scenario in ("pedestrian", "crowd"):
        s = people[scenario][method]
        name = scenario.capitalize()
        out.append((f"{name}: success", s["success_rate"], 0.85, True))
        out.append((f"{name}: collisions with people", s["collision_pedestrian"], 0.05, False))
    for test in ("follow", "guide"):
        verb = "following" if test == "follow" else "guiding"
        source = vip if vip is not None else static
        tests = [("Static", source["static"][method]["per_test"][test])]
        tests += [
            (sc.capitalize(), people[sc][method]["per_test"][test])
            for sc in ("pedestrian", "crowd")
        ]
        for name, s in tests:
            out.append((f"{verb}, {name}", s["success_rate"], 0.90, True))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--static", type=Path, required=True)
    parser.add_argument("--people", type=Path, required=True)
    parser.add_argument("--vip", type=Path)
    parser.add_argument("--method", default="lim2n")
    args = parser.parse_args()

    def load(path: Path) -> dict:
        return json.loads(path.read_text())

    vip = load(args.vip) if args.vip else None
    table = rows(load(args.static), load(args.people), vip, args.method)
    print("| target | measured | goal | |")
    print("|---|---|---|---|")
    for name, value, goal, at_least in table:
        short = goal - value if at_least else value - goal
        verdict = "met" if short <= 1e-9 else f"short by {100 * short:.1f} points"
        sign = "≥" if at_least else "≤"
        print(f"| {name} | {100 * value:.1f}% | {sign} {100 * goal:.0f}% | {verdict} |")


if __name__ == "__main__":
    main()
