"""A classical baseline with constraint information: A* on an inflated costmap, pure pursuit.

The costmap is the world raster plus the constraints the robot was told (potential
obstacles and safety zones drawn in as obstacles), inflated by the robot radius and a
safety margin, with a soft cost near obstacles so paths keep to the middle of gaps. A*
(compiled) plans to g^t, the same task goal the RL policy gets; pure pursuit tracks the
path; the laser slows and stops the robot for what the map does not show (people). This
stands in for the paper's "manual control with constraint information": what many users
would pick instead of RL.
"""

from __future__ import annotations

import heapq
import math
from typing import Any

import cv2
import numpy as np
from numba import njit

from lim2n.envs.constraints import vertices
from lim2n.envs.guidance import nearest_finite
from lim2n.envs.types import FloatArray


@njit(cache=True, nogil=True)
def _astar(cost: FloatArray, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
    """Cells (k, 2) of the cheapest 8-connected path; empty when the goal is unreachable.

    ``cost`` (h, w) is the price of entering a cell per unit step; inf marks obstacles.
    """
    h, w = cost.shape
    g = np.full((h, w), np.inf)
    parent = np.full((h, w), -1, dtype=np.int64)
    closed = np.zeros((h, w), dtype=np.bool_)
    sr, sc = start
    gr, gc = goal
    g[sr, sc] = 0.0
    heap = [(0.0, sr * w + sc)]
    dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    while heap:
        _, idx = heapq.heappop(heap)
        r, c = idx // w, idx % w
        if closed[r, c]:
            continue
        closed[r, c] = True
        if r == gr and c == gc:
            break
        for k in range(8):
            nr, nc = r + dr[k], c + dc[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w or closed[nr, nc]:
                continue
            step = 1.4142135623730951 if dr[k] != 0 and dc[k] != 0 else 1.0
            ng = g[r, c] + step * cost[nr, nc]
            if ng < g[nr, nc]:
                g[nr, nc] = ng
                parent[nr, nc] = r * w + c
                heur = math.hypot(nr - gr, nc - gc)
                heapq.heappush(heap, (ng + heur, nr * w + nc))
    if not closed[gr, gc]:
        return np.zeros((0, 2), dtype=np.int64)
    path = []
    idx = gr * w + gc
    while idx != -1:
        path.append(idx)
        idx = parent[idx // w, idx % w]
    out = np.empty((len(path), 2), dtype=np.int64)
    for i in range(len(path)):
        out[i, 0] = path[len(path) - 1 - i] // w
        out[i, 1] = path[len(path) - 1 - i] % w
    return out


class PlannerWithCI:
    """A* + pure pursuit with the constraint information the RL policy is also given.

    Call it with the observation like any policy; it reads the map, the told constraints
    and g^t from the env it was built for (privileged, as a map-based planner is).
    """

    def __init__(
        self,
        env: Any,
        margin: float = 0.1,
        lookahead: float = 0.6,
        replan_every: int = 10,
        stop_distance: float = 0.35,
    ) -> None:
        self.env = env.unwrapped
        self.margin = margin
        self.lookahead = lookahead
        self.replan_every = replan_every
        self.stop_distance = stop_distance
        self._costmap_key: tuple[int, int] | None = None
        self._cost = np.zeros((1, 1))
        self._path = np.zeros((0, 2))
        self._steps = 0
        self._target = np.full(2, np.nan)

    def _build_costmap(self) -> None:
        env = self.env
        world = env.world
        occ = world.occupancy.copy()
        shift = 4
        for c in env.constraints:
            pts = np.round(world.to_pixel(vertices(c.region)) * (1 << shift)).astype(np.int32)
            cv2.fillPoly(occ, [pts], 255, cv2.LINE_8, shift)
        free = (occ == 0).astype(np.uint8)
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = 0
        dist = (
            cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
            * world.config.resolution
        )
        r = env.robot.radius + self.margin
        # Hard wall inside the inflated radius; beyond it, a cost that fades over 0.5 m
        # keeps paths in the middle of passages.
        cost = 1.0 + 4.0 * np.clip(1.0 - (dist - r) / 0.5, 0.0, 1.0)
        cost[dist < r] = np.inf
        self._cost = cost.astype(np.float64)

    def _cell(self, xy: FloatArray) -> tuple[int, int]:
        world = self.env.world
        col, row = world.to_pixel(np.asarray(xy, dtype=np.float64)).astype(int)
        h, w = world.shape
        return int(min(max(row, 0), h - 1)), int(min(max(col, 0), w - 1))

    def _nearest_free(self, cell: tuple[int, int]) -> tuple[int, int]:
        # The robot (or a goal) may sit inside the inflation: start from the nearest free cell.
        return nearest_finite(self._cost, cell)

    def _plan(self, target: FloatArray) -> None:
        env = self.env
        start = self._nearest_free(self._cell(env.robot.position))
        goal = self._nearest_free(self._cell(target))
        cells = _astar(self._cost, start, goal)
        if cells.shape[0] == 0:
            self._path = np.asarray([target], dtype=np.float64)
            return
        self._path = env.world.to_metres(cells[:, 1], cells[:, 0])

    def __call__(self, obs: Any) -> np.ndarray:
        env = self.env
        key = (id(env.world.layout), id(env.constraints))
        if key != self._costmap_key:
            self._build_costmap()
            self._costmap_key = key
            self._steps = 0
        target = np.asarray(env.target, dtype=np.float64)
        moved = not np.allclose(target, self._target, atol=0.2)
        if moved or self._steps % self.replan_every == 0:
            self._plan(target)
            self._target = target
        self._steps += 1
        x, y, theta = env.robot.pose
        pos = np.array([x, y])
        d = np.hypot(*(self._path - pos).T)
        i = int(np.argmin(d))
        ahead = np.flatnonzero(d[i:] >= self.lookahead)
        aim = self._path[i + ahead[0]] if ahead.size else self._path[-1]
        bearing = math.remainder(math.atan2(aim[1] - y, aim[0] - x) - theta, math.tau)
        turn = max(-1.0, min(1.0, 2.0 * bearing))
        speed = max(0.0, math.cos(bearing)) ** 2
        # The laser sees what the map does not (people): slow down, then stop.
        scan = env.real_scan
        front = float(scan[np.abs(env.lidar.angles) < 0.5].min()) - env.robot.radius
        speed *= min(1.0, max(0.0, (front - self.stop_distance) / 0.5))
        if math.dist(pos, target) < 0.5:
            speed = min(speed, 0.5)
        return np.array([2.0 * speed - 1.0, turn], dtype=np.float32)
