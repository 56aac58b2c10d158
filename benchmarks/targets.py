"""Issue 20's targets on Benchmark v2, against what a method measured (``lim2n`` by default).

Run: ``python benchmarks/targets.py --static S --people P [--vip V]``, each a ``summary.json``
that ``python evaluate.py --out OUT`` wrote: S with the Static scenario, P with Pedestrian and
Crowd, and V (optional) a Static run of the following and guiding tests that replaces S's
for them (a run with the people monitor on, where S ran without it). The unseen maps are
every map but ``apartment`` (the one the policy trained on); their rates are pooled by
episode count. Prints a markdown table: each target, the figure, met or short by how much.
A missing or unreadable summary, or one without the scenario, is named; exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from seeds_benchmark import UNSEEN, pooled  # beside this script: the same unseen maps


def rows(
    static: dict[str, Any], people: dict[str, Any], vip: dict[str, Any] | None, method: str
) -> list[tuple[str, float, float, bool]]:
    """(target, figure, goal, whether the figure must be at least the goal) for each of
    issue 20's targets."""
    maps = static["per_map"]
    cells = [maps[m]["static"][method] for m in UNSEEN if m in maps]
    if not cells:
        raise KeyError(f"per_map: any of {', '.join(UNSEEN)}")
    out = [("unseen maps, Static: success", pooled(cells, "success_rate"), 0.90, True)]
    out.append(("unseen maps, Static: collisions", pooled(cells, "collision"), 0.05, False))
    out += [
        (f"unseen maps, Static: {k}", pooled(cells, k), 0.05, False)
        for k in ("alpha", "beta", "gamma")
    ]
    for scenario in ("pedestrian", "crowd"):
        cell = people[scenario][method]
        out.append((f"{scenario.capitalize()}: success", cell["success_rate"], 0.85, True))
        out.append(
            (f"{scenario.capitalize()}: collisions with people", cell["collision_pedestrian"],
             0.05, False)
        )  # fmt: skip
    tests = {"Static": (vip or static)["static"][method]["per_test"]}
    tests |= {sc.capitalize(): people[sc][method]["per_test"] for sc in ("pedestrian", "crowd")}
    for test, verb in (("follow", "following"), ("guide", "guiding")):
        out += [
            (f"{verb}, {name}", t[test]["success_rate"], 0.90, True) for name, t in tests.items()
        ]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--static", type=Path, required=True)
    parser.add_argument("--people", type=Path, required=True)
    parser.add_argument("--vip", type=Path)
    parser.add_argument("--method", default="lim2n")
    args = parser.parse_args(argv)
    try:
        static, people = (json.loads(p.read_text()) for p in (args.static, args.people))
        vip = json.loads(args.vip.read_text()) if args.vip else None
        table = rows(static, people, vip, args.method)
    except (OSError, ValueError) as e:
        print(f"targets: cannot read a summary: {e}", file=sys.stderr)
        return 2
    except KeyError as e:
        print(
            f"targets: a summary lacks {e}: give --static a run with the Static scenario, "
            f"--people one with Pedestrian and Crowd, each with --method {args.method!r}",
            file=sys.stderr,
        )
        return 2
    print("| target | measured | goal | |")
    print("|---|---|---|---|")
    for name, value, goal, at_least in table:
        short = goal - value if at_least else value - goal
        verdict = "met" if short <= 1e-9 else f"short by {100 * short:.1f} points"
        sign = "≥" if at_least else "≤"
        print(f"| {name} | {100 * value:.1f}% | {sign} {100 * goal:.0f}% | {verdict} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
