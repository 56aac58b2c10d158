"""Static maps from YAML: walls, objects, regions and occupancy grids, errors naming the field.

No numba and no OpenCV here, so the language and sketch layers load a map quickly.

A map file (format v2; metres, map frame) looks like::

    name: apartment
    size: [10.0, 8.0]            # optional: width along x, height along y from (0, 0)
    walls:                       # open polylines (thin partitions)
      - [[6.0, 8.0], [6.0, 5.6]]
    occupancy: flat.yaml         # optional: a Nav2 map_server map as the static geometry
    objects:                     # the same entries as the semantic map of lim2n.llm
      - {name: sofa, center: [1.4, 6.9], size: [2.0, 0.9], yaw: 0.0, aliases: [couch]}
      - {name: counter, polygon: [[6.5, 7.3], [8.1, 7.3], [8.1, 8.0], [6.5, 8.0]]}
      - {name: carpet, center: [2.5, 4.0], size: [2.0, 1.4], laser_visible: false}
    regions:                     # optional: named areas, not obstacles, unseen by the laser
      - {name: kitchen, polygon: [[6, 5.6], [10, 5.6], [10, 8], [6, 8]], aliases: [cooking area]}
    people:                      # optional, used by the language layer
      - {name: Robin, id: 5}

The map is the rectangle ``origin`` .. ``origin + (width, height)``, enclosed by walls:
``size`` gives it from (0, 0); without it, it is the occupancy grid's extent, else the bounds
of the walls, regions and objects (objects alone get 1 m of room around them). A Nav2
``map_server`` YAML (``image``, ``resolution``, ``origin``, ...) loads as a map by itself.

Laser-visible objects, walls and the grid's occupied and unknown cells are what the lidar
sees and the robot collides with; objects with ``laser_visible: false`` (carpets, puddles)
and regions are on the map but invisible to the laser and are not obstacles to the physics.
On an occupancy map a laser-visible object is already in the grid, so it only names a place.

Every file is read through :func:`lim2n.config.load_yaml` (a byte cap, UTF-8, alias and depth
limits), and every error is a :class:`MapError` naming the file, the entry and the field:
names are strings, objects and regions have distinct names and people distinct names and ids
(in 0..:data:`MAX_ID`), coordinates are finite and within :data:`MAX_COORDINATE` m, a wall has
no zero-length piece, and the map is at most :data:`MAX_MAP_SIDE` m a side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from lim2n.config import ConfigError, brief, check_keys
from lim2n.envs.occupancy import (
    MAX_COORDINATE,
    MAX_MAP_SIDE,
    GridError,
    OccupancyGrid,
    is_file,
    is_nav2_map,
    path_words,
    read_yaml,
)
from lim2n.envs.types import FloatArray

MAX_ID = 2**31 - 1
"""The largest id of a person on a map or a pedestrian in an episode (ids are 0..MAX_ID)."""


def polygon_segments(points: FloatArray) -> FloatArray:
    """Edges of a closed polygon (k, 2) as segments (k, 4)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.concatenate([p, np.roll(p, -1, axis=0)], axis=1)


def polyline_segments(points: FloatArray) -> FloatArray:
    """Pieces of an open polyline (k, 2) as segments (k - 1, 4)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.concatenate([p[:-1], p[1:]], axis=1)


def rectangle(
    center: tuple[float, float], size: tuple[float, float], yaw: float = 0.0
) -> FloatArray:
    """Corners (4, 2), counter-clockwise, of a ``size = (length, width)`` box turned by ``yaw``."""
    hl, hw = size[0] / 2, size[1] / 2
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]], dtype=np.float64)
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(local @ rot.T + np.asarray(center, dtype=np.float64), dtype=np.float64)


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
class Region:
    """A named area (a room, a zone): a place to go to or be in, not an obstacle, unseen by the
    laser and no hazard."""

    name: str
    polygon: FloatArray
    """Corners (k, 2) in m, counter-clockwise."""
    aliases: tuple[str, ...] = ()

    @property
    def shape(self) -> Polygon:
        """The area as a shapely polygon."""
        return Polygon(self.polygon)


@dataclass(frozen=True)
class Person:
    """A person the language layer may name ("follow Robin" means the pedestrian with this id)."""

    name: str
    id: int


@dataclass(frozen=True)
class StaticMap:
    """The fixed part of a world: an enclosed rectangle with walls, objects, regions and,
    on a robot's own map, an occupancy grid."""

    name: str
    width: float
    height: float
    walls: tuple[FloatArray, ...] = ()
    objects: tuple[MapObject, ...] = ()
    people: tuple[Person, ...] = ()
    source: str = "<dict>"
    origin: tuple[float, float] = (0.0, 0.0)
    """Map-frame coordinates of the rectangle's lower-left corner, in m."""
    regions: tuple[Region, ...] = ()
    grid: OccupancyGrid | None = None
    """The static geometry of a Nav2 map (None on a map of walls and objects)."""

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` in m."""
        x0, y0 = self.origin
        return x0, y0, x0 + self.width, y0 + self.height

    def contains(self, x: float, y: float) -> bool:
        """Whether map point (x, y) lies inside the map's rectangle."""
        x0, y0, x1, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1

    def extent(self) -> str:
        """The map's rectangle for messages: ``0..10 x 0..8 m``."""
        x0, y0, x1, y1 = self.bounds
        return f"{x0:g}..{x1:g} x {y0:g}..{y1:g} m"

    def obstacle_at(self, x: float, y: float) -> str | None:
        """What static obstacle map point (x, y) lies inside, in words (``"object 'box'"``,
        ``"an occupied cell"``, ``"unknown space"``), or None where there is none (walls are
        lines: nothing lies inside one)."""
        if self.grid is not None:
            cell = self.grid.cell_of(x, y)
            if cell is not None:
                value = int(self.grid.cells[cell])
                if value >= 100:
                    return "an occupied cell of the occupancy grid"
                if value < 0:
                    return "unknown space of the occupancy grid"
            return None
        here = shapely.Point(x, y)
        for o in self.objects:
            if o.laser_visible and o.shape.covers(here):
                return f"object {o.name!r}"
        return None

    @classmethod
    def load(cls, name_or_path: str | Path) -> StaticMap:
        """Load a built-in map by name (see :func:`builtin_maps`), a map YAML file or a Nav2
        ``map_server`` YAML file by path."""
        p = Path(name_or_path)
        if p.suffix not in (".yaml", ".yml") and is_file(MAPS_DIR / f"{name_or_path}.yaml"):
            p = MAPS_DIR / f"{name_or_path}.yaml"
        if not is_file(p):
            raise MapError(
                f"map {path_words(name_or_path)}: no such file and no built-in map of that "
                f"name (built-in: {', '.join(builtin_maps())})"
            )
        return cls.from_dict(read_yaml(p, MapError), source=str(p))

    @classmethod
    def from_grid(cls, grid: OccupancyGrid, name: str = "", **named: Any) -> StaticMap:
        """A map whose static geometry is ``grid``; ``named`` (``objects``, ``regions``,
        ``people`` as plain data) names things on it."""
        data = {"name": name or Path(grid.source).stem, **named}
        return cls.from_dict(data, source=grid.source, grid=grid)

    @classmethod
    def from_dict(
        cls, data: Any, source: str = "<dict>", grid: OccupancyGrid | None = None
    ) -> StaticMap:
        """Build and validate a map from plain data; errors name ``source``, entry and field.
        A Nav2 map YAML's fields load its grid (relative to ``source``'s folder)."""
        folder = Path(source).parent
        try:
            if is_nav2_map(data):
                grid = OccupancyGrid.from_nav2(data, folder, source)
                data = {"name": Path(source).stem}
            elif isinstance(data, dict) and data.get("occupancy") is not None:
                ref = data["occupancy"]
                if not isinstance(ref, str):
                    raise MapError(
                        f"{source}: occupancy: expected a Nav2 map YAML path, got {brief(ref)}"
                    )
                path = Path(ref) if Path(ref).is_absolute() else folder / ref
                if not is_file(path):
                    raise MapError(f"{source}: occupancy: {path_words(path)}: no such file")
                grid = OccupancyGrid.load(path)
        except GridError as exc:
            raise MapError(str(exc)) from exc
        if not isinstance(data, dict):
            raise MapError(f"{source}: a map file must be a mapping with 'size' and 'objects'")
        known = {"name", "size", "walls", "objects", "regions", "people", "occupancy", "resolution"}
        check_keys(data, known, source, MapError, "top-level key")
        name = data.get("name")
        if name is not None and not isinstance(name, str):
            raise MapError(f"{source}: name: expected a string, got {brief(name)}")
        if "resolution" in data:
            # Read by earlier map files, unused now: still checked, so no junk hides in it.
            res = _number(data["resolution"], f"{source}: resolution")
            if res <= 0:
                raise MapError(f"{source}: resolution must be > 0 m, got {res:g}")
        walls = [
            _wall(wall, f"{source}: walls[{i}]")
            for i, wall in enumerate(_entries(data, "walls", source))
        ]
        objects = [
            _map_object(entry, f"{source}: objects[{i}]")
            for i, entry in enumerate(_entries(data, "objects", source))
        ]
        regions = [
            _region(entry, f"{source}: regions[{i}]")
            for i, entry in enumerate(_entries(data, "regions", source))
        ]
        seen: dict[str, str] = {}
        named: list[tuple[str, Sequence[MapObject | Region]]] = [
            ("objects", objects),
            ("regions", regions),
        ]
        for kind, things in named:
            for i, thing in enumerate(things):
                where = f"{source}: {kind}[{i}]"
                if thing.name in seen:
                    raise MapError(
                        f"{where}: name {thing.name!r} is used twice ({seen[thing.name]})"
                    )
                seen[thing.name] = where
        origin, width, height = _extent(data, source, grid, walls, objects, regions)
        for i, pts in enumerate(walls):
            _check_inside(pts, origin, width, height, f"{source}: walls[{i}]")
        for kind, things in named:
            for i, thing in enumerate(things):
                _check_inside(
                    thing.polygon, origin, width, height, f"{source}: {kind}[{i}] ({thing.name})"
                )
        people = _people(_entries(data, "people", source), source)
        return cls(
            name=str(name or Path(source).stem),
            width=width,
            height=height,
            walls=tuple(walls),
            objects=tuple(objects),
            people=tuple(people),
            source=source,
            origin=origin,
            regions=tuple(regions),
            grid=grid,
        )

    def boundary_segments(self) -> FloatArray:
        """The four walls enclosing the map rectangle, as segments (4, 4)."""
        x0, y0 = self.origin
        return polygon_segments(
            rectangle((x0 + self.width / 2, y0 + self.height / 2), (self.width, self.height))
        )

    def segments(self) -> FloatArray:
        """All laser-visible geometry (boundary, walls, visible objects, the grid's blocked
        cells) as segments (m, 4)."""
        parts = [self.boundary_segments()]
        parts += [polyline_segments(w) for w in self.walls]
        parts += [polygon_segments(p) for p in self.obstacle_polygons()]
        if self.grid is not None:
            parts.append(self.grid.segments())
        return np.ascontiguousarray(np.concatenate(parts, axis=0))

    def obstacle_polygons(self) -> list[FloatArray]:
        """Footprints of laser-visible objects (k, 2), e.g. for a planner or for ORCA; none on
        an occupancy map, whose grid already holds them."""
        if self.grid is not None:
            return []
        return [o.polygon for o in self.objects if o.laser_visible]

    def region(self, name: str) -> Region:
        """The region called ``name`` (or with that alias)."""
        for r in self.regions:
            if name == r.name or name in r.aliases:
                return r
        raise KeyError(f"no region {name!r} on map {self.name!r}")

    def object(self, name: str) -> MapObject:
        """The object called ``name`` (or with that alias)."""
        for o in self.objects:
            if name == o.name or name in o.aliases:
                return o
        raise KeyError(f"no object {name!r} on map {self.name!r}")


def builtin_maps() -> list[str]:
    """Names of the maps that ship with lim2n."""
    return sorted(p.stem for p in MAPS_DIR.glob("*.yaml"))


def _number(v: Any, where: str, limit: float = MAX_COORDINATE) -> float:
    """A finite number within ``limit`` in magnitude (YAML's ints and floats, not bools)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MapError(f"{where}: expected a finite number, got {brief(v)}")
    try:
        x = float(v)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x) or abs(x) > limit:
        raise MapError(f"{where}: expected a finite number within {limit:g} of 0, got {brief(v)}")
    return x


def _pair(v: Any, where: str) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise MapError(f"{where}: expected [x, y], got {brief(v)}")
    return _number(v[0], where), _number(v[1], where)


def _points(v: Any, where: str, min_points: int) -> FloatArray:
    if not isinstance(v, list | tuple) or len(v) < min_points:
        raise MapError(
            f"{where}: expected a list of at least {min_points} [x, y] points, got {brief(v)}"
        )
    return np.array([_pair(p, f"{where}[{i}]") for i, p in enumerate(v)], dtype=np.float64)


def _wall(v: Any, where: str) -> FloatArray:
    """An open polyline of at least 2 points with no zero-length piece."""
    pts = _points(v, where, min_points=2)
    same = np.flatnonzero(np.all(pts[1:] == pts[:-1], axis=1))
    if same.size:
        i = int(same[0]) + 1
        x, y = pts[i]
        raise MapError(
            f"{where}[{i}]: point ({x:g}, {y:g}) repeats the point before it: a wall piece "
            "needs two different ends"
        )
    return pts


def _people(entries: list[Any], source: str) -> list[Person]:
    """The map's people: ``{name, id}`` each, distinct ids and names."""
    people: list[Person] = []
    ids: dict[int, str] = {}
    names: dict[str, str] = {}
    for i, entry in enumerate(entries):
        where = f"{source}: people[{i}]"
        if not isinstance(entry, dict) or set(entry) - {"name", "id"} or "id" not in entry:
            raise MapError(f"{where}: expected {{name: str, id: int}}, got {brief(entry)}")
        pid, name = entry["id"], entry.get("name", "")
        if not isinstance(pid, int) or isinstance(pid, bool) or not 0 <= pid <= MAX_ID:
            raise MapError(f"{where}.id: expected an integer in 0..{MAX_ID}, got {brief(pid)}")
        if not isinstance(name, str):
            raise MapError(f"{where}.name: expected a string, got {brief(name)}")
        if pid in ids:
            raise MapError(f"{where}: id {pid} is used twice ({ids[pid]})")
        if name and name in names:
            raise MapError(f"{where}: name {name!r} is used twice ({names[name]})")
        ids[pid] = where
        if name:
            names[name] = where
        people.append(Person(name=name, id=pid))
    return people


def _check_inside(
    pts: FloatArray, origin: tuple[float, float], width: float, height: float, where: str
) -> None:
    tol = 1e-6
    x0, y0 = origin
    bad = (
        (pts[:, 0] < x0 - tol)
        | (pts[:, 0] > x0 + width + tol)
        | (pts[:, 1] < y0 - tol)
        | (pts[:, 1] > y0 + height + tol)
    )
    if bad.any():
        x, y = pts[np.argmax(bad)]
        raise MapError(
            f"{where}: point ({x:g}, {y:g}) lies outside the map "
            f"({x0:g}..{x0 + width:g} x {y0:g}..{y0 + height:g} m)"
        )


OBJECTS_ONLY_MARGIN = 1.0
"""Room in m around the objects of a map that has nothing else to bound it."""


def _extent(
    data: dict[str, Any],
    source: str,
    grid: OccupancyGrid | None,
    walls: list[FloatArray],
    objects: list[MapObject],
    regions: list[Region],
) -> tuple[tuple[float, float], float, float]:
    """``(origin, width, height)`` of the map's rectangle, at most :data:`MAX_MAP_SIDE` m a
    side."""
    origin, width, height = _rectangle(data, source, grid, walls, objects, regions)
    if width > MAX_MAP_SIDE or height > MAX_MAP_SIDE:
        raise MapError(
            f"{source}: the map is {width:g} x {height:g} m; a map may be at most "
            f"{MAX_MAP_SIDE:g} m a side"
        )
    return origin, width, height


def _rectangle(
    data: dict[str, Any],
    source: str,
    grid: OccupancyGrid | None,
    walls: list[FloatArray],
    objects: list[MapObject],
    regions: list[Region],
) -> tuple[tuple[float, float], float, float]:
    if "size" in data:
        if grid is not None:
            raise MapError(f"{source}: size: an occupancy map's size is its grid's; drop 'size'")
        width, height = _pair(data["size"], f"{source}: size")
        if width <= 0 or height <= 0:
            raise MapError(f"{source}: size must be positive, got {[width, height]}")
        return (0.0, 0.0), width, height
    if grid is not None:
        return grid.origin, grid.width, grid.height
    outline = [*walls, *(r.polygon for r in regions)]
    margin = 0.0 if outline else OBJECTS_ONLY_MARGIN
    pts = [*outline, *(o.polygon for o in objects)]
    if not pts:
        raise MapError(
            f"{source}: missing 'size: [width, height]' (metres), and no walls, regions, "
            "objects or occupancy grid to take the bounds from"
        )
    every = np.concatenate(pts, axis=0)
    lo = every.min(axis=0) - margin
    hi = every.max(axis=0) + margin
    width, height = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    if width <= 0 or height <= 0:
        raise MapError(f"{source}: the walls, regions and objects span no area to move in")
    return (float(lo[0]), float(lo[1])), width, height


def _entries(data: dict[str, Any], key: str, source: str) -> list[Any]:
    value = data.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise MapError(f"{source}: {key}: expected a list, got {type(value).__name__}")
    return value


def _area(entry: dict[str, Any], where: str) -> tuple[FloatArray, Any, Any, float]:
    """Corners (counter-clockwise), center, size and yaw of an entry's ``polygon`` or
    ``center`` + ``size`` (+ ``yaw``)."""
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
    return pts, center, size, yaw


def _named(entry: Any, where: str, known: set[str]) -> tuple[str, str, tuple[str, ...]]:
    """The checked ``name`` and ``aliases`` of a map entry, and ``where`` with the name."""
    if not isinstance(entry, dict):
        raise MapError(f"{where}: expected a mapping with name and center/size or polygon")
    check_keys(entry, known, where, MapError, "field")
    name = entry.get("name")
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"{where}: 'name' must be a non-empty string, got {brief(name)}")
    where = f"{where} ({name})"
    aliases = entry.get("aliases")
    if aliases is None:
        aliases = []
    if not isinstance(aliases, list) or not all(isinstance(a, str) for a in aliases):
        raise MapError(f"{where}.aliases: expected a list of strings, got {brief(aliases)}")
    return name, where, tuple(aliases)


def _region(entry: Any, where: str) -> Region:
    name, where, aliases = _named(
        entry, where, {"name", "center", "size", "yaw", "polygon", "aliases"}
    )
    pts, *_ = _area(entry, where)
    return Region(name=name, polygon=pts, aliases=aliases)


def _map_object(entry: Any, where: str) -> MapObject:
    known = {"name", "center", "size", "yaw", "polygon", "aliases", "laser_visible"}
    name, where, aliases = _named(entry, where, known)
    visible = entry.get("laser_visible", True)
    if not isinstance(visible, bool):
        raise MapError(f"{where}.laser_visible: expected true or false, got {brief(visible)}")
    pts, center, size, yaw = _area(entry, where)
    return MapObject(
        name=name,
        polygon=pts,
        laser_visible=visible,
        aliases=tuple(aliases),
        center=center,
        size=size,
        yaw=yaw,
    )
