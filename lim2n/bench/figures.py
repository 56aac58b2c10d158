"""The benchmark's figures: success rates per test with 95% intervals, trajectories, the maps.

:func:`figures` writes, into the report's folder:

- ``success_<map>.png``: for each map of ``summary["per_map"]``, the success rate (%) of each
  test, bars grouped by method with their 95% interval (``success_rate_ci95``), one panel per
  scenario run on that map;
- ``success_<scenario>.png``: the same bars for each scenario over all maps together (the
  top-level blocks of ``summary``);
- ``trajectories_<map>_<scenario>_<test>.png``: the scene of the test (the map, what the
  robot was told, start and goal of seed 0) with the trail of each method's first episode
  drawn thick and those of its next four episodes thin, so the spread over seeds shows;
- ``gallery.png``: the maps side by side, each with the starts of its tests marked.

Any subset works: one map or several, any scenarios, methods and tests; a method missing from
a scenario or a test leaves a gap. matplotlib (an optional dependency) is imported here only.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from lim2n.bench.runner import SUITE, order_of_method, order_of_test
from lim2n.config import ConfigError

COLOURS_BGR: dict[str, tuple[int, int, int]] = {
    "lim2n": (0, 140, 255),
    "rl_without_ci": (200, 90, 30),
    "planner_with_ci": (90, 90, 90),
}
"""Each method's colour (OpenCV's blue-green-red order), in every figure."""
EXTRA_BGR = ((60, 160, 60), (160, 60, 160), (40, 40, 200), (150, 150, 0))
"""Colours of methods beyond :data:`COLOURS_BGR`, in turn."""
TRAILS_PER_METHOD = 5
"""Episodes of each method drawn on a trajectory figure: the first thick, the rest thin."""
THIN_ALPHA = 0.45
"""Opacity of the thin trails."""
DPI = 110
PANEL_HEIGHT = 2.6
"""Inches of one scenario's panel in a success figure (9 inches wide)."""


def figures(summary: dict[str, Any], results: list[dict[str, Any]], out: Path) -> None:
    """Write the success, trajectory and gallery figures of one benchmark run to ``out``.

    ``summary`` is ``summary.json`` (``{scenario: {method: block}}`` and ``"per_map"``:
    ``{map: {scenario: {method: block}}}``, each block with ``per_test``); ``results`` are the
    episodes (``map``, ``scenario``, ``method``, ``test``, ``episode``, ``trail``, ...)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    per_map = summary.get("per_map") or {}
    for map_name, scenarios in per_map.items():
        blocks = {s: m for s, m in scenarios.items() if _is_method_blocks(m)}
        if blocks:
            _success_figure(plt, blocks, f"{map_name}", out / f"success_{_safe(map_name)}.png")
    for scenario, methods in summary.items():
        if scenario != "per_map" and _is_method_blocks(methods):
            title = f"{scenario} scenario, all maps" if len(per_map) > 1 else f"{scenario}"
            _success_figure(plt, {scenario: methods}, title, out / f"success_{_safe(scenario)}.png")
    _trajectory_figures(results, out)
    maps = _ordered_maps(per_map or {r["map"] for r in results})
    if maps:
        _gallery(plt, maps, out / "gallery.png")


def _is_method_blocks(value: Any) -> bool:
    """Whether ``value`` is ``{method: block}`` (a scenario's entry of the summary)."""
    return (
        isinstance(value, dict)
        and bool(value)
        and all(isinstance(b, dict) and "success_rate" in b for b in value.values())
    )


def _safe(name: str) -> str:
    """``name`` as part of a file name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("_") or "unnamed"


def _ordered_maps(maps: Iterable[str]) -> list[str]:
    """The benchmark's maps in :data:`SUITE`'s order, then any others by name."""
    maps = set(maps)
    return [m for m in SUITE if m in maps] + sorted(maps - set(SUITE))


def _ordered_methods(methods: Iterable[str]) -> list[str]:
    return sorted(set(methods), key=order_of_method)


def _colour_bgr(method: str) -> tuple[int, int, int]:
    if method in COLOURS_BGR:
        return COLOURS_BGR[method]
    # A stable colour for a method outside the benchmark's three.
    return EXTRA_BGR[sum(map(ord, method)) % len(EXTRA_BGR)]


def _colour_rgb(method: str) -> tuple[float, float, float]:
    b, g, r = _colour_bgr(method)
    return (r / 255, g / 255, b / 255)


# -- success rates ----------------------------------------------------------------------------


def _success_figure(plt: Any, blocks: dict[str, dict[str, Any]], title: str, path: Path) -> None:
    """Bars of each test's success rate (%) grouped by method, with 95% intervals; one panel
    per scenario of ``blocks`` (``{scenario: {method: block}}``)."""
    rows = list(blocks.items())
    fig, axes = plt.subplots(
        len(rows), 1, figsize=(9, PANEL_HEIGHT * len(rows) + 0.5), squeeze=False
    )
    all_methods = _ordered_methods(m for _, methods in rows for m in methods)
    for ax, (scenario, methods) in zip(axes[:, 0], rows, strict=True):
        tests = sorted(
            {t for b in methods.values() for t in (b.get("per_test") or {})}, key=order_of_test
        )
        present = [m for m in all_methods if m in methods]
        # Bars of a method or two no wider than those of three.
        width = min(0.8 / max(1, len(present)), 0.27)
        x = np.arange(len(tests))
        for i, method in enumerate(present):
            per_test = methods[method].get("per_test") or {}
            xs, vals, ci_x, ci_v, lo, hi = [], [], [], [], [], []
            for j, t in enumerate(tests):
                b = per_test.get(t)
                if not b or b.get("success_rate") is None:
                    continue
                v = 100 * float(b["success_rate"])
                xs.append(x[j] + (i - (len(present) - 1) / 2) * width)
                vals.append(v)
                ci = b.get("success_rate_ci95")
                if ci is not None and len(ci) == 2 and None not in ci:
                    ci_x.append(xs[-1])
                    ci_v.append(v)
                    lo.append(max(0.0, v - 100 * float(ci[0])))
                    hi.append(max(0.0, 100 * float(ci[1]) - v))
            if not xs:
                continue
            ax.bar(xs, vals, width, color=_colour_rgb(method), label=method)
            for bx, v in zip(xs, vals, strict=True):
                if v == 0:
                    # A rate of 0 has no bar: say so (a missing method shows nothing).
                    ax.text(
                        bx, 1, "0", ha="center", va="bottom", fontsize=7, color=_colour_rgb(method)
                    )
            if ci_x:
                ax.errorbar(
                    ci_x,
                    ci_v,
                    yerr=np.array([lo, hi]),
                    fmt="none",
                    capsize=2.5,
                    elinewidth=0.9,
                    ecolor="0.15",
                )
        ax.set_xticks(x, tests)
        ax.set_xlim(-0.6, max(len(tests), 1) - 0.4)
        ax.set_ylim(0, 105)
        ax.set_ylabel("success (%)")
        ax.set_title(f"{scenario}", fontsize=10, loc="left")
        ax.grid(axis="y", alpha=0.3)
        ax.set_axisbelow(True)
        if not tests:
            ax.text(0.5, 0.5, "no tests", ha="center", va="center", transform=ax.transAxes)
    axes[-1, 0].set_xlabel("test")
    handles = [plt.Rectangle((0, 0), 1, 1, color=_colour_rgb(m), label=m) for m in all_methods]
    fig.suptitle(f"Success rate per test (95% CI): {title}", fontsize=11, x=0.01, ha="left")
    fig.legend(
        handles=handles,
        loc="upper right",
        ncol=len(handles),
        fontsize=8,
        frameon=False,
        bbox_to_anchor=(0.99, 1.0),
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    if len(rows) == 1:
        # Room for the title and the legend above a single panel.
        fig.subplots_adjust(top=0.8)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# -- trajectories -----------------------------------------------------------------------------


def _scene(scenario: str, test: str, map_name: str) -> tuple[Any, Any, np.ndarray]:
    """The test's env after ``reset(seed=0)``, its renderer without rays or trail, and the
    scene it draws (BGR)."""
    from lim2n.envs.render import Renderer
    from lim2n.envs.scenarios import BenchmarkEnv

    env = gym.make(
        "lim2n/Benchmark-v0", scenario=scenario, test=test, map=map_name, render_mode="rgb_array"
    )
    env.reset(seed=0)
    u = env.unwrapped
    assert isinstance(u, BenchmarkEnv)
    # The scene without rays: hazards, what was told, start and goal.
    renderer = Renderer(u.world, replace(u.config.render, ray_stride=10**6, trail=False))
    img = np.ascontiguousarray(renderer.draw(u)[:, :, ::-1])
    _clear_time_line(renderer, img)
    return env, renderer, img


def _clear_time_line(renderer: Any, img: np.ndarray) -> None:
    """Put the map back where the renderer wrote the time and speeds (nothing a still image
    of a test has to say)."""
    import cv2

    background = getattr(renderer, "_background", None)
    if not isinstance(background, np.ndarray) or background.shape != img.shape:
        return
    text = "t= 00.0s  v=-0.00 m/s  w=+0.00 rad/s"
    (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
    rows, cols = slice(0, min(img.shape[0], 16 + h)), slice(0, min(img.shape[1], 12 + w))
    img[rows, cols] = background[rows, cols]


def _trajectory_figures(results: list[dict[str, Any]], out: Path) -> None:
    import cv2

    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in results:
        key = (r["map"], r["scenario"], str(r["test"]))
        groups.setdefault(key, []).append(r)
    map_order = _ordered_maps(k[0] for k in groups)
    keys = sorted(groups, key=lambda k: (map_order.index(k[0]), k[1], order_of_test(k[2])))
    for map_name, scenario, test in keys:
        try:
            env, renderer, img = _scene(scenario, test, map_name)
        except (ConfigError, ValueError, KeyError, FileNotFoundError) as e:
            warnings.warn(
                f"no trajectory figure of {map_name}/{scenario}/test {test}: {e}", stacklevel=2
            )
            continue
        runs = groups[(map_name, scenario, test)]
        methods = _ordered_methods(r["method"] for r in runs)
        legend: list[tuple[str, tuple[int, int, int]]] = []
        # The benchmark's own method last, over the others; the trails under it wider, so
        # that where two methods drove the same way both show.
        for rank, method in reversed(list(enumerate(methods))):
            episodes = sorted(
                (r for r in runs if r["method"] == method), key=lambda r: r.get("episode", 0)
            )[:TRAILS_PER_METHOD]
            colour = _colour_bgr(method)
            thin = img.copy()
            for r in episodes[1:]:
                pts = _trail_px(renderer, r)
                if pts is not None:
                    cv2.polylines(thin, [pts], False, colour, 1, cv2.LINE_AA)
            cv2.addWeighted(thin, THIN_ALPHA, img, 1 - THIN_ALPHA, 0, dst=img)
            first = episodes[0]
            pts = _trail_px(renderer, first)
            if pts is not None:
                cv2.polylines(img, [pts], False, colour, min(2 + 2 * rank, 5), cv2.LINE_AA)
                end = (int(pts[-1, 0]), int(pts[-1, 1]))
                if first.get("success"):
                    cv2.circle(img, end, 5, colour, -1, cv2.LINE_AA)
                else:
                    cv2.drawMarker(img, end, colour, cv2.MARKER_TILTED_CROSS, 11, 2, cv2.LINE_AA)
            ok = sum(bool(r.get("success")) for r in runs if r["method"] == method)
            n = sum(1 for r in runs if r["method"] == method)
            legend.insert(0, (f"{method}  ({ok}/{n} succeeded)", colour))
        _caption(img, f"{map_name} / {scenario} / test {test}", legend)
        cv2.imwrite(
            str(out / f"trajectories_{_safe(map_name)}_{_safe(scenario)}_{_safe(test)}.png"), img
        )
        env.close()


def _trail_px(renderer: Any, result: dict[str, Any]) -> np.ndarray | None:
    """An episode's trail in pixels, or None where it has fewer than two points."""
    trail = np.asarray(result.get("trail") or [], dtype=np.float64)
    if trail.ndim != 2 or trail.shape[0] < 2 or trail.shape[1] < 2:
        return None
    return np.asarray(renderer.px(trail[:, :2]), dtype=np.int32)


def _caption(img: np.ndarray, title: str, legend: list[tuple[str, tuple[int, int, int]]]) -> None:
    """The title and legend on a white box in the top-left corner (over the renderer's
    time line, which says nothing of a finished episode)."""
    import cv2

    font, scale = cv2.FONT_HERSHEY_SIMPLEX, 0.45
    lines = [title] + [text for text, _ in legend]
    width = max(cv2.getTextSize(t, font, scale, 1)[0][0] for t in lines) + 40
    height = 10 + 17 * len(lines)
    box = img.copy()
    cv2.rectangle(box, (2, 2), (min(width, img.shape[1] - 3), height), (255, 255, 255), -1)
    cv2.addWeighted(box, 0.9, img, 0.1, 0, dst=img)
    cv2.putText(img, title, (8, 17), font, scale, (30, 30, 30), 1, cv2.LINE_AA)
    y = 34
    for text, colour in legend:
        cv2.line(img, (8, y - 4), (28, y - 4), colour, 2, cv2.LINE_AA)
        cv2.putText(img, text, (34, y), font, scale, colour, 1, cv2.LINE_AA)
        y += 17


# -- the maps ---------------------------------------------------------------------------------


def _gallery(plt: Any, maps: list[str], path: Path) -> None:
    """The maps side by side, each with its tests' starts marked and labelled."""
    panels = []
    for map_name in maps:
        try:
            panels.append((map_name, *_map_panel(map_name)))
        except (ConfigError, ValueError, KeyError, FileNotFoundError) as e:
            warnings.warn(f"no gallery panel of map {map_name!r}: {e}", stacklevel=2)
    if not panels:
        return
    cols = math.ceil(math.sqrt(len(panels)))
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 5 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (map_name, img, starts) in zip(axes.flat, panels, strict=False):
        ax.imshow(img)
        ax.set_title(map_name, fontsize=12)
        for (px, py, theta), ids in starts:
            ax.plot(px, py, "o", ms=7, mfc="#e8590c", mec="white", mew=1.2)
            ax.annotate(
                "",
                xy=(px + 16 * math.cos(theta), py - 16 * math.sin(theta)),
                xytext=(px, py),
                arrowprops={"arrowstyle": "->", "color": "#e8590c", "lw": 1.4},
            )
            ax.annotate(
                ", ".join(ids),
                (px, py),
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
                color="#222222",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
            )
    fig.suptitle("The benchmark's maps and the starts of their tests", fontsize=13)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _map_panel(
    map_name: str,
) -> tuple[np.ndarray, list[tuple[tuple[float, float, float], list[str]]]]:
    """The map's scene (RGB, static scenario, its first test) and its tests' starts in
    pixels with their ids, tests of one start together."""
    from lim2n.envs.scenarios import Scenario

    tests = Scenario.load("static", map_name).tests
    first = "1" if any(t.id == "1" for t in tests) else tests[0].id
    env, renderer, img = _scene("static", first, map_name)
    env.close()
    starts: dict[tuple[int, int], tuple[tuple[float, float, float], list[str]]] = {}
    for t in tests:
        p = renderer.px(np.array(t.start[:2], dtype=np.float64))
        key = (int(p[0]), int(p[1]))
        if key not in starts:
            starts[key] = ((float(p[0]), float(p[1]), float(t.start[2])), [])
        starts[key][1].append(t.id)
    return np.ascontiguousarray(img[:, :, ::-1]), list(starts.values())


__all__ = ["figures"]
