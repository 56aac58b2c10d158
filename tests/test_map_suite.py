"""The held-out map suite (configs/maps/suite/heldout.yaml): each map loads as built, the env runs
on it, its free space joins up where the layout says, and no training config names it."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import shapely
import yaml

from lim2n.config import ConfigError, apply_settings
from lim2n.envs import NavEnv
from lim2n.envs.config import EnvConfig
from lim2n.envs.guidance import Guidance
from lim2n.envs.robot import RobotConfig
from lim2n.envs.static_map import StaticMap, builtin_maps
from lim2n.envs.world import World, WorldConfig
from lim2n.policies.sac import TrainConfig

ROOT = Path(__file__).parent.parent
CONFIGS = ROOT / "configs"
# configs/maps is lim2n/envs/maps, where every top-level .yaml is a built-in map.
HELDOUT_FILE = CONFIGS / "maps" / "suite" / "heldout.yaml"
HELDOUT = ["doorway_flat", "l_flat", "studio"]
# width, height (m) and the rooms each map must have
LAYOUT = {
    "doorway_flat": (12.0, 8.0, {"living_room", "bedroom"}),
    "l_flat": (12.0, 10.0, {"corridor", "living_room", "bedroom", "kitchen"}),
    "studio": (10.0, 8.0, {"lounge", "sleeping_nook", "kitchenette", "work_corner"}),
}
APARTMENT_THINGS = {o.name for o in StaticMap.load("apartment").objects}
RADIUS = RobotConfig().radius
MARGIN = 0.1  # m of room beyond the robot's radius a passage must leave


def heldout_maps() -> list[str]:
    data = yaml.safe_load(HELDOUT_FILE.read_text())
    return list(data["maps"])


def map_names(ref: str) -> set[str]:
    """What a map reference (a built-in name or a path) can be recognised by."""
    return {ref, Path(ref).stem, StaticMap.load(ref).name}


def training_maps(path: Path) -> set[str]:
    """Every map a training config trains on, parsed as ``train.py --config`` parses it: the
    env section and each curriculum stage's env of a configs/*.yaml, or a configs/env/*.yaml
    env config itself."""
    if path.parent.name == "env":
        envs = [EnvConfig.load(path)]
    else:
        cfg = TrainConfig.load(path)
        envs = [cfg.env] + [cfg.stage_env(i) for i in range(len(cfg.curriculum))]
    return set().union(*(map_names(env.world.map) for env in envs))


def training_configs() -> list[Path]:
    return sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "env").glob("*.yaml"))


def finite(obs: Any) -> bool:
    if isinstance(obs, dict):
        return all(finite(v) for v in obs.values())
    return bool(np.all(np.isfinite(obs)))


def leaks(names: Iterable[str]) -> set[str]:
    return set(names) & set(heldout_maps())


# -- the maps ----------------------------------------------------------------------------------
def test_the_heldout_list_is_the_suite_and_built_in() -> None:
    assert heldout_maps() == HELDOUT
    assert set(HELDOUT) <= set(builtin_maps())
    for name in builtin_maps():  # every built-in name loads: no stray list among the maps
        assert StaticMap.load(name).name == name
    assert "apartment" not in HELDOUT


@pytest.mark.parametrize("name", HELDOUT)
def test_each_map_loads_as_built(name: str) -> None:
    m = StaticMap.load(name)
    width, height, rooms = LAYOUT[name]
    assert m.name == name
    assert (m.width, m.height) == (width, height)
    assert min(m.width, m.height) >= 8.0 and max(m.width, m.height) <= 14.0
    assert m.bounds == (0.0, 0.0, width, height)
    assert len(m.objects) >= 6
    assert {r.name for r in m.regions} >= rooms
    assert len(m.regions) >= 2
    assert len(m.people) >= 2
    assert any(not o.laser_visible for o in m.objects)  # something the laser cannot see
    # Its own furniture: no name shared with the apartment or another suite map.
    assert not {o.name for o in m.objects} & APARTMENT_THINGS
    for other in HELDOUT:
        if other != name:
            assert not {o.name for o in m.objects} & {o.name for o in StaticMap.load(other).objects}


def test_the_doorway_flat_is_a_nav2_map_with_an_overlay() -> None:
    m = StaticMap.load("doorway_flat")
    assert m.grid is not None and m.grid.source.endswith("doorway_flat.yaml")
    # The laser-visible furniture is in the grid: each object's middle is an occupied cell.
    for o in m.objects:
        middle = o.shape.centroid
        assert (m.obstacle_at(middle.x, middle.y) is not None) == o.laser_visible, o.name
    # The door: free cells across the wall at x = 6 over y 3.55..4.45, walled above and below.
    for y in np.arange(3.6, 4.45, 0.05):
        assert m.obstacle_at(6.0, float(y)) is None
    assert m.obstacle_at(6.0, 3.4) is not None and m.obstacle_at(6.0, 4.6) is not None


def test_the_studio_gaps_are_narrow_but_passable() -> None:
    m = StaticMap.load("studio")
    solid = [o for o in m.objects if o.laser_visible]
    assert len(solid) >= 12
    gaps = [a.shape.distance(b.shape) for i, a in enumerate(solid) for b in solid[i + 1 :]]
    assert min(gaps) >= 0.8 - 1e-9
    assert min(gaps) < 1.0  # cluttered: some gaps are tight
    room = shapely.box(*m.bounds).exterior
    for o in solid:  # flush with a wall (no trap) or far enough off it to pass
        d = o.shape.distance(room)
        assert d <= 0.1 + 1e-9 or d >= 0.8, (o.name, d)


# -- the env on them ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", HELDOUT)
def test_the_env_resets_and_steps_on_each_map(name: str) -> None:
    env = NavEnv({"world": {"map": name}})
    assert env.world.map.name == name
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        assert finite(obs)
        assert env.world.is_free(env.robot.position, env.robot.radius)
        assert env.world.is_free(env.goal, env.robot.radius)
        assert env.world.map.obstacle_at(*map(float, env.goal[:2])) is None
        for _ in range(3):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            assert finite(obs) and math.isfinite(float(reward))
            if terminated or truncated:
                break
    env.close()


# -- free space joins up -----------------------------------------------------------------------
def _passable(name: str) -> tuple[np.ndarray, Guidance]:
    """Labels of the places on the map's static raster where the robot fits with MARGIN to
    spare, and the map's distance field."""
    world = World(WorldConfig(map=name))
    field = Guidance(
        world.occupancy, world.config.resolution, world.map.height, origin=world.origin
    )
    fits = (field.gap >= RADIUS + MARGIN).astype(np.uint8)
    _, labels = cv2.connectedComponents(fits, connectivity=8)
    return labels, field


def _joined(name: str, a: tuple[float, float], b: tuple[float, float]) -> float:
    """Assert the robot fits between map points a and b with MARGIN to spare; the distance
    field's path length from a to b in m."""
    labels, field = _passable(name)
    cells = [field._clamp(field.to_cell(np.array(p))) for p in (a, b)]
    la, lb = (int(labels[c]) for c in cells)
    assert la != 0 and lb != 0, f"{name}: {a} or {b} has no room for the robot"
    assert la == lb, f"{name}: no passage {a} -> {b} with {RADIUS + MARGIN:g} m clearance"
    field.set_target(np.array(b))
    length = field.distance(np.array(a))
    assert math.isfinite(length)
    return length


def test_the_doorway_joins_the_two_rooms() -> None:
    living, bedroom = (3.0, 2.5), (8.5, 3.0)
    length = _joined("doorway_flat", living, bedroom)
    assert length < 2 * math.dist(living, bedroom)
    # Only through the doorway: with the door shut the rooms part.
    world = World(WorldConfig(map="doorway_flat"))
    shut = world.occupancy.copy()
    res, top = world.config.resolution, world.map.height
    rows = slice(round((top - 4.5) / res), round((top - 3.5) / res))
    cols = slice(round(5.9 / res), round(6.1 / res))
    shut[rows, cols] = 255
    field = Guidance(shut, res, top, origin=world.origin)
    _, labels = cv2.connectedComponents((field.gap >= RADIUS).astype(np.uint8), connectivity=8)
    a, b = (field._clamp(field.to_cell(np.array(p))) for p in (living, bedroom))
    assert labels[a] != labels[b]


def test_the_corridor_joins_the_l_flat() -> None:
    m = StaticMap.load("l_flat")
    corridor = m.region("corridor").shape
    west, east = (0.9, 4.75), (11.5, 4.75)  # both ends of the corridor
    assert corridor.contains(shapely.Point(west)) and corridor.contains(shapely.Point(east))
    assert _joined("l_flat", west, east) < 1.5 * math.dist(west, east)
    # Each room off it, and the far ends of the L, join up too.
    for room, xy in {
        "kitchen": (2.0, 8.5),
        "living_room": (3.0, 2.0),
        "bedroom": (8.5, 2.5),
    }.items():
        assert m.region(room).shape.contains(shapely.Point(xy))
        _joined("l_flat", west, xy)
    _joined("l_flat", (3.0, 9.0), (11.0, 2.5))
    # The neighbours' flat (the notch of the L) is not part of it.
    labels, field = _passable("l_flat")
    notch, home = (field._clamp(field.to_cell(np.array(p))) for p in ((9.0, 7.5), west))
    assert labels[notch] != labels[home]


def test_the_studio_is_crossable_between_far_objects() -> None:
    m = StaticMap.load("studio")
    sofa, counter = m.object("sectional_sofa").shape, m.object("galley_counter").shape
    front_of_sofa, front_of_counter = (1.35, 1.3), (6.9, 6.9)  # their free sides
    assert sofa.distance(shapely.Point(front_of_sofa)) < 0.5
    assert counter.distance(shapely.Point(front_of_counter)) < 0.6
    length = _joined("studio", front_of_sofa, front_of_counter)
    assert length >= math.dist(front_of_sofa, front_of_counter) - 0.2
    # The daybed's foot and the desk, the other diagonal.
    _joined("studio", (2.6, 6.5), (8.5, 1.1))


# -- training never sees them ------------------------------------------------------------------
def test_configs_are_found_and_parsed() -> None:
    configs = training_configs()
    assert (CONFIGS / "sac.yaml") in configs and (CONFIGS / "env" / "nav.yaml") in configs
    for path in configs:
        assert training_maps(path), path  # each names (or defaults to) a map


@pytest.mark.parametrize("path", training_configs(), ids=lambda p: str(p.relative_to(CONFIGS)))
def test_no_training_config_names_a_heldout_map(path: Path) -> None:
    assert not leaks(training_maps(path)), f"{path} trains on held-out map(s)"


def test_the_guard_catches_a_config_that_names_one(tmp_path: Path) -> None:
    named = tmp_path / "sac_studio.yaml"
    named.write_text("total_steps: 1000\nenv:\n  world:\n    map: studio\n")
    assert leaks(training_maps(named)) == {"studio"}
    by_path = tmp_path / "sac_by_path.yaml"
    studio_file = Path(StaticMap.load("l_flat").source)
    by_path.write_text(f"env:\n  world:\n    map: {json.dumps(str(studio_file))}\n")
    assert leaks(training_maps(by_path)) == {"l_flat"}
    # A curriculum stage cannot switch to one: TrainConfig refuses a stage that changes the map.
    staged = tmp_path / "sac_staged.yaml"
    staged.write_text(
        "total_steps: 1000\ncurriculum:\n  - until: 500\n    env:\n      world:\n"
        "        map: doorway_flat\n"
    )
    with pytest.raises(ConfigError, match=r"world\.map"):
        training_maps(staged)
    env_file = tmp_path / "env" / "nav.yaml"
    env_file.parent.mkdir()
    env_file.write_text("world:\n  map: studio\n")
    assert leaks(training_maps(env_file)) == {"studio"}
    # train.py --map studio sets env.world.map the same way.
    cfg = apply_settings(TrainConfig.load(CONFIGS / "sac.yaml"), ['env.world.map="studio"'])
    assert leaks(map_names(cfg.env.world.map)) == {"studio"}
