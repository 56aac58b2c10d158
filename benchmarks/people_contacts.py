"""Who walked into whom: the benchmark's collisions with people, by who closed the gap.

Run: ``python benchmarks/people_contacts.py OUT [OUT ...]``, each OUT a folder that
``python evaluate.py --out OUT`` wrote (its ``episodes.json``). For each scenario and
method: the episodes, the collisions with a person, and how they split by the speeds each
side closed the gap with at the contact (``contact_robot_closing`` and
``contact_person_closing`` of each episode, from ``info["pedestrian_contact"]``):

- *robot drove in*: the robot closed faster than the person;
- *walked into the robot*: the person closed faster (a robot standing or moving away
  included);
- *robot moving away*: of the second, those with the robot's closing speed below -0.05 m/s.

A run older than the contact fields counts its collisions as *unknown*.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any


def split(episodes: list[dict[str, Any]]) -> dict[tuple[str, str], dict[str, Any]]:
    """Per (scenario, method): counts of episodes, collisions with people and their split."""
    out: dict[tuple[str, str], dict[str, Any]] = defaultdict(
        lambda: {
            "episodes": 0,
            "people": 0,
            "robot": 0,
            "person": 0,
            "away": 0,
            "unknown": 0,
            "robot_speeds": [],
            "person_speeds": [],
        }
    )
    for e in episodes:
        row = out[(str(e.get("scenario", "?")), str(e.get("method", "?")))]
        row["episodes"] += 1
        if not e.get("collision_pedestrian"):
            continue
        row["people"] += 1
        robot, person = e.get("contact_robot_closing"), e.get("contact_person_closing")
        if robot is None or person is None:
            row["unknown"] += 1
            continue
        row["robot_speeds"].append(robot)
        row["person_speeds"].append(person)
        if robot > person:
            row["robot"] += 1
        else:
            row["person"] += 1
            row["away"] += robot < -0.05
    return out


def _pct(part: int, whole: int) -> str:
    return f"{100 * part / whole:.0f}%" if whole else "-"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="+", type=Path, help="folders evaluate.py --out wrote")
    args = parser.parse_args(argv)
    for folder in args.out:
        path = folder / "episodes.json"
        try:
            episodes = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            print(f"people_contacts.py: {path}: cannot read it ({exc})", file=sys.stderr)
            return 2
        if not isinstance(episodes, list):
            print(f"people_contacts.py: {path}: not a benchmark's episodes list", file=sys.stderr)
            return 2
        print(f"## {folder}")
        print(
            "| scenario | method | episodes | with people | robot drove in | walked into the "
            "robot | (robot moving away) | median closing robot / person (m/s) |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for (scenario, method), r in sorted(split(episodes).items()):
            if not r["people"]:
                continue
            n = r["people"] - r["unknown"]
            medians = (
                f"{statistics.median(r['robot_speeds']):.2f} / "
                f"{statistics.median(r['person_speeds']):.2f}"
                if n
                else "-"
            )
            print(
                f"| {scenario} | {method} | {r['episodes']} | {r['people']} "
                f"({_pct(r['people'], r['episodes'])}) | {_pct(r['robot'], n)} | "
                f"{_pct(r['person'], n)} | {_pct(r['away'], n)} | {medians} |"
                + (f" {r['unknown']} unknown" if r["unknown"] else "")
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
