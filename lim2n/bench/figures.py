"""The benchmark's figures: success rate per test, and each test's trajectories on its map."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from lim2n.bench.runner import order_of_test


def figures(summary: dict[str, Any], results: list[dict[str, Any]], out: Path) -> None:
    """``success_<scenario>.png`` (success rate per test and method) and
    ``trajectories_<scenario>_<test>.png`` (the first episode of each method) in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for scenario, methods in summary.items():
        tests = list(next(iter(methods.values()))["per_test"])
        fig, ax = plt.subplots(figsize=(8, 3.2))
        width = 0.8 / max(1, len(methods))
        for i, (method, s) in enumerate(methods.items()):
            vals = [100 * s["per_test"][t]["success_rate"] for t in tests]
            ax.bar(np.arange(len(tests)) + i * width, vals, width, label=method)
        ax.set_xticks(np.arange(len(tests)) + width * (len(methods) - 1) / 2, tests)
        ax.set_ylabel("success rate (%)")
        ax.set_ylim(0, 105)
        ax.set_title(f"{scenario} scenario")
        ax.legend(fontsize=8, ncol=3)
        fig.tight_layout()
        fig.savefig(out / f"success_{scenario}.png", dpi=120)
        plt.close(fig)
    _trajectory_figures(results, out)


def _trajectory_figures(results: list[dict[str, Any]], out: Path) -> None:
    import cv2

    from lim2n.envs.render import Renderer
    from lim2n.envs.scenarios import BenchmarkEnv

    colours = {
        "lim2n": (0, 140, 255),
        "rl_without_ci": (200, 90, 30),
        "planner_with_ci": (90, 90, 90),
    }
    for scenario in sorted({r["scenario"] for r in results}):
        for test in sorted(
            {r["test"] for r in results if r["scenario"] == scenario}, key=order_of_test
        ):
            env = gym.make(
                "lim2n/Benchmark-v0", scenario=scenario, test=test, render_mode="rgb_array"
            )
            env.reset(seed=0)
            u = env.unwrapped
            assert isinstance(u, BenchmarkEnv)
            # The scene without rays: hazards, what was told, start and goal.
            renderer = Renderer(u.world, replace(u.config.render, ray_stride=10**6, trail=False))
            img = renderer.draw(u)[:, :, ::-1].copy()
            for method, colour in colours.items():
                first = [
                    r
                    for r in results
                    if (r["scenario"], r["test"], r["method"]) == (scenario, test, method)
                ]
                if first:
                    pts = renderer.px(np.array(first[0]["trail"]))
                    cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA)
            y = 34
            for method, colour in colours.items():
                cv2.putText(
                    img, method, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA
                )
                y += 16
            cv2.imwrite(str(out / f"trajectories_{scenario}_{test}.png"), img)
            env.close()


__all__ = ["figures"]
