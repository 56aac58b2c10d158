"""The paper's benchmark: scenarios (Static, Pedestrian) of tests, and ``lim2n/Benchmark-v0``.

``gym.make("lim2n/Benchmark-v0", scenario="static", test=3)`` builds one test. Without
reset options the robot is told the test's ``expected`` plan (as a perfect parser would
tell it); ``reset(options={"mission": ..., "constraints": [...]})`` tells it something else
instead, e.g. what the language and sketch layers parsed, or nothing (``"constraints": []``
and a mission without via points, the paper's "RL without constraint information"). Every
episode is scored against the test's ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError, Range, check_keys, load_yaml, num, validate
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
MAX_EPISODES = 10_000
"""The most episodes a scenario may ask of each test."""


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


@dataclass(frozen=True)
class Scenario:
    """A named set of tests on one map, with the people who walk in all of them."""

    name: str
    map: str
    tests: tuple[BenchmarkTest, ...]
    pedestrians: tuple[dict[str, Any], ...] = ()
    episodes: int = num(10, ge=1, le=MAX_EPISODES, unit="episodes")
    """Episodes of each test (the paper's ten repetitions)."""
    source: str = ""

    def __post_init__(self) -> None:
        validate(self, recursive=False)

    def test(self, test_id: int | str) -> BenchmarkTest:
        """The test with id ``test_id`` (1..6, "follow", "guide")."""
        for t in self.tests:
            if t.id == str(test_id):
                return t
        ids = ", ".join(t.id for t in self.tests)
        raise ConfigError(f"scenario {self.name!r} has no test {test_id!r}; tests: {ids}")

    @classmethod
    def load(cls, name_or_path: str | Path) -> Scenario:
        """A built-in scenario (``static``, ``pedestrian``) or a scenario YAML file."""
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
        _check_keys(data, {"name", "map", "tests", "episodes", "pedestrians"}, where)
        tests_path = path.parent / str(data.get("tests", "tests.yaml"))
        raw_tests = load_yaml(tests_path)
        if not isinstance(raw_tests, list) or not raw_tests:
            raise ConfigError(f"{tests_path}: expected a list of tests")
        tests = tuple(_test(t, f"{tests_path}: test[{i}]") for i, t in enumerate(raw_tests))
        ids = [t.id for t in tests]
        if len(set(ids)) != len(ids):
            raise ConfigError(f"{tests_path}: test ids must be unique, got {ids}")
        peds = data.get("pedestrians") or []
        if not isinstance(peds, list):
            raise ConfigError(f"{where}: pedestrians must be a list")
        if len(peds) > MAX_PEDESTRIANS:
            raise ConfigError(
                f"{where}.pedestrians: {len(peds)} people, at most {MAX_PEDESTRIANS} may walk"
            )
        for key in ("name", "map"):
            if key in data and not isinstance(data[key], str):
                raise ConfigError(f"{where}.{key}: expected a string, got {data[key]!r}")
        episodes = data.get("episodes", 10)
        if isinstance(episodes, bool) or not isinstance(episodes, int):
            raise ConfigError(f"{where}.episodes: expected an integer, got {episodes!r}")
        try:
            return cls(
                name=str(data.get("name") or path.stem),
                map=str(data.get("map", "apartment")),
                tests=tests,
                pedestrians=tuple(peds),
                episodes=episodes,
                source=where,
            )
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None


def builtin_scenarios() -> list[str]:
    """Names of the scenarios that ship with lim2n."""
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.yaml") if p.stem != "tests")


def _check_keys(data: Any, known: set[str], where: str) -> None:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping")
    check_keys(data, known, where)


def _test(data: Any, where: str) -> BenchmarkTest:
    known = {"id", "name", "start", "instruction", "sketch", "expected", "truth"}
    _check_keys(data, known | {"pedestrians", "obstacles"}, where)
    if "id" not in data or "start" not in data or "expected" not in data:
        raise ConfigError(f"{where}: a test needs id, start and expected")
    where = f"{where} (id {data['id']})"
    start = np.asarray(data["start"], dtype=np.float64).reshape(-1)
    if start.shape[0] != 3 or not np.all(np.isfinite(start)):
        raise ConfigError(f"{where}.start: expected [x, y, theta], got {data['start']!r}")
    expected = data["expected"]
    _check_keys(
        expected, {"task", "vip", "goal", "via", "constraints", "clarify"}, f"{where}.expected"
    )
    truth = data.get("truth") or {}
    _check_keys(truth, {"hazards", "checkpoints"}, f"{where}.truth")
    sketch = data.get("sketch") or {"strokes": [], "clicks": []}
    _check_keys(sketch, {"strokes", "clicks"}, f"{where}.sketch")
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
        )
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc


class BenchmarkEnv(NavEnv):
    """One benchmark test as an env (``lim2n/Benchmark-v0``).

    The map is fixed (no random obstacles, no random pedestrians); each episode jitters the
    start pose by up to ``start_jitter`` m and ``heading_jitter`` rad, so that repeated
    episodes differ as the paper's ten repetitions do. See :class:`NavEnv` for the
    observation, action, reward and ``info``.
    """

    def __init__(
        self,
        scenario: str = "static",
        test: int | str = 1,
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        render_mode: str | None = None,
        start_jitter: float = 0.1,
        heading_jitter: float = 0.2,
    ) -> None:
        self.scenario = Scenario.load(scenario)
        self.test = self.scenario.test(test)
        base = EnvConfig.load(config)
        cfg = replace(
            base,
            # 90 s: the long tests need more than training's 50 s episodes.
            max_steps=900 if config is None else base.max_steps,
            randomize_obstacles=False,
            world=replace(base.world, map=self.scenario.map),
            pedestrians=replace(base.pedestrians, count=0),
        )
        for name, value, rng in (
            ("start_jitter", start_jitter, Range(ge=0, le=1.0, unit="m")),
            ("heading_jitter", heading_jitter, Range(ge=0, le=math.pi, unit="rad")),
        ):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{name}: expected a number, got {value!r}")
            problem = rng.problem(value)
            if problem is not None:
                raise ConfigError(f"{name}: {problem}")
        super().__init__(cfg, render_mode)
        self.start_jitter = start_jitter
        self.heading_jitter = heading_jitter

    def test_options(self, rng: np.random.Generator) -> dict[str, Any]:
        """The reset options of one episode of this test, told the expected plan."""
        t = self.test
        x, y, theta = t.start
        for _ in range(20):
            dx, dy = rng.uniform(-self.start_jitter, self.start_jitter, 2)
            if self.world.is_free(np.array([x + dx, y + dy]), self.robot.radius):
                x, y = x + dx, y + dy
                break
        theta += rng.uniform(-self.heading_jitter, self.heading_jitter)
        return {
            "start": [x, y, math.remainder(theta, math.tau)],
            "mission": t.expected,
            "constraints": list(t.expected_constraints),
            "hazards": list(t.hazards),
            "checkpoints": list(t.checkpoints),
            "pedestrians": [*t.pedestrians, *self.scenario.pedestrians],
            "obstacles": list(t.obstacles),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        # Seed first, so that the start jitter comes from the episode's own generator.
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
