"""The function library: map place names to shapely geometry, goals and via points.

The paper's LLM backbone does not compute coordinates itself; it names objects and
distances, and functions like ``expand_location(position, r)`` turn them into geometry.
Here the interpreter (:mod:`lim2n.llm.interpreter`) calls these functions with the names
of a validated plan, so no model output is ever executed.

A place is a map object or a region (a room, a zone). The goal at an object is a free spot
in front of it (:meth:`FunctionLibrary.approach_point`); the goal in a region is the free
spot inside it with the most room (:meth:`FunctionLibrary.region_point`). Both must be
reachable from the map's main free area.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from lim2n.errors import InputError
from lim2n.llm.semantic_map import SemanticMap

if TYPE_CHECKING:
    from lim2n.envs.constraints import PotentialObstacle, SafetyZone, ViaPoint
    from lim2n.envs.static_map import MapObject, Region
    from lim2n.envs.world import World

ROBOT_RADIUS = 0.2
"""Radius in m of the robot the goal and via points are chosen for (the env's default)."""
EXTRA_CLEARANCE = 0.15
"""Free space in m beyond the robot radius around a chosen point (the env's spawn clearance)."""
STANDOFF = 0.55
"""Distance in m from an object's side to the point in front of it: the robot's body then
stops a hand's width (0.35 m) short of the object."""
MAX_REACH = 1.0
"""Farthest a point "at" an object may lie from its footprint, in m."""
NEARBY = MAX_REACH + 1.5
"""Geometry farther than this (m) from an object cannot change where its approach point goes
(the room there is capped well below it)."""


MAX_DISTANCE = 5.0
"""Largest margin or radius in m a library call takes (the env's limit on constraints)."""
MIN_DISTANCE = 1e-6
"""Smaller margins in m are read as 0."""


def _distance(value: float, call: str, arg: str) -> float:
    """``value`` as the distance ``arg`` in m of ``call``, or a FunctionError saying what
    it must be."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise FunctionError(f"{call}: {arg} must be a number of metres, got {type(value).__name__}")
    if not (math.isfinite(value) and 0 <= value <= MAX_DISTANCE):
        raise FunctionError(
            f"{call}: {arg} must be >= 0 m and <= {MAX_DISTANCE:g} m, got {value!r}"
        )
    # Below a micrometre a margin is none: buffering by 1e-185 m gives no stable shape.
    return float(value) if value >= MIN_DISTANCE else 0.0


class FunctionError(InputError):
    """A function-library call cannot be carried out (no such object, no free spot, a
    radius that is no distance)."""


@dataclass
class FunctionLibrary:
    """Geometry for the names of one semantic map; points are cached per place."""

    smap: SemanticMap
    robot_radius: float = ROBOT_RADIUS
    clearance: float = EXTRA_CLEARANCE
    standoff: float = STANDOFF
    _world: World | None = field(default=None, repr=False)
    _free: tuple[np.ndarray, tuple[float, float]] | None = field(default=None, repr=False)
    _points: dict[str, tuple[float, float]] = field(default_factory=dict, repr=False)
    _reach: np.ndarray | None = field(default=None, repr=False)

    # -- geometry of places --------------------------------------------------------------
    def footprint(self, name: str) -> Polygon:
        """The object's footprint (rotated by its yaw), or the region's area, as a shapely
        polygon."""
        return self._place(name).shape

    def expand_location(self, name: str, r: float) -> Polygon:
        """The paper's ``expand_location(position, r)``: the footprint buffered by ``r`` m."""
        r = _distance(r, f"expand_location({name!r}, r)", "r")
        poly = self.footprint(name)
        return poly if r == 0 else poly.buffer(r, quad_segs=4)

    def potential_obstacle(self, name: str, margin: float = 0.0) -> PotentialObstacle:
        """Something the laser cannot see as a potential obstacle: a carpet's footprint, or
        a region's area ("keep out of the bedroom")."""
        from lim2n.envs.constraints import PotentialObstacle

        margin = _distance(margin, f"potential_obstacle({name!r}, margin)", "margin")
        return PotentialObstacle(
            name=self._canonical(name), polygon=self.footprint(name), margin=margin
        )

    def safety_zone(self, name: str, r: float) -> SafetyZone:
        """The safety zone ``expand_location(name, r)``, as the footprint and the margin ``r``.

        The plan JSON carries the footprint and the margin, and the env grows the footprint
        again from them; the zone is built by :meth:`expand_location` (which also rejects a
        bad ``r``) and must be the one the env will grow, or the plan would mean another zone.
        """
        from lim2n.envs.constraints import SafetyZone

        r = _distance(r, f"safety_zone({name!r}, r)", "r")
        region = self.expand_location(name, r)
        zone = SafetyZone(name=self._canonical(name), footprint=self.footprint(name), margin=r)
        if not zone.region.equals(region):
            raise AssertionError(
                f"safety zone {zone.name!r}: the env's region is not expand_location's"
            )
        return zone

    def via_point(
        self, name: str, radius: float = 0.5, keep_out: Sequence[shapely.Geometry] = ()
    ) -> ViaPoint:
        """A via point at the place (see :meth:`goal_point`)."""
        from lim2n.envs.constraints import ViaPoint

        xy = self.goal_point(name, keep_out)
        return ViaPoint(xy=xy, name=self._canonical(name), radius=radius)

    def goal_point(
        self, name: str, keep_out: Sequence[shapely.Geometry] = ()
    ) -> tuple[float, float]:
        """Where the robot goes for the place ``name``: in front of an object
        (:meth:`approach_point`), inside a region (:meth:`region_point`, away from
        ``keep_out``)."""
        if self.smap.is_region(name):
            return self.region_point(name, keep_out)
        return self.approach_point(name)

    def approach_point(self, name: str) -> tuple[float, float]:
        """A point in front of the object on its free side, where the robot can stop.

        Each side of the footprint is tried at :attr:`standoff` m out (farther, up to
        :data:`MAX_REACH`, where nothing fits), sliding along the side to where there is the
        most room; the point must be free for the robot radius plus the extra clearance and
        in the map's main free region (so it is reachable). Of the sides, the one with the
        most room wins, ties going to the side that faces the middle of the free space.
        """
        key = self._object(name).name
        if key not in self._points:
            self._points[key] = self._approach(key)
        return self._points[key]

    def region_point(
        self, name: str, keep_out: Sequence[shapely.Geometry] = ()
    ) -> tuple[float, float]:
        """The free point inside the region with the most room, where the robot can stop.

        Candidates are the raster cells whose centres lie in the region, are free for the
        robot radius plus the extra clearance (walls, laser-visible objects and the
        occupancy grid's blocked cells) and lie in the map's main free region (so they are
        reachable), with the robot's body clear of ``keep_out`` (the areas of the plan's
        constraints). The room at a cell is its clearance, but at most its depth inside the
        region, so the point lies well inside a room, not in its doorway; ties go to the
        larger clearance, then to the point nearest the region's centroid, then to the
        raster order: the same map gives the same point.
        """
        region = self._region(name)
        if keep_out:
            return self._region_point(region, keep_out)
        if region.name not in self._points:
            self._points[region.name] = self._region_point(region, ())
        return self._points[region.name]

    def reachable(self, xy: Sequence[float]) -> bool:
        """Whether the robot can stand at ``xy`` and get there from the map's main free area
        (:meth:`_reachable`); False off the map, inside an obstacle or in a walled-off
        pocket, and for a point that is no pair of finite numbers."""
        if len(xy) != 2 or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in xy
        ):
            return False
        world = self.world()
        if self._reach is None:
            self._reach = self._reachable()
        col, row = np.floor(world.to_pixel(np.array([float(xy[0]), float(xy[1])]))).astype(int)
        rows, cols = self._reach.shape
        return bool(0 <= row < rows and 0 <= col < cols and self._reach[row, col])

    # -- internals ---------------------------------------------------------------------
    def _place(self, name: str) -> MapObject | Region:
        try:
            return self.smap.place(name)
        except KeyError as exc:
            raise FunctionError(self._no_such(name)) from exc

    def _object(self, name: str) -> MapObject:
        try:
            return self.smap.object(name)
        except KeyError as exc:
            raise FunctionError(self._no_such(name)) from exc

    def _region(self, name: str) -> Region:
        try:
            return self.smap.region(name)
        except KeyError as exc:
            regions = ", ".join(self.smap.region_names) or "none"
            raise FunctionError(
                f"no region {name!r} on map {self.smap.name!r} (regions: {regions})"
            ) from exc

    def _no_such(self, name: str) -> str:
        if not self.smap.region_names:
            return (
                f"no object {name!r} on map {self.smap.name!r} "
                f"(objects: {', '.join(self.smap.object_names)})"
            )
        return (
            f"no object or region {name!r} on map {self.smap.name!r} "
            f"(places: {', '.join(self.smap.place_names)})"
        )

    def _canonical(self, name: str) -> str:
        return self._place(name).name

    def world(self) -> World:
        """The map's raster world (built on first use; costs a few ms)."""
        if self._world is None:
            from lim2n.envs.world import World, WorldConfig

            self._world = World(WorldConfig(), static_map=self.smap.static_map)
        return self._world

    def _free_region(self) -> tuple[np.ndarray, tuple[float, float]]:
        """Mask of where a robot with clearance may stop and can get to (:meth:`_reachable`),
        and its centroid."""
        if self._free is None:
            world = self.world()
            need = self.robot_radius + self.clearance + world.config.resolution
            if self._reach is None:
                self._reach = self._reachable()
            region = self._reach & (world.clearance >= need)
            rows, cols = np.nonzero(region)
            if rows.size == 0:  # nowhere to stop: every point is refused, the centre is moot
                rows, cols = np.array([world.shape[0] / 2]), np.array([world.shape[1] / 2])
            centre = world.to_metres(cols.mean(), rows.mean())
            self._free = (region, (float(centre[0]), float(centre[1])))
        return self._free

    def _others(self, name: str) -> shapely.Geometry:
        """Everything laser-visible on the map near the object ``name``, except the object
        itself (on an occupancy map, the grid's blocked cells under it are left out too)."""
        m = self.smap.static_map
        x0, y0, x1, y1 = m.bounds
        parts: list[shapely.Geometry] = [
            shapely.geometry.LinearRing([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        ]
        parts += [shapely.geometry.LineString(w) for w in m.walls]
        parts += [o.shape for o in m.objects if o.laser_visible and o.name != name]
        if m.grid is not None:
            own = self.footprint(name)
            parts.append(
                _segments_near(m.grid.segments(), own.buffer(NEARBY)).difference(
                    own.buffer(1.5 * m.grid.resolution)
                )
            )
        return shapely.union_all(parts)

    def _room(self, xy: np.ndarray, others: shapely.Geometry) -> float:
        """Room in m at ``xy`` (distance to everything but the object being approached);
        -1 where the robot does not fit or cannot get to."""
        world = self.world()
        region, _ = self._free_region()
        col, row = world.to_pixel(xy).astype(int)
        if not (0 <= row < region.shape[0] and 0 <= col < region.shape[1]):
            return -1.0
        if not region[row, col]:
            return -1.0
        return float(others.distance(Point(xy)))

    def _approach(self, name: str) -> tuple[float, float]:
        poly = self.footprint(name)
        pts = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords)
        _, centre = self._free_region()
        others = self._others(name)
        res = self.world().config.resolution
        comfortable = self.robot_radius + self.clearance + 0.3
        best: tuple[float, tuple[float, float]] | None = None
        for a, b in itertools.pairwise(pts):
            edge = b - a
            length = float(np.hypot(*edge))
            if length < 1e-9:
                continue
            along = edge / length
            normal = np.array([along[1], -along[0]])  # outward for a counter-clockwise ring
            mid = (a + b) / 2
            steps = np.arange(0.0, length / 2 + 1e-9, res)
            offsets = np.concatenate([[0.0], np.ravel(np.column_stack([-steps[1:], steps[1:]]))])
            for d in np.arange(self.standoff, MAX_REACH + 1e-9, 0.05):
                side_best: tuple[float, float, np.ndarray] | None = None
                for t in offsets:
                    xy = mid + t * along + d * normal
                    room = self._room(xy, others)
                    if room < 0 or poly.distance(Point(xy)) < d - 1e-6:
                        continue
                    # Slide along the side only for real extra room (a wall right beside
                    # the spot), never past the side's end.
                    score = min(room, comfortable) - 0.2 * abs(t)
                    if side_best is None or score > side_best[0] + 1e-9:
                        side_best = (score, room, xy)
                if side_best is not None:
                    _, room, xy = side_best
                    to_centre = math.hypot(xy[0] - centre[0], xy[1] - centre[1])
                    key = min(room, MAX_REACH) - 0.1 * to_centre - 0.5 * (d - self.standoff)
                    if best is None or key > best[0] + 1e-9:
                        best = (key, (round(float(xy[0]), 2), round(float(xy[1]), 2)))
                    break
        if best is None:
            raise FunctionError(
                f"no free spot within {MAX_REACH:g} m of {name!r} for a robot of radius "
                f"{self.robot_radius:g} m; move the object or pick another"
            )
        return best[1]

    def _reachable(self) -> np.ndarray:
        """Cells the robot's body can get to from the map's main free area: the largest
        connected region where it fits (its radius plus one cell), and those cells only."""
        import cv2

        world = self.world()
        body = self.robot_radius + world.config.resolution
        fits = (world.clearance >= body).astype(np.uint8)
        n, labels = cv2.connectedComponents(fits, connectivity=8)
        if n < 2:  # the body fits nowhere
            return np.zeros(labels.shape, dtype=bool)
        counts = np.bincount(labels.ravel(), minlength=n)
        counts[0] = 0
        return np.asarray(labels == int(np.argmax(counts)))

    def _region_point(
        self, region: Region, keep_out: Sequence[shapely.Geometry]
    ) -> tuple[float, float]:
        world = self.world()
        m = self.smap.static_map
        area = region.shape
        need = self.robot_radius + self.clearance
        xmin, ymin, xmax, ymax = area.bounds
        corners = world.to_pixel(np.array([[xmin, ymax], [xmax, ymin]]))
        rows_n, cols_n = world.shape
        c0, r0 = np.clip(np.floor(corners[0]).astype(int), 0, [cols_n - 1, rows_n - 1])
        c1, r1 = np.clip(np.ceil(corners[1]).astype(int), 0, [cols_n - 1, rows_n - 1])
        rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
        rows, cols = rows.ravel(), cols.ravel()
        xy = world.to_metres(cols, rows)
        x, y = xy[:, 0], xy[:, 1]
        ok = shapely.contains_xy(area, x, y) & self._free_region()[0][rows, cols]
        room = world.clearance[rows, cols].astype(np.float64)
        # On an occupancy map the objects are meant to be in the grid already; counting
        # their footprints again costs nothing there and keeps goals off them everywhere.
        solid = [o.shape for o in m.objects if o.laser_visible]
        if solid:
            room = np.minimum(room, shapely.distance(shapely.union_all(solid), shapely.points(xy)))
        ok &= room >= need
        if keep_out:
            away = shapely.distance(shapely.union_all(list(keep_out)), shapely.points(xy))
            ok &= away >= self.robot_radius + 1e-6
        if not ok.any():
            avoid = " outside the places to keep away from" if keep_out else ""
            raise FunctionError(
                f"no free spot in {region.name!r}{avoid} that a robot of radius "
                f"{self.robot_radius:g} m can reach; pick another place"
            )
        x, y, room = x[ok], y[ok], room[ok]
        depth = shapely.distance(area.exterior, shapely.points(np.column_stack([x, y])))
        score = np.round(np.minimum(room, depth), 6)
        centre = area.centroid
        to_centre = np.round(np.hypot(x - centre.x, y - centre.y), 6)
        # lexsort: the last key is the primary one; ties fall to the earlier keys.
        order = np.lexsort((np.arange(x.size), to_centre, -np.round(room, 6), -score))
        best = int(order[0])
        return round(float(x[best]), 2), round(float(y[best]), 2)


def _segments_near(segments: np.ndarray, area: shapely.Geometry) -> shapely.Geometry:
    """The segments (m, 4) whose bounding boxes meet ``area``'s, as one geometry."""
    xmin, ymin, xmax, ymax = area.bounds
    lo = np.minimum(segments[:, :2], segments[:, 2:])
    hi = np.maximum(segments[:, :2], segments[:, 2:])
    near = (hi[:, 0] >= xmin) & (lo[:, 0] <= xmax) & (hi[:, 1] >= ymin) & (lo[:, 1] <= ymax)
    picked = segments[near].reshape(-1, 2, 2)
    if picked.shape[0] == 0:
        return shapely.geometry.GeometryCollection()
    return shapely.multilinestrings(shapely.linestrings(picked))
