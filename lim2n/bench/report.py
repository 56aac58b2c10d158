"""The benchmark's report: ``summary.json`` in DESIGN.md's contract, ``results.md``'s tables."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.bench.figures import figures
from lim2n.bench.runner import METHODS, EvalConfig, order_of_test
from lim2n.metrics import summarise


def summarise_runs(results: list[dict[str, Any]], tests: Iterable[str]) -> dict[str, Any]:
    """``summary.json`` in DESIGN.md's contract: scenario -> method -> rates and per-test rates.

    The top-level rates of a method cover the six tests (``tests``); the following and
    guiding tests appear under ``per_test`` only.
    """
    tests = list(tests)
    out: dict[str, Any] = {}
    for r in results:
        out.setdefault(r["scenario"], {}).setdefault(r["method"], [])
    for scenario, methods in out.items():
        for method in list(methods):
            runs = [r for r in results if r["scenario"] == scenario and r["method"] == method]
            six = [r for r in runs if r["test"] in tests]
            block = _contract(summarise(six) if six else summarise(runs))
            block["per_test"] = {
                t: _contract(summarise([r for r in runs if r["test"] == t]))
                for t in sorted({r["test"] for r in runs}, key=order_of_test)
            }
            methods[method] = block
    return out


def _contract(s: dict[str, Any]) -> dict[str, Any]:
    keys = ("success_rate", "alpha", "beta", "gamma", "collision", "timeout", "episodes")
    out = {k: s[k] for k in keys}
    out.update(
        {
            "completed": s["completed"],
            "collision_pedestrian": s["collision_pedestrian"],
            "time_to_goal_s": s["time_to_goal_s"],
            "path_length_m": s["path_length_m"],
        }
    )
    return out


def write_report(cfg: EvalConfig, results: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """Write ``summary.json``, ``episodes.json``, ``results.md`` and the figures to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise_runs(results, cfg.tests)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "episodes.json").write_text(json.dumps(results) + "\n")
    lines = [
        "# Benchmark results",
        "",
        f"{cfg.episodes} episodes per test, seeds {cfg.seed}..{cfg.seed + cfg.episodes - 1}; "
        f"told: {cfg.told}; model: `{cfg.model}`"
        + (f"; env: {', '.join(f'`{s}`' for s in cfg.env)}." if cfg.env else "."),
        "",
        "## Failure rates over the six tests (the paper's table)",
        "",
        "| scenario | method | success | alpha | beta | gamma | collision | timeout |"
        " time to goal (s) | path (m) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for scenario, methods in summary.items():
        for method, s in methods.items():
            lines.append(
                f"| {scenario} | {method} | {_pct(s['success_rate'])} | {_pct(s['alpha'])} | "
                f"{_pct(s['beta'])} | {_pct(s['gamma'])} | {_pct(s['collision'])} | "
                f"{_pct(s['timeout'])} | {_num(s['time_to_goal_s'])} | {_num(s['path_length_m'])} |"
            )
    lines += ["", "## Success rate per test", ""]
    for scenario, methods in summary.items():
        tests = list(next(iter(methods.values()))["per_test"])
        lines += [
            f"### {scenario}",
            "",
            "| method | " + " | ".join(tests) + " |",
            "|---|" + "---|" * len(tests),
        ]
        for method, s in methods.items():
            row = " | ".join(_pct(s["per_test"][t]["success_rate"]) for t in tests)
            lines.append(f"| {method} | {row} |")
        lines.append("")
    lines += _task_lines(results)
    lines += _social_lines(results)
    (out / "results.md").write_text("\n".join(lines) + "\n")
    figures(summary, results, out)
    return summary


def _task_lines(results: list[dict[str, Any]]) -> list[str]:
    """Following and guiding: success, time, share of time in the follow band, VIP distance."""
    rows = [
        "## Following and guiding",
        "",
        "| scenario | test | method | success | time (s) | time in follow band |"
        " mean robot-VIP distance (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    keys = sorted(
        {(r["scenario"], r["test"], r["method"]) for r in results if r["task"] != "goto"},
        key=lambda k: (k[0] != "static", order_of_test(k[1]), METHODS.index(k[2])),
    )
    for scenario, test, method in keys:
        runs = [
            r
            for r in results
            if (r["scenario"], r["test"], r["method"]) == (scenario, test, method)
        ]
        vip = [r["mean_vip_distance"] for r in runs if r["mean_vip_distance"] is not None]
        band = (
            _num(float(np.mean([r["follow_band_fraction"] for r in runs])), 2)
            if test == "follow"
            else "—"
        )
        rows.append(
            f"| {scenario} | {test} | {method} | {_pct(np.mean([r['success'] for r in runs]))} | "
            f"{_num(float(np.mean([r['time_s'] for r in runs])))} | {band} | "
            f"{_num(float(np.mean(vip)), 2) if vip else '—'} |"
        )
    return [*rows, ""]


def _social_lines(results: list[dict[str, Any]]) -> list[str]:
    rows = [
        "## Social metrics",
        "",
        "| scenario | method | min distance to people (m) |"
        " personal-space intrusions (share of steps) |",
        "|---|---|---|---|",
    ]
    seen = set()
    for r in results:
        key = (r["scenario"], r["method"])
        if key in seen:
            continue
        seen.add(key)
        runs = [x for x in results if (x["scenario"], x["method"]) == key]
        d = [
            x["min_pedestrian_distance"]
            for x in runs
            if math.isfinite(x["min_pedestrian_distance"])
        ]
        intr = [x["intrusion_share"] for x in runs]
        rows.append(
            f"| {key[0]} | {key[1]} | {_contact(min(d)) if d else 'no people'} | "
            f"{_num(float(np.mean(intr)), 3)} |"
        )
    return [*rows, ""]


def _contact(d: float) -> str:
    return "0 (contact)" if d <= 0 else f"{d:.2f}"


def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.0f}%"


def _num(v: float | None, digits: int = 1) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


__all__ = ["summarise_runs", "write_report"]
