"""Two benchmark runs on the same episodes, side by side: what a change did, with McNemar's test.

Run: ``python benchmarks/paired_runs.py BASE NEW [--by map|task|test]``, each a folder
that ``python evaluate.py --out`` wrote (its ``episodes.json``, or the ``episodes.jsonl``
journal of a run still going or stopped). Episodes pair by map, scenario, method, test and
seed; those in only one run are left out and counted, so NEW may be a run of fewer seeds or
fewer scenarios than BASE (``--episodes 20`` against a run of 50). Printed per group
(scenario and method, then ``--by``'s key if given): the pairs, success, collisions with
people and all collisions in each run, each outcome's discordant pairs (better, worse) and
McNemar's exact p-value, and the mean time to goal of the successes.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from lim2n.bench.stats import paired

KEY = ("map", "scenario", "method", "test", "seed")
OUTCOMES = ("success", "collision_pedestrian", "collision")
"""What is compared; success is better higher, the two collisions lower."""


def load(folder: Path) -> list[dict[str, Any]]:
    """The episodes of a benchmark run folder (``episodes.json``, else the journal)."""
    whole = folder / "episodes.json"
    if whole.is_file():
        episodes = json.loads(whole.read_text(encoding="utf-8"))
        if not isinstance(episodes, list):
            raise ValueError(f"{whole}: not a benchmark's list of episodes")
        return episodes
    journal = folder / "episodes.jsonl"
    if not journal.is_file():
        raise ValueError(f"{folder}: has neither episodes.json nor episodes.jsonl")
    lines = journal.read_text(encoding="utf-8").splitlines()
    rows = [json.loads(line) for line in lines if line.strip()]
    return [r for r in rows if "format" not in r]  # the first line names the run


def _index(episodes: list[dict[str, Any]], which: str) -> dict[tuple[str, ...], dict[str, Any]]:
    """``episodes`` by :data:`KEY`; ValueError on an episode twice (two runs in one folder)."""
    out: dict[tuple[str, ...], dict[str, Any]] = {}
    for e in episodes:
        key = tuple(str(e[k]) for k in KEY)
        if key in out:
            raise ValueError(f"{which} has the episode {dict(zip(KEY, key, strict=True))} twice")
        out[key] = e
    return out


def pair(
    base: list[dict[str, Any]], new: list[dict[str, Any]], by: str | None = None
) -> tuple[dict[tuple[str, ...], list[tuple[dict[str, Any], dict[str, Any]]]], int, int]:
    """The episodes of both runs paired by :data:`KEY`, grouped by scenario, method and
    ``by``; and how many of ``base`` and of ``new`` found no partner."""
    index = _index(base, "the base run")
    groups: dict[tuple[str, ...], list[tuple[dict[str, Any], dict[str, Any]]]] = defaultdict(list)
    matched = 0
    for key, e in _index(new, "the new run").items():
        partner = index.get(key)
        if partner is None:
            continue
        matched += 1
        group = (str(e["scenario"]), str(e["method"])) + ((str(e[by]),) if by else ())
        groups[group].append((partner, e))
    return dict(groups), len(base) - matched, len(new) - matched


def _time(runs: list[dict[str, Any]]) -> str:
    times = [float(r["time_s"]) for r in runs if r.get("success")]
    return f"{sum(times) / len(times):.1f}" if times else "-"


def table(groups: dict[tuple[str, ...], list[tuple[dict[str, Any], dict[str, Any]]]]) -> str:
    """The comparison as a markdown table."""
    head = ["group", "pairs"]
    for o in OUTCOMES:
        head += [f"{o} base → new", f"{o} better / worse (p)"]
    head += ["time to goal (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for group, pairs in sorted(groups.items()):
        row = [" ".join(group), str(len(pairs))]
        for o in OUTCOMES:
            a = [bool(b.get(o)) for b, _ in pairs]
            b = [bool(n.get(o)) for _, n in pairs]
            t = paired(b, a)  # new against base: only_a = where new has the outcome alone
            better, worse = (
                (t["only_a"], t["only_b"]) if o == "success" else (t["only_b"], t["only_a"])
            )
            row += [
                f"{100 * sum(a) / len(a):.1f} → {100 * sum(b) / len(b):.1f}",
                f"{better} / {worse} ({t['p_mcnemar']:.2g})",
            ]
        row.append(f"{_time([b for b, _ in pairs])} → {_time([n for _, n in pairs])}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="the run before the change")
    parser.add_argument("new", type=Path, help="the run after it")
    parser.add_argument("--by", choices=["map", "task", "test"], help="split each group further")
    args = parser.parse_args(argv)
    try:
        base, new = load(args.base), load(args.new)
        groups, base_only, new_only = pair(base, new, args.by)
    except (OSError, UnicodeDecodeError, ValueError, KeyError) as exc:
        print(f"paired_runs.py: {exc}", file=sys.stderr)
        return 2
    if not groups:
        print(
            f"paired_runs.py: no episode of {args.new} has a partner in {args.base}: pair runs "
            "of the same maps, tests and seeds",
            file=sys.stderr,
        )
        return 2
    print(f"{args.base} → {args.new}: {sum(map(len, groups.values()))} pairs")
    print(f"({base_only} episodes only in the base run, {new_only} only in the new one)\n")
    print(table(groups))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
