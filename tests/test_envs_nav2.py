"""The env on a robot's own Nav2 map: the test flat (origin offset, unknown cells), the overlay
that names things on it, and a 20 x 20 m SLAM-like grid; the grid march against the exact
segment caster."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import lim2n  # noqa: F401
from lim2n.envs import NavEnv, ResetError
from lim2n.envs.geometry import SegmentIndex, indexed_within, point_segments_distance
from lim2n.envs.geometry import segment_segments_distance as seg_seg
from lim2n.envs.lidar import GridMarch, Lidar, cast_rays
from lim2n.envs.occupancy import OccupancyGrid
from lim2n.envs.render import ROBOT, UNKNOWN, WALL
from lim2n.envs.static_map import StaticMap
from lim2n.envs.world import World, WorldConfig

NAV2 = Path(__file__).parent / "data" / "nav2"
FLAT = str(NAV2 / "flat.yaml")
NAMED = str(NAV2 / "flat_named.yaml")
BENCH = Path(__file__).parent.parent / "benchmarks" / "bench_grid_lidar.py"
# Beams of the default 360-beam lidar: behind, right, ahead, left of the heading.
BEHIND, RIGHT, AHEAD, LEFT = 0, 90, 180, 270


def bare(**more: Any) -> dict[str, Any]:
    """The flat with nothing random: no clutter, people or constraints."""
    return {
        "world": {"map": FLAT},
        "randomize_obstacles": False,
        "pedestrians": {"count": 0},
        "constraints": {"probability": 0.0},
        **more,
    }


def bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_grid_lidar", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def free_known(grid: OccupancyGrid, xy: Any) -> bool:
    cell = grid.cell_of(float(xy[0]), float(xy[1]))
    return cell is not None and int(grid.cells[cell]) == 0


# -- the lidar -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("start", "expected"),
    [
        # In the corridor facing east: its far end 5.4 m ahead, the west wall 0.4 m behind,
        # the corridor's walls 0.6 m to the left and 0.5 m to the right.
        ([-0.5, 0.1, 0.0], {AHEAD: 5.4, BEHIND: 0.4, LEFT: 0.6, RIGHT: 0.5}),
        # In the kitchen facing north: the outer wall ahead, the bedroom wall to the right,
        # and behind, through the kitchen door, the corridor's far wall.
        ([0.6, 1.6, math.pi / 2], {AHEAD: 0.8, RIGHT: 1.35, LEFT: 1.5, BEHIND: 2.0}),
        # In the bedroom facing north, under the unexplored corner: unknown cells block.
        ([4.5, 1.2, math.pi / 2], {AHEAD: 0.8, RIGHT: 0.4}),
    ],
)
def test_the_first_scan_from_a_pinned_start_sees_the_walls(
    start: list[float], expected: dict[int, float]
) -> None:
    env = gym.make("lim2n/Nav-v0", config=bare())
    obs, _ = env.reset(seed=0, options={"start": start, "goal": [3.4, 1.8]})
    base = env.unwrapped
    assert isinstance(base, NavEnv)
    for beam, metres in expected.items():
        assert base.real_scan[beam] == pytest.approx(metres, abs=1e-9)
        assert obs["scan"][beam] == pytest.approx(metres / 12.0, abs=1e-6)


def poses_near_cells(grid: OccupancyGrid, rng: np.random.Generator, n: int) -> np.ndarray:
    """Poses on cell corners, on grid lines, a hair off corners, and anywhere."""
    res, (x0, y0) = grid.resolution, grid.origin
    k = rng.integers(0, grid.cols + 1, n)
    j = rng.integers(0, grid.rows + 1, n)
    eps = rng.choice([0.0, 1e-10, -1e-10, 1e-7, -1e-7, 1e-4], size=(n, 2))
    inside = rng.uniform(0, res, (n, 2))
    x = x0 + k * res + np.where(rng.random(n) < 0.3, inside[:, 0], eps[:, 0])
    y = y0 + j * res + np.where(rng.random(n) < 0.3, inside[:, 1], eps[:, 1])
    # Axis headings put beams exactly along grid lines; the rest are anywhere.
    theta = np.where(
        rng.random(n) < 0.5,
        rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2], n),
        rng.uniform(-math.pi, math.pi, n),
    )
    anywhere = rng.random(n) < 0.2
    x[anywhere] = rng.uniform(x0, x0 + grid.width, int(anywhere.sum()))
    y[anywhere] = rng.uniform(y0, y0 + grid.height, int(anywhere.sum()))
    return np.stack([x, y, theta], axis=1)


def random_grid(seed: int) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(5, 40)), int(rng.integers(5, 40)))
    cells = np.where(rng.random(shape) < rng.uniform(0.05, 0.5), 100, 0).astype(np.int8)
    cells[rng.random(shape) < 0.05] = -1
    res = float(rng.choice([0.05, 0.1, 0.25]))
    return OccupancyGrid(cells, res, (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5))))


@pytest.mark.parametrize("seed", [*range(12), -1])
def test_the_grid_march_equals_the_segment_cast_of_the_outline(seed: int) -> None:
    grid = StaticMap.load(FLAT).grid if seed < 0 else random_grid(seed)
    assert grid is not None
    march, outline = GridMarch.of(grid), grid.segments()
    rng = np.random.default_rng(seed + 100)
    for num_beams in (360, 7):
        inc = 2 * math.pi / num_beams
        for pose in poses_near_cells(grid, rng, 150):
            p = (float(pose[0]), float(pose[1]), float(pose[2]))
            want = cast_rays(p, outline, num_beams=num_beams, angle_increment=inc)
            got = march.cast(p, num_beams=num_beams, angle_increment=inc)
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f"pose {p}")


def test_the_env_scan_equals_the_segment_cast_of_everything() -> None:
    # Random clutter and pedestrians on top of the grid: march plus cast, nearest wins.
    env = NavEnv({"world": {"map": FLAT}})
    lidar = Lidar(env.config.lidar)
    for seed in range(6):
        env.reset(seed=seed)
        for _ in range(15):
            env.step(env.action_space.sample())
            everything = lidar.scan(env.robot.pose, env.world.layout.segments, env.crowd.circles())
            np.testing.assert_allclose(env.real_scan, everything, rtol=0, atol=1e-9)


# -- placing and colliding -------------------------------------------------------------------
def test_starts_goals_and_pedestrians_land_in_free_known_space() -> None:
    env = NavEnv({"world": {"map": FLAT}})
    grid = env.world.map.grid
    assert grid is not None
    for seed in range(40):
        env.reset(seed=seed)
        r = env.robot.radius
        assert free_known(grid, env.robot.position)
        assert env.world.obstacle_distance(*env.robot.position) >= r
        assert free_known(grid, env.goal)
        assert env.world.obstacle_distance(*env.goal) >= r
        for p, pr in zip(env.crowd.positions, env.crowd.radii, strict=True):
            assert free_known(grid, p)
            assert env.world.obstacle_distance(*p) >= pr
        for sq in env.world.layout.random_squares:
            assert all(env.world.map.contains(*c) for c in sq)
        # The pedestrians walk and stay off the grid's walls.
        for _ in range(30):
            env.step(np.array([-1.0, 0.0], np.float32))
            for p in env.crowd.positions:
                assert free_known(grid, p)


def test_unknown_space_is_no_start() -> None:
    env = gym.make("lim2n/Nav-v0", config=bare())
    with pytest.raises(ValueError, match=r"not free space.*x -1\.\.5, y -0\.5\.\.2\.5"):
        env.reset(seed=0, options={"start": [4.5, 2.25, 0.0], "goal": [0.0, 0.1]})


def test_a_collision_with_a_grid_wall_terminates() -> None:
    env = gym.make("lim2n/Nav-v0", config=bare())
    # 0.4 m from the corridor's west wall, facing it.
    env.reset(seed=0, options={"start": [-0.5, 0.1, math.pi], "goal": [3.4, 1.8]})
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        if terminated or truncated:
            break
    assert terminated and info["collision_obstacle"]
    assert info["pose"][0] < -0.65


@pytest.mark.parametrize("resolution", [0.05, 0.1, 0.15])
def test_the_raster_is_the_grid_resampled_conservatively(resolution: float) -> None:
    world = World(WorldConfig(map=FLAT, resolution=resolution))
    grid = world.map.grid
    assert grid is not None
    if resolution == grid.resolution:
        assert np.array_equal(world.occupancy > 0, grid.blocked)
    # Every blocked grid cell's centre lies in a blocked raster cell, and the raster's cells
    # map back into the map with its origin.
    rows, cols = np.nonzero(grid.blocked)
    x = grid.origin[0] + (cols + 0.5) * grid.resolution
    y = grid.origin[1] + grid.height - (rows + 0.5) * grid.resolution
    px = world.to_pixel(np.stack([x, y], axis=1)).astype(int)
    assert world.occupancy[px[:, 1], px[:, 0]].all()
    corner = world.to_metres(0, world.shape[0] - 1)
    assert corner == pytest.approx(np.array([-1.0, -0.5]) + resolution / 2)


def test_clearances_on_a_grid_are_exact() -> None:
    world = World(WorldConfig(map=FLAT))
    layout = world.reset(np.random.default_rng(0))
    rng = np.random.default_rng(1)
    x0, y0, x1, y1 = world.map.bounds
    for x, y in zip(rng.uniform(x0, x1, 500), rng.uniform(y0, y1, 500), strict=True):
        assert world.obstacle_distance(x, y) == point_segments_distance(x, y, layout.segments)


def test_the_segment_index_answers_as_a_scan_of_all_segments() -> None:
    smap = StaticMap.from_grid(bench().slam_like_grid(size_m=8.0))
    runs = smap.grid.segments() if smap.grid is not None else np.zeros((0, 4))
    index = SegmentIndex.build(runs, smap.bounds)
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = smap.bounds
    for _ in range(300):
        x, y = rng.uniform(x0 - 1, x1 + 1), rng.uniform(y0 - 1, y1 + 1)
        assert index.distance(x, y) == point_segments_distance(x, y, runs)
        edge = np.array([x, y, x + rng.uniform(-1, 1), y + rng.uniform(-1, 1)])
        gap = rng.uniform(0.05, 0.8)
        near = indexed_within(
            edge,
            gap,
            runs,
            index.starts,
            index.items,
            *index.origin,
            index.cell,
            index.nx,
            index.ny,
        )
        assert near == (seg_seg(edge, runs) < gap)
        close = index.near(np.array([[x, y]]), gap)
        d = [point_segments_distance(x, y, r[None]) for r in close]
        assert sum(v < gap for v in d) == sum(
            point_segments_distance(x, y, r[None]) < gap for r in runs
        )


def test_a_start_goal_distance_the_flat_cannot_give_says_what_to_change() -> None:
    env = NavEnv({"world": {"map": FLAT, "start_goal_min_distance": 7.0}})
    with pytest.raises(ResetError, match=r"flat.*x -1\.\.5, y -0\.5\.\.2\.5.*start_goal_min"):
        env.reset(seed=0)


# -- guidance and rendering ------------------------------------------------------------------
def test_the_path_leads_along_the_corridor() -> None:
    config = bare(observation={"types": {"scan": {}, "goal": {}, "path": {"lookahead": 0.6}}})
    env = gym.make("lim2n/Nav-v0", config=config)
    goal = np.array([2.4, 2.0])  # in the bedroom, its door at x 3.0..3.8 on the corridor
    obs, _ = env.reset(seed=0, options={"start": [-0.5, 0.1, 0.0], "goal": goal.tolist()})
    s, c, _ = obs["path"]
    gs, gc = obs["goal"][1:]
    # The goal is 33 degrees to the left, through walls; the subgoal points down the corridor.
    assert math.degrees(math.atan2(gs, gc)) > 30
    assert abs(math.degrees(math.atan2(s, c))) < 10
    base = env.unwrapped
    assert isinstance(base, NavEnv) and base.guidance is not None
    point = np.array([-0.5, 0.1])
    for _ in range(40):
        point = base.guidance.lookahead(point, 0.3)
        assert point[1] < 0.7 or 2.95 < point[0] < 3.85  # in the corridor or the door
        if point[1] > 0.8:
            break
    for _ in range(20):
        point = base.guidance.lookahead(point, 0.3)
    assert math.dist(point, goal) < 0.15


def test_rendering_follows_the_origin_offset() -> None:
    env = gym.make(
        "lim2n/Nav-v0", config=bare(render={"pixels_per_metre": 50.0}), render_mode="rgb_array"
    )
    env.reset(seed=0, options={"start": [-0.5, 0.1, 0.0], "goal": [3.4, 1.8]})
    frame = env.render()
    assert frame is not None and frame.shape == (150, 300, 3)

    def at(x: float, y: float) -> tuple[int, ...]:
        col, row = round((x + 1.0) * 50), round((2.5 - y) * 50)
        return tuple(int(v) for v in frame[row, col])

    rgb = lambda bgr: tuple(reversed(bgr))  # noqa: E731
    assert at(-0.5, 0.2) == rgb(ROBOT)  # 0.1 m above the robot's centre, on its body
    assert at(0.0, 0.78) == rgb(WALL)  # the corridor's wall, west of the kitchen door
    assert at(4.5, 2.25) == rgb(UNKNOWN)


# -- the overlay and a big grid --------------------------------------------------------------
def test_the_overlay_flat_runs_with_its_names() -> None:
    env = NavEnv({"world": {"map": NAMED}}, render_mode="rgb_array")
    grid = env.world.map.grid
    assert grid is not None and env.world.map.name == "nav2_flat"
    for seed in range(10):
        env.reset(seed=seed)
        assert free_known(grid, env.robot.position) and free_known(grid, env.goal)
        for _ in range(10):
            env.step(env.action_space.sample())
    assert "Robin" in env.crowd.names
    assert env.render() is not None


def test_the_slam_like_grid_env_steps(tmp_path: Path) -> None:
    module = bench()
    path = module.write_nav2(module.slam_like_grid(), tmp_path, "slam")
    env = gym.make("lim2n/Nav-v0", config={"world": {"map": str(path)}})
    base = env.unwrapped
    assert isinstance(base, NavEnv)
    assert base.world.map.bounds == pytest.approx((-10.0, -10.0, 10.0, 10.0))
    lidar = Lidar(base.config.lidar)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(20):
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs)
            if terminated or truncated:
                break
        exact = lidar.scan(base.robot.pose, base.world.layout.segments, base.crowd.circles())
        np.testing.assert_allclose(base.real_scan, exact, rtol=0, atol=1e-9)
