"""The function library: map object names to shapely geometry, goals and via points.

The paper's LLM backbone does not compute coordinates itself; it names objects and
distances, and functions like ``expand_location(position, r)`` turn them into geometry.
Here the interpreter (:mod:`lim2n.llm.interpreter`) calls these functions with the names
of a validated plan, so no model output is ever executed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from lim2n.llm.semantic_map import SemanticMap

if TYPE_CHECKING:
    from lim2n.envs.constraints import PotentialObstacle, SafetyZone, ViaPoint
    from lim2n.envs.static_map import MapObject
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


class FunctionError(ValueError):
    """A function-library call cannot be carried out (no such object, no free spot)."""


@dataclass
class FunctionLibrary:
    """Geometry for the names of one semantic map; points are cached per object."""

    smap: SemanticMap
    robot_radius: float = ROBOT_RADIUS
    clearance: float = EXTRA_CLEARANCE
    standoff: float = STANDOFF
    _world: World | None = field(default=None, repr=False)
    _free: tuple[np.ndarray, tuple[float, float]] | None = field(default=None, repr=False)
    _points: dict[str, tuple[float, float]] = field(default_factory=dict, repr=False)

    # -- geometry of objects -------------------------------------------------------------
    def footprint(self, name: str) -> Polygon:
        """The object's footprint (rotated by its yaw) as a shapely polygon."""
        return self._object(name).shape

    def expand_location(self, name: str, r: float) -> Polygon:
        """The paper's ``expand_location(position, r)``: the footprint buffered by ``r`` m."""
        if not (math.isfinite(r) and r >= 0):
            raise FunctionError(f"expand_location({name!r}, r): r must be >= 0 m, got {r}")
        poly = self.footprint(name)
        return poly if r == 0 else poly.buffer(r, quad_segs=4)

    def potential_obstacle(self, name: str, margin: float = 0.0) -> PotentialObstacle:
        """A laser-invisible object (a carpet) as a potential obstacle: its footprint."""
        from lim2n.envs.constraints import PotentialObstacle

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

        region = self.expand_location(name, r)
        zone = SafetyZone(name=self._canonical(name), footprint=self.footprint(name), margin=r)
        if not zone.region.equals(region):
            raise AssertionError(
                f"safety zone {zone.name!r}: the env's region is not expand_location's"
            )
        return zone

    def via_point(self, name: str, radius: float = 0.5) -> ViaPoint:
        """A via point on the object's free side (see :meth:`approach_point`)."""
        from lim2n.envs.constraints import ViaPoint

        return ViaPoint(xy=self.approach_point(name), name=self._canonical(name), radius=radius)

    def approach_point(self, name: str) -> tuple[float, float]:
        """A point in front of the object on its free side, where the robot can stop.

        Each side of the footprint is tried at :attr:`standoff` m out (farther, up to
        :data:`MAX_REACH`, where nothing fits), sliding along the side to where there is the
        most room; the point must be free for the robot radius plus the extra clearance and
        in the map's main free region (so it is reachable). Of the sides, the one with the
        most room wins, ties going to the side that faces the middle of the free space.
        """
        key = self._canonical(name)
        if key not in self._points:
            self._points[key] = self._approach(key)
        return self._points[key]

    # -- internals ---------------------------------------------------------------------
    def _object(self, name: str) -> MapObject:
        try:
            return self.smap.object(name)
        except KeyError as exc:
            raise FunctionError(
                f"no object {name!r} on map {self.smap.name!r} "
                f"(objects: {', '.join(self.smap.object_names)})"
            ) from exc

    def _canonical(self, name: str) -> str:
        return self._object(name).name

    def world(self) -> World:
        """The map's raster world (built on first use; costs a few ms)."""
        if self._world is None:
            from lim2n.envs.world import World, WorldConfig

            self._world = World(WorldConfig(), static_map=self.smap.static_map)
        return self._world

    def _free_region(self) -> tuple[np.ndarray, tuple[float, float]]:
        """Mask of the largest region a robot with clearance fits in, and its centroid."""
        if self._free is None:
            import cv2

            world = self.world()
            need = self.robot_radius + self.clearance + world.config.resolution
            mask = (world.clearance >= need).astype(np.uint8)
            n, labels = cv2.connectedComponents(mask, connectivity=8)
            counts = np.bincount(labels.ravel(), minlength=n)
            counts[0] = 0
            region = labels == int(np.argmax(counts))
            rows, cols = np.nonzero(region)
            centre = world.to_metres(cols.mean(), rows.mean())
            self._free = (region, (float(centre[0]), float(centre[1])))
        return self._free

    def _others(self, name: str) -> shapely.Geometry:
        """Everything laser-visible on the map except the object ``name`` itself."""
        m = self.smap.static_map
        parts: list[shapely.Geometry] = [
            shapely.geometry.LinearRing([(0, 0), (m.width, 0), (m.width, m.height), (0, m.height)])
        ]
        parts += [shapely.geometry.LineString(w) for w in m.walls]
        parts += [o.shape for o in m.objects if o.laser_visible and o.name != name]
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
