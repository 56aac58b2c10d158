"""The UI's scenario picker: every test of every built-in scenario, and a free run on a map."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

from lim2n.envs.config import EnvConfig
from lim2n.envs.nav_env import NavEnv
from lim2n.envs.scenarios import BenchmarkEnv, Scenario, builtin_scenarios
from lim2n.envs.static_map import StaticMap
from lim2n.plan import PlanError
from lim2n.policies.registry import PolicyRef

FREE = "free"
"""The scenario choice without a benchmark test: the bare map, a seeded random start."""
DEFAULT_MAP = "apartment"
"""The map of the built-in scenarios, and of a free run unless the UI is given another."""


@dataclass(frozen=True)
class Choice:
    """One entry of the scenario picker."""

    id: str
    label: str
    scenario: str | None = None
    test: str | None = None
    instruction: str = ""
    sketch: dict[str, Any] = field(default_factory=dict)
    start: tuple[float, float, float] | None = None
    pedestrians: tuple[tuple[float, float, str], ...] = ()
    obstacles: tuple[tuple[tuple[float, float], ...], ...] = ()
    map: str = DEFAULT_MAP

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "label": self.label,
            "instruction": self.instruction,
            "sketch": self.sketch or {"strokes": [], "clicks": []},
            "start": list(self.start) if self.start else None,
            "pedestrians": [list(p) for p in self.pedestrians],
        }


@lru_cache(maxsize=4)
def choices(free_map: str = DEFAULT_MAP) -> tuple[Choice, ...]:
    """The picker: every test of every built-in scenario (Static first), then a free run on
    ``free_map`` (a built-in name, a map YAML or a Nav2 map YAML). A free run on a map other
    than the apartment the scenarios are set in comes first: the page opens on the map the
    UI was started with."""
    free = Choice(FREE, f"free run on {StaticMap.load(free_map).name}", map=free_map)
    out = []
    for name in sorted(builtin_scenarios(), key=lambda n: (n != "static", n)):
        sc = Scenario.load(name)
        for t in sc.tests:
            peds = [*t.pedestrians, *sc.pedestrians]
            out.append(
                Choice(
                    id=f"{sc.name}/{t.id}",
                    label=f"{sc.name} · {t.id}: {t.name}",
                    scenario=sc.name,
                    test=t.id,
                    instruction=t.instruction,
                    sketch=dict(t.sketch),
                    start=t.start,
                    pedestrians=tuple(
                        (float(p["position"][0]), float(p["position"][1]), _ped_label(p))
                        for p in peds
                    ),
                    obstacles=tuple(tuple((float(x), float(y)) for x, y in o) for o in t.obstacles),
                    map=sc.map,
                )
            )
    if free_map != DEFAULT_MAP:
        return (free, *out)
    return (*out, free)


def _ped_label(p: dict[str, Any]) -> str:
    return str(p.get("name") or p.get("id", ""))


def choice(choice_id: str, free_map: str = DEFAULT_MAP) -> Choice:
    """The picker entry ``choice_id``; PlanError for an unknown one."""
    for c in choices(free_map):
        if c.id == choice_id:
            return c
    known = ", ".join(c.id for c in choices(free_map))
    raise PlanError(f"unknown scenario {choice_id!r}; choose one of {known}")


def make_env(c: Choice, policy: PolicyRef, people_monitor: bool = False) -> NavEnv:
    """The env of one picker entry: the benchmark test, or the bare map for a free run;
    ``people_monitor`` switches the people monitor on (:mod:`lim2n.envs.shield`)."""
    base = policy.env_config()
    monitor = ("shield.enabled=true",) if people_monitor else ()
    if c.scenario is not None:
        return BenchmarkEnv(scenario=c.scenario, test=c.test or "1", config=base, settings=monitor)
    cfg = base or EnvConfig()
    cfg = replace(
        cfg,
        max_steps=900 if base is None else cfg.max_steps,
        randomize_obstacles=False,
        world=replace(cfg.world, map=c.map, generated_share=0.0),  # the map picked
        shield=replace(cfg.shield, enabled=cfg.shield.enabled or people_monitor),
    )
    return NavEnv(cfg)
