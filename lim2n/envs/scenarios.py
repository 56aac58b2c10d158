"""The benchmark's scenarios and tests, and ``lim2n/Benchmark-v0``.

A *test set* is the tests of one map (``tests.yaml`` for the apartment, ``tests_<map>.yaml``
for the others): the paper's six kinds, a following and a guiding test, written for that map,
and the map's *walkers* (the people who cross the robot's way in the Pedestrian scenario). A
*scenario* says who walks: nobody (Static), the map's walkers (Pedestrian), or those plus
random ones up to a head count (Crowd), and how they behave.

``gym.make("lim2n/Benchmark-v0", scenario="static", test=3, map="studio")`` builds one test.
Each seed samples the start from the test's start region and varies the walkers' starts,
routes, speeds and policies, so that repeated episodes differ. Without reset options the
robot is told the test's ``expected`` plan (as a perfect parser would tell it);
``reset(options={"mission": ..., "constraints": [...]})`` tells it something else instead,
e.g. what the language and sketch layers parsed, or nothing (``"constraints": []`` and a
mission without via points, the paper's "RL without constraint information"). Every episode
is scored against the test's ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lim2n.config import ConfigError, Range, apply_settings, check_keys, load_yaml, num, validate
from lim2n.envs.config import EnvConfig
from lim2n.envs.constraints import (
    Constraint,
    Mission,
    ViaPoint,
    constraints_from,
    mission_from,
    via_from,
)
from lim2n.envs.nav_env import NavEnv
from lim2n.envs.pedestrians import MAX_PEDESTRIANS

SCENARIOS_DIR = Path(__file__).with_suffix("")
DEFAULT_MAP = "apartment"
MAX_EPISODES = 10_000
"""The most episodes a scenario may ask of each test."""
WALKER_JITTER = 0.3
"""m: how far each seed moves a scripted walker's start and route points."""
SPEED_JITTER = 0.2
"""Each seed scales a scripted walker's speed by a factor in [1 - this, 1 + this]."""
VIP_SPEED_JITTER = 0.1
"""... and a VIP's by one in [1 - this, 1 + this]: a VIP written at 0.5 m/s stays below the
robot's 0.6 m/s, or following would test the top speed, not the policy."""
COUNT_KEY = "pedestrians.count"


@dataclass(frozen=True)
class BenchmarkTest:
    """One test: start, what the user says and draws, the expected plan and the truth."""

    id: str
    name: str
    start: tuple[float, float, float]
    instruction: str
    sketch: dict[str, Any]
    expected: Mission
    expected_constraints: tuple[Constraint, ...]
    hazards: tuple[Constraint, ...]
    checkpoints: tuple[ViaPoint, ...]
    pedestrians: tuple[dict[str, Any], ...] = ()
    obstacles: tuple[Any, ...] = ()
    expected_plan: dict[str, Any] = field(default_factory=dict)
    """The expected plan exactly as written (the ``lim2n parse`` JSON shape)."""
    start_spread: float = num(0.4, ge=0, le=5.0, unit="m")
    """Each seed draws the start uniformly from the disc of this radius round ``start``
    (where the robot fits)."""
    heading_spread: float = num(0.4, ge=0, le=math.pi, unit="rad")
    """... and the heading from ``start``'s ± this."""
    start_region: tuple[tuple[float, float], ...] = ()
    """A polygon to draw the start from instead of the disc (empty: the disc)."""


@dataclass(frozen=True)
class TestSet:
    """The tests of one map and the map's walkers (a ``tests*.yaml`` file)."""

    map: str
    tests: tuple[BenchmarkTest, ...]
    walkers: tuple[dict[str, Any], ...] = ()
    """The people who cross the robot's way in scenarios with ``walkers: scripted``."""
    source: str = ""

    @classmethod
    def load(cls, path: str | Path, map_name: str = DEFAULT_MAP) -> TestSet:
        """A test set from YAML: a list of tests (on ``map_name``), or a mapping with
        ``map``, ``walkers`` and ``tests``."""
        path = Path(path)
        data = load_yaml(path)
        where = str(path)
        walkers: list[Any] = []
        if isinstance(data, dict):
            _check_keys(data, {"map", "walkers", "tests"}, where)
            if "map" in data and not isinstance(data["map"], str):
                raise ConfigError(f"{where}.map: expected a map name, got {data['map']!r}")
            map_name = data.get("map", map_name)
            walkers = data.get("walkers") or []
            if not isinstance(walkers, list):
                raise ConfigError(f"{where}.walkers: expected a list of people")
            data = data.get("tests")
        if not isinstance(data, list) or not data:
            raise ConfigError(f"{where}: expected a list of tests (or a mapping with tests:)")
        tests = tuple(_test(t, f"{where}: test[{i}]") for i, t in enumerate(data))
        ids = [t.id for t in tests]
        if len(set(ids)) != len(ids):
            raise ConfigError(f"{where}: test ids must be unique, got {ids}")
        _check_people(walkers, f"{where}.walkers")
        return cls(map=map_name, tests=tests, walkers=tuple(walkers), source=where)


def test_set_path(map_name: str) -> Path:
    """The built-in test set of ``map_name``."""
    return SCENARIOS_DIR / ("tests.yaml" if map_name == DEFAULT_MAP else f"tests_{map_name}.yaml")


def maps_with_tests() -> list[str]:
    """The built-in maps that have a test set: the apartment first, then the rest by name."""
    others = sorted(p.stem[len("tests_") :] for p in SCENARIOS_DIR.glob("tests_*.yaml"))
    return [DEFAULT_MAP, *others]


@dataclass(frozen=True)
class Scenario:
    """A named set of tests on one map, with the people who walk in all of them."""

    name: str
    map: str
    tests: tuple[BenchmarkTest, ...]
    pedestrians: tuple[dict[str, Any], ...] = ()
    """The people who walk in every test (the map's walkers, then the scenario's own)."""
    episodes: int = num(10, ge=1, le=MAX_EPISODES, unit="episodes")
    """Episodes of each test."""
    source: str = ""
    count: int = num(0, ge=0, le=MAX_PEDESTRIANS, unit="walkers")
    """Walkers in all: random ones join :attr:`pedestrians` up to this head count
    (``--env pedestrians.count=N`` changes it where the scenario has walkers)."""
    orca_fraction: float = num(0.5, ge=0, le=1.0)
    """Share of the random walkers driven by ORCA (plain RVO2); the rest use the SFM."""
    vary: bool = True
    """Each seed varies the walkers' starts, routes, speeds and policies."""
    env: tuple[str, ...] = ()
    """Dotted ``KEY=VALUE`` env settings of this scenario, e.g. the walkers' manners."""
    walkers: bool = False
    """Whether the map's scripted walkers walk (and so ``pedestrians.count`` applies)."""

    def __post_init__(self) -> None:
        validate(self, recursive=False)

    def test(self, test_id: int | str) -> BenchmarkTest:
        """The test with id ``test_id`` (1..6, "follow", "guide")."""
        for t in self.tests:
            if t.id == str(test_id):
                return t
        ids = ", ".join(t.id for t in self.tests)
        raise ConfigError(
            f"scenario {self.name!r} on {self.map!r} has no test {test_id!r}; tests: {ids}"
        )

    @classmethod
    def load(cls, name_or_path: str | Path, map: str | None = None) -> Scenario:
        """A built-in scenario (:func:`builtin_scenarios`) or a scenario YAML file, on ``map``
        (a map with a built-in test set, :func:`maps_with_tests`; default: the scenario's
        own map, the apartment)."""
        path = Path(name_or_path)
        if not path.is_file():
            path = SCENARIOS_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ConfigError(
                f"scenario {str(name_or_path)!r}: no such file and no built-in scenario of "
                f"that name (built-in: {', '.join(builtin_scenarios())})"
            )
        data = load_yaml(path)
        where = str(path)
        known = {"name", "map", "tests", "episodes", "pedestrians", "walkers", "count"}
        _check_keys(data, known | {"orca_fraction", "vary", "env"}, where)
        for key in ("name", "map", "tests"):
            if key in data and not isinstance(data[key], str):
                raise ConfigError(f"{where}.{key}: expected a string, got {data[key]!r}")
        own = path.parent / str(data.get("tests", "tests.yaml"))
        if (map is None or map == data.get("map", DEFAULT_MAP)) and own.is_file():
            # The scenario's own test set (beside it, tests.yaml unless it names another).
            tests = TestSet.load(own, data.get("map", DEFAULT_MAP))
        elif map is None and "tests" in data:
            raise ConfigError(f"{where}.tests: {own}: no such file")
        else:
            name = map or data.get("map", DEFAULT_MAP)
            tests_path = test_set_path(name)
            if not tests_path.is_file():
                raise ConfigError(
                    f"map {name!r} has no benchmark tests (no {tests_path.name}); maps with "
                    f"tests: {', '.join(maps_with_tests())}"
                )
            tests = TestSet.load(tests_path, name)
        walkers = data.get("walkers", "none")
        if walkers not in ("none", "scripted"):
            raise ConfigError(
                f"{where}.walkers: expected none or scripted (the test set's walkers), "
                f"got {walkers!r}"
            )
        peds = data.get("pedestrians") or []
        _check_people(peds, f"{where}.pedestrians")
        people = (*(tests.walkers if walkers == "scripted" else ()), *peds)
        if len(people) > MAX_PEDESTRIANS:
            raise ConfigError(f"{where}: {len(people)} people, at most {MAX_PEDESTRIANS} may walk")
        settings = data.get("env") or []
        if not isinstance(settings, list) or not all(isinstance(s, str) for s in settings):
            raise ConfigError(f"{where}.env: expected a list of KEY=VALUE strings")
        for key, default in (("episodes", 10), ("count", len(people))):
            value = data.get(key, default)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"{where}.{key}: expected an integer, got {value!r}")
        vary = data.get("vary", True)
        if not isinstance(vary, bool):
            raise ConfigError(f"{where}.vary: expected true or false, got {vary!r}")
        try:
            apply_settings(EnvConfig(), settings)
            return cls(
                name=str(data.get("name") or path.stem),
                map=tests.map,
                tests=tests.tests,
                pedestrians=tuple(people),
                episodes=data.get("episodes", 10),
                source=where,
                count=max(len(people), data.get("count", len(people))),
                orca_fraction=float(data.get("orca_fraction", 0.5)),
                vary=vary,
                env=tuple(settings),
                walkers=walkers == "scripted",
            )
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None


def builtin_scenarios() -> list[str]:
    """Names of the scenarios that ship with lim2n."""
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.yaml") if not p.stem.startswith("tests"))


def _check_keys(data: Any, known: set[str], where: str) -> None:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping")
    check_keys(data, known, where)


def _check_people(people: Any, where: str) -> None:
    if not isinstance(people, list):
        raise ConfigError(f"{where}: expected a list of people")
    if len(people) > MAX_PEDESTRIANS:
        raise ConfigError(f"{where}: {len(people)} people, at most {MAX_PEDESTRIANS} may walk")
    for i, p in enumerate(people):
        if not isinstance(p, dict) or "position" not in p:
            raise ConfigError(f"{where}[{i}]: expected a person {{id, position, ...}}, got {p!r}")


def _test(data: Any, where: str) -> BenchmarkTest:
    known = {"id", "name", "start", "instruction", "sketch", "expected", "truth"}
    spread = {"start_spread", "heading_spread", "start_region"}
    _check_keys(data, known | spread | {"pedestrians", "obstacles"}, where)
    if "id" not in data or "start" not in data or "expected" not in data:
        raise ConfigError(f"{where}: a test needs id, start and expected")
    where = f"{where} (id {data['id']})"
    start = np.asarray(data["start"], dtype=np.float64).reshape(-1)
    if start.shape[0] != 3 or not np.all(np.isfinite(start)):
        raise ConfigError(f"{where}.start: expected [x, y, theta], got {data['start']!r}")
    region = _region(data.get("start_region"), f"{where}.start_region")
    expected = data["expected"]
    _check_keys(
        expected, {"task", "vip", "goal", "via", "constraints", "clarify"}, f"{where}.expected"
    )
    truth = data.get("truth") or {}
    _check_keys(truth, {"hazards", "checkpoints"}, f"{where}.truth")
    sketch = data.get("sketch") or {"strokes": [], "clicks": []}
    _check_keys(sketch, {"strokes", "clicks"}, f"{where}.sketch")
    for key in ("start_spread", "heading_spread"):
        value = data.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ConfigError(f"{where}.{key}: expected a number, got {value!r}")
    try:
        mission = mission_from(expected, f"{where}.expected")
        return BenchmarkTest(
            id=str(data["id"]),
            name=str(data.get("name", "")),
            start=(float(start[0]), float(start[1]), float(start[2])),
            instruction=str(data.get("instruction", "")),
            sketch={"strokes": sketch.get("strokes") or [], "clicks": sketch.get("clicks") or []},
            expected=mission,
            expected_constraints=constraints_from(
                expected.get("constraints"), f"{where}.expected.constraints"
            ),
            hazards=constraints_from(truth.get("hazards"), f"{where}.truth.hazards"),
            checkpoints=via_from(truth.get("checkpoints"), f"{where}.truth.checkpoints"),
            pedestrians=tuple(data.get("pedestrians") or []),
            obstacles=tuple(data.get("obstacles") or []),
            expected_plan=dict(expected),
            start_spread=float(data.get("start_spread", 0.4)),
            heading_spread=float(data.get("heading_spread", 0.4)),
            start_region=region,
        )
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}" if where not in str(exc) else str(exc)) from exc


def _region(raw: Any, where: str) -> tuple[tuple[float, float], ...]:
    if raw is None:
        return ()
    try:
        pts = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError):
        pts = np.zeros((0,))
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3 or not np.all(np.isfinite(pts)):
        raise ConfigError(f"{where}: expected a polygon [[x, y], ...] of 3 or more points")
    return tuple((float(x), float(y)) for x, y in pts)


class BenchmarkEnv(NavEnv):
    """One benchmark test as an env (``lim2n/Benchmark-v0``).

    The map is fixed (no random obstacles). Each seed draws the start from the test's start
    region (:attr:`BenchmarkTest.start_spread`, ``heading_spread``, ``start_region``; the
    ``start_jitter``/``heading_jitter`` arguments replace the disc and heading spreads) and,
    with the scenario's ``vary``, moves each scripted walker's start and route points by up
    to :data:`WALKER_JITTER` m, scales its speed, and draws its policy (SFM or ORCA); random
    walkers then join them up to the scenario's head count. ``settings`` are dotted
    ``KEY=VALUE`` env changes applied after the scenario's own (``pedestrians.count=N`` sets
    the head count where the scenario has walkers). See :class:`NavEnv` for the
    observation, action, reward and ``info``.
    """

    def __init__(
        self,
        scenario: str = "static",
        test: int | str = 1,
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        render_mode: str | None = None,
        start_jitter: float | None = None,
        heading_jitter: float | None = None,
        map: str | None = None,
        settings: Sequence[str] = (),
    ) -> None:
        self.scenario = Scenario.load(scenario, map)
        self.test = self.scenario.test(test)
        for name, value, rng in (
            ("start_jitter", start_jitter, Range(ge=0, le=1.0, unit="m")),
            ("heading_jitter", heading_jitter, Range(ge=0, le=math.pi, unit="rad")),
        ):
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{name}: expected a number, got {value!r}")
            problem = rng.problem(value)
            if problem is not None:
                raise ConfigError(f"{name}: {problem}")
        if isinstance(settings, str) or not all(isinstance(x, str) for x in settings):
            raise ConfigError(f"settings: expected a list of KEY=VALUE strings, got {settings!r}")
        count, rest = head_count(settings)
        sc = self.scenario
        base = apply_settings(apply_settings(EnvConfig.load(config), sc.env), rest)
        total = sc.count if count is None or not sc.walkers else count
        if total > MAX_PEDESTRIANS:
            raise ConfigError(f"{COUNT_KEY}: {total} walkers, at most {MAX_PEDESTRIANS}")
        peds = base.pedestrians
        if not any(k.startswith("pedestrians.orca_fraction=") for k in rest):
            peds = replace(peds, orca_fraction=sc.orca_fraction)
        cfg = replace(
            base,
            # 90 s: the long tests need more than training's 50 s episodes.
            max_steps=900 if config is None else base.max_steps,
            randomize_obstacles=False,
            # The scenario's map and head count, whatever a training config drew.
            world=replace(base.world, map=sc.map, generated_share=0.0),
            pedestrians=replace(peds, count=max(0, total - len(sc.pedestrians)), count_max=-1),
        )
        super().__init__(cfg, render_mode)
        self.start_jitter = self.test.start_spread if start_jitter is None else start_jitter
        self.heading_jitter = self.test.heading_spread if heading_jitter is None else heading_jitter

    def test_options(self, rng: np.random.Generator) -> dict[str, Any]:
        """The reset options of one episode of this test, told the expected plan."""
        t = self.test
        x, y = self._start_xy(rng)
        theta = t.start[2] + rng.uniform(-self.heading_jitter, self.heading_jitter)
        start = np.array([x, y])
        people = [self._vary(p, rng, start, vip=True) for p in t.pedestrians]
        people += [self._vary(p, rng, start, vip=False) for p in self.scenario.pedestrians]
        return {
            "start": [x, y, math.remainder(theta, math.tau)],
            "mission": t.expected,
            "constraints": list(t.expected_constraints),
            "hazards": list(t.hazards),
            "checkpoints": list(t.checkpoints),
            "pedestrians": people,
            "obstacles": list(t.obstacles),
        }

    def _start_xy(self, rng: np.random.Generator) -> tuple[float, float]:
        """A start drawn from the test's region where the robot fits (20 tries, then the
        test's own start). The draws per seed are fixed, so every method meets the same."""
        t = self.test
        x0, y0 = t.start[0], t.start[1]
        clearance = self.robot.radius + 0.05
        if t.start_region:
            poly = np.array(t.start_region, dtype=np.float32)
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            draws = rng.uniform(lo, hi, (20, 2))
            for px, py in draws:
                inside = cv2.pointPolygonTest(poly, (float(px), float(py)), False) >= 0
                if inside and self.world.is_free(np.array([px, py]), clearance):
                    return float(px), float(py)
            return x0, y0
        r = self.start_jitter * np.sqrt(rng.uniform(0.0, 1.0, 20))
        a = rng.uniform(-math.pi, math.pi, 20)
        for dx, dy in zip(r * np.cos(a), r * np.sin(a), strict=True):
            if self.world.is_free(np.array([x0 + dx, y0 + dy]), clearance):
                return float(x0 + dx), float(y0 + dy)
        return x0, y0

    def _vary(
        self, person: dict[str, Any], rng: np.random.Generator, start: np.ndarray, vip: bool
    ) -> dict[str, Any]:
        """``person`` as this seed places it: start and route points moved by up to
        :data:`WALKER_JITTER` m where a body fits (and, for the start, clear of the robot),
        speed scaled (:data:`SPEED_JITTER`, a VIP's :data:`VIP_SPEED_JITTER`), and a
        walker's policy drawn (a VIP keeps its own). Always the same number of draws."""
        if not self.scenario.vary:
            return person
        out = dict(person)
        body = self.config.pedestrians.radius + 0.05
        route = [np.asarray(p, dtype=float) for p in person.get("route") or []]
        points = [np.asarray(person["position"], dtype=float), *route]
        moves = rng.uniform(-WALKER_JITTER, WALKER_JITTER, (len(points), 2))
        jitter = VIP_SPEED_JITTER if vip else SPEED_JITTER
        scale = rng.uniform(1.0 - jitter, 1.0 + jitter)
        orca = rng.uniform() < 0.5
        moved = []
        for i, (p, d) in enumerate(zip(points, moves, strict=True)):
            q = p + d
            ok = self.world.is_free(q, body) and (
                i > 0 or np.hypot(*(q - start)) > self.robot.radius + body + 0.5
            )
            moved.append([float(v) for v in (q if ok else p)])
        out["position"] = moved[0]
        if route:
            out["route"] = moved[1:]
        speed = person.get("speed")
        base = self.config.pedestrians.preferred_speed if speed is None else float(speed)
        out["speed"] = base * scale
        if not vip:
            out["policy"] = "orca" if orca else "sfm"
        return out

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        # Seed first, so that the start and the walkers come from the episode's generator.
        super(NavEnv, self).reset(seed=seed)
        merged = self.test_options(self.np_random)
        for key, value in (options or {}).items():
            if key not in ("mission", "constraints"):
                raise ValueError(
                    f"Benchmark-v0 takes reset options 'mission' and 'constraints' (what the "
                    f"robot is told), not {key!r}; the rest comes from the test"
                )
            merged[key] = value
        return super().reset(options=merged)


def head_count(settings: Sequence[str]) -> tuple[int | None, list[str]]:
    """``pedestrians.count`` of ``settings`` (the walkers' head count), and the rest."""
    count, rest = None, []
    for item in settings:
        key, _, raw = item.partition("=")
        if key.strip() != COUNT_KEY:
            rest.append(item)
            continue
        try:
            count = int(raw)
        except ValueError:
            raise ConfigError(
                f"env setting {item!r}: {COUNT_KEY} takes a whole number of walkers"
            ) from None
        if count < 0:
            raise ConfigError(f"env setting {item!r}: {COUNT_KEY} must be >= 0")
    return count, rest
