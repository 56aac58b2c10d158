"""The benchmark's report: ``summary.json`` in DESIGN.md's contract, ``results.md``'s tables.

``summary.json`` is ``scenario -> method -> block`` over every map and test of the run, and
``per_map -> map -> scenario -> method -> block`` for each map. A block holds the rates
(``success_rate``, ``alpha``, ``beta``, ``gamma``, ``collision``, ``timeout``, ``completed``,
``collision_pedestrian``), each with its 95% bootstrap interval ``<rate>_ci95``; the number
of episodes; time and path of the successful episodes; the social and task metrics of
:data:`lim2n.metrics.MEAN_KEYS`; ``per_test`` (test -> the same block); and at the top
level ``paired`` (other method -> :func:`lim2n.bench.stats.paired` on the same episodes).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from lim2n.bench.figures import figures
from lim2n.bench.runner import EvalConfig, order_of_method, order_of_test
from lim2n.bench.stats import paired, rate_ci
from lim2n.envs.scenarios import DEFAULT_MAP
from lim2n.metrics import MEAN_KEYS, summarise

RATES = (
    "success_rate",
    "alpha",
    "beta",
    "gamma",
    "collision",
    "timeout",
    "completed",
    "collision_pedestrian",
)
"""The rates of a block, each with ``<rate>_ci95``."""
_FLAG = {"success_rate": "success"}  # the episode key of a rate, where the names differ


def summarise_runs(
    results: list[dict[str, Any]], tests: Iterable[str] | None = None
) -> dict[str, Any]:
    """``summary.json`` in DESIGN.md's contract (see the module docstring). ``tests``
    limits the tests the blocks cover (default: every test of ``results``; following and
    guiding count like the six)."""
    results = with_maps(results)
    if tests is not None:
        keep = set(tests)
        results = [r for r in results if r["test"] in keep]
    out: dict[str, Any] = {}
    for scenario, runs in _groups(results, "scenario").items():
        out[scenario] = {
            method: _block(these, ("map", "test")) for method, these in _by_method(runs).items()
        }
        for method, block in out[scenario].items():
            block["paired"] = {
                other: _paired(runs, method, other) for other in out[scenario] if other != method
            }
    out["per_map"] = {
        map_name: {
            scenario: {method: _block(these, ("test",)) for method, these in _by_method(s).items()}
            for scenario, s in _groups(runs, "scenario").items()
        }
        for map_name, runs in _groups(results, "map").items()
    }
    return out


def with_maps(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``results`` with each episode's ``map``: episodes of a run before the map suite have
    none, and were all on the default map."""
    return [r if "map" in r else {**r, "map": DEFAULT_MAP} for r in results]


def _groups(results: list[dict[str, Any]], key: str) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        out.setdefault(r[key], []).append(r)
    return out


def _by_method(runs: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    groups = _groups(runs, "method")
    return {m: groups[m] for m in sorted(groups, key=order_of_method)}


def _block(runs: list[dict[str, Any]], strata: tuple[str, ...]) -> dict[str, Any]:
    """Rates with their intervals (resampled within ``strata`` cells), means, per test."""
    block = _rates(runs, strata)
    block["per_test"] = {
        t: _rates(these, ("map",))
        for t, these in sorted(_groups(runs, "test").items(), key=lambda kv: order_of_test(kv[0]))
    }
    return block


def _rates(runs: list[dict[str, Any]], strata: tuple[str, ...]) -> dict[str, Any]:
    s = summarise(runs)
    cells = [tuple(r[k] for k in strata) for r in runs]
    out: dict[str, Any] = {}
    for rate in RATES:
        out[rate] = s[rate]
        out[f"{rate}_ci95"] = rate_ci([r[_FLAG.get(rate, rate)] for r in runs], cells)
    out["episodes"] = s["episodes"]
    out["time_to_goal_s"] = s["time_to_goal_s"]
    out["path_length_m"] = s["path_length_m"]
    out.update({k: s[k] for k in MEAN_KEYS})
    return out


def _paired(runs: list[dict[str, Any]], a: str, b: str) -> dict[str, Any]:
    """Success of ``a`` against ``b`` on the episodes both ran (same map, test and seed)."""

    def key(r: dict[str, Any]) -> tuple[Any, ...]:
        return (r["map"], r["test"], r["seed"])

    theirs = {key(r): r["success"] for r in runs if r["method"] == b}
    pairs = [(r["success"], theirs[key(r)]) for r in runs if r["method"] == a and key(r) in theirs]
    return paired([p[0] for p in pairs], [p[1] for p in pairs])


# -- results.md ---------------------------------------------------------------------------
def write_report(cfg: EvalConfig, results: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """Write ``summary.json``, ``episodes.json``, ``results.md`` and the figures to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    results = with_maps(results)
    summary = summarise_runs(results)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "episodes.json").write_text(json.dumps(results) + "\n")
    (out / "results.md").write_text("\n".join(report_lines(cfg, summary)) + "\n")
    figures(summary, results, out)
    return summary


def report_lines(cfg: EvalConfig, summary: dict[str, Any]) -> list[str]:
    """``results.md``: every rate with its 95% interval."""
    scenarios = {k: v for k, v in summary.items() if k != "per_map"}
    maps = list(summary.get("per_map", {}))
    tests = (*cfg.tests, *cfg.extra_tests)
    lines = [
        "# Benchmark results",
        "",
        f"Maps: {', '.join(maps)}. Tests: {', '.join(tests)}. {cfg.episodes} episodes per "
        f"map, scenario, test and method (seeds {cfg.seed}..{cfg.seed + cfg.episodes - 1}, "
        f"the same for every method); told: {cfg.told}; model: `{cfg.model}`"
        + (f"; env: {', '.join(f'`{s}`' for s in cfg.env)}." if cfg.env else "."),
        "",
        "Rates are in % with their 95% stratified bootstrap interval in brackets (episodes "
        "resampled within each map and test). An interval of a single value means every "
        "episode of every cell ended the same way; it does not mean certainty.",
        "",
        "## All maps together",
        "",
    ]
    lines += _rate_table([(sc, m, b) for sc, ms in scenarios.items() for m, b in ms.items()])
    lines += ["", "### Social and task metrics", ""]
    lines += _metric_table([(sc, m, b) for sc, ms in scenarios.items() for m, b in ms.items()])
    lines += ["", "### Paired comparisons (success, same episodes)", ""]
    lines += [
        "| scenario | method | against | pairs | difference (points) | only this one | "
        "only the other | McNemar p |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sc, ms in scenarios.items():
        names = list(ms)
        for i, m in enumerate(names):
            for other in names[i + 1 :]:
                p = ms[m]["paired"][other]
                lo, hi = p["diff_ci95"]
                lines.append(
                    f"| {sc} | {m} | {other} | {p['pairs']} | {100 * p['diff']:+.0f} "
                    f"[{100 * lo:+.0f}, {100 * hi:+.0f}] | {p['only_a']} | {p['only_b']} | "
                    f"{_p(p['p_mcnemar'])} |"
                )
    lines += ["", "### Success per test", ""]
    lines += _test_table([(sc, m, b) for sc, ms in scenarios.items() for m, b in ms.items()], tests)
    lines += _paper_lines(summary)
    lines += _unseen_lines(summary)
    for map_name in maps:
        per = summary["per_map"][map_name]
        rows = [(sc, m, b) for sc, ms in per.items() for m, b in ms.items()]
        lines += ["", f"## {map_name}", ""]
        lines += _rate_table(rows)
        lines += ["", "Success per test:", ""]
        lines += _test_table(rows, tests)
        lines += ["", "Social and task metrics:", ""]
        lines += _metric_table(rows)
    return lines


_TABLE_RATES = (
    "success_rate",
    "alpha",
    "beta",
    "gamma",
    "collision",
    "collision_pedestrian",
    "timeout",
)


PAPER_TABLE_I = {
    ("static", "lim2n"): (0.033, 0.225, 0.117),
    ("static", "rl_without_ci"): (0.20, 0.75, 0.367),
    ("static", "planner_with_ci"): (0.20, 0.175, 0.183),
    ("pedestrian", "lim2n"): (0.267, 0.125, 0.233),
    ("pedestrian", "rl_without_ci"): (0.367, 0.825, 0.45),
    ("pedestrian", "planner_with_ci"): (0.433, 0.10, 0.383),
}
"""The paper's Table I (failure rates alpha, beta, gamma in its two simulated scenarios) by
our scenario and method; its third method, manual control with constraint information,
stands beside ``planner_with_ci``, which replaces it here."""


def _paper_lines(summary: dict[str, Any]) -> list[str]:
    """The paper's Table I beside ours: the apartment, the six tests."""
    per = summary.get("per_map", {}).get("apartment")
    if not per:
        return []
    out = [
        "",
        "## Against the paper's Table I (the apartment, the six tests)",
        "",
        "alpha, beta, gamma: share of the episodes of tests 1-6 that touched a potential "
        "obstacle, entered a safety zone, or missed a point to pass (paper → here, with the "
        "95% interval, resampled within each test). The paper's third method is manual "
        "control with constraint information (MC w/ CI); `planner_with_ci` stands in for it.",
        "",
        "| scenario | method | alpha | beta | gamma | success |",
        "|---|---|---|---|---|---|",
    ]
    for scenario, methods in per.items():
        for method, block in methods.items():
            six = {t: b for t, b in block["per_test"].items() if t.isdigit()}
            if not six:
                continue
            paper = PAPER_TABLE_I.get((scenario, method))
            cells = []
            for i, key in enumerate(("alpha", "beta", "gamma", "success_rate")):
                was = f"{100 * paper[i]:.1f}% → " if paper and i < 3 else ""
                cells.append(was + _pooled([((t,), b) for t, b in six.items()], key, "%"))
            out.append(f"| {scenario} | {method} | {' | '.join(cells)} |")
    return out


TRAINED_ON = DEFAULT_MAP
"""The one map the shipped policy was trained on; the rest of the suite it never saw."""


def _unseen_lines(summary: dict[str, Any]) -> list[str]:
    """Success on the training map against the maps the policy never saw, pooled."""
    per = summary.get("per_map", {})
    unseen = [m for m in per if m != TRAINED_ON]
    if TRAINED_ON not in per or not unseen:
        return []
    out = [
        "",
        f"## The map it trained on against the maps it never saw ({', '.join(unseen)})",
        "",
        "All eight tests; pooled over the unseen maps, resampled within each map and test.",
        "",
        "| scenario | method | success, apartment | success, unseen | collision, apartment | "
        "collision, unseen |",
        "|---|---|---|---|---|---|",
    ]
    for scenario in per[TRAINED_ON]:
        for method in per[TRAINED_ON][scenario]:
            cells = []
            for key in ("success_rate", "collision"):
                for maps in ([TRAINED_ON], unseen):
                    blocks = [
                        ((m, t), b)
                        for m in maps
                        for t, b in (per.get(m, {}).get(scenario, {}).get(method) or {})
                        .get("per_test", {})
                        .items()
                    ]
                    cells.append(_pooled(blocks, key))
            out.append(f"| {scenario} | {method} | {' | '.join(cells)} |")
    return out


def _pooled(
    blocks: Sequence[tuple[tuple[str, ...], dict[str, Any]]], key: str, unit: str = ""
) -> str:
    """The pooled rate ``key`` of per-test ``blocks`` (each with its stratum), with its 95%
    interval resampled within the strata: the episodes' 0/1 outcomes are rebuilt from each
    block's rate and episode count."""
    flags: list[int] = []
    strata: list[tuple[str, ...]] = []
    for stratum, b in blocks:
        k = round(b[key] * b["episodes"])
        flags += [1] * k + [0] * (b["episodes"] - k)
        strata += [stratum] * b["episodes"]
    if not flags:
        return "—"
    lo, hi = rate_ci(flags, strata)
    rate = sum(flags) / len(flags)  # as the blocks' rates are, so the tables print alike
    return f"{100 * rate:.0f}{unit} [{100 * lo:.0f}, {100 * hi:.0f}]"


def _md(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _rate_table(rows: list[tuple[str, str, dict[str, Any]]]) -> list[str]:
    header = ["scenario", "method", "episodes", "success", "alpha", "beta", "gamma"]
    header += ["collision", "with people", "timeout"]
    return _md(
        header,
        ([sc, m, str(b["episodes"]), *(_rate(b, k) for k in _TABLE_RATES)] for sc, m, b in rows),
    )


def _test_table(rows: list[tuple[str, str, dict[str, Any]]], tests: Iterable[str]) -> list[str]:
    tests = [t for t in tests if any(t in b["per_test"] for _, _, b in rows)]
    return _md(
        ["scenario", "method", *tests],
        (
            [sc, m, *(_rate(b["per_test"][t], "success_rate") if t in b["per_test"] else "—"
                      for t in tests)]
            for sc, m, b in rows
        ),
    )  # fmt: skip


def _metric_table(rows: list[tuple[str, str, dict[str, Any]]]) -> list[str]:
    header = ["scenario", "method", "SPL", "time to goal (s)", "path (m)"]
    header += ["min distance to people (m)", "in personal space (s)", "jerk (m/s³)"]
    header += ["follow band", "guide lead"]
    return _md(
        header,
        (
            [
                sc,
                m,
                _num(b["spl"], 2),
                _num(b["time_to_goal_s"]),
                _num(b["path_length_m"]),
                _num(b["min_pedestrian_distance"], 2),
                _num(b["personal_space_s"]),
                _num(b["jerk"], 1),
                _share(b["follow_band_fraction"]),
                _share(b["guide_lead_fraction"]),
            ]
            for sc, m, b in rows
        ),
    )


def _rate(block: dict[str, Any], key: str) -> str:
    lo, hi = block[f"{key}_ci95"]
    return f"{100 * block[key]:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]"


def _num(v: float | None, digits: int = 1) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _share(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.0f}%"


def _p(p: float) -> str:
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


__all__ = ["RATES", "report_lines", "summarise_runs", "write_report"]
