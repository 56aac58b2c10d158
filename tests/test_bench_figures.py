"""The benchmark's figures from a small fake run: every expected PNG is written and decodes."""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

pytest.importorskip("matplotlib")

from lim2n.bench.figures import figures
from lim2n.envs.scenarios import Scenario, maps_with_tests

METHODS = ("lim2n", "rl_without_ci")
TESTS = ("1", "follow")


def _two_maps() -> list[str]:
    """The apartment and one more map with tests 1 and follow (the studio where it has them)."""
    usable = [
        m
        for m in maps_with_tests()
        if set(TESTS) <= {t.id for t in Scenario.load("static", m).tests}
    ]
    others = sorted((m for m in usable if m != "apartment"), key=lambda m: m != "studio")
    assert "apartment" in usable and others, usable
    return ["apartment", others[0]]


def _results(maps: list[str], skip: Collection[tuple[str, str, str]] = ()) -> list[dict[str, Any]]:
    """Two episodes per map, test and method (but those in ``skip``), each a short trail
    from the test's start."""
    out = []
    for m in maps:
        starts = {t.id: t.start for t in Scenario.load("static", m).tests}
        for method in METHODS:
            for test in TESTS:
                if (m, test, method) in skip:
                    continue
                x, y, theta = starts[test]
                for episode in range(2):
                    s = np.linspace(0.0, 1.0 + 0.3 * episode, 6)
                    trail = np.stack(
                        [x + s * np.cos(theta + 0.2 * episode), y + s * np.sin(theta)], -1
                    )
                    out.append(
                        {
                            "map": m,
                            "scenario": "static",
                            "method": method,
                            "test": test,
                            "episode": episode,
                            "success": episode == 0,
                            "trail": trail.round(3).tolist(),
                        }
                    )
    return out


def _block(runs: list[dict[str, Any]], per_test: bool = True) -> dict[str, Any]:
    rate = float(np.mean([r["success"] for r in runs]))
    block: dict[str, Any] = {
        "success_rate": rate,
        "success_rate_ci95": [max(0.0, rate - 0.25), min(1.0, rate + 0.25)],
        "episodes": len(runs),
    }
    if per_test:
        tests = sorted({r["test"] for r in runs})
        block["per_test"] = {
            t: _block([r for r in runs if r["test"] == t], per_test=False) for t in tests
        }
    return block


def _summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """``summary.json``'s shape, by hand: scenario -> method -> block, and ``per_map``."""

    def by_method(runs: list[dict[str, Any]]) -> dict[str, Any]:
        methods = sorted({r["method"] for r in runs})
        return {m: _block([r for r in runs if r["method"] == m]) for m in methods}

    out: dict[str, Any] = {}
    for sc in sorted({r["scenario"] for r in results}):
        out[sc] = by_method([r for r in results if r["scenario"] == sc])
    out["per_map"] = {
        m: {
            sc: by_method([r for r in results if (r["map"], r["scenario"]) == (m, sc)])
            for sc in sorted({r["scenario"] for r in results if r["map"] == m})
        }
        for m in sorted({r["map"] for r in results})
    }
    return out


def _decodes(path: Path) -> None:
    assert path.is_file(), f"missing {path.name}"
    img = cv2.imread(str(path))
    assert img is not None and img.size > 0 and img.shape[0] > 50 and img.shape[1] > 50


def test_figures_of_two_maps(tmp_path: Path) -> None:
    maps = _two_maps()
    # The second method never ran the following test on the second map: a gap, no crash.
    results = _results(maps, skip={(maps[1], "follow", "rl_without_ci")})
    figures(_summary(results), results, tmp_path)
    expected = ["gallery.png", "success_static.png"]
    expected += [f"success_{m}.png" for m in maps]
    expected += [f"trajectories_{m}_static_{t}.png" for m in maps for t in TESTS]
    for name in expected:
        _decodes(tmp_path / name)
    names = {p.name for p in tmp_path.glob("*.png")}
    assert names == set(expected), names ^ set(expected)


def test_figures_of_one_map_one_method_one_test(tmp_path: Path) -> None:
    results = [
        r
        for r in _results(["apartment"])
        if r["method"] == "lim2n" and r["test"] == "1" and r["episode"] == 0
    ]
    summary = _summary(results)
    # A summary without intervals (an older report) still draws.
    for block in summary["static"].values():
        block.pop("success_rate_ci95")
        for b in block["per_test"].values():
            b.pop("success_rate_ci95")
    figures(summary, results, tmp_path)
    for name in (
        "gallery.png",
        "success_static.png",
        "success_apartment.png",
        "trajectories_apartment_static_1.png",
    ):
        _decodes(tmp_path / name)
