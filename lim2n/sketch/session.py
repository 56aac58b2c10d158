"""What the UI runs: scenario choices, merging text and sketch into one plan, live episodes.

Nothing here imports FastAPI, so the plan merging and the episode loop are testable (and
usable from a notebook) without the ``ui`` extra.
"""

from __future__ import annotations

import math
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np

from lim2n.envs.config import EnvConfig
from lim2n.envs.constraints import (
    Constraint,
    ConstraintError,
    Mission,
    ViaPoint,
    constraints_from,
    via_from,
)
from lim2n.envs.static_map import StaticMap
from lim2n.envs.world import World, WorldConfig
from lim2n.sketch.strokes import SketchConfig, SketchResult, interpret_strokes

ParseFn = Callable[[str, str, str], dict[str, Any]]
"""``(text, map_name, backend) -> plan`` in the ``lim2n parse`` JSON shape."""
TranscribeFn = Callable[[Path, str], str]
"""``(wav_path, map_name) -> text``."""
Driver = Literal["policy", "manual"]
FREE = "free"
"""The scenario choice without a benchmark test: the bare map, a seeded random start."""


class Unavailable(RuntimeError):
    """An optional part (the language layer, speech-to-text) is not installed."""


class PlanError(ValueError):
    """The instruction and the sketch do not make a runnable plan; the message says why."""


@dataclass(frozen=True)
class UIConfig:
    """The browser UI server: what it serves, who drives, and the request limits."""

    map: str = "apartment"
    """Map of free runs (built-in name or YAML path); scenarios bring their own."""
    policy: str = "planner"
    """Who drives: ``planner`` (A* with constraint info), ``gap``, or an SB3 SAC ``.zip``."""
    backend: str = "rules"
    """``lim2n.llm`` parser backend."""
    pixels_per_metre: int = 60
    """Scale of the map picture."""
    max_body_bytes: int = 256 * 1024
    """Largest JSON request body."""
    max_audio_bytes: int = 2 * 1024 * 1024
    """Largest voice upload (about 60 s of 16 kHz 16-bit mono WAV)."""
    max_audio_seconds: float = 30.0
    """Longest voice recording."""
    max_runs: int = 4
    """Episodes kept at once; the oldest finished one is dropped for a new one."""
    sketch: SketchConfig = field(default_factory=SketchConfig)

    def __post_init__(self) -> None:
        if not 10 <= self.pixels_per_metre <= 200:
            raise ValueError("pixels_per_metre must be in [10, 200]")
        if self.max_body_bytes < 1024 or self.max_audio_bytes < 1024 or self.max_runs < 1:
            raise ValueError("UI limits must allow at least 1 KiB bodies and one run")


# -- scenario choices ---------------------------------------------------------------------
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
    map: str = "apartment"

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
def choices(free_map: str = "apartment") -> tuple[Choice, ...]:
    """The picker: every test of every built-in scenario (Static first), then a free run on
    ``free_map``."""
    from lim2n.envs.scenarios import Scenario, builtin_scenarios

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
    out.append(Choice(FREE, f"free run on {StaticMap.load(free_map).name}", map=free_map))
    return tuple(out)


def _ped_label(p: dict[str, Any]) -> str:
    return str(p.get("name") or p.get("id", ""))


def choice(choice_id: str, free_map: str = "apartment") -> Choice:
    """The picker entry ``choice_id``; PlanError for an unknown one."""
    for c in choices(free_map):
        if c.id == choice_id:
            return c
    known = ", ".join(c.id for c in choices(free_map))
    raise PlanError(f"unknown scenario {choice_id!r}; choose one of {known}")


@lru_cache(maxsize=32)
def _world(map_name: str, obstacles: tuple[tuple[tuple[float, float], ...], ...]) -> World:
    world = World(WorldConfig(map=map_name))
    world.reset(
        np.random.default_rng(0),
        randomize=False,
        extra=[np.asarray(o, dtype=np.float64) for o in obstacles],
    )
    return world


def map_picture(c: Choice, pixels_per_metre: int) -> bytes:
    """PNG of the map as the robot sees it: the world's occupancy raster (with the test's
    clutter), scaled up without smoothing, and a light one-metre grid."""
    world = _world(c.map, c.obstacles)
    occ = world.occupancy
    gray = np.where(occ > 0, 70, 250).astype(np.uint8)
    scale = pixels_per_metre * world.config.resolution
    w = round(world.map.width * pixels_per_metre)
    h = round(world.map.height * pixels_per_metre)
    img = cv2.resize(
        gray, (w, h), interpolation=cv2.INTER_NEAREST if scale >= 1 else cv2.INTER_AREA
    )
    rgb = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    grid = (232, 232, 232)
    for x in range(1, math.ceil(world.map.width)):
        col = round(x * pixels_per_metre)
        rgb[:, col][img[:, col] > 128] = grid
    for y in range(1, math.ceil(world.map.height)):
        row = h - round(y * pixels_per_metre)
        rgb[row][img[row] > 128] = grid
    # The enclosing walls lie on the raster's outer edge; draw them so the room is closed.
    cv2.rectangle(rgb, (0, 0), (w - 1, h - 1), (70, 70, 70), 2)
    ok, png = cv2.imencode(".png", rgb)
    if not ok:
        raise RuntimeError("could not encode the map picture")
    return bytes(png.tobytes())


def map_info(c: Choice, pixels_per_metre: int) -> dict[str, Any]:
    """The semantic map for the page: size, labelled objects, walls, people, start pose."""
    smap = _world(c.map, c.obstacles).map
    return {
        "name": smap.name,
        "width": smap.width,
        "height": smap.height,
        "pixels_per_metre": pixels_per_metre,
        "objects": [
            {
                "name": o.name,
                "polygon": o.polygon.round(3).tolist(),
                "laser_visible": o.laser_visible,
            }
            for o in smap.objects
        ],
        "clutter": [list(map(list, o)) for o in c.obstacles],
        "people": [{"name": p.name, "id": p.id} for p in smap.people],
        **c.to_dict(),
    }


# -- one plan from the instruction and the sketch -----------------------------------------
@dataclass(frozen=True)
class Told:
    """What the robot will be told, and where each part came from (for drawing)."""

    mission: Mission | None
    constraints: tuple[Constraint, ...] = ()
    items: tuple[dict[str, Any], ...] = ()
    """Display items ``{"source": "text" | "sketch", "kind", "name", geometry...}``."""
    clarify: str | None = None
    plan: dict[str, Any] | None = None
    """The parser's plan as it came."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "clarify": self.clarify,
            "mission": None if self.mission is None else self.mission.to_dict(),
            "told": list(self.items),
            "plan": self.plan,
        }


def tell(
    instruction: str,
    strokes: list[Any],
    clicks: list[Any],
    map_name: str,
    parse: ParseFn,
    backend: str,
    sketch_config: SketchConfig | None = None,
    via_radius: float = 0.5,
) -> Told:
    """Merge the parsed instruction with the sketch.

    The task and the VIP come from the text; the goal is the clicked one, else the one the
    text names, else the end of the traced route; via points are the text's, then the
    route's in drawing order; constraints are the text's and the sketch's. A parser
    question comes back as ``clarify`` with nothing to run.
    """
    smap = StaticMap.load(map_name)
    sketch: SketchResult = interpret_strokes(strokes, clicks, smap, sketch_config)
    plan: dict[str, Any] | None = None
    text = instruction.strip()
    if text:
        plan = parse(text, map_name, backend)
        if not isinstance(plan, dict):
            raise PlanError(f"the parser returned {type(plan).__name__}, not a plan")
        if plan.get("clarify"):
            return Told(None, clarify=str(plan["clarify"]), plan=plan)
    try:
        text_constraints = constraints_from((plan or {}).get("constraints"), "plan.constraints")
        text_via = via_from((plan or {}).get("via"), "plan.via", via_radius)
    except ConstraintError as exc:
        raise PlanError(f"the parsed plan is malformed: {exc}") from exc
    task = str((plan or {}).get("task") or "goto")
    vip = (plan or {}).get("vip")
    goal_data = (plan or {}).get("goal") or {}
    goal: tuple[float, float] | None = None
    goal_name = ""
    if isinstance(goal_data, dict) and goal_data.get("xy") is not None:
        xy = goal_data["xy"]
        goal, goal_name = (float(xy[0]), float(xy[1])), str(goal_data.get("name") or "")
    via: tuple[ViaPoint, ...] = text_via + sketch.via(via_radius)
    if sketch.goal is not None:
        goal, goal_name = sketch.goal, "clicked goal"
    elif goal is None and task != "follow" and sketch.via(via_radius):
        goal, via, goal_name = via[-1].xy, via[:-1], "end of the traced route"
    if goal is None and task in ("goto", "guide"):
        raise PlanError(
            "no goal: click on the map (Goal tool), trace a route, or name a place in the "
            "instruction"
        )
    try:
        mission = Mission(
            task=task,  # type: ignore[arg-type]  # Mission checks the name
            goal=goal,
            goal_name=goal_name,
            via=via,
            vip=vip if isinstance(vip, int) and not isinstance(vip, bool) else None,
        )
    except ConstraintError as exc:
        raise PlanError(str(exc)) from exc
    items: list[dict[str, Any]] = [{"source": "text", **c.to_dict()} for c in text_constraints]
    items += [{"source": "text", "kind": "via", **v.to_dict()} for v in text_via]
    if goal is not None and sketch.goal is None and plan is not None and goal_name:
        items.append({"source": "text", "kind": "goal", "name": goal_name, "xy": list(goal)})
    items += [{"source": "sketch", **i.to_dict()} for i in sketch.items]
    return Told(
        mission,
        constraints=text_constraints + sketch.constraints,
        items=tuple(items),
        plan=plan,
    )


# -- policies ----------------------------------------------------------------------------
Policy = Callable[[Any], np.ndarray]


@dataclass(frozen=True)
class PolicySpec:
    """Who drives: ``planner``, ``gap`` or a path to an SB3 SAC ``.zip`` (checked up front)."""

    name: str = "planner"

    def __post_init__(self) -> None:
        if self.name in ("planner", "gap"):
            return
        path = Path(self.name)
        if path.suffix != ".zip" or not path.is_file():
            raise ValueError(
                f"policy {self.name!r}: use 'planner', 'gap' or an existing SB3 SAC model .zip"
            )

    @property
    def label(self) -> str:
        """What the page shows."""
        if self.name == "planner":
            return "classical planner with constraint info (A*)"
        if self.name == "gap":
            return "reactive gap follower"
        return f"SAC policy {Path(self.name).name}"

    def env_config(self) -> EnvConfig | None:
        """The env config a trained model needs (from its run folder), else None."""
        if self.name.endswith(".zip"):
            from lim2n.evaluation import run_env_config

            return run_env_config(Path(self.name))
        return None

    def make(self, env: Any) -> Policy:
        """The policy for ``env``."""
        if self.name == "planner":
            from lim2n.policies.planner import PlannerWithCI

            return PlannerWithCI(env)
        from lim2n.evaluation import load_policy

        return load_policy(self.name, env)


def make_env(c: Choice, spec: PolicySpec) -> Any:
    """The env of one picker entry: the benchmark test, or the bare map for a free run."""
    base = spec.env_config()
    if c.scenario is not None:
        from lim2n.envs.scenarios import BenchmarkEnv

        return BenchmarkEnv(scenario=c.scenario, test=c.test or "1", config=base)
    from lim2n.envs.nav_env import NavEnv

    cfg = base or EnvConfig()
    cfg = replace(
        cfg,
        max_steps=900 if base is None else cfg.max_steps,
        randomize_obstacles=False,
        world=replace(cfg.world, map=c.map),
    )
    return NavEnv(cfg)


# -- live episodes -------------------------------------------------------------------------
def sse(event: str, data: dict[str, Any]) -> str:
    """One server-sent event."""
    import json

    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


def _r(v: float, nd: int = 3) -> float:
    return round(float(v), nd)


class Episode:
    """One run the page watches: the env, the driver, and the stream of frames."""

    beam_stride = 2
    """Every n-th laser beam is streamed."""

    def __init__(
        self,
        env: Any,
        told: Told,
        policy: Policy | None,
        seed: int,
        speed: float,
        driver: Driver = "policy",
    ) -> None:
        assert told.mission is not None
        self.id = uuid.uuid4().hex
        self.env = env
        self.told = told
        self.driver = driver
        self.speed = 1.0 if driver == "manual" else speed
        self.seed = seed
        self.command = np.array([-1.0, 0.0], dtype=np.float32)
        """Manual command in action units: [-1, 0] stands still."""
        self.stop_requested = False
        self.streaming = False
        self.finished = False
        self.created = time.monotonic()
        self._lock = threading.Lock()
        self.obs, _ = env.reset(
            seed=seed,
            options={"mission": told.mission, "constraints": list(told.constraints)},
        )
        self.policy = policy
        self._sent = 0
        self.path_m = 0.0

    def control(self, linear: float, angular: float) -> None:
        """Manual driving: ``linear`` in [0, 1] of v_max, ``angular`` in [-1, 1] of w_max."""
        self.command = np.array([2.0 * linear - 1.0, angular], dtype=np.float32)

    def _frame(self) -> dict[str, Any]:
        u = self.env.unwrapped
        x, y, th = u.robot.pose
        crowd = u.crowd
        peds = [
            [_r(p[0], 2), _r(p[1], 2), _r(crowd.radii[i], 2), crowd.names[i] or str(crowd.ids[i])]
            for i, p in enumerate(crowd.positions)
        ]
        trail = u.trail[self._sent :]
        self._sent = len(u.trail)
        return {
            "step": int(u.steps),
            "t": _r(u.steps * u.config.dt, 2),
            "robot": [_r(x), _r(y), _r(th)],
            "target": [_r(v) for v in u.target],
            "peds": peds,
            "scan": [_r(r, 2) for r in u.scan[:: self.beam_stride]],
            "trail": [[_r(a), _r(b)] for a, b in trail],
        }

    def start_event(self) -> dict[str, Any]:
        u = self.env.unwrapped
        return {
            "run_id": self.id,
            "dt": float(u.config.dt),
            "radius": float(u.robot.radius),
            "angles": [_r(a, 4) for a in u.lidar.angles[:: self.beam_stride]],
            "range_max": float(u.lidar.config.range_max),
            "goal": [_r(v) for v in u.goal],
            "driver": self.driver,
        }

    def _outcome(self, info: dict[str, Any], truncated: bool) -> dict[str, Any]:
        u = self.env.unwrapped
        collision = bool(info["collision"])
        if self.stop_requested:
            reason = "stopped"
        elif info["is_success"]:
            reason = "task completed"
        elif collision:
            reason = "collision with a " + (
                "person" if info["collision_pedestrian"] else "laser-visible obstacle"
            )
        elif info["task_completed"]:
            failed = [
                name
                for key, name in (
                    ("touched_potential_obstacle", "touched a potential obstacle (α)"),
                    ("entered_safety_zone", "entered a safety zone (β)"),
                    ("missed_waypoint", "missed a point to pass (γ)"),
                )
                if info[key]
            ]
            reason = "reached the goal but " + ", ".join(failed)
        elif truncated:
            reason = "timed out"
        else:
            reason = "ended"
        return {
            "success": bool(info["is_success"]),
            "completed": bool(info["task_completed"]),
            "collision": collision,
            "alpha": bool(info["touched_potential_obstacle"]),
            "beta": bool(info["entered_safety_zone"]),
            "gamma": bool(info["missed_waypoint"]),
            "timeout": bool(truncated and not collision),
            "stopped": self.stop_requested,
            "time_s": _r(u.steps * u.config.dt, 2),
            "path_m": _r(self.path_m, 2),
            "steps": int(u.steps),
            "reason": reason,
            "truth": [c.to_dict() for c in u.hazards],
            "checkpoints": [list(cp.xy) for cp in u.checkpoints],
        }

    def events(self, sleep: Callable[[float], None] = time.sleep) -> Iterator[str]:
        """Run the episode, yielding server-sent events: ``start``, ``frame``s, ``outcome``.

        ``speed`` times real time (0: as fast as it computes); at higher speeds only every
        few steps is sent, so the page gets at most about 20 frames a second.
        """
        with self._lock:
            if self.streaming or self.finished:
                yield sse("error", {"error": "this run is already being watched or is over"})
                return
            self.streaming = True
        u = self.env.unwrapped
        dt = float(u.config.dt)
        stride = 5 if self.speed == 0 else max(1, math.ceil(self.speed / 2))
        try:
            yield sse("start", self.start_event())
            yield sse("frame", self._frame())
            prev = np.asarray(u.robot.position, dtype=np.float64)
            info: dict[str, Any] = {}
            truncated = False
            while True:
                tick = time.monotonic()
                for _ in range(stride):
                    if self.driver == "manual" or self.policy is None:
                        action = self.command.copy()
                    else:
                        action = self.policy(self.obs)
                    self.obs, _, terminated, truncated, info = self.env.step(action)
                    pos = np.asarray(u.robot.position, dtype=np.float64)
                    self.path_m += float(np.hypot(*(pos - prev)))
                    prev = pos
                    if terminated or truncated or self.stop_requested:
                        break
                yield sse("frame", self._frame())
                if terminated or truncated or self.stop_requested:
                    break
                if self.speed > 0:
                    sleep(max(0.0, dt * stride / self.speed - (time.monotonic() - tick)))
            yield sse("outcome", self._outcome(info, truncated))
        finally:
            self.finished = True


class Runs:
    """The episodes the server holds, at most ``limit`` (finished ones make room first)."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self._runs: dict[str, Episode] = {}
        self._lock = threading.Lock()

    def add(self, ep: Episode) -> None:
        with self._lock:
            while len(self._runs) >= self.limit:
                done = [e for e in self._runs.values() if e.finished or not e.streaming]
                victim = min(done or self._runs.values(), key=lambda e: e.created)
                victim.stop_requested = True
                del self._runs[victim.id]
            self._runs[ep.id] = ep

    def get(self, run_id: str) -> Episode | None:
        with self._lock:
            return self._runs.get(run_id)
