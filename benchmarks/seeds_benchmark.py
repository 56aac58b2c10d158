"""Benchmark v2 over several seeds: the issue-20 targets, each run and their mean ± sd.

Run: ``python benchmarks/seeds_benchmark.py OUT [OUT ...] [--method lim2n]``, where each OUT
is a folder ``evaluate.py --out OUT`` wrote (its ``summary.json``), one per trained seed.
Printed, per scenario, as a Markdown table: success and collisions on the maps the policy
never saw (every test pooled over ``doorway_flat``, ``l_flat`` and ``studio``), alpha, beta
and gamma there, collisions with people, following and guiding success (every map), and
success on the apartment, the map of the paper (and of the shipped policy's training).
A missing or unreadable summary is named, exit status 2.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

UNSEEN = ("doorway_flat", "l_flat", "studio")
TRAINED_ON = "apartment"
COLUMNS = (
    ("unseen success", "success_rate", "unseen"),
    ("unseen collisions", "collision", "unseen"),
    ("alpha", "alpha", "unseen"),
    ("beta", "beta", "unseen"),
    ("gamma", "gamma", "unseen"),
    ("with people", "collision_pedestrian", "all"),
    ("follow", "success_rate", "follow"),
    ("guide", "success_rate", "guide"),
    ("apartment success", "success_rate", TRAINED_ON),
)


def pooled(cells: list[dict[str, Any]], key: str) -> float:
    """The rate ``key`` over ``cells`` (summaries with ``episodes``), weighted by episodes."""
    n = sum(c["episodes"] for c in cells)
    return sum(c[key] * c["episodes"] for c in cells) / n


def figures(summary: dict[str, Any], scenario: str, method: str) -> dict[str, float]:
    """Each column of :data:`COLUMNS` for one run's ``scenario`` and ``method``."""
    maps = summary["per_map"]
    out = {}
    for name, key, where in COLUMNS:
        if where == "unseen":
            cells = [maps[m][scenario][method] for m in UNSEEN if m in maps]
        elif where == "all":
            cells = [summary[scenario][method]]
        elif where in ("follow", "guide"):
            cells = [summary[scenario][method]["per_test"][where]]
        else:
            cells = [maps[where][scenario][method]]
        out[name] = pooled(cells, key)
    return out


def table(summaries: dict[str, dict[str, Any]], method: str) -> str:
    """Markdown: a row per scenario and run, and the mean ± sd over the runs."""
    head = "| scenario | run | " + " | ".join(name for name, _, _ in COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 2)]
    scenarios = [
        s for s in ("static", "pedestrian", "crowd") if all(s in x for x in summaries.values())
    ]
    for scenario in scenarios:
        rows = {run: figures(s, scenario, method) for run, s in summaries.items()}
        for run, row in rows.items():
            cells = " | ".join(f"{100 * row[name]:.0f}" for name, _, _ in COLUMNS)
            lines.append(f"| {scenario} | {run} | {cells} |")
        if len(rows) > 1:
            cells = " | ".join(
                f"{100 * statistics.mean(r[name] for r in rows.values()):.0f} ± "
                f"{100 * statistics.stdev(r[name] for r in rows.values()):.0f}"
                for name, _, _ in COLUMNS
            )
            lines.append(f"| {scenario} | mean ± sd | {cells} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="evaluate.py --out folders")
    parser.add_argument("--method", default="lim2n")
    args = parser.parse_args(argv)
    summaries = {}
    for run in args.runs:
        path = run / "summary.json"
        try:
            summaries[run.name] = json.loads(path.read_text())
            figures(summaries[run.name], next(iter(summaries[run.name])), args.method)
        except (OSError, ValueError, KeyError, StopIteration) as exc:
            print(
                f"{path}: not a Benchmark v2 summary with {args.method!r} ({exc!r})",
                file=sys.stderr,
            )
            return 2
    print(table(summaries, args.method))
    return 0


if __name__ == "__main__":
    sys.exit(main())
