"""Walkers in homes: routed legs through doors, SFM that passes a 0.8-1.0 m door, head counts."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from lim2n.config import ConfigError, from_dict
from lim2n.envs import NavEnv
from lim2n.envs.generator import generate_home
from lim2n.envs.guidance import Guidance, route_points
from lim2n.envs.pedestrians import Crowd, PedestrianConfig, PedestrianSpec
from lim2n.envs.static_map import StaticMap
from lim2n.envs.world import World, WorldConfig

FAR = np.array([-100.0, -100.0])  # a robot out of everyone's way


def two_rooms(door: float) -> StaticMap:
    """Two 4 x 4 m rooms side by side, one wall between them with a door of ``door`` m."""
    lo, hi = 2.0 - door / 2, 2.0 + door / 2
    return StaticMap.from_dict(
        {
            "name": f"door_{door}",
            "size": [8.0, 4.0],
            "walls": [[[4.0, 0.0], [4.0, lo]], [[4.0, hi], [4.0, 4.0]]],
            "objects": [],
        }
    )


def walk(crowd: Crowd, world: World, steps: int, rng: np.random.Generator) -> list[np.ndarray]:
    trace = []
    for _ in range(steps):
        crowd.step(rng, world, 0.1, FAR, np.zeros(2), 0.2)
        trace.append(crowd.positions.copy())
    return trace


@pytest.mark.parametrize("door", [0.8, 0.9, 1.0])
@pytest.mark.parametrize("policy", ["sfm", "orca"])
def test_a_walker_passes_a_narrow_door(door: float, policy: str) -> None:
    world = World(WorldConfig(num_squares=0, num_segments=0), two_rooms(door))
    rng = np.random.default_rng(0)
    world.reset(rng, randomize=False)
    crowd = Crowd(PedestrianConfig(count=0, preferred_speed=0.6))
    spec = {"id": 1, "position": [1.0, 1.0], "route": [[2.0, 2.0], [7.0, 3.0]], "loop": False}
    crowd.reset(rng, world, FAR, [PedestrianSpec.from_dict({**spec, "policy": policy}, "spec")], {})
    trace = walk(crowd, world, 250, rng)
    assert trace[-1][0][0] > 5.0, f"{policy} walker stalled at {trace[-1][0]} ({door} m door)"


def test_route_points_are_straight_legs_clear_of_walls() -> None:
    world = World(WorldConfig(num_squares=0, num_segments=0), generate_home(3))
    rng = np.random.default_rng(1)
    world.reset(rng, randomize=False)
    field = Guidance.for_world(world, (), 0.3)
    for _ in range(10):
        a = world.sample_free(rng, 0.3)
        b = world.sample_free(rng, 0.3, near_to=a, min_distance=2.0)
        points = route_points(field, a, b)
        assert points, "a reachable goal has a route"
        assert np.allclose(points[-1], b)
        legs = [a, *points]
        for p, q in itertools.pairwise(legs):
            n = max(2, math.ceil(math.dist(p, q) / 0.05))
            for t in np.linspace(0, 1, n):
                xy = p + t * (q - p)
                # The legs keep a body (0.25 m) off the walls, with a cell of slack.
                assert world.obstacle_distance(*xy) > 0.25, (p, q, xy)


def test_a_cut_off_goal_has_no_route() -> None:
    closed = StaticMap.from_dict(
        {"name": "closed", "size": [8.0, 4.0], "walls": [[[4.0, 0.0], [4.0, 4.0]]], "objects": []}
    )
    world = World(WorldConfig(num_squares=0, num_segments=0), closed)
    world.reset(np.random.default_rng(0), randomize=False)
    field = Guidance.for_world(world, (), 0.3)
    assert route_points(field, np.array([1.0, 2.0]), np.array([7.0, 2.0])) == []


def stuck_share(route_goals: bool, orca_fraction: float, homes: int = 4) -> float:
    """Share of walker-steps at under 0.1 m/s, alone in generated homes."""
    stuck = total = 0
    for seed in range(homes):
        world = World(WorldConfig(num_squares=0, num_segments=0), generate_home(seed))
        rng = np.random.default_rng(seed)
        world.reset(rng)
        cfg = PedestrianConfig(count=1, orca_fraction=orca_fraction, route_goals=route_goals)
        crowd = Crowd(cfg)
        crowd.reset(rng, world, FAR)
        before = crowd.positions.copy()
        for positions in walk(crowd, world, 400, rng):
            speed = np.hypot(*(positions - before).T) / 0.1
            stuck += int((speed < 0.1).sum())
            total += speed.size
            before = positions
    return stuck / total


@pytest.mark.parametrize("orca_fraction", [0.0, 1.0])
def test_routed_walkers_keep_walking_in_generated_homes(orca_fraction: float) -> None:
    # Straight at a goal in another room, a walker presses on the wall between for most of
    # its time; routed, it walks through the doors.
    assert stuck_share(True, orca_fraction) < 0.05
    assert stuck_share(False, orca_fraction) > 0.3


def test_head_count_is_drawn_from_count_to_count_max() -> None:
    env = NavEnv({"pedestrians": {"count": 0, "count_max": 6}})
    counts = {len(env.crowd) for seed in range(40) if env.reset(seed=seed)}
    assert counts == set(range(7))
    again = NavEnv({"pedestrians": {"count": 0, "count_max": 6}})
    again.reset(seed=5)
    env.reset(seed=5)
    assert np.array_equal(env.crowd.positions, again.crowd.positions)


def test_count_max_below_count_is_refused() -> None:
    with pytest.raises(ConfigError, match="count_max"):
        from_dict(PedestrianConfig, {"count": 4, "count_max": 2})


def test_generated_share_plays_fresh_homes_and_the_map() -> None:
    env = NavEnv({"world": {"generated_share": 0.5}, "pedestrians": {"count": 2}})
    names = []
    for seed in range(12):
        env.reset(seed=seed)
        names.append(env.world.map.name)
        for _ in range(5):
            env.step(env.action_space.sample())
    generated = [n for n in names if n.startswith("gen_")]
    assert 0 < len(generated) < len(names) and "apartment" in names
    assert len(set(generated)) == len(generated), "a fresh home each time"
    twin = NavEnv({"world": {"generated_share": 0.5}, "pedestrians": {"count": 2}})
    a, _ = env.reset(seed=7)
    b, _ = twin.reset(seed=7)
    assert env.world.map.name == twin.world.map.name
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_generated_seeds_bound_the_homes() -> None:
    env = NavEnv({"world": {"generated_share": 1.0, "generated_seeds": [500, 503]}})
    names = {env.reset(seed=s) and env.world.map.name for s in range(10)}
    assert names <= {"gen_500", "gen_501", "gen_502"}
    with pytest.raises(ConfigError, match="generated_seeds"):
        NavEnv({"world": {"generated_seeds": [5, 5]}})


def test_generated_share_zero_leaves_episodes_as_they_were() -> None:
    a, _ = NavEnv().reset(seed=3)
    b, _ = NavEnv({"world": {"generated_share": 0.0}}).reset(seed=3)
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_an_episode_with_placed_things_stays_on_the_map() -> None:
    # The options' coordinates are the map's: no generated home under a pinned start.
    env = NavEnv({"world": {"generated_share": 1.0}})
    for seed in range(4):
        env.reset(seed=seed, options={"start": [1.0, 1.0, 0.0]})
        assert env.world.map.name == "apartment"
        env.reset(seed=seed)
        assert env.world.map.name.startswith("gen_")


def test_a_reverted_reconfigure_keeps_the_crowd_as_it_was() -> None:
    env = NavEnv({"pedestrians": {"count": 4}})
    env.reset(seed=0)
    env.reconfigure({"pedestrians": {"count": 1}})
    env.reconfigure({"pedestrians": {"count": 4}})
    env.reset(seed=1)
    assert len(env.crowd) == 4


def test_following_a_routed_random_walker_ends_at_its_destination() -> None:
    # Without a route the VIP walks to a random goal in legs; the episode ends at the last.
    env = NavEnv({"pedestrians": {"count": 0}})
    vip = {"id": 7, "position": [2.1, 2.2], "speed": 0.5}
    options = {"start": [1.0, 1.0, 0.0], "mission": {"task": "follow", "vip": 7}}
    for seed in range(6):
        env.reset(seed=seed, options={**options, "pedestrians": [vip]})
        slot = env.crowd.index_of(7)
        legs = env.crowd.legs[slot]
        end = legs[-1] if legs else env.crowd.goals[slot]
        np.testing.assert_array_equal(env.goal, end)


def test_a_walker_with_no_goal_left_waits_out_its_timeout() -> None:
    box = StaticMap.from_dict({"name": "box", "size": [2.0, 2.0], "objects": []})
    world = World(WorldConfig(num_squares=0, num_segments=0), box)
    rng = np.random.default_rng(0)
    world.reset(rng, randomize=False)
    crowd = Crowd(PedestrianConfig(count=0, goal_timeout=3.0))
    crowd.reset(rng, world, FAR, [PedestrianSpec.from_dict({"id": 1, "position": [1, 1]}, "p")])
    calls = 0
    draw = world.sample_free

    def counting(*args: object, **kwargs: object) -> np.ndarray:
        nonlocal calls
        calls += 1
        return draw(*args, **kwargs)  # type: ignore[arg-type]

    world.sample_free = counting  # type: ignore[method-assign]
    walk(crowd, world, 50, rng)  # 5 s: no goal 2 m off in a 2 m box
    assert 1 <= calls <= 2, calls
