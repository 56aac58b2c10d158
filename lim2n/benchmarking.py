"""The paper's benchmark: tests x scenarios x methods, run in parallel, summarised and drawn.

Methods (names are a public contract, DESIGN.md):

* ``lim2n`` — the trained SAC policy, told the constraints, via points and task parsed from
  each test's instruction and sketch (the language and sketch layers, or the test's
  expected plan with ``told: expected``);
* ``rl_without_ci`` — the same policy told only the target (the goal, or the VIP): no
  constraints merged, no via points, as the paper's "RL w/o CI";
* ``planner_with_ci`` — A* on the inflated costmap with the same parsed constraints,
  tracked by pure pursuit (:class:`lim2n.policies.planner.PlannerWithCI`).

Every episode is scored against the test's ground truth.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lim2n  # noqa: F401  (registers the envs)
from lim2n.config import ConfigError, load_config, with_overrides
from lim2n.envs.config import EnvConfig
from lim2n.envs.constraints import Constraint, Mission
from lim2n.envs.scenarios import BenchmarkTest, Scenario
from lim2n.evaluation import apply_settings, run_episode, summarise

METHODS = ("lim2n", "rl_without_ci", "planner_with_ci")
SIX_TESTS = ("1", "2", "3", "4", "5", "6")


@dataclass(frozen=True)
class EvalConfig:
    """What ``evaluate.py`` runs (``configs/eval/default.yaml``)."""

    scenarios: tuple[str, ...] = ("static", "pedestrian")
    methods: tuple[str, ...] = METHODS
    tests: tuple[str, ...] = SIX_TESTS
    extra_tests: tuple[str, ...] = ("follow", "guide")
    """Tests reported beside the six (following and guiding)."""
    episodes: int = 10
    seed: int = 0
    model: str = "models/sac_lim2n.zip"
    """The SAC policy of ``lim2n`` and ``rl_without_ci``."""
    told: str = "parsed"
    """``parsed``: constraints from the language and sketch layers; ``expected``: the
    test's expected plan (an oracle parser)."""
    parser: str = "rules"
    """Language backend for ``told: parsed``."""
    workers: int = 2
    """Parallel processes."""
    env: tuple[str, ...] = ()
    """Dotted ``KEY=VALUE`` changes to the benchmark's env for every method, e.g.
    ``pedestrians.orca_robot_margin=0`` (plain RVO2 walkers)."""

    def __post_init__(self) -> None:
        for m in self.methods:
            if m not in METHODS:
                raise ValueError(f"unknown method {m!r}; methods: {', '.join(METHODS)}")
        if self.told not in ("parsed", "expected"):
            raise ValueError(f"told must be 'parsed' or 'expected', got {self.told!r}")
        if self.episodes < 1 or self.workers < 1:
            raise ValueError("episodes and workers must be >= 1")
        changed = EnvConfig().fixed_changes(apply_settings(EnvConfig(), self.env))
        if changed:
            raise ValueError(
                f"env settings may not change {', '.join(changed)}: those come from the "
                "policy's own run"
            )

    @classmethod
    def load(cls, path: str | Path | None, overrides: dict[str, Any] | None = None) -> EvalConfig:
        """A config from YAML (or the defaults), with top-level ``overrides`` applied."""
        return with_overrides(cls() if path is None else load_config(cls, path), overrides)


# -- what each method is told ---------------------------------------------------------------
def parsed_plan(
    test: BenchmarkTest, map_name: str, parser: str
) -> tuple[Mission, list[Constraint]]:
    """The mission and constraints the language and sketch layers make of a test."""
    from lim2n.envs.constraints import constraints_from, mission_from
    from lim2n.envs.static_map import StaticMap

    try:
        from lim2n.llm import parse_instruction
    except ImportError as exc:
        raise ImportError(
            "told: parsed needs the language layer (lim2n.llm); install lim2n[llm] or run "
            "with --told expected"
        ) from exc
    static_map = StaticMap.load(map_name)
    plan = parse_instruction(test.instruction, static_map, backend=parser)
    if plan.get("clarify"):
        raise ValueError(f"test {test.id}: the parser asks {plan['clarify']!r} instead of a plan")
    constraints = list(constraints_from(plan.get("constraints"), f"test {test.id} plan"))
    via = list(plan.get("via") or [])
    goal = plan.get("goal")
    strokes = test.sketch.get("strokes") or []
    clicks = test.sketch.get("clicks") or []
    if strokes or clicks:
        from lim2n.sketch import interpret_sketch

        for item in interpret_sketch(strokes, clicks, static_map):
            if item.constraint is not None:
                constraints.append(item.constraint)
            elif item.kind == "route":
                via += [{"name": "", "xy": list(p)} for p in item.waypoints]
            elif item.kind == "goal" and item.xy is not None:
                goal = {"name": None, "xy": list(item.xy)}
    plan = {**plan, "via": via, "goal": goal, "constraints": []}
    return mission_from(plan, f"test {test.id} plan"), constraints


def told_options(
    method: str, test: BenchmarkTest, map_name: str, told: str, parser: str
) -> dict[str, Any]:
    """Reset options for ``lim2n/Benchmark-v0``: what ``method`` is told in ``test``."""
    if told == "expected":
        mission, constraints = test.expected, list(test.expected_constraints)
    else:
        mission, constraints = parsed_plan(test, map_name, parser)
    if method == "rl_without_ci":
        # The target only, set "in code": no constraints merged, no via points.
        return {"mission": replace(mission, via=()), "constraints": []}
    return {"mission": mission, "constraints": constraints}


# -- workers ------------------------------------------------------------------------------
_POLICIES: dict[tuple[str, str], Any] = {}


def _policy(method: str, model: str, env: gym.Env[Any, Any]) -> Callable[[Any], np.ndarray]:
    if method == "planner_with_ci":
        from lim2n.policies.planner import PlannerWithCI

        return PlannerWithCI(env)
    key = (method, model)
    if key not in _POLICIES:
        from lim2n.evaluation import load_policy

        _POLICIES[key] = load_policy(model, env)
    act: Callable[[Any], np.ndarray] = _POLICIES[key]
    return act


def policy_view(trained: EnvConfig) -> EnvConfig:
    """The benchmark's env for a policy trained in ``trained``: the policy's control period,
    robot, lidar and observation layout, and the benchmark's own everything else (the
    pedestrians' behaviour and the goal tolerance), so every method meets the same people."""
    return replace(EnvConfig(), **{k: getattr(trained, k) for k in EnvConfig.POLICY_FIELDS})


def _run(job: dict[str, Any]) -> dict[str, Any]:
    """One episode (in a worker process): returns its outcome and its trajectory."""
    import torch

    torch.set_num_threads(1)
    from lim2n.evaluation import run_env_config

    env_cfg = EnvConfig()
    if job["method"] != "planner_with_ci":
        trained = run_env_config(Path(job["model"]))
        if trained is not None:
            env_cfg = policy_view(trained)
    env = gym.make(
        "lim2n/Benchmark-v0",
        scenario=job["scenario"],
        test=job["test"],
        config=replace(apply_settings(env_cfg, job["env"]), max_steps=900),
    )
    act = _policy(job["method"], job["model"], env)
    u: Any = env.unwrapped
    result = run_episode(env, act, seed=job["seed"], options=job["options"])
    trail = [[round(x, 3), round(y, 3)] for x, y in u.trail]
    env.close()
    return {
        **{k: job[k] for k in ("scenario", "method", "test", "episode")},
        **result,
        "trail": trail,
    }


# -- the run ------------------------------------------------------------------------------
def jobs(cfg: EvalConfig) -> list[dict[str, Any]]:
    """Every episode of the run, with what its method is told (parsed once per test)."""
    out = []
    for scenario in cfg.scenarios:
        sc = Scenario.load(scenario)
        for test_id in (*cfg.tests, *cfg.extra_tests):
            test = sc.test(test_id)
            for method in cfg.methods:
                options = told_options(method, test, sc.map, cfg.told, cfg.parser)
                for k in range(cfg.episodes):
                    out.append(
                        {
                            "scenario": scenario,
                            "method": method,
                            "test": test.id,
                            "episode": k,
                            "seed": cfg.seed + k,
                            "options": options,
                            "model": cfg.model,
                            "env": cfg.env,
                        }
                    )
    return out


def run_benchmark(cfg: EvalConfig, progress: bool = True) -> list[dict[str, Any]]:
    """Run every episode of ``cfg`` in ``cfg.workers`` processes; episode results."""
    if any(m != "planner_with_ci" for m in cfg.methods) and not Path(cfg.model).is_file():
        raise ConfigError(
            f"model {cfg.model}: no such file; train one (python train.py) or pass --model"
        )
    todo = jobs(cfg)
    results: list[dict[str, Any]] = []
    bar = _progress(len(todo), progress)
    if cfg.workers == 1:
        for job in todo:
            results.append(_run(job))
            bar(1)
    else:
        with mp.get_context("spawn").Pool(cfg.workers) as pool:
            for res in pool.imap_unordered(_run, todo, chunksize=1):
                results.append(res)
                bar(1)
    bar(0, close=True)
    key = {m: i for i, m in enumerate(METHODS)}
    order = {s: i for i, s in enumerate(cfg.scenarios)}
    results.sort(
        key=lambda r: (order[r["scenario"]], key[r["method"]], _test_order(r["test"]), r["episode"])
    )
    return results


def _progress(total: int, enabled: bool) -> Callable[..., None]:
    if not enabled:
        return lambda n, close=False: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="ep", desc="benchmark")

    def update(n: int, close: bool = False) -> None:
        bar.update(n)
        if close:
            bar.close()

    return update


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
                for t in sorted({r["test"] for r in runs}, key=_test_order)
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


def _test_order(t: str) -> tuple[int, str]:
    return (int(t), "") if t.isdigit() else (99, t)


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
    _figures(summary, results, out)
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
        key=lambda k: (k[0] != "static", _test_order(k[1]), METHODS.index(k[2])),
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


def _figures(summary: dict[str, Any], results: list[dict[str, Any]], out: Path) -> None:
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

    colours = {
        "lim2n": (0, 140, 255),
        "rl_without_ci": (200, 90, 30),
        "planner_with_ci": (90, 90, 90),
    }
    for scenario in sorted({r["scenario"] for r in results}):
        for test in sorted(
            {r["test"] for r in results if r["scenario"] == scenario}, key=_test_order
        ):
            env = gym.make(
                "lim2n/Benchmark-v0", scenario=scenario, test=test, render_mode="rgb_array"
            )
            env.reset(seed=0)
            u: Any = env.unwrapped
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


__all__ = ["METHODS", "EvalConfig", "run_benchmark", "summarise_runs", "write_report"]
