"""Lidar and env speed on occupancy-grid maps: a 20 x 20 m SLAM-like grid at 0.05 m beside
the apartment.

Run: ``python benchmarks/bench_grid_lidar.py`` (one core, about a minute). The grid map is
made here, seeded: rooms with 0.1 m walls and doors, furniture blocks, unexplored (unknown)
areas, and wall edges roughened cell by cell the way a SLAM map's are. Printed, in the same
process:

* lidar scans/s: the apartment (segment cast), the grid cast exactly against its outline
  (:meth:`lim2n.envs.occupancy.OccupancyGrid.segments`, runs of cell edges: the cost follows
  the number of runs) and the grid marched cell by cell (:class:`lim2n.envs.lidar.GridMarch`,
  what the env uses), with the largest difference between the two grid figures;
* ``lim2n/Nav-v0`` steps/s and resets/s with the env's defaults (random obstacles, four
  pedestrians) on the apartment and on the grid, written as a Nav2 map (YAML + PGM).

Cases are timed in interleaved rounds and each keeps its best round, so that a busy machine
skews the ratios less.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
from shapely.geometry import Point, Polygon  # noqa: E402

import lim2n  # noqa: E402, F401  (registers the envs)
from lim2n.envs.lidar import GridMarch, Lidar, LidarConfig  # noqa: E402
from lim2n.envs.occupancy import OccupancyGrid  # noqa: E402
from lim2n.envs.static_map import StaticMap  # noqa: E402


def slam_like_grid(size_m: float = 20.0, res: float = 0.05, seed: int = 0) -> OccupancyGrid:
    """A seeded flat of rooms on a ``size_m`` square grid, with ragged walls and unknown areas."""
    rng = np.random.default_rng(seed)
    n = round(size_m / res)
    cells = np.zeros((n, n), dtype=np.int8)
    wall = round(0.1 / res)
    cells[:wall, :] = cells[-wall:, :] = cells[:, :wall] = cells[:, -wall:] = 100
    # A 4 x 4 grid of rooms, each wall with a 0.9 m door at a random place.
    step = n // 4
    door = round(0.9 / res)
    for k in range(1, 4):
        cells[k * step : k * step + wall, :] = 100
        cells[:, k * step : k * step + wall] = 100
        for j in range(4):
            a = j * step + rng.integers(wall + 2, step - door - 2)
            cells[k * step : k * step + wall, a : a + door] = 0
            b = j * step + rng.integers(wall + 2, step - door - 2)
            cells[b : b + door, k * step : k * step + wall] = 0
    # Furniture: 3 blocks per room against the walls or free-standing.
    for i in range(4):
        for j in range(4):
            for _ in range(3):
                h, w = rng.integers(8, 30, size=2)
                r = i * step + rng.integers(wall, step - h - wall)
                c = j * step + rng.integers(wall, step - w - wall)
                cells[r : r + h, c : c + w] = 100
    # SLAM roughness: flip free cells next to obstacles to occupied with some probability.
    occ = cells == 100
    near = np.zeros_like(occ)
    near[1:, :] |= occ[:-1, :]
    near[:-1, :] |= occ[1:, :]
    near[:, 1:] |= occ[:, :-1]
    near[:, :-1] |= occ[:, 1:]
    rough = near & ~occ & (rng.random(occ.shape) < 0.25)
    cells[rough] = 100
    # Two unexplored patches.
    cells[step // 2 : step, 3 * step + step // 2 : 4 * step - wall] = -1
    cells[3 * step + wall : 3 * step + step // 3, wall : step // 2] = -1
    return OccupancyGrid(cells, res, (-size_m / 2, -size_m / 2), "slam_like_20m")


def write_nav2(grid: OccupancyGrid, folder: Path, name: str = "map") -> Path:
    """Save ``grid`` as a Nav2 ``map_server`` map (trinary PGM + YAML, as ``map_saver_cli``
    writes one) in ``folder``; returns the YAML's path."""
    pixels = np.full(grid.cells.shape, 254, dtype=np.uint8)  # free
    pixels[grid.cells >= 100] = 0
    pixels[grid.cells < 0] = 205  # unknown
    Image.fromarray(pixels).save(folder / f"{name}.pgm")
    path = folder / f"{name}.yaml"
    path.write_text(
        f"image: {name}.pgm\nmode: trinary\nresolution: {grid.resolution}\n"
        f"origin: [{grid.origin[0]}, {grid.origin[1]}, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return path


def best_rates(cases: dict[str, Callable[[int], object]], seconds: float) -> dict[str, float]:
    """Calls/s of each case (called with a running count), in interleaved rounds of about
    ``seconds / 5`` each, the best round kept."""
    for fn in cases.values():
        fn(0)  # compile, warm up
    best = dict.fromkeys(cases, 0.0)
    for _ in range(5):
        for name, fn in cases.items():
            n, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < seconds / 5:
                fn(n)
                n += 1
            best[name] = max(best[name], n / (time.perf_counter() - t0))
    return best


def free_poses(smap: StaticMap, count: int, seed: int = 1) -> np.ndarray:
    """``count`` seeded poses in free space, 0.3 m clear of anything the laser sees."""
    rng = np.random.default_rng(seed)
    lidar = Lidar(LidarConfig(num_beams=36))
    segments = smap.segments()
    x0, y0, x1, y1 = smap.bounds
    out: list[list[float]] = []
    while len(out) < count:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if smap.grid is not None:
            cell = smap.grid.cell_of(x, y)
            if cell is None or smap.grid.cells[cell] != 0:
                continue
        elif any(Polygon(p).contains(Point(x, y)) for p in smap.obstacle_polygons()):
            continue
        if lidar.scan((x, y, 0.0), segments).min() >= 0.3:
            out.append([x, y, rng.uniform(-np.pi, np.pi)])
    return np.array(out)


def bench_lidar(apartment: StaticMap, grid_map: StaticMap, seconds: float) -> None:
    grid = grid_map.grid
    assert grid is not None
    lidar = Lidar(LidarConfig())
    march = GridMarch.of(grid)
    box = grid_map.boundary_segments()  # what the env casts beside the march here
    outline = grid_map.segments()
    flat_poses, grid_poses = free_poses(apartment, 200), free_poses(grid_map, 200)
    walls = apartment.segments()

    def pose(poses: np.ndarray, n: int) -> tuple[float, float, float]:
        x, y, theta = poses[n % len(poses)]
        return float(x), float(y), float(theta)

    cases: dict[str, Callable[[int], object]] = {
        "apartment: segment cast": lambda n: lidar.scan(pose(flat_poses, n), walls),
        "grid: segment cast of its outline": lambda n: lidar.scan(pose(grid_poses, n), outline),
        "grid: grid march (the env's)": lambda n: lidar.scan(pose(grid_poses, n), box, grid=march),
    }
    sizes = [len(walls), len(outline), len(box)]
    rates = best_rates(cases, 3 * seconds)
    base = rates["apartment: segment cast"]
    print("\nLidar scans/s, 360 beams, 12 m range, 200 random free poses, one thread")
    for (name, rate), size in zip(rates.items(), sizes, strict=True):
        print(
            f"  {name:36s} {size:6d} segments  {rate:8.0f} scans/s  {1e6 / rate:7.1f} us/scan"
            f"  {rate / base:6.3f}x the apartment's rate"
        )
    march_rate = rates["grid: grid march (the env's)"]
    cast_rate = rates["grid: segment cast of its outline"]
    print(
        f"  grid march vs segment cast: {march_rate / cast_rate:.1f}x faster; a grid scan "
        f"costs {base / march_rate:.1f}x an apartment scan"
    )
    worst = max(
        float(
            np.abs(
                lidar.scan(pose(grid_poses, k), outline)
                - lidar.scan(pose(grid_poses, k), box, grid=march)
            ).max()
        )
        for k in range(len(grid_poses))
    )
    print(f"  largest difference between the two grid scans: {worst:.1e} m")


def bench_envs(maps: dict[str, str], seconds: float) -> None:
    actions = np.random.default_rng(0).uniform(-1, 1, (4096, 2)).astype(np.float32)
    still = np.array([-1.0, 0.0], np.float32)
    cases: dict[str, Callable[[int], object]] = {}
    for name, path in maps.items():
        env = gym.make("lim2n/Nav-v0", config={"world": {"map": path}})
        env.reset(seed=0)
        forward = gym.make("lim2n/Nav-v0", config={"world": {"map": path}, "max_steps": 10**9})
        forward.reset(seed=0)

        def step(n: int, env: gym.Env = env) -> None:
            _, _, terminated, truncated, _ = env.step(actions[n % len(actions)])
            if terminated or truncated:
                env.reset()

        def reset(n: int, env: gym.Env = forward) -> None:
            env.reset()
            env.step(still)  # the first step builds the episode's ORCA solver

        cases[f"{name}: random actions, resets included"] = step
        cases[f"{name}: step alone (no episode ends)"] = lambda n, e=forward: e.step(still)
        cases[f"{name}: reset and first step"] = reset
    rates = best_rates(cases, 3 * seconds)
    print("\nEnv lim2n/Nav-v0 through gym.make, defaults (random obstacles, 4 pedestrians)")
    names = list(maps)
    for kind in (
        "random actions, resets included",
        "step alone (no episode ends)",
        "reset and first step",
    ):
        base = rates[f"{names[0]}: {kind}"]
        for name in names:
            r = rates[f"{name}: {kind}"]
            unit = "resets/s" if kind.startswith("reset") else "steps/s "
            print(
                f"  {name:12s} {kind:34s} {r:8.0f} {unit} {1e6 / r:8.1f} us"
                f"  {base / r:5.2f}x the apartment's cost"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="time per case")
    args = parser.parse_args()
    grid = slam_like_grid()
    cells = grid.cells
    print(
        f"SLAM-like grid: {cells.shape[1]} x {cells.shape[0]} cells, "
        f"{int((cells == 100).sum())} occupied, {int((cells < 0).sum())} unknown, outline in "
        f"{len(grid.segments())} runs of cell edges"
    )
    bench_lidar(StaticMap.load("apartment"), StaticMap.from_grid(grid), args.seconds)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_nav2(grid, Path(tmp), "slam_like_20m")
        bench_envs({"apartment": "apartment", "SLAM grid": str(path)}, args.seconds)


if __name__ == "__main__":
    main()
