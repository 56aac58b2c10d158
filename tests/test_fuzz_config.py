"""Env configs at the door: every field typed, finite and in range, or refused naming its key.

The property tests draw config dicts (random sections and fields, with values in range and
junk: NaN, inf, negatives, huge integers, bools, strings, lists) and check that each is
either accepted, and then makes an env that resets and steps with finite observations and
rewards, or refused with an :class:`~lim2n.errors.InputError` whose message names a key
the dict set. The regression tests are the configs the fuzzing of issue 17 found.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import lim2n
from lim2n.config import Range, to_dict
from lim2n.envs import EnvConfig, NavEnv, ResetError
from lim2n.envs.config import SECTIONS, RewardConfig
from lim2n.envs.observation import OBSERVATION_TYPES
from lim2n.envs.pedestrians import Crowd, PedestrianConfig, PedestrianSpec
from lim2n.envs.render import frame_size
from lim2n.envs.scenarios import BenchmarkEnv, Scenario
from lim2n.envs.sfm import SocialForceModel, SocialForceParams
from lim2n.envs.world import World, WorldConfig
from lim2n.errors import InputError, OptionError

NAN, INF = float("nan"), float("inf")
JUNK: list[Any] = [NAN, INF, -INF, -1, -1.0, 0, 2**31, 2**63, 10**400, 1e308]
JUNK += [True, "x", [1, 2], None, {}]
"""Values no numeric field takes (or only some do: 0, -1)."""


# -- the schema: every field of every section, with its range ------------------------------
def _ranged_fields(cls: type, where: str) -> dict[str, tuple[Any, Range | None, Any]]:
    """Dotted key -> (annotation, range, default) of every leaf field of dataclass ``cls``."""
    out: dict[str, tuple[Any, Range | None, Any]] = {}
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        key = f"{where}.{f.name}" if where else f.name
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out.update(_ranged_fields(tp, key))  # type: ignore[arg-type]
        elif f.name != "types":
            default = (
                f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
            )
            out[key] = (tp, f.metadata.get("range"), default)
    return out


FIELDS = _ranged_fields(EnvConfig, "")
PARAMS = {
    name: _ranged_fields(cls.Params, f"observation.types.{name}")
    for name, cls in OBSERVATION_TYPES.items()
}

CHEAP: dict[str, tuple[float, float]] = {
    "max_steps": (1, 8),
    "lidar.num_beams": (1, 720),
    "world.resolution": (0.05, 0.2),
    "world.num_squares": (0, 6),
    "world.num_segments": (0, 6),
    "world.detour_candidates": (1, 6),
    "pedestrians.count": (0, 6),
    "pedestrians.orca.max_neighbors": (0, 10),
    "constraints.potential_obstacles": (0, 3),
    "constraints.safety_zones": (0, 3),
    "constraints.via_points": (0, 3),
    "observation.types.local_map.size": (8, 64),
    "observation.types.pedestrians.k": (1, 8),
}
"""Narrower draws for the fields whose cost grows with their value, where an env is run."""


def _is_number(tp: Any) -> bool:
    return tp in (int, float) or (
        typing.get_origin(tp) is tuple and all(a in (int, float) for a in typing.get_args(tp))
    )


def _in_range(key: str, tp: Any, rng: Range, cheap: bool) -> st.SearchStrategy[Any]:
    lo = rng.ge if rng.ge is not None else rng.gt
    hi = rng.le if rng.le is not None else rng.lt
    assert lo is not None and hi is not None, key
    if cheap and key in CHEAP:
        lo, hi = max(lo, CHEAP[key][0]), min(hi, CHEAP[key][1])
    base = typing.get_args(tp)[0] if typing.get_origin(tp) is tuple else tp
    if base is int:
        one: st.SearchStrategy[Any] = st.integers(math.ceil(lo), math.floor(hi))
    else:
        one = st.floats(lo, hi, exclude_min=rng.gt is not None, exclude_max=rng.lt is not None)
    if typing.get_origin(tp) is tuple:
        return st.lists(one, min_size=2, max_size=2).map(
            lambda v: sorted(v) if v[0] != v[1] or base is int else v
        ) | st.lists(one, min_size=2, max_size=2)
    return one


def _value(
    key: str, tp: Any, rng: Range | None, default: Any, cheap: bool
) -> st.SearchStrategy[Any]:
    """A strategy for field ``key``: its default, a value of its type and range, or junk
    (one draw in three; one in eight where an env is run, so that most envs get built)."""
    good: st.SearchStrategy[Any] = st.just(to_dict(default))
    if _is_number(tp) and rng is not None:
        good = good | _in_range(key, tp, rng, cheap)
    elif tp is bool:
        good = st.booleans()
    elif typing.get_origin(tp) is typing.Literal:
        good = st.sampled_from(typing.get_args(tp))
    return _sometimes(1 / 8 if cheap else 1 / 3).flatmap(
        lambda bad: st.sampled_from(JUNK) if bad else good
    )


def _sometimes(p: float) -> st.SearchStrategy[bool]:
    """True about once in ``1 / p`` draws. Hypothesis draws a range's ends far more often than
    the rest, so True is a value in the middle (and False is what a failure shrinks to)."""
    n = round(1 / p)
    return st.integers(1, n).map(lambda i: i == (n + 1) // 2)


def _set(d: dict[str, Any], key: str, value: Any) -> None:
    *parents, leaf = key.split(".")
    for part in parents:
        d = d.setdefault(part, {})
    d[leaf] = value


@st.composite
def config_dicts(draw: st.DrawFn, cheap: bool = False) -> dict[str, Any]:
    """A config dict: a few fields set (maybe an unknown key), and maybe observation types."""
    out: dict[str, Any] = {}
    keys = draw(st.lists(st.sampled_from(sorted(FIELDS)), max_size=6, unique=True))
    skip = {"world.map", "lidar.preset"}
    for key in keys:
        if key in skip:
            continue
        tp, rng, default = FIELDS[key]
        _set(out, key, draw(_value(key, tp, rng, default, cheap)))
    if draw(_sometimes(0.05)):
        _set(out, draw(st.sampled_from(["junk", "robot.junk", "pedestrians.sfm.junk"])), 1)
    if draw(st.booleans()):
        types: dict[str, Any] = {}
        for name in draw(st.lists(st.sampled_from(sorted(PARAMS)), max_size=4, unique=True)):
            params: dict[str, Any] = {}
            for key in draw(st.lists(st.sampled_from(sorted(PARAMS[name]) or [""]), max_size=3)):
                if key:
                    tp, rng, default = PARAMS[name][key]
                    params[key.rsplit(".", 1)[1]] = draw(_value(key, tp, rng, default, cheap))
            types[name] = params
        if draw(_sometimes(0.05)):
            types[draw(st.sampled_from(["lidar", "scan"]))] = draw(st.sampled_from(JUNK))
        out["observation"] = {"types": types}
    return out


def _keys(d: Any, where: str = "") -> set[str]:
    """Every dotted key set in ``d``, at every depth."""
    out = set()
    if isinstance(d, dict):
        for k, v in d.items():
            key = f"{where}.{k}" if where else str(k)
            out.add(key)
            out |= _keys(v, key)
    return out


def _names_a_key(exc: Exception, d: dict[str, Any]) -> bool:
    message = str(exc)
    return any(key in message for key in _keys(d))


def _finite(obs: Any) -> bool:
    if isinstance(obs, dict):
        return all(_finite(v) for v in obs.values())
    return bool(np.all(np.isfinite(np.asarray(obs, dtype=np.float64))))


# -- property tests ----------------------------------------------------------------------
@given(config_dicts())
def test_a_config_dict_loads_or_names_its_key(d: dict[str, Any]) -> None:
    try:
        cfg = EnvConfig.load(d)
    except InputError as exc:
        assert _names_a_key(exc, d), f"{exc} names none of {sorted(_keys(d))}"
        return
    # Accepted: every number is finite and the config goes back and forth unchanged.
    for key in FIELDS:
        value: Any = cfg
        for part in key.split("."):
            value = getattr(value, part)
        for x in np.ravel(np.asarray(value, dtype=object)):
            assert not isinstance(x, float) or math.isfinite(x), key
    assert EnvConfig.load(cfg.to_dict()) == cfg


@given(config_dicts(cheap=True), st.integers(0, 2**16))
def test_an_accepted_config_runs_with_finite_numbers(d: dict[str, Any], seed: int) -> None:
    try:
        env = gym.make("lim2n/Nav-v0", config=d)
    except InputError as exc:
        assert _names_a_key(exc, d), f"{exc} names none of {sorted(_keys(d))}"
        return
    nav = env.unwrapped
    assert isinstance(nav, NavEnv)
    nav.reset_attempts = 3
    try:
        obs, _ = env.reset(seed=seed)
    except ResetError as exc:
        # A sound config the map cannot host: refused with what to change.
        assert "could not place" in str(exc) and "Lower" in str(exc)
        return
    assert _finite(obs)
    env.action_space.seed(seed)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert _finite(obs) and math.isfinite(float(reward))
        assert all(math.isfinite(v) for v in info["reward_terms"].values())
        if terminated or truncated:
            break
    env.close()


BAD_INTS: list[int] = [-1, 0, 2**31, 2**63, 10**400]
BAD_FLOATS: list[float] = [NAN, INF, -INF, -1.0, 0.0, 1e308, *BAD_INTS]


def _typed(key: str, tp: Any, rng: Range) -> st.SearchStrategy[Any]:
    """A value of field ``key``'s type (what mypy lets a caller pass), in range or not."""
    pair = typing.get_origin(tp) is tuple
    base = typing.get_args(tp)[0] if pair else tp
    bad = st.sampled_from(BAD_INTS if base is int else BAD_FLOATS)
    one = _in_range(key, base, rng, cheap=False) | bad
    return st.tuples(one, one) if pair else one


def _section_kwargs() -> st.SearchStrategy[tuple[str, dict[str, Any]]]:
    def kwargs(name: str) -> st.SearchStrategy[tuple[str, dict[str, Any]]]:
        leaves = {
            k.split(".", 1)[1]: v
            for k, v in FIELDS.items()
            if k.startswith(f"{name}.") and k.count(".") == 1 and _is_number(v[0])
        }
        optional = {k: _typed(f"{name}.{k}", tp, rng) for k, (tp, rng, _) in leaves.items() if rng}
        return st.fixed_dictionaries({}, optional=optional).map(lambda kw: (name, kw))

    return st.sampled_from([n for n in SECTIONS if n != "observation"]).flatmap(kwargs)


@given(_section_kwargs())
def test_direct_construction_is_checked_with_dotted_keys(drawn: tuple[str, dict[str, Any]]) -> None:
    name, kwargs = drawn
    try:
        section = SECTIONS[name](**kwargs)
        cfg = EnvConfig(**{name: section})
    except InputError as exc:
        assert any(f"{name}.{k}" in str(exc) for k in kwargs), str(exc)
        return
    assert EnvConfig.load(cfg.to_dict()) == cfg


# -- every field has a finite range ------------------------------------------------------
def test_every_numeric_field_has_a_finite_range() -> None:
    fields = {**FIELDS, **{k: v for p in PARAMS.values() for k, v in p.items()}}
    numeric = {k: v for k, v in fields.items() if _is_number(v[0])}
    assert len(numeric) > 80
    for key, (_, rng, default) in numeric.items():
        assert rng is not None, f"{key} has no num() range"
        lo = rng.ge if rng.ge is not None else rng.gt
        hi = rng.le if rng.le is not None else rng.lt
        assert lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi), key
        for x in np.ravel(default):
            assert rng.problem(float(x)) is None, f"{key}'s default {default} is out of its range"


def test_the_repository_configs_still_load() -> None:
    root = Path(__file__).parent.parent
    for path in sorted((root / "configs" / "env").glob("*.yaml")):
        EnvConfig.load(path)
    import yaml

    for path in sorted((root / "configs").glob("sac*.yaml")):
        env = (yaml.safe_load(path.read_text()) or {}).get("env") or {}
        EnvConfig.load(env)
    for name in ("static", "pedestrian"):
        Scenario.load(name)


# -- the configs issue 17's fuzzing found ------------------------------------------------
REFUSED = [
    (
        {"observation": {"types": {"goal": {"max_distance": NAN}}}},
        "observation.types.goal.max_distance",
    ),
    ({"reward": {"step": NAN}}, "reward.step"),
    ({"pedestrians": {"personal_space": INF}}, "pedestrians.personal_space"),
    ({"pedestrians": {"preferred_speed": NAN}}, "pedestrians.preferred_speed"),
    ({"constraints": {"safety_margin": [6.0, 7.0]}}, "constraints.safety_margin"),
    ({"pedestrians": {"speed_std": -1}}, "pedestrians.speed_std"),
    ({"world": {"resolution": INF}}, "world.resolution"),
    ({"dt": NAN}, "dt"),
    ({"dt": 2**63}, "dt"),
    ({"dt": 1e6}, "dt"),
    ({"lidar": {"num_beams": 2**31}}, "lidar.num_beams"),
    ({"lidar": {"fov": 5e-324}}, "lidar.fov"),
    ({"pedestrians": {"count": 10000}}, "pedestrians.count"),
    (
        {"observation": {"types": {"local_map": {"size": 20000}}}},
        "observation.types.local_map.size",
    ),
    ({"max_steps": 2**31}, "max_steps"),
    ({"world": {"square_size": [0.5, 0.1]}}, "world.square_size"),
    ({"lidar": {"range_min": 5.0, "range_max": 1.0}}, "lidar.range_min"),
    ({"task": {"follow_band": [1.5, 0.8]}}, "task.follow_band"),
    ({"pedestrians": {"speed_range": [1.3, 0.4]}}, "pedestrians.speed_range"),
    ({"constraints": {"via_points": [3, 1]}}, "constraints.via_points"),
    ({"pedestrians": {"sfm": {"max_substep": 1e-9}}}, "pedestrians.sfm.max_substep"),
    ({"pedestrians": {"sfm": {"ped_range": 1e-3}}}, "pedestrians.sfm.ped_range"),
    ({"pedestrians": {"orca": {"time_horizon": 1e-300}}}, "pedestrians.orca.time_horizon"),
    ({"render": {"pixels_per_metre": 1e9}}, "render.pixels_per_metre"),
    ({"observation": {"types": {"lidar": {}}}}, "observation.types.lidar"),
    ({"observation": {"types": {}}}, "observation.types"),
]


@pytest.mark.parametrize(("config", "key"), REFUSED, ids=[k for _, k in REFUSED])
def test_bad_values_are_refused_at_load_naming_the_key(config: dict[str, Any], key: str) -> None:
    # Refused while the dict is read, before any world, scan or crowd is built.
    with pytest.raises(InputError, match=rf"(^|\W){key}\b"):
        EnvConfig.load(config)
    with pytest.raises(InputError, match=rf"(^|\W){key}\b"):
        gym.make("lim2n/Nav-v0", config=config)


def test_a_huge_integer_is_refused_naming_the_key() -> None:
    with pytest.raises(InputError, match=r"lidar\.num_beams: .*integer.* is out of range"):
        EnvConfig.load({"lidar": {"num_beams": 10**400}})
    with pytest.raises(InputError, match=r"world\.num_squares: .*integer.* is out of range"):
        EnvConfig(world=WorldConfig(num_squares=10**400))


def test_direct_construction_is_checked() -> None:
    with pytest.raises(InputError, match=r"reward\.step: nan is not a finite number"):
        EnvConfig(reward=RewardConfig(step=NAN))
    bad = RewardConfig()
    object.__setattr__(bad, "step", INF)  # a section built around its own check
    with pytest.raises(InputError, match=r"reward\.step"):
        EnvConfig(reward=bad)
    with pytest.raises(InputError, match=r"robot: expected a RobotConfig"):
        EnvConfig(robot={"radius": 0.2})  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"pedestrians\.sfm\.tau must be > 0"):
        SocialForceParams(tau=0.0)
    with pytest.raises(InputError, match=r"pedestrians\.sfm\.tau: .*integer.* is out of range"):
        SocialForceParams(tau=10**400)


def test_the_message_says_what_is_accepted() -> None:
    with pytest.raises(InputError) as caught:
        EnvConfig.load({"lidar": {"num_beams": 2**31}})
    assert "<= 8192" in str(caught.value)
    with pytest.raises(InputError) as caught:
        EnvConfig.load({"pedestrians": {"count": 10000}})
    assert "<= 200" in str(caught.value)
    with pytest.raises(InputError) as caught:
        EnvConfig.load({"dt": 1e6})
    assert "<= 1 s" in str(caught.value)


def _map(tmp_path: Path, width: float, height: float) -> str:
    path = tmp_path / "hall.yaml"
    path.write_text(f"name: hall\nsize: [{width}, {height}]\nobjects: []\n")
    return str(path)


def test_a_map_over_the_size_cap_is_refused_at_make(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"200 m a side"):
        NavEnv({"world": {"map": _map(tmp_path, 2000, 2000)}})


def test_a_raster_over_the_cell_cap_is_refused_naming_the_resolution(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"world\.resolution: .*25,000,000.*at least 0\.03 m"):
        NavEnv({"world": {"map": _map(tmp_path, 150, 150), "resolution": 0.01}})
    with pytest.raises(InputError, match=r"world\.resolution: 0\.001 m on map 'apartment'"):
        NavEnv({"world": {"resolution": 0.001}})


def test_a_frame_over_the_pixel_cap_is_refused_naming_the_scale() -> None:
    assert frame_size(10.0, 8.0, 50.0) == (500, 400)
    assert frame_size(0.01, 0.01, 1.0) == (1, 1)
    with pytest.raises(InputError, match=r"render\.pixels_per_metre: 1000 px/m .* at most 457\.9"):
        frame_size(10.0, 8.0, 1000.0)


# -- what a reset samples is sound at the caps -------------------------------------------
def test_a_safety_margin_at_its_cap_resets() -> None:
    zones = {"probability": 1.0, "safety_zones": [3, 3], "safety_margin": [5.0, 5.0]}
    env = NavEnv({"constraints": zones, "pedestrians": {"count": 0}, "max_steps": 3})
    for seed in range(5):
        env.reset(seed=seed)


def test_zero_speed_spread_and_still_pedestrians_run() -> None:
    peds = {"count": 3, "speed_std": 0.0, "speed_range": [0.0, 0.0], "preferred_speed": 0.0}
    env = NavEnv({"pedestrians": peds, "max_steps": 5})
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, reward, *_ = env.step(env.action_space.sample())
        assert _finite(obs) and math.isfinite(reward)


def test_the_largest_crowd_and_scan_run_with_finite_numbers() -> None:
    env = NavEnv(
        {
            "pedestrians": {"count": 200, "radius": 0.05, "spawn_distance": 0.0},
            "lidar": {"num_beams": 8192},
            "observation": {"types": {"scan": {}, "pedestrians": {"k": 200}, "local_map": {}}},
            "max_steps": 2,
        }
    )
    obs, _ = env.reset(seed=0)
    obs, reward, *_ = env.step(env.action_space.sample())
    assert obs["scan"].shape == (8192,) and obs["pedestrians"].shape == (200, 5)
    assert _finite(obs) and math.isfinite(reward)


def test_the_narrowest_fan_of_the_most_beams_scans() -> None:
    # Every beam 1.2e-6 rad from the next: each obstacle is cast against the beams it
    # covers, not against the millions of increments round its angle.
    env = NavEnv({"lidar": {"fov": 0.01, "num_beams": 8192}, "max_steps": 3})
    obs, _ = env.reset(seed=0)
    obs, reward, *_ = env.step(env.action_space.sample())
    assert _finite(obs) and math.isfinite(reward) and obs["scan"].min() < 1.0


def test_social_forces_stay_finite_at_the_range_limits() -> None:
    strongest = SocialForceParams(
        ped_strength=1000.0,
        ped_range=0.02,
        obstacle_strength=1000.0,
        obstacle_range=0.02,
        side_bias=10.0,
        max_speed_factor=10.0,
        tau=0.01,
    )
    # Three bodies of the largest radius on one spot, a robot of the largest radius on them.
    pos = np.array([[1.0, 1.0], [1.0, 1.0], [1.0 + 1e-9, 1.0]])
    new_pos, new_vel = SocialForceModel(strongest).step(
        pos,
        np.zeros((3, 2)),
        np.array([[5.0, 1.0]] * 3),
        5.0,
        1.5,
        np.array([[0.0, 0.0, 0.0, 5.0]]),
        1.0,
        others_pos=[[1.0, 1.0]],
        others_radius=2.0,
    )
    assert np.all(np.isfinite(new_pos)) and np.all(np.isfinite(new_vel))


# -- the benchmark's scenarios and placed pedestrians ------------------------------------
def test_benchmark_jitter_is_checked() -> None:
    for bad in (NAN, -0.1, 5.0, True, 10**400):
        with pytest.raises(InputError, match="start_jitter"):
            BenchmarkEnv(start_jitter=bad)
    with pytest.raises(InputError, match="heading_jitter"):
        BenchmarkEnv(heading_jitter=INF)


def test_scenario_fields_are_checked(tmp_path: Path) -> None:
    (tmp_path / "tests.yaml").write_text(
        (Path(lim2n.__file__).parent / "envs" / "scenarios" / "tests.yaml").read_text()
    )
    for line, match in (
        ("episodes: 0", r"s\.yaml: episodes: 0(\.0)? is out of range; it must be >= 1"),
        ("episodes: ten", r"episodes: expected an integer"),
        ("episodes: true", r"episodes: expected an integer"),
        ("map: [1, 2]", r"map: expected a string"),
    ):
        path = tmp_path / "s.yaml"
        path.write_text(f"name: s\ntests: tests.yaml\n{line}\n")
        with pytest.raises(InputError, match=match):
            Scenario.load(path)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"id": 2**63, "position": [1.0, 1.0]}, r"\.id: .* out of range"),
        ({"id": -1, "position": [1.0, 1.0]}, r"\.id: .* out of range"),
        ({"id": 1, "position": ["1", "2"]}, r"\.position: expected two finite numbers"),
        ({"id": 1, "position": [True, 1.0]}, r"\.position: expected two finite numbers"),
        ({"id": 1, "position": [1.0, 10**400]}, r"\.position: expected two finite numbers"),
        ({"id": 1, "position": [1.0, 1.0], "loop": "no"}, r"\.loop: expected true or false"),
        ({"id": 1, "position": [1.0, 1.0], "name": 5}, r"\.name: expected a string"),
        ({"id": 1, "position": [1.0, 1.0], "speed": NAN}, r"\.speed: expected a speed"),
        ({"id": 1, "position": [1.0, 1.0], "route": 5}, r"\.route: expected a list"),
    ],
)
def test_a_placed_pedestrian_is_checked(spec: dict[str, Any], match: str) -> None:
    with pytest.raises(OptionError, match=rf"pedestrians\[0\]{match}"):
        PedestrianSpec.from_dict(spec, "pedestrians[0]")


def test_a_placed_pedestrians_route_must_stay_on_the_map() -> None:
    crowd, world = Crowd(PedestrianConfig(count=0)), World(WorldConfig())
    person = {"id": 3, "position": [1.0, 1.0], "route": [[2.0, 1.0], [500.0, 1.0]]}
    spec = PedestrianSpec.from_dict(person, "pedestrians[0]")
    with pytest.raises(OptionError, match=r"pedestrians\[0\]\.route\[1\].*off the map"):
        crowd.reset(np.random.default_rng(0), world, np.array([5.0, 4.0]), [spec])
