"""Constraints and missions as plain data over shapely geometry (map frame, metres).

These are the objects the language and sketch layers produce and ``env.reset`` takes:

* :class:`PotentialObstacle` — a polygon the laser cannot see (a carpet, a puddle);
  touching it is failure alpha.
* :class:`SafetyZone` — an object's footprint expanded by a margin r; entering the zone is
  failure beta.
* :class:`ViaPoint` — a point the robot must pass within a radius, in order; missing one
  is failure gamma.
* :class:`Mission` — the task (``goto``, ``follow`` or ``guide``), the end goal, the via
  points and the VIP's id.

They also read the JSON shapes of DESIGN.md (``lim2n parse`` output)::

    {"kind": "potential_obstacle" | "safety_zone", "name": str, "margin": float,
     "polygon": [[x, y], ...]}

For a safety zone ``polygon`` is the object's footprint and ``margin`` the distance to keep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import shapely
from shapely.geometry import Polygon

from lim2n.config import check_keys
from lim2n.envs.types import FloatArray

TaskName = Literal["goto", "follow", "guide"]
TASKS: tuple[TaskName, ...] = ("goto", "follow", "guide")


class ConstraintError(ValueError):
    """A constraint or mission is malformed; the message says which and what to do."""


def _polygon(value: Any, where: str) -> Polygon:
    if isinstance(value, Polygon):
        poly = value
    else:
        try:
            pts = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ConstraintError(
                f"{where}: expected a list of [x, y] points, got {value!r}"
            ) from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3:
            raise ConstraintError(f"{where}: expected at least 3 [x, y] points, got {value!r}")
        if not np.all(np.isfinite(pts)):
            raise ConstraintError(f"{where}: coordinates must be finite numbers")
        poly = Polygon(pts)
    if not poly.is_valid or poly.area <= 0:
        raise ConstraintError(
            f"{where}: not a simple polygon with an area ({shapely.is_valid_reason(poly)}); "
            "draw its outline without crossing itself"
        )
    return shapely.geometry.polygon.orient(poly, 1.0)


def _xy(value: Any, where: str) -> tuple[float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ConstraintError(f"{where}: expected [x, y] in m, got {value!r}") from exc
    if arr.shape[0] != 2 or not np.all(np.isfinite(arr)):
        raise ConstraintError(f"{where}: expected two finite numbers [x, y] in m, got {value!r}")
    return float(arr[0]), float(arr[1])


def vertices(poly: Polygon) -> FloatArray:
    """A polygon's exterior corners (k, 2), without the closing repeat."""
    return np.asarray(poly.exterior.coords[:-1], dtype=np.float64)


@dataclass(frozen=True)
class PotentialObstacle:
    """Something on the floor the laser cannot see; the robot must not touch it."""

    name: str
    polygon: Polygon
    margin: float = 0.0
    """Extra distance in m to keep from it (0: just do not touch it)."""

    kind: Literal["potential_obstacle"] = field(default="potential_obstacle", init=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= 5.0):
            raise ConstraintError(
                f"potential obstacle {self.name!r}: margin must be between 0 and 5 m, "
                f"got {self.margin}"
            )

    @property
    def region(self) -> Polygon:
        """The area the robot's body must stay out of."""
        if self.margin == 0:
            return self.polygon
        return self.polygon.buffer(self.margin, quad_segs=4)

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape."""
        return {
            "kind": self.kind,
            "name": self.name,
            "margin": self.margin,
            "polygon": vertices(self.polygon).round(4).tolist(),
        }


@dataclass(frozen=True)
class SafetyZone:
    """An object's footprint plus a margin the robot's body must stay out of."""

    name: str
    footprint: Polygon
    margin: float

    kind: Literal["safety_zone"] = field(default="safety_zone", init=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= 5.0):
            raise ConstraintError(
                f"safety zone {self.name!r}: margin must be between 0 and 5 m, got {self.margin}"
            )

    @property
    def region(self) -> Polygon:
        """The zone: the footprint buffered by the margin (rounded corners)."""
        if self.margin == 0:
            return self.footprint
        return self.footprint.buffer(self.margin, quad_segs=4)

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape."""
        return {
            "kind": self.kind,
            "name": self.name,
            "margin": self.margin,
            "polygon": vertices(self.footprint).round(4).tolist(),
        }


Constraint = PotentialObstacle | SafetyZone


@dataclass(frozen=True)
class ViaPoint:
    """A point to pass within ``radius`` m, in the order of the route."""

    xy: tuple[float, float]
    name: str = ""
    radius: float = 0.5

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape."""
        return {"name": self.name, "xy": [self.xy[0], self.xy[1]]}


@dataclass(frozen=True)
class Mission:
    """What to do: the task, the end goal, the via points in order, the VIP's id."""

    task: TaskName = "goto"
    goal: tuple[float, float] | None = None
    goal_name: str = ""
    via: tuple[ViaPoint, ...] = ()
    vip: int | None = None

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ConstraintError(f"mission task must be one of {TASKS}, got {self.task!r}")
        if self.task == "goto" and self.goal is None:
            raise ConstraintError("a goto mission needs a goal: {'goal': {'xy': [x, y]}}")
        if self.task == "guide" and (self.goal is None or self.vip is None):
            raise ConstraintError("a guide mission needs a goal and the VIP's id ('vip')")
        if self.task == "follow" and self.vip is None:
            raise ConstraintError("a follow mission needs the VIP's id ('vip')")

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape (without constraints and clarify)."""
        return {
            "task": self.task,
            "vip": self.vip,
            "goal": {
                "name": self.goal_name or None,
                "xy": None if self.goal is None else list(self.goal),
            },
            "via": [v.to_dict() for v in self.via],
        }


def constraint_from_dict(data: Any, where: str = "constraint") -> Constraint:
    """A constraint from its DESIGN.md JSON shape (or the object itself)."""
    if isinstance(data, PotentialObstacle | SafetyZone):
        return data
    if not isinstance(data, dict):
        raise ConstraintError(
            f"{where}: expected a mapping with kind, name and polygon, got {data!r}"
        )
    check_keys(data, ("kind", "name", "margin", "polygon"), where, ConstraintError, "field")
    kind = data.get("kind")
    name = str(data.get("name") or "")
    if "polygon" not in data:
        raise ConstraintError(f"{where} ({name or kind}): missing polygon: [[x, y], ...]")
    poly = _polygon(data["polygon"], f"{where} ({name or kind}).polygon")
    margin = data.get("margin", 0.0)
    if isinstance(margin, bool) or not isinstance(margin, int | float) or not math.isfinite(margin):
        raise ConstraintError(
            f"{where} ({name}).margin: expected a number of metres, got {margin!r}"
        )
    try:
        if kind == "potential_obstacle":
            return PotentialObstacle(name=name, polygon=poly, margin=float(margin))
        if kind == "safety_zone":
            return SafetyZone(name=name, footprint=poly, margin=float(margin))
    except ConstraintError as exc:
        raise ConstraintError(f"{where}: {exc}") from exc
    raise ConstraintError(
        f"{where}: kind must be 'potential_obstacle' or 'safety_zone', got {kind!r}"
    )


def constraints_from(data: Any, where: str = "constraints") -> tuple[Constraint, ...]:
    """A tuple of constraints from a list of objects or dicts."""
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ConstraintError(f"{where}: expected a list of constraints, got {data!r}")
    return tuple(constraint_from_dict(c, f"{where}[{i}]") for i, c in enumerate(data))


def via_from(data: Any, where: str = "via", radius: float = 0.5) -> tuple[ViaPoint, ...]:
    """Via points from a list of ``{"name", "xy", "radius"}`` dicts, ``[x, y]`` pairs or
    ViaPoints; ``radius`` (m) is the default passing radius."""
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ConstraintError(f"{where}: expected a list of via points, got {data!r}")
    out = []
    for i, v in enumerate(data):
        if isinstance(v, ViaPoint):
            out.append(v)
            continue
        if not isinstance(v, dict):
            out.append(ViaPoint(_xy(v, f"{where}[{i}]"), "", radius))
            continue
        check_keys(v, ("name", "xy", "radius"), f"{where}[{i}]", ConstraintError, "field")
        r = v.get("radius", radius)
        if (
            isinstance(r, bool)
            or not isinstance(r, int | float)
            or not (math.isfinite(r) and r > 0)
        ):
            raise ConstraintError(f"{where}[{i}].radius: expected a distance in m > 0, got {r!r}")
        out.append(
            ViaPoint(_xy(v.get("xy"), f"{where}[{i}].xy"), str(v.get("name") or ""), float(r))
        )
    return tuple(out)


PLAN_KEYS = ("task", "vip", "goal", "via", "constraints", "clarify")
"""The fields of the ``lim2n parse`` JSON shape."""


def mission_fields(data: dict[str, Any], where: str, via_radius: float = 0.5) -> dict[str, Any]:
    """The mission's parts of a ``lim2n parse`` JSON plan, each checked, as keyword arguments
    of :class:`Mission` (``task``, ``goal``, ``goal_name``, ``via``, ``vip``). Whether they
    make a whole mission is :class:`Mission`'s to say: a plan that asks a question may lack
    its goal."""
    goal = data.get("goal")
    goal_xy: tuple[float, float] | None = None
    goal_name = ""
    if isinstance(goal, dict):
        check_keys(goal, ("name", "xy"), f"{where}.goal", ConstraintError, "field")
        goal_name = str(goal.get("name") or "")
        if goal.get("xy") is not None:
            goal_xy = _xy(goal["xy"], f"{where}.goal.xy")
    elif goal is not None:
        goal_xy = _xy(goal, f"{where}.goal")
    vip = data.get("vip")
    if vip is not None and (isinstance(vip, bool) or not isinstance(vip, int)):
        raise ConstraintError(f"{where}.vip: expected an integer id, got {vip!r}")
    return {
        "task": data.get("task", "goto"),
        "goal": goal_xy,
        "goal_name": goal_name,
        "via": via_from(data.get("via"), f"{where}.via", via_radius),
        "vip": vip,
    }


def mission_from(data: Any, where: str = "mission", via_radius: float = 0.5) -> Mission:
    """A mission from its DESIGN.md JSON shape (``lim2n parse`` output) or a Mission;
    ``via_radius`` (m) is the passing radius of via points that do not give one."""
    if isinstance(data, Mission):
        return data
    if not isinstance(data, dict):
        raise ConstraintError(f"{where}: expected a mapping with task and goal, got {data!r}")
    check_keys(data, PLAN_KEYS, where, ConstraintError, "field")
    if data.get("clarify"):
        raise ConstraintError(
            f"{where}: the plan asks for clarification ({data['clarify']!r}); answer it "
            "before running"
        )
    fields = mission_fields(data, where, via_radius)
    try:
        return Mission(**fields)
    except ConstraintError as exc:
        raise ConstraintError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class RandomConstraintsConfig:
    """Random constraints for training, so the policy learns that virtual obstacles are
    obstacles and that via points come before the goal. Counts are [min, max] per episode."""

    probability: float = 0.8
    """Share of episodes that get random constraints and via points."""
    potential_obstacles: tuple[int, int] = (0, 2)
    potential_obstacle_size: tuple[float, float] = (0.4, 1.2)
    """Side lengths in m of the random rectangles."""
    safety_zones: tuple[int, int] = (0, 2)
    """Safety zones around randomly chosen laser-visible map objects."""
    safety_margin: tuple[float, float] = (0.2, 0.6)
    """Zone margin in m."""
    via_points: tuple[int, int] = (0, 2)

    def __post_init__(self) -> None:
        if not 0 <= self.probability <= 1:
            raise ValueError(f"probability must be in [0, 1], got {self.probability}")
        for name in ("potential_obstacles", "safety_zones", "via_points"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be [min, max] with 0 <= min <= max, got {[lo, hi]}")
        for name in ("potential_obstacle_size", "safety_margin"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(
                    f"{name} must be [min, max] m with 0 <= min <= max, got {[lo, hi]}"
                )
