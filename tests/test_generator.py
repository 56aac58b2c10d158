"""The procedural home generator (lim2n.envs.generator): deterministic, distinct, valid."""

from __future__ import annotations

import hashlib
import itertools
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import lim2n  # noqa: F401  (registers lim2n/Nav-v0)
from lim2n.config import ConfigError
from lim2n.envs.generator import HomeGenConfig, check_home, generate_home, home_dict
from lim2n.envs.static_map import StaticMap
from lim2n.envs.world import World, WorldConfig

HELD_OUT = {"doorway_flat", "l_flat", "studio"}


def fingerprint(m: StaticMap) -> str:
    walls = [np.round(w, 3).tolist() for w in m.walls]
    objects = [(o.name, np.round(o.polygon, 3).tolist()) for o in m.objects]
    text = json.dumps([m.width, m.height, walls, objects])
    return hashlib.sha256(text.encode()).hexdigest()


def test_same_seed_same_home() -> None:
    assert home_dict(7) == home_dict(7)
    assert fingerprint(generate_home(7)) == fingerprint(generate_home(7))
    assert fingerprint(generate_home(7)) != fingerprint(generate_home(8))


def test_two_hundred_seeds_distinct_valid_and_quick() -> None:
    t = time.perf_counter()
    homes = [generate_home(s) for s in range(200)]
    took = time.perf_counter() - t
    assert took < 30.0, f"200 homes took {took:.1f} s"
    assert len({fingerprint(m) for m in homes}) == 200
    for seed, m in enumerate(homes):
        assert m.name == f"gen_{seed}"
        assert m.name not in HELD_OUT
        assert not HELD_OUT & {t.name for t in (*m.objects, *m.regions)}
        assert 8.0 <= m.width <= 16.0 and 8.0 <= m.height <= 16.0
        assert m.regions and 2 <= len(m.people) <= 3
        assert len({p.id for p in m.people}) == len(m.people)
        rooms = [tuple(r.polygon.min(0)) + tuple(r.polygon.max(0)) for r in m.regions]
        assert check_home(m, rooms) is None


def test_homes_have_what_the_issue_asks() -> None:
    homes = [generate_home(s) for s in range(40)]
    kinds = {r.name.rstrip("_0123456789") for m in homes for r in m.regions}
    assert {"living_room", "kitchen", "bedroom", "hallway"} <= kinds
    assert any(len(m.regions) >= 4 for m in homes)
    # Some are L-shaped: a corner walled off, in no region.
    floor = [
        sum(float(np.prod(r.polygon.max(0) - r.polygon.min(0))) for r in m.regions) for m in homes
    ]
    assert any(f < m.width * m.height - 1.0 for f, m in zip(floor, homes, strict=True))
    for m in homes:
        hazards = [o for o in m.objects if not o.laser_visible]
        assert hazards, m.name
        assert all(o.name.rstrip("_0123456789") for o in hazards)
    visible = [o for m in homes for o in m.objects if o.laser_visible]
    thin = [o for o in visible if o.size is not None and min(o.size) <= 0.1]
    assert len(thin) > 40
    assert any(o.name == "chair_leg_2" for o in visible)
    assert any(abs(o.yaw) > 0.05 for o in visible)
    # Doorways 0.8-1.2 m: the gaps between collinear pieces of a wall line.
    gaps = []
    for m in homes:
        ends = {}
        for w in m.walls:
            (x0, y0), (x1, y1) = w[0], w[-1]
            axis = 0 if abs(x0 - x1) < 1e-9 else 1
            fixed = x0 if axis == 0 else y0
            lo, hi = sorted((y0, y1) if axis == 0 else (x0, x1))
            ends.setdefault((axis, round(fixed, 3)), []).append((lo, hi))
        for spans in ends.values():
            spans.sort()
            gaps += [b[0] - a[1] for a, b in itertools.pairwise(spans) if b[0] > a[1] + 1e-6]
    assert gaps and min(gaps) >= 0.8 - 1e-6 and max(gaps) <= 1.2 + 1e-6


def test_loads_as_a_user_map_and_drives_an_env(tmp_path: Path) -> None:
    data = home_dict(3)
    path = tmp_path / "gen_3.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    loaded = StaticMap.load(path)
    assert fingerprint(loaded) == fingerprint(generate_home(3))
    world = World(WorldConfig(), loaded)
    assert world.occupancy.any()
    env = gym.make("lim2n/Nav-v0", config={"world": {"map": str(path)}})
    try:
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
        assert env.unwrapped.world.map.name == "gen_3"
    finally:
        env.close()


def test_config_is_checked() -> None:
    with pytest.raises(ConfigError):
        HomeGenConfig(door_width=(0.5, 1.0))
    with pytest.raises(ConfigError):
        HomeGenConfig(size=(12.0, 9.0))
    with pytest.raises(ConfigError):
        generate_home(-1)
    small = HomeGenConfig(size=(8.0, 9.0), rooms=(2, 3), hazards=(0, 0))
    m = generate_home(5, small)
    assert not [o for o in m.objects if not o.laser_visible]
    assert m.width <= 9.0


def test_rooms_joined_by_a_shortest_path() -> None:
    """A second, independent check: guidance's grid shortest path (0.1 m cells) joins the
    roomiest spot of every room to the first room's for a disc of 0.3 m."""
    from lim2n.envs.guidance import shortest_length

    for seed in range(0, 60, 4):
        m = generate_home(seed)
        world = World(WorldConfig(num_squares=0, num_segments=0), m)
        res = world.config.resolution
        xs = (np.arange(world.shape[1]) + 0.5) * res
        ys = m.height - (np.arange(world.shape[0]) + 0.5) * res
        spots = []
        for r in m.regions:
            (x0, y0), (x1, y1) = r.polygon.min(0), r.polygon.max(0)
            inside = ((ys > y0) & (ys < y1))[:, None] & ((xs > x0) & (xs < x1))[None, :]
            c = np.where(inside, world.clearance, -1.0)
            row, col = np.unravel_index(int(np.argmax(c)), c.shape)
            spots.append(np.array([xs[col], ys[row]]))
        for spot in spots[1:]:
            length = shortest_length(world, [spots[0], spot], robot_radius=0.3)
            assert np.isfinite(length), (m.name, spot)


def test_a_range_closed_by_rounding_is_its_low_end() -> None:
    # 2.0 m of shared wall less 0.8 m of jambs less a door of 1.2000000000000002 m: a range
    # below zero by a rounding error stopped a training run; it is the point itself.
    import numpy as np

    from lim2n.envs.generator import _uniform

    rng = np.random.default_rng(0)
    assert _uniform(rng, 1.0, 1.0 - 2e-16) == pytest.approx(1.0)
