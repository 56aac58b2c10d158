"""The 2D world: a static map from YAML, per-episode random obstacles, raster and free space.

A map file (metres, map frame, origin at the lower-left corner) looks like::

    name: apartment
    size: [10.0, 8.0]            # width along x, height along y; walls enclose this rectangle
    walls:                       # open polylines (thin partitions)
      - [[6.0, 8.0], [6.0, 5.6]]
    objects:                     # the same entries as the semantic map of lim2n.llm
      - {name: sofa, center: [1.4, 6.9], size: [2.0, 0.9], yaw: 0.0, aliases: [couch]}
      - {name: counter, polygon: [[6.5, 7.3], [8.1, 7.3], [8.1, 8.0], [6.5, 8.0]]}
      - {name: carpet, center: [2.5, 4.0], size: [2.0, 1.4], laser_visible: false}
    people:                      # optional, used by the language layer
      - {name: Robin, id: 5}

Laser-visible objects and walls are what the lidar sees and the robot collides with;
objects with ``laser_visible: false`` (carpets, puddles) are on the map but invisible to
the laser and are not obstacles to the physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import shapely
from numba import njit
from shapely.geometry import Polygon

from lim2n.config import ConfigError, load_yaml
from lim2n.envs.geometry import (
    point_segment_distance,
    point_segments_distance,
    polygon_segments,
    polyline_segments,
    rectangle,
    segment_segments_distance,
)
from lim2n.envs.types import FloatArray

MAPS_DIR = Path(__file__).parent / "maps"


class MapError(ConfigError):
    """A map file is malformed; the message names the file, the entry and the field."""


@dataclass(frozen=True)
class MapObject:
    """One named thing on the map: a footprint polygon and how the laser sees it."""

    name: str
    polygon: FloatArray
    """Footprint corners (k, 2) in m, counter-clockwise."""
    laser_visible: bool = True
    aliases: tuple[str, ...] = ()
    center: tuple[float, float] | None = None
    size: tuple[float, float] | None = None
    yaw: float = 0.0

    @property
    def shape(self) -> Polygon:
        """The footprint as a shapely polygon."""
        return Polygon(self.polygon)


@dataclass(frozen=True)
class Person:
    """A person the language layer may name ("follow Robin" means the pedestrian with this id)."""

    name: str
    id: int


@dataclass(frozen=True)
class StaticMap:
    """The fixed part of a world: an enclosed rectangle with walls and objects."""

    name: str
    width: float
    height: float
    walls: tuple[FloatArray, ...] = ()
    objects: tuple[MapObject, ...] = ()
    people: tuple[Person, ...] = ()
    source: str = "<dict>"

    @classmethod
    def load(cls, name_or_path: str | Path) -> StaticMap:
        """Load a built-in map by name (see :func:`builtin_maps`) or a YAML file by path."""
        p = Path(name_or_path)
        if p.suffix not in (".yaml", ".yml") and (MAPS_DIR / f"{name_or_path}.yaml").is_file():
            p = MAPS_DIR / f"{name_or_path}.yaml"
        if not p.is_file():
            raise MapError(
                f"map {str(name_or_path)!r}: no such file and no built-in map of that name "
                f"(built-in: {', '.join(builtin_maps())})"
            )
        try:
            data = load_yaml(p)
        except ConfigError as exc:
            raise MapError(str(exc)) from exc
        return cls.from_dict(data, source=str(p))

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> StaticMap:
        """Build and validate a map from plain data; errors name ``source``, entry and field."""
        if not isinstance(data, dict):
            raise MapError(f"{source}: a map file must be a mapping with 'size' and 'objects'")
        known = {"name", "size", "walls", "objects", "people", "resolution"}
        for key in data:
            if key not in known:
                raise MapError(
                    f"{source}: unknown top-level key {key!r}; expected one of "
                    f"{', '.join(sorted(known))}"
                )
        if "size" not in data:
            raise MapError(f"{source}: missing 'size: [width, height]' (metres)")
        width, height = _pair(data["size"], f"{source}: size")
        if width <= 0 or height <= 0:
            raise MapError(f"{source}: size must be positive, got {[width, height]}")
        walls = []
        for i, wall in enumerate(data.get("walls") or []):
            pts = _points(wall, f"{source}: walls[{i}]", min_points=2)
            _check_inside(pts, width, height, f"{source}: walls[{i}]")
            walls.append(pts)
        objects = []
        names: set[str] = set()
        for i, entry in enumerate(data.get("objects") or []):
            obj = _map_object(entry, f"{source}: objects[{i}]")
            if obj.name in names:
                raise MapError(f"{source}: objects[{i}]: name {obj.name!r} is used twice")
            names.add(obj.name)
            _check_inside(obj.polygon, width, height, f"{source}: objects[{i}] ({obj.name})")
            objects.append(obj)
        people = []
        for i, entry in enumerate(data.get("people") or []):
            where = f"{source}: people[{i}]"
            if not isinstance(entry, dict) or set(entry) - {"name", "id"} or "id" not in entry:
                raise MapError(f"{where}: expected {{name: str, id: int}}, got {entry!r}")
            if not isinstance(entry["id"], int) or isinstance(entry["id"], bool):
                raise MapError(f"{where}.id: expected an integer, got {entry['id']!r}")
            people.append(Person(name=str(entry.get("name", "")), id=entry["id"]))
        return cls(
            name=str(data.get("name") or Path(source).stem),
            width=width,
            height=height,
            walls=tuple(walls),
            objects=tuple(objects),
            people=tuple(people),
            source=source,
        )

    def boundary_segments(self) -> FloatArray:
        """The four walls enclosing the map rectangle, as segments (4, 4)."""
        return polygon_segments(
            rectangle((self.width / 2, self.height / 2), (self.width, self.height))
        )

    def segments(self) -> FloatArray:
        """All laser-visible geometry (boundary, walls, visible objects) as segments (m, 4)."""
        parts = [self.boundary_segments()]
        parts += [polyline_segments(w) for w in self.walls]
        parts += [polygon_segments(o.polygon) for o in self.objects if o.laser_visible]
        return np.ascontiguousarray(np.concatenate(parts, axis=0))

    def obstacle_polygons(self) -> list[FloatArray]:
        """Footprints of laser-visible objects (k, 2), e.g. for a planner or for ORCA."""
        return [o.polygon for o in self.objects if o.laser_visible]

    def object(self, name: str) -> MapObject:
        """The object called ``name`` (or with that alias)."""
        for o in self.objects:
            if name == o.name or name in o.aliases:
                return o
        raise KeyError(f"no object {name!r} on map {self.name!r}")


def builtin_maps() -> list[str]:
    """Names of the maps that ship with lim2n."""
    return sorted(p.stem for p in MAPS_DIR.glob("*.yaml"))


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise MapError(f"{where}: expected a finite number, got {v!r}")
    return float(v)


def _pair(v: Any, where: str) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise MapError(f"{where}: expected [x, y], got {v!r}")
    return _number(v[0], where), _number(v[1], where)


def _points(v: Any, where: str, min_points: int) -> FloatArray:
    if not isinstance(v, list | tuple) or len(v) < min_points:
        raise MapError(
            f"{where}: expected a list of at least {min_points} [x, y] points, got {v!r}"
        )
    return np.array([_pair(p, f"{where}[{i}]") for i, p in enumerate(v)], dtype=np.float64)


def _check_inside(pts: FloatArray, width: float, height: float, where: str) -> None:
    tol = 1e-6
    bad = (
        (pts[:, 0] < -tol)
        | (pts[:, 0] > width + tol)
        | (pts[:, 1] < -tol)
        | (pts[:, 1] > height + tol)
    )
    if bad.any():
        x, y = pts[np.argmax(bad)]
        raise MapError(
            f"{where}: point ({x:g}, {y:g}) lies outside the map (0..{width:g} x 0..{height:g} m)"
        )


def _map_object(entry: Any, where: str) -> MapObject:
    known = {"name", "center", "size", "yaw", "polygon", "aliases", "laser_visible"}
    if not isinstance(entry, dict):
        raise MapError(f"{where}: expected a mapping with name and center/size or polygon")
    for key in entry:
        if key not in known:
            raise MapError(
                f"{where}: unknown field {key!r}; expected one of {', '.join(sorted(known))}"
            )
    name = entry.get("name")
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"{where}: 'name' must be a non-empty string, got {name!r}")
    where = f"{where} ({name})"
    aliases = entry.get("aliases") or []
    if not isinstance(aliases, list) or not all(isinstance(a, str) for a in aliases):
        raise MapError(f"{where}.aliases: expected a list of strings, got {aliases!r}")
    visible = entry.get("laser_visible", True)
    if not isinstance(visible, bool):
        raise MapError(f"{where}.laser_visible: expected true or false, got {visible!r}")
    yaw = _number(entry.get("yaw", 0.0), f"{where}.yaw")
    center = size = None
    if "polygon" in entry:
        if "center" in entry or "size" in entry:
            raise MapError(f"{where}: give either 'polygon' or 'center' and 'size', not both")
        pts = _points(entry["polygon"], f"{where}.polygon", min_points=3)
    else:
        if "center" not in entry or "size" not in entry:
            raise MapError(
                f"{where}: needs 'center: [x, y]' and 'size: [length, width]', or 'polygon'"
            )
        center = _pair(entry["center"], f"{where}.center")
        size = _pair(entry["size"], f"{where}.size")
        if size[0] <= 0 or size[1] <= 0:
            raise MapError(f"{where}.size: length and width must be positive, got {list(size)}")
        pts = rectangle(center, size, yaw)
    poly = Polygon(pts)
    if not poly.is_valid or poly.area <= 0:
        raise MapError(f"{where}.polygon: not a simple polygon ({shapely.is_valid_reason(poly)})")
    pts = np.asarray(
        shapely.geometry.polygon.orient(poly, 1.0).exterior.coords[:-1], dtype=np.float64
    )
    return MapObject(
        name=name,
        polygon=pts,
        laser_visible=visible,
        aliases=tuple(aliases),
        center=center,
        size=size,
        yaw=yaw,
    )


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

    def __post_init__(self) -> None:
        if self.resolution <= 0:
            raise ValueError(f"resolution must be > 0 m, got {self.resolution}")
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
            raise RuntimeError(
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
