"""Static maps from YAML: walls and objects in metres, with errors that name the field.

No numba and no OpenCV here, so the language and sketch layers load a map quickly.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from lim2n.config import ConfigError, check_keys, load_yaml
from lim2n.envs.types import FloatArray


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
        check_keys(data, known, source, MapError, "top-level key")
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
    check_keys(entry, known, where, MapError, "field")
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
