"""The benchmark runner: maps x scenarios x tests x methods x seeds, episodes in worker
processes (each keeps its envs and its policies from one episode to the next).

Methods (names are a public contract, DESIGN.md):

* ``lim2n`` — the trained SAC policy, told the constraints, via points and task parsed from
  each test's instruction and sketch (the language and sketch layers, or the test's
  expected plan with ``told: expected``);
* ``rl_without_ci`` — the same policy told only the target (the goal, or the VIP): no
  constraints merged, no via points, as the paper's "RL w/o CI";
* ``planner_with_ci`` — A* on the inflated costmap with the same parsed constraints,
  tracked by pure pursuit (:class:`lim2n.policies.planner.PlannerWithCI`).

Every episode is scored against the test's ground truth. Episode ``k`` of a cell has seed
``seed + k`` whatever the method, so all methods meet the same starts and walkers (the
comparisons of :mod:`lim2n.bench.stats` pair them).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym

import lim2n  # noqa: F401  (registers the envs)
from lim2n.bench import journal
from lim2n.config import ConfigError, apply_settings, load_config, with_overrides
from lim2n.envs.config import EnvConfig
from lim2n.envs.scenarios import BenchmarkTest, Scenario, head_count, maps_with_tests
from lim2n.metrics import run_episode
from lim2n.plan import Plan, make_plan
from lim2n.policies.registry import PolicyRef

METHODS = ("lim2n", "rl_without_ci", "planner_with_ci")
SIX_TESTS = ("1", "2", "3", "4", "5", "6")
SUITE = ("apartment", "doorway_flat", "l_flat", "studio")
"""The maps of the benchmark: the apartment (the paper's, and the one the policy trained on)
and the held-out homes (``configs/maps/suite/heldout.yaml``)."""


@dataclass(frozen=True)
class EvalConfig:
    """What ``evaluate.py`` runs (``configs/eval/default.yaml``)."""

    scenarios: tuple[str, ...] = ("static", "pedestrian", "crowd")
    maps: tuple[str, ...] = SUITE
    """Maps with a built-in test set (:func:`lim2n.envs.scenarios.maps_with_tests`)."""
    methods: tuple[str, ...] = METHODS
    tests: tuple[str, ...] = SIX_TESTS
    extra_tests: tuple[str, ...] = ("follow", "guide")
    """Following and guiding: tests like the six, counted in every summary."""
    episodes: int = 50
    """Per cell (map, scenario, test, method); seeds ``seed`` .. ``seed + episodes - 1``."""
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
    """Dotted ``KEY=VALUE`` changes to the benchmark's env for every method, after the
    scenario's own, e.g. ``pedestrians.count=6`` (walkers in all, where a scenario has
    walkers) or ``pedestrians.orca_robot_margin=0.3`` (polite ORCA walkers)."""

    def __post_init__(self) -> None:
        for m in self.methods:
            if m not in METHODS:
                raise ValueError(f"unknown method {m!r}; methods: {', '.join(METHODS)}")
        if self.told not in ("parsed", "expected"):
            raise ValueError(f"told must be 'parsed' or 'expected', got {self.told!r}")
        if self.episodes < 1 or self.workers < 1:
            raise ValueError("episodes and workers must be >= 1")
        if not self.maps:
            raise ValueError("maps: name at least one map")
        known = maps_with_tests()
        for m in self.maps:
            if m not in known:
                raise ValueError(
                    f"map {m!r} has no benchmark tests; the benchmark runs on maps with a test "
                    f"set ({', '.join(known)}). For random episodes on a map of your own: "
                    f"evaluate.py --policy POLICY --map {m}"
                )
        # The walkers' head count is the scenario's, not an env setting (BenchmarkEnv).
        _, rest = head_count(self.env)
        changed = EnvConfig().fixed_changes(apply_settings(EnvConfig(), rest))
        if changed:
            raise ValueError(
                f"env settings may not change {', '.join(changed)}: those come from the "
                "policy's own run"
            )

    @property
    def needs_model(self) -> bool:
        """Whether a method of the run drives with the SAC model (all but the planner)."""
        return any(m != "planner_with_ci" for m in self.methods)

    @classmethod
    def load(cls, path: str | Path | None, overrides: dict[str, Any] | None = None) -> EvalConfig:
        """A config from YAML (or the defaults), with top-level ``overrides`` applied."""
        return with_overrides(cls() if path is None else load_config(cls, path), overrides)


# -- what each method is told ---------------------------------------------------------------
def parsed_plan(test: BenchmarkTest, map_name: str, parser: str) -> Plan:
    """The plan the language and sketch layers make of a test's instruction and sketch."""
    try:
        plan = make_plan(
            test.instruction,
            map_name,
            test.sketch.get("strokes") or [],
            test.sketch.get("clicks") or [],
            backend=parser,
        )
    except ImportError as exc:
        raise ImportError(f"told: parsed: {exc}, or run with --told expected") from exc
    if plan.clarify:
        raise ValueError(f"test {test.id}: the parser asks {plan.clarify!r} instead of a plan")
    return plan


def told_options(
    method: str, test: BenchmarkTest, map_name: str, told: str, parser: str
) -> dict[str, Any]:
    """Reset options for ``lim2n/Benchmark-v0``: what ``method`` is told in ``test``."""
    if told == "expected":
        plan = Plan.of(test.expected, test.expected_constraints)
    else:
        plan = parsed_plan(test, map_name, parser)
    if method == "rl_without_ci":
        # The target only, set "in code": no constraints merged, no via points.
        plan = plan.without_constraint_info()
    return plan.reset_options()


def policy_view(trained: EnvConfig, episodes: EnvConfig | None = None) -> EnvConfig:
    """The env ``episodes`` (default: the benchmark's) for a policy trained in ``trained``:
    the policy's control period, robot, lidar and observation layout, and everything else
    ``episodes``' own (the pedestrians' behaviour and the goal tolerance), so every policy
    meets the same people."""
    base = EnvConfig() if episodes is None else episodes
    return replace(base, **{k: getattr(trained, k) for k in EnvConfig.POLICY_FIELDS})


def method_policy(method: str, model: str) -> PolicyRef:
    """Who drives ``method``: the planner, or the SAC model of ``lim2n`` and ``rl_without_ci``."""
    return PolicyRef("planner" if method == "planner_with_ci" else model)


# -- workers ------------------------------------------------------------------------------
_ENVS: dict[tuple[Any, ...], tuple[Any, dict[tuple[str, str], Any]]] = {}
"""A worker's envs by test and policy, each with the policies that drive it by method."""


def _episode_env(job: dict[str, Any], policy: PolicyRef) -> tuple[Any, Any]:
    """The env of ``job``'s test and ``job``'s policy driving it, kept for the worker's next
    episode of the same test (a policy is built per env: the planner reads the env)."""
    key = (job["scenario"], job["map"], job["test"], tuple(job["env"]), policy.name)
    if key not in _ENVS:
        if len(_ENVS) >= 8:  # a worker walks through the tests in order: keep the recent
            _ENVS.pop(next(iter(_ENVS)))[0].close()
        trained = policy.env_config()
        env_cfg = EnvConfig() if trained is None else policy_view(trained)
        env = gym.make(
            "lim2n/Benchmark-v0",
            scenario=job["scenario"],
            test=job["test"],
            map=job["map"],
            config=replace(env_cfg, max_steps=900),
            settings=tuple(job["env"]),
        )
        _ENVS[key] = (env, {})
    env, drivers = _ENVS[key]
    who = (job["method"], job["model"])
    if who not in drivers:
        drivers[who] = policy.make(env)
    return env, drivers[who]


def _run(job: dict[str, Any]) -> dict[str, Any]:
    """One episode (in a worker process): returns its outcome and its trajectory."""
    import torch

    torch.set_num_threads(1)
    env, act = _episode_env(job, method_policy(job["method"], job["model"]))
    result = run_episode(env, act, job["seed"], job["options"], trail=True)
    result["trail"] = [[round(x, 3), round(y, 3)] for x, y in result["trail"]]
    keys = ("map", "scenario", "method", "test", "episode")
    return {**{k: job[k] for k in keys}, **result}


# -- the run ------------------------------------------------------------------------------
def jobs(cfg: EvalConfig) -> list[dict[str, Any]]:
    """Every episode of the run, with what its method is told (parsed once per test)."""
    out = []
    for map_name in cfg.maps:
        for scenario in cfg.scenarios:
            sc = Scenario.load(scenario, map_name)
            for test_id in (*cfg.tests, *cfg.extra_tests):
                test = sc.test(test_id)
                for method in cfg.methods:
                    options = told_options(method, test, sc.map, cfg.told, cfg.parser)
                    for k in range(cfg.episodes):
                        out.append(
                            {
                                "map": sc.map,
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


def run_benchmark(
    cfg: EvalConfig,
    progress: bool = True,
    out: Path | None = None,
    resume: bool = False,
    ray: str = "",
) -> list[dict[str, Any]]:
    """Run every episode of ``cfg``; episode results.

    Where: ``cfg.workers`` local processes, or with ``ray`` (``local``, ``auto``,
    ``HOST:PORT``, ``ray://HOST:PORT``) Ray tasks (:mod:`lim2n.bench.ray_runner`). With
    ``out``, each finished episode goes into ``out``'s journal as it arrives
    (:mod:`lim2n.bench.journal`); with ``resume`` too, the episodes already there are kept
    and only the missing ones run."""
    if cfg.needs_model and not Path(cfg.model).is_file():
        raise ConfigError(
            f"model {cfg.model}: no such file; train one (python train.py) or pass --model"
        )
    if resume and out is None:
        raise ConfigError("resume needs the run's out folder")
    if out is not None and not resume and journal.unfinished(out):
        raise ConfigError(
            f"{out} holds a run that did not finish ({journal.NAME}); go on with it "
            f"(evaluate.py --resume {out}), or give another --out, or delete "
            f"{out / journal.NAME} to start over"
        )
    todo = jobs(cfg)
    results: list[dict[str, Any]] = []
    run = journal.identity(cfg) if out is not None else {}
    if resume and out is not None:
        wanted = {journal.key(j) for j in todo}
        results = [r for r in journal.read(out, run) if journal.key(r) in wanted]
        done = {journal.key(r) for r in results}
        todo = [j for j in todo if journal.key(j) not in done]
    if ray:  # a bad address is refused before the journal is begun
        from lim2n.cluster import check_address

        check_address(ray)
    book = journal.Journal(out, run, resume, model=cfg.model) if out is not None else None
    bar = _progress(len(todo), progress)

    def finished(result: dict[str, Any]) -> None:
        results.append(result)
        if book is not None:
            book.add(result)
        bar(1)

    try:
        if ray and todo:
            from lim2n.bench.ray_runner import run_on_ray

            model = cfg.model if cfg.needs_model else None
            run_on_ray(todo, ray, cfg.workers, model, finished, episode=_run)
        elif cfg.workers == 1 or not todo:  # nothing left to run: no pool to start
            for job in todo:
                finished(_run(job))
        else:
            with mp.get_context("spawn").Pool(cfg.workers) as pool:
                for res in pool.imap_unordered(_run, todo, chunksize=1):
                    finished(res)
    finally:
        bar(0, close=True)
        if book is not None:
            book.close()
    order = {s: i for i, s in enumerate(cfg.scenarios)}
    maps = {m: i for i, m in enumerate(cfg.maps)}
    results.sort(
        key=lambda r: (
            maps.get(r["map"], len(maps)),
            order[r["scenario"]],
            order_of_method(r["method"]),
            order_of_test(r["test"]),
            r["episode"],
        )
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


def order_of_method(m: str) -> tuple[int, str]:
    """Sort key of method names: :data:`METHODS` in order, then any others by name."""
    return (METHODS.index(m), "") if m in METHODS else (len(METHODS), m)


def order_of_test(t: str) -> tuple[int, str]:
    """Sort key of test ids: the numbered tests in order, then the named ones."""
    return (int(t), "") if t.isdigit() else (99, t)


__all__ = [
    "METHODS",
    "SIX_TESTS",
    "SUITE",
    "EvalConfig",
    "jobs",
    "run_benchmark",
    "told_options",
]
