"""The 2D world: a static map plus per-episode random obstacles, its raster and free space.

Maps and their YAML format are in :mod:`lim2n.envs.static_map`. The world covers the map's
rectangle, wherever its origin lies (a Nav2 map's lower-left corner is rarely (0, 0)).

On an occupancy map the raster is the grid's blocked cells (occupied or unknown, so that no
start, goal or pedestrian lands in unexplored space), resampled conservatively: a raster
cell is blocked if any grid cell under it is. The lidar marches the grid itself
(:class:`~lim2n.envs.lidar.GridMarch`) and the collision checks ask a bucketed index of its
outline (:class:`~lim2n.envs.geometry.SegmentIndex`): both exact, both at a cost that does not
grow with the length of the outline. A distance transform of the mask would be cheaper still
but only exact to a cell (2.5 cm at 0.05 m), too coarse to call a collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit

from lim2n.config import ConfigError, num, validate
from lim2n.envs.geometry import (
    SegmentIndex,
    indexed_within,
    point_segment_distance,
    point_segments_distance,
    segment_segments_distance,
)
from lim2n.envs.lidar import GridMarch
from lim2n.envs.occupancy import MAX_MAP_SIDE, OccupancyGrid
from lim2n.envs.static_map import (
    StaticMap,
    polygon_segments,
)
from lim2n.envs.types import FloatArray

# MAX_MAP_SIDE (200 m) is the map files' own cap (occupancy.py): one limit for a map, read or built.
MAX_RASTER_CELLS = 25_000_000
"""The most raster cells a world may have (200 x 125 m at 0.05 m): each reset copies, draws
and distance-transforms the raster."""


class FreeSpaceError(RuntimeError):
    """No free point meets a :meth:`World.sample_free` request (clearance, distance)."""


@dataclass(frozen=True)
class WorldConfig:
    """The world: which map, how it is rasterised, and the per-episode randomisation."""

    map: str = "apartment"
    """Built-in map name, path to a map YAML file, or path to a Nav2 ``map_server`` YAML."""
    resolution: float = num(0.05, ge=0.001, le=1.0, unit="m")
    """Raster cell size in m (occupancy, free-space sampling)."""
    num_squares: int = num(2, ge=0, le=100)
    """Random square obstacles per episode (the paper uses two)."""
    square_size: tuple[float, float] = num((0.3, 0.7), gt=0, le=20.0, unit="m")
    """Range of square side lengths in m."""
    num_segments: int = num(4, ge=0, le=100)
    """Random line-segment obstacles per episode (the paper uses four)."""
    segment_length: tuple[float, float] = num((0.5, 1.5), gt=0, le=20.0, unit="m")
    """Range of segment lengths in m."""
    obstacle_gap: float = num(0.6, ge=0, le=10.0, unit="m")
    """Least free gap in m between a random obstacle and any other obstacle, so that the
    randomisation narrows passages without sealing them."""
    start_goal_min_distance: float = num(3.0, ge=0, le=2 * MAX_MAP_SIDE, unit="m")
    """Least straight-line distance in m between start and goal."""
    spawn_clearance: float = num(0.15, ge=0, le=10.0, unit="m")
    """Extra free space in m beyond the robot radius around start and goal."""
    detour_goals: float = num(0.0, ge=0, le=1.0)
    """Share of random goals drawn as the longest detour: of ``detour_candidates`` reachable
    goals, the one whose path from the start is longest against the straight line (round a
    wall end, into a pocket). Most uniform goals are in plain sight; this trains the turns."""
    detour_candidates: int = num(8, ge=1, le=100)
    """Reachable goals a detour goal is picked from."""
    generated_share: float = num(0.0, ge=0, le=1.0)
    """Share of episodes played in a freshly generated home (:func:`~lim2n.envs.generator.
    generate_home`, a new layout each time) instead of ``map``: training for homes the
    policy never saw. 0: every episode on ``map``."""
    generated_seeds: tuple[int, int] = num((0, 1_000_000), ge=0, le=2**31 - 1)
    """[first, end) of the generator seeds the homes are drawn from. Held-out homes come from
    a range apart (the training config's evaluation uses one)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.detour_goals <= 1.0:
            raise ConfigError(f"world.detour_goals must be in [0, 1], got {self.detour_goals}")
        validate(self, "world", recursive=False)
        lo, hi = self.generated_seeds
        if not lo < hi:
            raise ConfigError(
                f"world.generated_seeds: must be [first, end) with first < end, got {[lo, hi]}"
            )
        for name in ("square_size", "segment_length"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ConfigError(
                    f"world.{name}: must be [min, max] with 0 < min <= max m, got {[lo, hi]}"
                )


def check_extent(static_map: StaticMap, resolution: float) -> None:
    """Refuse a map wider or taller than :data:`MAX_MAP_SIDE`, or one whose raster at
    ``resolution`` would have more than :data:`MAX_RASTER_CELLS` cells, before any of it is
    drawn: the raster, its distance transform and the free-space labels all scale with it."""
    w, h = static_map.width, static_map.height
    if not (
        math.isfinite(w) and math.isfinite(h) and 0 < w <= MAX_MAP_SIDE and 0 < h <= MAX_MAP_SIDE
    ):
        raise ConfigError(
            f"world.map: map {static_map.name!r} is {w:g} x {h:g} m; a map may be at most "
            f"{MAX_MAP_SIDE:g} m a side"
        )
    cells = math.ceil(h / resolution) * math.ceil(w / resolution)
    if cells > MAX_RASTER_CELLS:
        least = math.sqrt(w * h / MAX_RASTER_CELLS)
        raise ConfigError(
            f"world.resolution: {resolution:g} m on map {static_map.name!r} ({w:g} x {h:g} m) "
            f"makes {cells:,} raster cells, more than the {MAX_RASTER_CELLS:,} allowed; use a "
            f"resolution of at least {math.ceil(least * 1000) / 1000:g} m"
        )


@dataclass
class Layout:
    """One episode's obstacles: the static map plus the random ones, ready for the lidar."""

    segments: FloatArray
    """Every laser-visible segment (m, 4), static first (on an occupancy map the grid's
    outline too: what pedestrians and exact checks read)."""
    random_squares: list[FloatArray] = field(default_factory=list)
    random_segments: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    cast_segments: FloatArray | None = None
    """What the lidar casts beside ``grid``: ``segments`` less the grid's outline (the same
    array on a map without a grid; None here means that)."""
    grid: GridMarch | None = None
    """The occupancy map's blocked cells, marched by the lidar (None on a map of walls)."""

    def __post_init__(self) -> None:
        if self.cast_segments is None:
            self.cast_segments = self.segments

    @property
    def lidar_segments(self) -> FloatArray:
        """The segments the lidar casts (with ``grid`` beside them)."""
        assert self.cast_segments is not None
        return self.cast_segments


class World:
    """A static map plus per-episode randomisation, its raster, and free-space queries."""

    def __init__(
        self, config: WorldConfig | None = None, static_map: StaticMap | None = None
    ) -> None:
        self.config = config or WorldConfig()
        self.map = static_map or StaticMap.load(self.config.map)
        res = self.config.resolution
        check_extent(self.map, res)
        m = self.map
        self.origin: tuple[float, float] = m.origin
        """Map-frame coordinates of the raster's lower-left corner (the map's), in m."""
        self._top = m.origin[1] + m.height
        self.static_segments = m.segments()
        self.grid_march: GridMarch | None = None
        """The occupancy map's blocked cells as the lidar marches them (None without a grid)."""
        self.outline: SegmentIndex | None = None
        """The occupancy map's outline runs, bucketed for the collision checks."""
        if m.grid is None:
            self.shape = (math.ceil(m.height / res), math.ceil(m.width / res))
            self._static_cast = self.static_segments
            self._static_raster = self._draw(
                np.zeros(self.shape, np.uint8), self.static_segments, m.obstacle_polygons()
            )
        else:
            # A grid's extent is a whole number of its cells: no sliver row from rounding.
            self.shape = (math.ceil(m.height / res - 1e-9), math.ceil(m.width / res - 1e-9))
            runs = m.grid.segments()
            # StaticMap.segments() lists the grid's outline last; the rest (the enclosing
            # rectangle, walls) is cast as segments.
            self._static_cast = np.ascontiguousarray(
                self.static_segments[: len(self.static_segments) - len(runs)]
            )
            self.grid_march = GridMarch.of(m.grid)
            self.outline = SegmentIndex.build(runs, m.bounds)
            self._static_raster = self._draw(
                self._grid_raster(m.grid), self._static_cast, m.obstacle_polygons()
            )
        self._static_clearance = self._clearance(self._static_raster)
        # Where a random obstacle's centre may go: free, and the gap away from the static map.
        self._seed_cells = np.flatnonzero(self._static_clearance >= self.config.obstacle_gap)
        self.layout = self._layout(self.static_segments, self._static_cast)
        self.occupancy = self._static_raster
        self.clearance = self._static_clearance
        self._labels: dict[float, tuple[int, np.ndarray, int]] = {}

    # -- coordinates -------------------------------------------------------------------
    def to_pixel(self, xy: FloatArray) -> FloatArray:
        """Map metres (..., 2) to raster (col, row) in pixels; row 0 is the top (the map's
        largest y), column 0 the map's smallest x."""
        xy = np.asarray(xy, dtype=np.float64)
        res = self.config.resolution
        return np.stack(
            [(xy[..., 0] - self.origin[0]) / res, (self._top - xy[..., 1]) / res], axis=-1
        )

    def to_metres(self, col: FloatArray | int, row: FloatArray | int) -> FloatArray:
        """Raster cell centres to map metres (..., 2)."""
        res = self.config.resolution
        return np.stack(
            [
                self.origin[0] + (np.asarray(col) + 0.5) * res,
                self._top - (np.asarray(row) + 0.5) * res,
            ],
            axis=-1,
        )

    def _layout(
        self,
        segments: FloatArray,
        cast: FloatArray,
        squares: list[FloatArray] | None = None,
        random_segments: FloatArray | None = None,
    ) -> Layout:
        return Layout(
            segments,
            squares or [],
            np.zeros((0, 4)) if random_segments is None else random_segments,
            cast_segments=cast,
            grid=self.grid_march,
        )

    def _grid_raster(self, grid: OccupancyGrid) -> np.ndarray:
        """The grid's blocked cells on the raster (uint8, 255 blocked): a raster cell is
        blocked if any grid cell under it is. Both start at the map's top-left corner."""
        rows, cols = self.shape
        k = self.config.resolution / grid.resolution
        sat = np.zeros((grid.rows + 1, grid.cols + 1), np.int64)
        sat[1:, 1:] = grid.blocked.astype(np.int64).cumsum(0).cumsum(1)

        def spans(n: int, limit: int) -> tuple[np.ndarray, np.ndarray]:
            i = np.arange(n)
            # Grid cells that overlap raster cell i (touching at an edge is not overlap).
            lo = np.clip(np.floor(i * k + 1e-9), 0, limit).astype(np.int64)
            hi = np.clip(np.ceil((i + 1) * k - 1e-9), 0, limit).astype(np.int64)
            return lo, hi

        r0, r1 = spans(rows, grid.rows)
        c0, c1 = spans(cols, grid.cols)
        total = sat[r1][:, c1] - sat[r0][:, c1] - sat[r1][:, c0] + sat[r0][:, c0]
        empty = (r1 <= r0)[:, None] | (c1 <= c0)[None, :]
        return np.where((total > 0) | empty, 255, 0).astype(np.uint8)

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
        gridded = self.grid_march is not None
        segments = self.static_segments
        # On a grid map the lidar casts all but the grid's outline; elsewhere all of it.
        cast = self._static_cast
        squares: list[FloatArray] = [np.asarray(p, dtype=np.float64) for p in extra or []]
        lines: list[FloatArray] = []
        if squares:
            more = [polygon_segments(p) for p in squares]
            segments = np.concatenate([segments, *more])
            cast = np.concatenate([cast, *more]) if gridded else segments
        if randomize and cfg.num_squares + cfg.num_segments:
            keep = np.zeros((0, 2)) if keep_clear is None else np.asarray(keep_clear, float)
            placed, lines = self._random_obstacles(rng, cast, keep.reshape(-1, 2), keep_distance)
            squares += placed
            more = [*(polygon_segments(sq) for sq in placed), np.reshape(lines, (-1, 4))]
            segments = np.concatenate([segments, *more])
            cast = np.concatenate([cast, *more]) if gridded else segments
        rand_segs = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
        segments = np.ascontiguousarray(segments)
        cast = np.ascontiguousarray(cast) if gridded else segments
        self.layout = self._layout(segments, cast, squares, rand_segs)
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
        """This episode's squares and segments, each ``obstacle_gap`` from everything
        (``existing``, and on a grid map the grid's outline).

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
        x0, y0, x1, y1 = self.map.bounds
        inside = np.all(
            (shapes >= np.array([x0, y0])) & (shapes <= np.array([x1, y1])), axis=(2, 3)
        )
        corners = np.array([4] * n_sq + [2] * n_seg, dtype=np.int64)
        runs = _NO_INDEX if self.outline is None else self.outline
        chosen = _place_all(
            shapes,
            corners,
            inside,
            existing,
            cfg.obstacle_gap,
            keep,
            keep_distance,
            runs.segments,
            runs.starts,
            runs.items,
            runs.origin[0],
            runs.origin[1],
            runs.cell,
            runs.nx,
            runs.ny,
        )
        squares = [shapes[k, chosen[k]].copy() for k in range(n_sq) if chosen[k] >= 0]
        lines = [shapes[k, chosen[k], :2].copy() for k in range(n_sq, n) if chosen[k] >= 0]
        return squares, lines

    def is_free(self, xy: FloatArray, clearance: float) -> bool:
        """Whether ``xy`` lies in free space with at least ``clearance`` m to every obstacle."""
        x, y = float(xy[0]), float(xy[1])
        x0, y0, x1, y1 = self.map.bounds
        if not (x0 <= x < x1 and y0 <= y < y1):
            return False
        col, row = self.to_pixel(np.array([x, y])).astype(int)
        row = min(row, self.shape[0] - 1)
        col = min(col, self.shape[1] - 1)
        if self.occupancy[row, col]:
            return False
        return bool(self.obstacle_distance(x, y) >= clearance)

    def walls_near(self, points: FloatArray, margin: float) -> FloatArray:
        """The laser-visible segments that may come within ``margin`` m of any of ``points``
        (k, 2), e.g. the walls a crowd can feel this step: on a grid map the cast segments
        and the outline runs nearby (a superset of those within ``margin``), else all."""
        if self.outline is None:
            return self.layout.segments
        return self.outline.near(points, margin, head=self.layout.lidar_segments)

    def slide(self, start: FloatArray, end: FloatArray, radius: FloatArray) -> FloatArray:
        """Where bodies of ``radius`` (k,) moving from ``start`` to ``end`` (k, 2) stop short
        of the grid's walls: ``end`` if clear, else the move along x or along y alone (the
        grid's walls are axis-aligned, so a body slides along them), else ``start``. A body
        already too close may still move if it gets no closer. Without a grid: ``end``."""
        if self.outline is None:
            return end
        out = np.array(end, dtype=np.float64)
        for i in range(out.shape[0]):
            r = float(radius[i])
            x0, y0 = float(start[i, 0]), float(start[i, 1])
            need = min(r, self.outline.distance(x0, y0))
            for x, y in ((out[i, 0], out[i, 1]), (out[i, 0], y0), (x0, out[i, 1]), (x0, y0)):
                if (x, y) == (x0, y0) or self.outline.distance(x, y) >= need:
                    out[i] = (x, y)
                    break
        return out

    def obstacle_distance(self, x: float, y: float) -> float:
        """Exact distance in m from ``(x, y)`` to the nearest laser-visible segment of this
        episode (walls, furniture, random clutter, a grid's outline); inf if there is none."""
        d = float(point_segments_distance(x, y, self.layout.lidar_segments))
        if self.outline is not None:
            d = min(d, self.outline.distance(x, y))
        return d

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


_NO_INDEX = SegmentIndex(
    np.zeros((0, 4)), np.zeros(2, np.int64), np.zeros(0, np.int64), (0.0, 0.0), 1.0, 1, 1
)
"""No runs: the random obstacles of a map without a grid check its segments only."""


@njit(cache=True, nogil=True)
def _place_all(
    shapes: FloatArray,
    corners: np.ndarray,
    ok: np.ndarray,
    static: FloatArray,
    gap: float,
    keep: FloatArray,
    keep_distance: float,
    runs: FloatArray,
    starts: np.ndarray,
    items: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
) -> np.ndarray:
    """For each obstacle in order, the first candidate whose edges keep ``gap`` from the
    static segments, from the bucketed ``runs`` (a grid's outline, :class:`SegmentIndex`'s
    arrays) and from the obstacles already placed, and ``keep_distance`` from the points
    ``keep``; -1 where none does."""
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
                if segment_segments_distance(edge, placed[:count]) < gap or indexed_within(
                    edge, gap, runs, starts, items, x0, y0, cell, nx, ny
                ):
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
