"""The 2D world: a static map plus per-episode random obstacles, its raster and free space.

Maps and their YAML format are in :mod:`lim2n.envs.static_map`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit

from lim2n.envs.geometry import (
    point_segment_distance,
    point_segments_distance,
    segment_segments_distance,
)
from lim2n.envs.static_map import (
    StaticMap,
    polygon_segments,
)
from lim2n.envs.types import FloatArray


class FreeSpaceError(RuntimeError):
    """No free point meets a :meth:`World.sample_free` request (clearance, distance)."""


@dataclass(frozen=True)
class WorldConfig:
    """The world: which map, how it is rasterised, and the per-episode randomisation."""

    map: str = "apartment"
    """Built-in map name or path to a map YAML file."""
    resolution: float = 0.05
    """Raster cell size in m (occupancy, free-space sampling)."""
    num_squares: int = 2
    """Random square obstacles per episode (the paper uses two)."""
    square_size: tuple[float, float] = (0.3, 0.7)
    """Range of square side lengths in m."""
    num_segments: int = 4
    """Random line-segment obstacles per episode (the paper uses four)."""
    segment_length: tuple[float, float] = (0.5, 1.5)
    """Range of segment lengths in m."""
    obstacle_gap: float = 0.6
    """Least free gap in m between a random obstacle and any other obstacle, so that the
    randomisation narrows passages without sealing them."""
    start_goal_min_distance: float = 3.0
    """Least straight-line distance in m between start and goal."""
    spawn_clearance: float = 0.15
    """Extra free space in m beyond the robot radius around start and goal."""
    detour_goals: float = 0.0
    """Share of random goals drawn as the longest detour: of ``detour_candidates`` reachable
    goals, the one whose path from the start is longest against the straight line (round a
    wall end, into a pocket). Most uniform goals are in plain sight; this trains the turns."""
    detour_candidates: int = 8

    def __post_init__(self) -> None:
        if self.resolution <= 0:
            raise ValueError(f"resolution must be > 0 m, got {self.resolution}")
        if not 0.0 <= self.detour_goals <= 1.0:
            raise ValueError(f"detour_goals must be in [0, 1], got {self.detour_goals}")
        if self.detour_candidates < 1:
            raise ValueError(f"detour_candidates must be >= 1, got {self.detour_candidates}")
        for name in ("num_squares", "num_segments"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("square_size", "segment_length"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"{name} must be [min, max] with 0 < min <= max m, got {[lo, hi]}")
        if self.obstacle_gap < 0 or self.spawn_clearance < 0 or self.start_goal_min_distance < 0:
            raise ValueError(
                "obstacle_gap, spawn_clearance and start_goal_min_distance must be >= 0"
            )


@dataclass
class Layout:
    """One episode's obstacles: the static map plus the random ones, ready for the lidar."""

    segments: FloatArray
    """Every laser-visible segment (m, 4), static first."""
    random_squares: list[FloatArray] = field(default_factory=list)
    random_segments: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))


class World:
    """A static map plus per-episode randomisation, its raster, and free-space queries."""

    def __init__(
        self, config: WorldConfig | None = None, static_map: StaticMap | None = None
    ) -> None:
        self.config = config or WorldConfig()
        self.map = static_map or StaticMap.load(self.config.map)
        res = self.config.resolution
        self.shape = (math.ceil(self.map.height / res), math.ceil(self.map.width / res))
        self.static_segments = self.map.segments()
        self._static_raster = self._draw(
            np.zeros(self.shape, np.uint8), self.static_segments, self.map.obstacle_polygons()
        )
        self._static_clearance = self._clearance(self._static_raster)
        # Where a random obstacle's centre may go: free, and the gap away from the static map.
        self._seed_cells = np.flatnonzero(self._static_clearance >= self.config.obstacle_gap)
        self.layout = Layout(self.static_segments)
        self.occupancy = self._static_raster
        self.clearance = self._static_clearance
        self._labels: dict[float, tuple[int, np.ndarray, int]] = {}

    # -- coordinates -------------------------------------------------------------------
    def to_pixel(self, xy: FloatArray) -> FloatArray:
        """Map metres (..., 2) to raster (col, row) in pixels; row 0 is the top (y = height)."""
        xy = np.asarray(xy, dtype=np.float64)
        res = self.config.resolution
        return np.stack([xy[..., 0] / res, (self.map.height - xy[..., 1]) / res], axis=-1)

    def to_metres(self, col: FloatArray | int, row: FloatArray | int) -> FloatArray:
        """Raster cell centres to map metres (..., 2)."""
        res = self.config.resolution
        return np.stack(
            [(np.asarray(col) + 0.5) * res, self.map.height - (np.asarray(row) + 0.5) * res],
            axis=-1,
        )

    def _draw(
        self, img: np.ndarray, segments: FloatArray, polygons: list[FloatArray]
    ) -> np.ndarray:
        shift = 4  # sub-pixel precision for OpenCV's integer drawing
        scale = float(1 << shift)
        if polygons:
            pts = [np.round(self.to_pixel(p) * scale).astype(np.int32) for p in polygons]
            cv2.fillPoly(img, pts, 255, lineType=cv2.LINE_8, shift=shift)
        if len(segments):
            ends = np.round(self.to_pixel(segments.reshape(-1, 2)) * scale).astype(np.int32)
            for a, b in ends.reshape(-1, 2, 2).tolist():
                cv2.line(img, a, b, 255, 1, cv2.LINE_8, shift)
        return img

    def _clearance(self, occupancy: np.ndarray) -> FloatArray:
        free = (occupancy == 0).astype(np.uint8)
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = 0  # the enclosing walls
        dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        return np.asarray(dist, dtype=np.float64) * self.config.resolution

    # -- episodes ----------------------------------------------------------------------
    def reset(
        self,
        rng: np.random.Generator,
        randomize: bool = True,
        extra: list[FloatArray] | None = None,
        keep_clear: FloatArray | None = None,
        keep_distance: float = 0.0,
    ) -> Layout:
        """Place this episode's obstacles; rebuild raster and clearance.

        ``extra`` polygons (each (k, 2), laser-visible, e.g. a benchmark test's clutter) are
        placed as given; with ``randomize`` the random squares and segments are added, each
        at least ``keep_distance`` m from the points ``keep_clear`` (k, 2), e.g. a start
        pose the caller pinned.
        """
        cfg = self.config
        segments = self.static_segments
        squares: list[FloatArray] = [np.asarray(p, dtype=np.float64) for p in extra or []]
        lines: list[FloatArray] = []
        if squares:
            segments = np.concatenate([segments, *(polygon_segments(p) for p in squares)])
        if randomize and cfg.num_squares + cfg.num_segments:
            keep = np.zeros((0, 2)) if keep_clear is None else np.asarray(keep_clear, float)
            placed, lines = self._random_obstacles(
                rng, segments, keep.reshape(-1, 2), keep_distance
            )
            squares += placed
            segments = np.concatenate(
                [segments, *(polygon_segments(sq) for sq in placed), np.reshape(lines, (-1, 4))]
            )
        rand_segs = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
        self.layout = Layout(np.ascontiguousarray(segments), squares, rand_segs)
        if squares or lines:
            self.occupancy = self._draw(self._static_raster.copy(), rand_segs, squares)
            self.clearance = self._clearance(self.occupancy)
        else:
            self.occupancy = self._static_raster
            self.clearance = self._static_clearance
        self._labels.clear()
        return self.layout

    def _random_obstacles(
        self,
        rng: np.random.Generator,
        existing: FloatArray,
        keep: FloatArray,
        keep_distance: float,
        tries: int = 64,
    ) -> tuple[list[FloatArray], list[FloatArray]]:
        """This episode's squares and segments, each ``obstacle_gap`` from everything.

        All candidates (``tries`` per obstacle) are drawn at once; a compiled pass then keeps,
        in order, the first candidate of each obstacle that fits. An obstacle with no fitting
        candidate is left out: a crowded map gets fewer random obstacles rather than a stall.
        """
        cfg = self.config
        n_sq, n_seg = cfg.num_squares, cfg.num_segments
        n = n_sq + n_seg
        cells = self._seed_cells
        if cells.size == 0:
            return [], []
        picked = cells[rng.integers(cells.size, size=(n, tries))]
        rows, cols = np.divmod(picked, self.shape[1])
        res = self.config.resolution
        centres = self.to_metres(cols, rows) + rng.uniform(-0.5, 0.5, (n, tries, 2)) * res
        angle = np.empty((n, tries))
        angle[:n_sq] = rng.uniform(0, math.pi / 2, (n_sq, tries))
        angle[n_sq:] = rng.uniform(0, math.pi, (n_seg, tries))
        half = np.empty(n)
        half[:n_sq] = rng.uniform(*cfg.square_size, n_sq) / 2
        half[n_sq:] = rng.uniform(*cfg.segment_length, n_seg) / 2
        # Squares: corners at (+-h, +-h) turned by the angle; segments: (+-h, 0), repeated
        # so every shape has four corners (the compiled pass uses only the first two).
        local = np.zeros((n, 4, 2))
        local[:n_sq] = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float64)
        local[n_sq:] = np.array([[-1, 0], [1, 0], [1, 0], [-1, 0]], np.float64)
        local *= half[:, None, None]
        c, sn = np.cos(angle)[..., None], np.sin(angle)[..., None]
        lx, ly = local[:, None, :, 0], local[:, None, :, 1]
        shapes = np.stack([c * lx - sn * ly, sn * lx + c * ly], axis=-1) + centres[:, :, None, :]
        size = np.array([self.map.width, self.map.height])
        inside = np.all((shapes >= 0) & (shapes <= size), axis=(2, 3))
        corners = np.array([4] * n_sq + [2] * n_seg, dtype=np.int64)
        chosen = _place_all(
            shapes, corners, inside, existing, cfg.obstacle_gap, keep, keep_distance
        )
        squares = [shapes[k, chosen[k]].copy() for k in range(n_sq) if chosen[k] >= 0]
        lines = [shapes[k, chosen[k], :2].copy() for k in range(n_sq, n) if chosen[k] >= 0]
        return squares, lines

    def is_free(self, xy: FloatArray, clearance: float) -> bool:
        """Whether ``xy`` lies in free space with at least ``clearance`` m to every obstacle."""
        x, y = float(xy[0]), float(xy[1])
        if not (0 <= x < self.map.width and 0 <= y < self.map.height):
            return False
        col, row = self.to_pixel(np.array([x, y])).astype(int)
        row = min(row, self.shape[0] - 1)
        col = min(col, self.shape[1] - 1)
        if self.occupancy[row, col]:
            return False
        return bool(point_segments_distance(x, y, self.layout.segments) >= clearance)

    def connected(
        self, points: list[FloatArray], clearance: float, blocked: list[FloatArray]
    ) -> bool:
        """Whether a disc of radius ``clearance`` can travel between all ``points`` when the
        polygons ``blocked`` (each (k, 2)) are obstacles too."""
        occupancy = self._draw(self.occupancy.copy(), np.zeros((0, 4)), blocked)
        mask = (self._clearance(occupancy) >= clearance).astype(np.uint8)
        _, labels = cv2.connectedComponents(mask, connectivity=8)
        found = set()
        for p in points:
            col, row = self.to_pixel(np.asarray(p, dtype=np.float64)[:2]).astype(int)
            row = min(max(row, 0), self.shape[0] - 1)
            col = min(max(col, 0), self.shape[1] - 1)
            found.add(int(labels[row, col]))
        return len(found) == 1 and 0 not in found

    def _components(self, clearance: float) -> tuple[int, np.ndarray, int]:
        """Connected regions where a disc of radius ``clearance`` fits: (count, labels, largest)."""
        if clearance not in self._labels:
            # One cell of margin: the raster distance is exact only to a cell, and sampled
            # points are jittered inside their cell.
            mask = (self.clearance >= clearance + self.config.resolution).astype(np.uint8)
            n, labels = cv2.connectedComponents(mask, connectivity=8)
            counts = np.bincount(labels.ravel(), minlength=n)
            counts[0] = 0
            self._labels[clearance] = (n, labels, int(np.argmax(counts)))
        return self._labels[clearance]

    def sample_free(
        self,
        rng: np.random.Generator,
        clearance: float,
        near_to: FloatArray | None = None,
        min_distance: float = 0.0,
    ) -> FloatArray:
        """A random free point with ``clearance`` m to obstacles.

        Without ``near_to`` the point lies in the largest free region (not in a pocket that
        the random obstacles closed off). With ``near_to`` it is reachable from ``near_to``
        for a disc of radius ``clearance`` and at least ``min_distance`` m away from it.
        Raises :class:`FreeSpaceError` when no such point exists in this episode's layout.
        """
        _, labels, label = self._components(clearance)
        if near_to is not None:
            col, row = self.to_pixel(np.asarray(near_to)[:2]).astype(int)
            here = int(
                labels[min(max(row, 0), self.shape[0] - 1), min(max(col, 0), self.shape[1] - 1)]
            )
            # A point squeezed into a spot narrower than the clearance belongs to no region:
            # then the largest region is the best guess of where it can get to.
            label = here or label
        res = self.config.resolution
        flat = labels.ravel()
        ref = None if near_to is None else np.asarray(near_to, dtype=np.float64)[:2]
        # Rejection sampling first: the region usually covers much of the map.
        for _ in range(64):
            cell = int(rng.integers(flat.size))
            if label and flat[cell] == label:
                row, col = divmod(cell, self.shape[1])
                xy = self.to_metres(col, row)
                if ref is None or math.hypot(xy[0] - ref[0], xy[1] - ref[1]) >= min_distance:
                    return np.asarray(xy + rng.uniform(-0.5, 0.5, 2) * res, dtype=np.float64)
        cells = np.flatnonzero(flat == label) if label else np.zeros(0, np.int64)
        if ref is not None and cells.size:
            rows, cols = np.divmod(cells, self.shape[1])
            pts = self.to_metres(cols, rows)
            cells = cells[np.hypot(pts[:, 0] - ref[0], pts[:, 1] - ref[1]) >= min_distance]
        if cells.size == 0:
            raise FreeSpaceError(
                f"map {self.map.name!r} has no free cell with {clearance:.2f} m clearance"
                + (
                    f" at {min_distance:.1f} m from {ref.round(2).tolist()}"
                    if ref is not None
                    else ""
                )
                + "; lower the robot radius, spawn_clearance or start_goal_min_distance"
            )
        row, col = divmod(int(cells[rng.integers(cells.size)]), self.shape[1])
        return np.asarray(
            self.to_metres(col, row) + rng.uniform(-0.5, 0.5, 2) * res, dtype=np.float64
        )


@njit(cache=True, nogil=True)
def _place_all(
    shapes: FloatArray,
    corners: np.ndarray,
    ok: np.ndarray,
    static: FloatArray,
    gap: float,
    keep: FloatArray,
    keep_distance: float,
) -> np.ndarray:
    """For each obstacle in order, the first candidate whose edges keep ``gap`` from the
    static segments and from the obstacles already placed, and ``keep_distance`` from the
    points ``keep``; -1 where none does."""
    n, tries = shapes.shape[0], shapes.shape[1]
    placed = np.empty((static.shape[0] + 4 * n, 4))
    placed[: static.shape[0]] = static
    count = static.shape[0]
    chosen = np.full(n, -1, dtype=np.int64)
    edge = np.empty(4)
    for k in range(n):
        m = corners[k]
        n_edges = m if m > 2 else 1  # a polygon closes; a 2-point line is one segment
        for t in range(tries):
            if not ok[k, t]:
                continue
            fits = True
            for e in range(n_edges):
                edge[0] = shapes[k, t, e, 0]
                edge[1] = shapes[k, t, e, 1]
                edge[2] = shapes[k, t, (e + 1) % m, 0]
                edge[3] = shapes[k, t, (e + 1) % m, 1]
                if segment_segments_distance(edge, placed[:count]) < gap:
                    fits = False
                    break
                for q in range(keep.shape[0]):
                    if (
                        point_segment_distance(
                            keep[q, 0], keep[q, 1], edge[0], edge[1], edge[2], edge[3]
                        )
                        < keep_distance
                    ):
                        fits = False
                if not fits:
                    break
            if fits:
                chosen[k] = t
                for e in range(n_edges):
                    placed[count, 0] = shapes[k, t, e, 0]
                    placed[count, 1] = shapes[k, t, e, 1]
                    placed[count, 2] = shapes[k, t, (e + 1) % m, 0]
                    placed[count, 3] = shapes[k, t, (e + 1) % m, 1]
                    count += 1
                break
    return chosen
