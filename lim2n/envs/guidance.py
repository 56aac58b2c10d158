"""Geodesic guidance on the known map: a distance field to g^t and a lookahead point along it.

A straight-line distance to the goal lies in a room with walls: the robot must often move
away from the goal to reach it, and a policy rewarded for closing the straight line learns to
stall in front of the wall. :class:`Guidance` computes, on a coarse copy of the map the robot
is given (walls, furniture and the clutter present at reset) with the told constraints drawn
in, the cost-weighted path length from every cell to the current target (a compiled
Dijkstra). The env uses it for

* the ``geodesic`` progress reward (``reward.progress_metric``): metres gained along the
  path, not along the straight line; and
* the ``path`` observation: the point ``lookahead`` metres down the field from the robot, in
  the robot frame, the way a global planner hands a local controller its next subgoal.

People are not in the field (they move; the scan shows them). Told constraints are costly but
not walls, so a robot that starts inside one is led out of it; cells within the robot radius
of a wall or a constraint cost more, which keeps paths in the middle of gaps.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
from numba import njit

from lim2n.envs.constraints import vertices
from lim2n.envs.types import FloatArray

if TYPE_CHECKING:
    from lim2n.envs.world import World

_DR = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
_DC = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
_SQRT2 = math.sqrt(2.0)


@njit(cache=True, nogil=True)
def _field(cost: FloatArray, goal_r: int, goal_c: int) -> FloatArray:
    """Cheapest 8-connected path cost (in cells) from every cell to the goal; inf where
    unreachable. Entering a cell costs ``cost`` there times the step length."""
    h, w = cost.shape
    dist = np.full((h, w), np.inf)
    dist[goal_r, goal_c] = 0.0
    heap = [(0.0, goal_r * w + goal_c)]
    while heap:
        d, idx = heapq.heappop(heap)
        r, c = idx // w, idx % w
        if d > dist[r, c]:
            continue
        for k in range(8):
            nr, nc = r + _DR[k], c + _DC[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w:
                continue
            ce = cost[r, c]  # moving from (nr, nc) into (r, c) on the way to the goal
            if not np.isfinite(cost[nr, nc]) or not np.isfinite(ce):
                continue
            step = _SQRT2 if _DR[k] != 0 and _DC[k] != 0 else 1.0
            nd = d + step * ce
            if nd < dist[nr, nc]:
                dist[nr, nc] = nd
                heapq.heappush(heap, (nd, nr * w + nc))
    return dist


@njit(cache=True, nogil=True)
def _value(dist: FloatArray, fr: float, fc: float) -> float:
    """Field value at the fractional cell (fr, fc): the best neighbour cell's value plus the
    straight distance to its centre, so the value changes smoothly as the robot moves."""
    h, w = dist.shape
    r0, c0 = int(fr), int(fc)
    best = np.inf
    for dr in range(-1, 2):
        for dc in range(-1, 2):
            r, c = r0 + dr, c0 + dc
            if r < 0 or r >= h or c < 0 or c >= w or not np.isfinite(dist[r, c]):
                continue
            v = dist[r, c] + math.hypot(fr - (r + 0.5), fc - (c + 0.5))
            best = min(best, v)
    return best


@njit(cache=True, nogil=True)
def _step_down(dist: FloatArray, r: int, c: int) -> tuple[int, int]:
    """The neighbour of (r, c) with the lowest field value; (r, c) itself at a minimum."""
    h, w = dist.shape
    best, br, bc = dist[r, c], r, c
    for k in range(8):
        nr, nc = r + _DR[k], c + _DC[k]
        if 0 <= nr < h and 0 <= nc < w and dist[nr, nc] < best:
            best, br, bc = dist[nr, nc], nr, nc
    return br, bc


@njit(cache=True, nogil=True)
def _descend(dist: FloatArray, r: int, c: int, n: int) -> tuple[int, int]:
    """The cell reached by ``n`` steepest-descent steps from (r, c), stopping at a minimum."""
    for _ in range(n):
        br, bc = _step_down(dist, r, c)
        if br == r and bc == c:
            break
        r, c = br, bc
    return r, c


@njit(cache=True, nogil=True)
def _clear(gap: FloatArray, r0: float, c0: float, r1: float, c1: float, need: float) -> bool:
    """Whether every point of the segment (r0, c0)-(r1, c1) (fractional cells) has at least
    ``need`` m of ``gap`` (sampled every half cell)."""
    h, w = gap.shape
    n = max(1, int(math.ceil(2.0 * math.hypot(r1 - r0, c1 - c0))))
    for i in range(n + 1):
        t = i / n
        r = min(max(int(r0 + t * (r1 - r0)), 0), h - 1)
        c = min(max(int(c0 + t * (c1 - c0)), 0), w - 1)
        if gap[r, c] < need:
            return False
    return True


@njit(cache=True, nogil=True)
def _descend_visible(
    dist: FloatArray, gap: FloatArray, r: int, c: int, fr: float, fc: float, n: int, need: float
) -> tuple[int, int]:
    """Like :func:`_descend` from (r, c), the cell of the robot at (fr, fc), but stopping
    before the first cell that the straight line from the robot reaches with less than
    ``need`` m of gap (the robot would cut the corner to it). At least one step is taken."""
    # A robot already closer than ``need`` to something may still move away from it.
    need = min(need, gap[r, c])
    seen_r, seen_c = -1, -1
    for _ in range(n):
        br, bc = _step_down(dist, r, c)
        if br == r and bc == c:
            break
        r, c = br, bc
        if seen_r >= 0 and not _clear(gap, fr, fc, r + 0.5, c + 0.5, need):
            break
        seen_r, seen_c = r, c
    if seen_r < 0:
        return r, c
    return seen_r, seen_c


def nearest_finite(cost: FloatArray, cell: tuple[int, int]) -> tuple[int, int]:
    """``cell`` if its cost is finite, else the nearest cell that is (a point in a wall)."""
    if np.isfinite(cost[cell]):
        return cell
    open_cells = np.argwhere(np.isfinite(cost))
    if open_cells.size == 0:
        return cell
    k = int(np.argmin(((open_cells - np.array(cell)) ** 2).sum(1)))
    return int(open_cells[k, 0]), int(open_cells[k, 1])


class Guidance:
    """The distance field of one episode: rebuilt when the map or the constraints change,
    recomputed when the target moves to another cell.

    ``occupancy`` is the world raster (uint8, 255 where occupied, row 0 at the top) at
    ``resolution`` m, ``height`` m tall, its lower-left corner at ``origin`` in the map frame;
    the field works on cells ``cell`` m wide (a multiple of it).
    """

    def __init__(
        self,
        occupancy: np.ndarray,
        resolution: float,
        height: float,
        constraints: Sequence[Any] = (),
        robot_radius: float = 0.2,
        cell: float = 0.1,
        constraint_cost: float = 30.0,
        origin: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        factor = max(1, round(cell / resolution))
        self.cell = resolution * factor
        self.height = height
        self.origin = (float(origin[0]), float(origin[1]))
        self._top = self.origin[1] + height
        h, w = occupancy.shape
        hc, wc = math.ceil(h / factor), math.ceil(w / factor)
        padded = np.zeros((hc * factor, wc * factor), np.uint8)
        padded[:h, :w] = occupancy
        # A coarse cell is a wall if any fine cell in it is: thin walls stay closed.
        walls = padded.reshape(hc, factor, wc, factor).max(axis=(1, 3)) > 0
        told = np.zeros((hc, wc), np.uint8)
        shift = 4
        for c in constraints:
            pts = self.to_cell(vertices(c.region))[:, ::-1] * (1 << shift)
            cv2.fillPoly(told, [np.round(pts).astype(np.int32)], 255, cv2.LINE_8, shift)
        free = (~walls & (told == 0)).astype(np.uint8)
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = 0
        gap = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * self.cell
        self.gap = np.ascontiguousarray(gap, dtype=np.float64)
        """Distance in m from each cell to the nearest wall or told constraint."""
        self.robot_radius = robot_radius
        # Cheap in open space, dearer near things (paths keep to the middle of gaps),
        # dear inside the robot radius of a wall or in a constraint, impassable in a wall.
        cost = 1.0 + 2.0 * np.clip(1.0 - (gap - robot_radius) / 0.4, 0.0, 1.0)
        cost[gap < robot_radius + 0.05] = 20.0
        cost[told > 0] = constraint_cost
        cost[walls] = np.inf
        self.cost = np.ascontiguousarray(cost, dtype=np.float64)
        self._goal: tuple[int, int] | None = None
        self.dist = np.zeros_like(self.cost)

    @classmethod
    def for_world(
        cls, world: World, constraints: Sequence[Any] = (), robot_radius: float = 0.2
    ) -> Guidance:
        """The field on ``world``'s current raster (its map and this episode's clutter)."""
        return cls(
            world.occupancy,
            world.config.resolution,
            world.map.height,
            constraints,
            robot_radius,
            origin=world.origin,
        )

    # -- coordinates -----------------------------------------------------------------
    def to_cell(self, xy: FloatArray) -> FloatArray:
        """Map metres (..., 2) to fractional (row, col) cells."""
        xy = np.asarray(xy, dtype=np.float64)
        return np.stack(
            [(self._top - xy[..., 1]) / self.cell, (xy[..., 0] - self.origin[0]) / self.cell], -1
        )

    def _clamp(self, rc: FloatArray) -> tuple[int, int]:
        h, w = self.cost.shape
        return int(min(max(rc[0], 0), h - 1)), int(min(max(rc[1], 0), w - 1))

    # -- queries -----------------------------------------------------------------------
    def set_target(self, xy: FloatArray) -> None:
        """Aim the field at ``xy`` (m); recomputed only when it falls in another cell."""
        goal = nearest_finite(self.cost, self._clamp(self.to_cell(xy)))
        if goal != self._goal:
            self.dist = _field(self.cost, goal[0], goal[1])
            self._goal = goal

    def distance(self, xy: FloatArray) -> float:
        """Cost-weighted path length in m from ``xy`` to the target (inf if cut off)."""
        fr, fc = self.to_cell(xy)
        return float(_value(self.dist, float(fr), float(fc))) * self.cell

    def lookahead(self, xy: FloatArray, metres: float, line_of_sight: bool = False) -> FloatArray:
        """The point (m) about ``metres`` down the field from ``xy``: the next subgoal.

        With ``line_of_sight`` it is the furthest point down the field, up to ``metres``,
        that the robot can drive straight to with its radius clear of walls and told
        constraints: round a wall end the subgoal stays short of the corner instead of
        pointing across it."""
        steps = max(1, round(metres / self.cell))
        rc = self.to_cell(xy)
        r, c = self._clamp(rc)
        if line_of_sight:
            # The gap is measured between coarse cell centres: a cell's worth of margin keeps
            # the true clearance at the robot radius or more.
            need = self.robot_radius + self.cell
            fr, fc = float(rc[0]), float(rc[1])
            r, c = _descend_visible(self.dist, self.gap, r, c, fr, fc, steps, need)
        else:
            r, c = _descend(self.dist, r, c, steps)
        return np.array([self.origin[0] + (c + 0.5) * self.cell, self._top - (r + 0.5) * self.cell])


def shortest_length(
    world: World,
    points: Sequence[FloatArray],
    blocked: Sequence[Any] = (),
    robot_radius: float = 0.2,
    radii: Sequence[float] = (),
    end_radius: float = 0.0,
) -> float:
    """Length in m of the shortest path through ``points`` in order on which the robot's
    disc keeps clear of the walls, the clutter and the ``blocked`` regions (constraints): the
    reference of SPL. An inner point with a radius in ``radii`` (a point to pass within that
    distance) is passed at the best of its centre and eight points on a ring at 0.9 of its
    radius. Paths are found 8-connected on the guidance grid (0.1 m), then pulled taut along
    lines of sight; a point inside a wall or a region counts from the nearest free cell. The
    last leg ends ``end_radius`` short of the last point (the goal tolerance). inf where a
    leg is cut off."""
    g = Guidance.for_world(world, blocked, robot_radius)
    # Unit cost wherever the disc fits: a length, not a preference for the middle of gaps.
    g.cost = np.ascontiguousarray(np.where(g.gap >= robot_radius, 1.0, np.inf))
    pts = [np.asarray(p, dtype=np.float64) for p in points]
    for k in range(1, len(pts) - 1):
        r = float(radii[k]) if k < len(radii) else 0.0
        if r > 0:
            pts[k] = _best_pass(g, pts[k - 1], pts[k], pts[k + 1], 0.9 * r)
    total, hop = 0.0, 0.0
    for a, b in itertools.pairwise(pts):
        leg, hop = _taut_leg(g, a, b)
        if not math.isfinite(leg):
            return math.inf
        total += leg
    return total - min(end_radius, hop)


def _grid_distance(g: Guidance, xy: FloatArray) -> float:
    """Grid path length in m from ``xy`` (its nearest free cell) to ``g``'s target."""
    r, c = nearest_finite(g.cost, g._clamp(g.to_cell(xy)))
    return float(g.dist[r, c]) * g.cell


def _best_pass(
    g: Guidance, prev: FloatArray, centre: FloatArray, nxt: FloatArray, ring: float
) -> FloatArray:
    """The point of ``centre``'s disc (the centre or one of 8 on the ``ring``) where the
    robot fits that makes prev -> point -> nxt shortest on the grid."""
    angles = np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
    candidates = [centre, *(centre + ring * np.array([math.cos(a), math.sin(a)]) for a in angles)]
    fits = [q for q in candidates if math.isfinite(g.cost[g._clamp(g.to_cell(q))])] or [centre]
    g.set_target(prev)
    back = [_grid_distance(g, q) for q in fits]
    g.set_target(nxt)
    ahead = [_grid_distance(g, q) for q in fits]
    return fits[int(np.argmin(np.add(back, ahead)))]


def _taut_leg(g: Guidance, a: FloatArray, b: FloatArray) -> tuple[float, float]:
    """Length in m of the grid path from ``a`` to ``b`` pulled taut (hops to the furthest
    point down the field the disc can drive straight to, so the length is that of straight
    legs, not of grid steps), and the length of its last straight hop."""
    g.set_target(b)
    r, c = nearest_finite(g.cost, g._clamp(g.to_cell(a)))
    if not math.isfinite(g.dist[r, c]):
        return math.inf, 0.0
    p = np.array([g.origin[0] + (c + 0.5) * g.cell, g._top - (r + 0.5) * g.cell])
    total = float(np.hypot(*(p - a)))
    hop = total  # the last straight hop so far
    for _ in range(10_000):
        if g.distance(p) <= g.cell or math.dist(p, b) <= g.cell:
            break
        q = g.lookahead(p, 2.0, line_of_sight=True)
        if np.allclose(q, p):
            break
        hop = float(np.hypot(*(q - p)))
        total += hop
        p = q
    tail = float(np.hypot(*(b - p)))
    return total + tail, hop + tail


def route_points(
    g: Guidance, a: FloatArray, b: FloatArray, max_points: int = 200
) -> list[FloatArray]:
    """The grid path from ``a`` to ``b`` on ``g`` pulled taut, as the points where it turns,
    ending at ``b`` itself: straight legs a disc of ``g.robot_radius`` can walk. Empty when
    ``b`` is cut off from ``a``. Walkers with a far goal walk it leg by leg (through doors,
    round wall ends) instead of pressing against the wall between."""
    g.set_target(b)
    r, c = nearest_finite(g.cost, g._clamp(g.to_cell(a)))
    if not math.isfinite(g.dist[r, c]):
        return []
    p = np.asarray(a, dtype=np.float64)
    points: list[FloatArray] = []
    for _ in range(max_points):
        if g.distance(p) <= 2 * g.cell or math.dist(p, b) <= 2 * g.cell:
            break
        q = g.lookahead(p, 2.0, line_of_sight=True)
        if np.allclose(q, p):
            break
        # Collinear hops (2 m legs down a long corridor) merge into one.
        if len(points) >= 2:
            d0, d1 = points[-1] - points[-2], q - points[-1]
            if abs(d0[0] * d1[1] - d0[1] * d1[0]) < 1e-3 * float(np.hypot(*d0) * np.hypot(*d1)):
                points[-1] = q
                p = q
                continue
        if not points or math.dist(points[-1], q) > 0.25:
            points.append(q)
        p = q
    end = np.asarray(b, dtype=np.float64)
    if points and math.dist(points[-1], end) <= 0.25:
        points.pop()  # a hop of a few cells short of the end: the end itself
    points.append(end)
    return points
