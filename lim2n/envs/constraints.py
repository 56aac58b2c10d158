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
Every coordinate is a finite real number (not a bool, not a string) within
:data:`~lim2n.envs.static_map.MAX_COORDINATE` m of the map frame's origin; a polygon has at
least 3 distinct corners, an area and no crossing edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import shapely
from shapely.geometry import Polygon

from lim2n.config import ConfigError, brief, check_keys, num, validate
from lim2n.envs.occupancy import MAX_COORDINATE
from lim2n.envs.static_map import MAX_ID
from lim2n.envs.types import FloatArray
from lim2n.errors import OptionError

TaskName = Literal["goto", "follow", "guide"]
TASKS: tuple[TaskName, ...] = ("goto", "follow", "guide")


class ConstraintError(OptionError):
    """A constraint or mission is malformed; the message says which and what to do."""


MIN_AREA = 1e-6
"""The smallest area in m² a constraint polygon may have (a square millimetre): less is a
line or a point drawn as a polygon."""


def is_real(value: Any) -> bool:
    """Whether ``value`` is a real number as options take them: an int or a float (numpy's
    too), never a bool or a string."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def _float(value: Any) -> float:
    """``float(value)`` of a real number, inf for an integer too large for a float."""
    try:
        return float(value)
    except OverflowError:
        return math.inf


def real_numbers(value: Any, sizes: tuple[int, ...], where: str, what: str) -> FloatArray:
    """``value`` as a float array of one of the lengths ``sizes``, each a finite real number
    within :data:`MAX_COORDINATE` in magnitude; else :class:`ConstraintError` naming
    ``where`` and saying ``what`` is wanted (``"[x, y] in m"``)."""
    if isinstance(value, np.ndarray):
        items = value.tolist() if value.ndim == 1 else None
    elif isinstance(value, list | tuple):
        items = list(value)
    else:
        items = None
    if items is None or len(items) not in sizes:
        raise ConstraintError(f"{where}: expected {what}, got {brief(value)}")
    out = []
    for v in items:
        if not is_real(v):
            raise ConstraintError(
                f"{where}: expected {what}; {brief(v)} is not a number (true/false and "
                "strings are not numbers)"
            )
        x = _float(v)
        if not math.isfinite(x) or abs(x) > MAX_COORDINATE:
            raise ConstraintError(
                f"{where}: expected {what}; got {brief(v)}, but coordinates must be finite "
                f"numbers within {MAX_COORDINATE:g} m of 0"
            )
        out.append(x)
    return np.array(out, dtype=np.float64)


def polygon_from(value: Any, where: str) -> Polygon:
    """A checked polygon (counter-clockwise) from ``[[x, y], ...]`` or a shapely Polygon: at
    least 3 distinct corners, finite coordinates, an area of at least :data:`MIN_AREA` m²,
    edges that do not cross; else :class:`ConstraintError` naming ``where``."""
    if isinstance(value, Polygon):
        poly = value
        corners = np.asarray(poly.exterior.coords, dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(corners)) or np.abs(corners).max(initial=0) > MAX_COORDINATE:
            raise ConstraintError(
                f"{where}: coordinates must be finite numbers within {MAX_COORDINATE:g} m of 0"
            )
    else:
        if not isinstance(value, list | tuple | np.ndarray) or len(value) < 3:
            raise ConstraintError(f"{where}: expected at least 3 [x, y] points, got {brief(value)}")
        pts = np.array(
            [real_numbers(p, (2,), f"{where}[{i}]", "[x, y] in m") for i, p in enumerate(value)]
        )
        if len(np.unique(pts, axis=0)) < 3:
            raise ConstraintError(
                f"{where}: needs at least 3 distinct [x, y] points, got {brief(value)}"
            )
        poly = Polygon(pts)
    if not poly.is_valid or poly.area < MIN_AREA:
        reason = shapely.is_valid_reason(poly) if not poly.is_valid else "no area"
        raise ConstraintError(
            f"{where}: not a simple polygon with an area ({reason}); draw its outline "
            "without crossing itself"
        )
    return shapely.geometry.polygon.orient(poly, 1.0)


def _polygon(value: Any, where: str) -> Polygon:
    return polygon_from(value, where)


def _xy(value: Any, where: str) -> tuple[float, float]:
    arr = real_numbers(value, (2,), where, "two finite numbers [x, y] in m")
    return float(arr[0]), float(arr[1])


def _name(value: Any, where: str) -> str:
    """An optional name: a string, or nothing (null, absent) for no name."""
    if value is None:
        return ""
    if not isinstance(value, str):
        raise ConstraintError(f"{where}: expected a name (a string), got {brief(value)}")
    return value


def vertices(poly: Polygon) -> FloatArray:
    """A polygon's exterior corners (k, 2), without the closing repeat."""
    return np.asarray(poly.exterior.coords[:-1], dtype=np.float64)


def _grown(poly: Polygon, margin: float) -> Polygon:
    """``poly`` buffered by ``margin`` m (rounded corners, 4 segments a quarter circle)."""
    grown = poly.buffer(margin, quad_segs=4)
    # A margin so small that floating point buffers the polygon to nothing: it is the polygon.
    return grown if isinstance(grown, Polygon) and not grown.is_empty else poly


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
        return _grown(self.polygon, self.margin)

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
        return _grown(self.footprint, self.margin)

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape."""
        return {
            "kind": self.kind,
            "name": self.name,
            "margin": self.margin,
            "polygon": vertices(self.footprint).round(4).tolist(),
        }


Constraint = PotentialObstacle | SafetyZone

MAX_VIA_RADIUS = 10.0
"""The largest passing radius in m of a via point."""


@dataclass(frozen=True)
class ViaPoint:
    """A point to pass within ``radius`` m, in the order of the route."""

    xy: tuple[float, float]
    name: str = ""
    radius: float = 0.5

    def __post_init__(self) -> None:
        if not (
            len(self.xy) == 2
            and all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in self.xy)
        ):
            raise ConstraintError(
                f"via point {self.name!r}: xy must be two finite numbers in m, got {self.xy}"
            )
        if not (math.isfinite(self.radius) and 0.0 < self.radius <= MAX_VIA_RADIUS):
            raise ConstraintError(
                f"via point {self.name!r}: radius must be > 0 and <= {MAX_VIA_RADIUS:g} m, "
                f"got {self.radius}"
            )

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
            raise ConstraintError(f"mission task must be one of {TASKS}, got {brief(self.task)}")
        if self.task == "goto" and self.goal is None:
            raise ConstraintError("a goto mission needs a goal: {'goal': {'xy': [x, y]}}")
        if self.task == "guide" and (self.goal is None or self.vip is None):
            raise ConstraintError("a guide mission needs a goal and the VIP's id ('vip')")
        if self.task == "follow" and self.vip is None:
            raise ConstraintError("a follow mission needs the VIP's id ('vip')")
        if self.goal is not None and not (
            len(self.goal) == 2
            and all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in self.goal)
        ):
            raise ConstraintError(f"mission goal must be two finite numbers in m, got {self.goal}")
        if self.vip is not None and not 0 <= self.vip <= MAX_ID:
            raise ConstraintError(f"mission vip must be an id in 0..{MAX_ID}, got {self.vip}")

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
    """A constraint from its DESIGN.md JSON shape (or the object itself, its polygon
    checked as a dict's would be)."""
    if isinstance(data, PotentialObstacle | SafetyZone):
        shape = data.polygon if isinstance(data, PotentialObstacle) else data.footprint
        if not isinstance(shape, Polygon):
            raise ConstraintError(f"{where} ({data.name}): expected a shapely Polygon")
        polygon_from(shape, f"{where} ({data.name or data.kind}).polygon")
        return data
    if not isinstance(data, dict):
        raise ConstraintError(
            f"{where}: expected a mapping with kind, name and polygon, got {brief(data)}"
        )
    check_keys(data, ("kind", "name", "margin", "polygon"), where, ConstraintError, "field")
    kind = data.get("kind")
    if not isinstance(kind, str) or kind not in ("potential_obstacle", "safety_zone"):
        raise ConstraintError(
            f"{where}: kind must be 'potential_obstacle' or 'safety_zone', got {brief(kind)}"
        )
    name = _name(data.get("name"), f"{where}.name")
    if "polygon" not in data:
        raise ConstraintError(f"{where} ({name or kind}): missing polygon: [[x, y], ...]")
    poly = _polygon(data["polygon"], f"{where} ({name or kind}).polygon")
    margin = data.get("margin", 0.0)
    if not is_real(margin) or not math.isfinite(_float(margin)):
        raise ConstraintError(
            f"{where} ({name}).margin: expected a number of metres, got {brief(margin)}"
        )
    try:
        if kind == "potential_obstacle":
            return PotentialObstacle(name=name, polygon=poly, margin=float(margin))
        return SafetyZone(name=name, footprint=poly, margin=float(margin))
    except ConstraintError as exc:
        raise ConstraintError(f"{where}: {exc}") from exc


def constraints_from(data: Any, where: str = "constraints") -> tuple[Constraint, ...]:
    """A tuple of constraints from a list of objects or dicts."""
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ConstraintError(f"{where}: expected a list of constraints, got {brief(data)}")
    return tuple(constraint_from_dict(c, f"{where}[{i}]") for i, c in enumerate(data))


def via_from(data: Any, where: str = "via", radius: float = 0.5) -> tuple[ViaPoint, ...]:
    """Via points from a list of ``{"name", "xy", "radius"}`` dicts, ``[x, y]`` pairs or
    ViaPoints; ``radius`` (m) is the default passing radius."""
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ConstraintError(f"{where}: expected a list of via points, got {brief(data)}")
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
        if not is_real(r) or not 0 < _float(r) <= MAX_VIA_RADIUS:
            raise ConstraintError(
                f"{where}[{i}].radius: expected a distance in m > 0 and <= "
                f"{MAX_VIA_RADIUS:g}, got {brief(r)}"
            )
        name = _name(v.get("name"), f"{where}[{i}].name")
        out.append(ViaPoint(_xy(v.get("xy"), f"{where}[{i}].xy"), name, float(r)))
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
        goal_name = _name(goal.get("name"), f"{where}.goal.name")
        if goal.get("xy") is not None:
            goal_xy = _xy(goal["xy"], f"{where}.goal.xy")
    elif goal is not None:
        goal_xy = _xy(goal, f"{where}.goal")
    vip = data.get("vip")
    if vip is not None and (
        isinstance(vip, bool | np.bool_)
        or not isinstance(vip, int | np.integer)
        or not 0 <= vip <= MAX_ID
    ):
        raise ConstraintError(
            f"{where}.vip: expected an integer id, got {brief(vip)}; a pedestrian's id is "
            f"0..{MAX_ID}"
        )
    if vip is not None:
        vip = int(vip)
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
        raise ConstraintError(f"{where}: expected a mapping with task and goal, got {brief(data)}")
    check_keys(data, PLAN_KEYS, where, ConstraintError, "field")
    if data.get("clarify"):
        raise ConstraintError(
            f"{where}: the plan asks for clarification ({brief(data['clarify'])}); answer it "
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

    probability: float = num(0.8, ge=0, le=1.0)
    """Share of episodes that get random constraints and via points."""
    potential_obstacles: tuple[int, int] = num((0, 2), ge=0, le=20)
    """[min, max] random potential obstacles per episode."""
    potential_obstacle_size: tuple[float, float] = num((0.4, 1.2), gt=0, le=20.0, unit="m")
    """Side lengths in m of the random rectangles."""
    safety_zones: tuple[int, int] = num((0, 2), ge=0, le=20)
    """Safety zones around randomly chosen laser-visible map objects."""
    # A safety zone's margin is at most 5 m (SafetyZone refuses more at reset).
    safety_margin: tuple[float, float] = num((0.2, 0.6), ge=0, le=5.0, unit="m")
    """Zone margin in m."""
    via_points: tuple[int, int] = num((0, 2), ge=0, le=20)
    """[min, max] random via points per episode."""

    def __post_init__(self) -> None:
        validate(self, "constraints", recursive=False)
        for name in (
            "potential_obstacles",
            "safety_zones",
            "via_points",
            "potential_obstacle_size",
            "safety_margin",
        ):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ConfigError(
                    f"constraints.{name}: must be [min, max] with min <= max, got {[lo, hi]}"
                )
