"""Lidar speed on occupancy-grid maps: a 20 x 20 m SLAM-like grid at 0.05 m beside polygon maps.

Run: ``python benchmarks/bench_grid_lidar.py`` (one core, about 20 s). The grid map is made
here, seeded: rooms with 0.1 m walls and doors, furniture blocks, unexplored (unknown) areas,
and wall edges roughened cell by cell the way a SLAM map's are. The lidar casts exactly
against the grid's outline (:meth:`lim2n.envs.occupancy.OccupancyGrid.segments`, runs of
cell edges), so the cost follows the number of runs; the polygon maps are printed beside it
in the same process.
"""

from __future__ import annotations

import argparse
import os
import time

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402
from shapely.geometry import Point, Polygon  # noqa: E402

from lim2n.envs.lidar import Lidar, LidarConfig  # noqa: E402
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


def scans_per_second(segments: np.ndarray, poses: np.ndarray, seconds: float) -> float:
    lidar = Lidar(LidarConfig())
    lidar.scan(tuple(poses[0]), segments)  # compile
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        lidar.scan(tuple(poses[n % len(poses)]), segments)
        n += 1
    return n / (time.perf_counter() - t0)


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="time per case")
    args = parser.parse_args()
    grid = slam_like_grid()
    cases = {
        "apartment (polygons, 10 x 8 m)": StaticMap.load("apartment"),
        "SLAM-like grid, 20 x 20 m at 0.05 m": StaticMap.from_grid(grid),
    }
    print("Lidar scans/s, 360 beams, 12 m range, random free poses, one thread")
    base = None
    for name, smap in cases.items():
        segments = smap.segments()
        rate = scans_per_second(segments, free_poses(smap, 200), args.seconds)
        base = base or rate
        print(
            f"  {name:38s} {len(segments):6d} segments  {rate:8.0f} scans/s"
            f"  {1e6 / rate:7.1f} us/scan  {base / rate:5.1f}x the apartment's cost"
        )
    cells = grid.cells
    print(
        f"grid: {cells.shape[1]} x {cells.shape[0]} cells, {int((cells == 100).sum())} occupied,"
        f" {int((cells < 0).sum())} unknown, outline in {len(grid.segments())} runs of cell edges"
    )


if __name__ == "__main__":
    main()
