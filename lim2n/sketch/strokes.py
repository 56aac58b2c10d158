"""Stroke interpretation: hand-drawn strokes and clicks (map metres) to constraints and goals.

The paper's sketch language (Intelligent Sensing Module):

* a **closed pattern** — a loop whose ends meet, nearly meet (a small gap) or overshoot and
  cross the start — marks a *potential obstacle* (:class:`PotentialObstacle`);
* a **traced line** — any other stroke — is a *route*, simplified to waypoints in drawing
  order;
* an **outline with extended lines** — a closed loop plus one or more short, straight
  strokes that start on or near it and point outward — marks a dangerous object and the
  distance to keep: a *safety zone* (:class:`SafetyZone`) whose margin is the length of the
  extension strokes (their mean when there are several);
* a **click** is the goal.

Strokes are resampled at an even spacing and lightly smoothed first, so uneven point
spacing (a fast mouse, a touch screen) and hand jitter do not change the result. Bad input
(fewer than two points, zero length, values that are not numbers, NaN, infinite or huge
coordinates, points off the map, more strokes, clicks or points than
:class:`SketchConfig` allows) is refused with a :class:`SketchError` naming the stroke or
click, never dropped.

A loop that crosses itself is read by its enclosed areas. Small twists (hand jitter where
the pen closes the loop) and further rounds of the same loop are ignored and the main area
kept; a figure-8 — areas the stroke goes round in opposite directions, each big and round
enough to be a loop of its own — is refused with a message asking for one loop per area,
never shrunk to one lobe or a sliver. An outline that
crosses itself more than ``max_crossings`` times is a scribble, not a loop: it is read as a
route. A self-crossing outline is simplified (Douglas-Peucker, ``outline_tolerance``) and
its crossings counted before any repair of the polygon, so the work is bounded; and the
whole reading of a sketch has a CPU budget (``time_budget``), checked between steps.

Example:
    >>> from lim2n.envs.static_map import StaticMap
    >>> loop = [[5.0, 3.6], [6.0, 3.6], [6.0, 4.4], [5.0, 4.4], [5.0, 3.7]]
    >>> result = interpret({"strokes": [loop], "clicks": [[9.0, 6.4]]}, StaticMap.load("apartment"))
    >>> [item.kind for item in result.items]
    ['potential_obstacle', 'goal']
"""

from __future__ import annotations

import math
import reprlib
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Point, Polygon

from lim2n.config import ConfigError, num, validate
from lim2n.envs.constraints import (
    Constraint,
    PotentialObstacle,
    SafetyZone,
    ViaPoint,
    vertices,
)
from lim2n.envs.static_map import MapObject, Region, StaticMap
from lim2n.envs.types import FloatArray
from lim2n.errors import InputError

IntArray = npt.NDArray[np.intp]
ItemKind = Literal["potential_obstacle", "route", "safety_zone", "goal"]


class SketchError(InputError):
    """A stroke or click cannot be interpreted; the message names it and says what to do."""

    def __init__(self, message: str, stroke: int | None = None, click: int | None = None):
        super().__init__(message)
        self.stroke = stroke
        """Index of the offending stroke in ``strokes`` (None when it is not a stroke)."""
        self.click = click
        """Index of the offending click in ``clicks``."""


@dataclass(frozen=True)
class SketchConfig:
    """Thresholds of stroke interpretation (metres unless noted), and the limits of a sketch."""

    spacing: float = num(0.05, gt=0, le=1.0, unit="m")
    """Strokes are resampled to points this far apart along their length."""
    max_samples: int = num(1000, ge=8, le=10_000)
    """At most this many resampled points per stroke (long strokes get a coarser spacing)."""
    smooth_window: int = num(3, ge=1, le=101)
    """Points in the moving average that removes hand jitter (1: no smoothing)."""
    min_length: float = num(0.1, gt=0, unit="m")
    """Strokes shorter than this are refused as zero-length (a tap belongs in ``clicks``)."""
    close_gap_fraction: float = num(0.15, ge=0, le=1)
    """A loop counts as closed when its ends are within this share of its length..."""
    close_gap_max: float = num(1.0, gt=0, unit="m")
    """...and no further apart than this."""
    overshoot_fraction: float = num(0.25, ge=0, lt=0.5)
    """Share of the length that may run past the closing point (or lead in before it) and
    be cut off; an overshoot that crosses the start is found by the crossing."""
    min_compactness: float = num(0.08, ge=0, le=1)
    """Least 4πA/P² (1 for a circle) of a closed loop; thinner "loops" (a line drawn there
    and back) are routes."""
    min_area: float = num(0.01, ge=0, unit="m²")
    """Least area in m² a closed loop must enclose."""
    polygon_tolerance: float = num(0.03, gt=0, le=1.0, unit="m")
    """Douglas-Peucker tolerance of obstacle outlines."""
    route_tolerance: float = num(0.12, gt=0, le=5.0, unit="m")
    """Douglas-Peucker tolerance of routes."""
    waypoint_min_spacing: float = num(0.4, ge=0, unit="m")
    """Route waypoints closer than this to the previous one are dropped (the last is kept)."""
    waypoint_max_spacing: float = num(1.5, gt=0, unit="m")
    """Long straight route legs get intermediate waypoints this far apart at most, so the
    robot follows the traced line rather than cutting corners between far points."""
    extension_max_length: float = num(2.5, gt=0, le=5.0, unit="m")
    """Longest stroke (start to end) read as a safety-zone extension line (a safety zone's
    margin is at most 5 m)."""
    extension_attach: float = num(0.3, ge=0, unit="m")
    """An extension line starts within this distance of its outline."""
    extension_outward: float = num(0.6, ge=0, le=1)
    """An extension line gains at least this share of its length in distance from the
    outline (1: exactly perpendicular, 0.6: up to about 53° off the normal)."""
    extension_straightness: float = num(0.8, ge=0, le=1)
    """Least ratio of start-to-end distance to drawn length of an extension line."""
    bounds_tolerance: float = num(0.05, ge=0, le=10.0, unit="m")
    """Points may lie this far outside the map rectangle (a pen leaving the edge)."""
    name_overlap: float = num(0.3, ge=0, le=1)
    """A drawn outline that overlaps a map object by this share (intersection over union)
    takes the object's name; otherwise it is called ``sketch_<stroke number>``."""
    max_strokes: int = num(64, ge=1, le=10_000)
    """Most strokes in one sketch."""
    max_clicks: int = num(64, ge=1, le=10_000)
    """Most clicks in one sketch."""
    max_points: int = num(4000, ge=2, le=1_000_000)
    """Most points in one stroke as drawn (before resampling)."""
    outline_tolerance: float = num(0.01, gt=0, le=1.0, unit="m")
    """Douglas-Peucker tolerance of an outline that crosses itself, before its areas are
    worked out (fewer corners, less work)."""
    max_outline_vertices: int = num(500, ge=4, le=10_000)
    """Most corners of a self-crossing outline after that simplification; more, or more
    than ``max_crossings`` crossings, is a scribble (read as a route)."""
    max_crossings: int = num(64, ge=0, le=1000)
    """Most self-crossings of a loop's outline (hand jitter, a figure-8)."""
    lobe_fraction: float = num(0.25, ge=0, le=1)
    """A self-crossing loop with a second area that looks meant (at least ``min_area`` and
    ``min_compactness``), lies beside its largest (not around or inside it, as when a loop
    is drawn round twice) and is at least this share of it is a figure-8, and refused."""
    time_budget: float = num(2.0, gt=0, le=600.0, unit="s")
    """CPU seconds (of the calling thread) one sketch may take; more is refused with a
    SketchError asking for fewer or simpler strokes."""

    def __post_init__(self) -> None:
        validate(self, "SketchConfig")
        if not self.waypoint_min_spacing < self.waypoint_max_spacing:
            raise ConfigError(
                "SketchConfig needs waypoint_min_spacing < waypoint_max_spacing, got "
                f"{self.waypoint_min_spacing:g} and {self.waypoint_max_spacing:g} m"
            )


@dataclass(frozen=True)
class SketchItem:
    """One interpreted thing: a constraint, a route or a goal, and where it came from."""

    kind: ItemKind
    name: str
    strokes: tuple[int, ...] = ()
    """Indices of the strokes that made it (the outline first for a safety zone)."""
    click: int | None = None
    """Index of the click that made a goal."""
    constraint: Constraint | None = None
    """The potential obstacle or safety zone."""
    waypoints: tuple[tuple[float, float], ...] = ()
    """A route's points in drawing order."""
    xy: tuple[float, float] | None = None
    """A goal's position."""

    def to_dict(self) -> dict[str, Any]:
        """The DESIGN.md JSON shape of one ``lim2n sketch`` item.

        Constraint items have exactly the keys of a ``lim2n parse`` constraint, so they can
        be handed to ``env.reset(options={"constraints": [...]})`` as they are.
        """
        if self.constraint is not None:
            return self.constraint.to_dict()
        if self.kind == "route":
            return {
                "kind": "route",
                "name": self.name,
                "waypoints": [[round(x, 4), round(y, 4)] for x, y in self.waypoints],
            }
        assert self.xy is not None
        x, y = self.xy
        return {"kind": "goal", "name": self.name, "xy": [round(x, 4), round(y, 4)]}


@dataclass(frozen=True)
class SketchResult:
    """Everything a sketch said, in drawing order (goals last)."""

    items: tuple[SketchItem, ...] = ()

    @property
    def constraints(self) -> tuple[Constraint, ...]:
        """The potential obstacles and safety zones."""
        return tuple(i.constraint for i in self.items if i.constraint is not None)

    @property
    def goal(self) -> tuple[float, float] | None:
        """The goal: the last click, or None."""
        goals = [i.xy for i in self.items if i.kind == "goal" and i.xy is not None]
        return goals[-1] if goals else None

    def via(self, radius: float = 0.5) -> tuple[ViaPoint, ...]:
        """The waypoints of all routes, in drawing order, as via points of ``radius`` m."""
        return tuple(
            ViaPoint(xy, f"{i.name}.{k}", radius)
            for i in self.items
            if i.kind == "route"
            for k, xy in enumerate(i.waypoints)
        )

    def to_dict(self) -> dict[str, Any]:
        """``{"items": [...]}``, the ``lim2n sketch`` output."""
        return {"items": [i.to_dict() for i in self.items]}


@dataclass
class _Stroke:
    """A validated, resampled stroke and what it turned out to be."""

    index: int
    raw: FloatArray
    points: FloatArray
    length: float
    loop: Polygon | None = None
    extensions: list[int] = field(default_factory=list)


# -- validation -------------------------------------------------------------------------
class _Brief(reprlib.Repr):
    """Short reprs of bad input for messages: a huge integer is not printed digit by digit
    (which would be slow, and fails past 4300 digits), long lists and strings are cut."""

    def __init__(self) -> None:
        super().__init__()
        self.maxlist = self.maxtuple = 4
        self.maxstring = self.maxother = 40

    def repr_int(self, x: int, level: int) -> str:
        if x.bit_length() > 64:
            return f"<an integer of about {int(x.bit_length() * math.log10(2)) + 1} digits>"
        return repr(x)


_brief = _Brief().repr


def _coordinate(v: Any) -> float | None:
    """A coordinate as a float, or None when ``v`` is no number (a bool, a string, an int
    too large for a float)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        return None
    try:
        return float(v)
    except OverflowError:
        return None


def _point(p: Any) -> tuple[float, float] | None:
    """An [x, y] pair as two floats (maybe not finite), or None when it is no such pair."""
    if not (isinstance(p, list | tuple) and len(p) == 2):
        return None
    x, y = _coordinate(p[0]), _coordinate(p[1])
    return None if x is None or y is None else (x, y)


def _as_points(value: Any, where: str, stroke: int, cfg: SketchConfig) -> FloatArray:
    """A (k, 2) float array from a list of [x, y], or a SketchError naming ``where``."""
    if not isinstance(value, list | tuple):
        raise SketchError(
            f"{where}: expected a list of [x, y] points in metres, got {type(value).__name__}",
            stroke,
        )
    if len(value) > cfg.max_points:
        raise SketchError(
            f"{where}: has {len(value)} points, more than the {cfg.max_points} a stroke may "
            "have; draw it as several strokes or send fewer points",
            stroke,
        )
    pts = np.empty((len(value), 2), dtype=np.float64)
    for k, p in enumerate(value):
        xy = _point(p)
        if xy is None:
            raise SketchError(
                f"stroke {stroke}, point {k} (strokes[{stroke}][{k}]): expected [x, y] "
                f"(two numbers, metres), got {_brief(p)}",
                stroke,
            )
        if not (math.isfinite(xy[0]) and math.isfinite(xy[1])):
            raise SketchError(
                f"stroke {stroke}, point {k} (strokes[{stroke}][{k}]): coordinates must be "
                f"finite numbers, got {_brief(p)}",
                stroke,
            )
        pts[k] = xy
    return pts


def _check_inside(pts: FloatArray, smap: StaticMap, tol: float, where: str, stroke: int) -> None:
    x0, y0, x1, y1 = smap.bounds
    out = (
        (pts[:, 0] < x0 - tol)
        | (pts[:, 0] > x1 + tol)
        | (pts[:, 1] < y0 - tol)
        | (pts[:, 1] > y1 + tol)
    )
    if out.any():
        k = int(np.argmax(out))
        x, y = pts[k]
        raise SketchError(
            f"stroke {stroke}, point {k} (strokes[{stroke}][{k}]): point ({x:g}, {y:g}) lies "
            f"outside map {smap.name!r} ({_extent(smap)})",
            stroke,
        )


def _extent(smap: StaticMap) -> str:
    """The map's rectangle for a message: "0..10 x 0..8 m"."""
    x0, y0, x1, y1 = smap.bounds
    return f"{x0:g}..{x1:g} x {y0:g}..{y1:g} m"


def _click(raw: Any, k: int, smap: StaticMap, cfg: SketchConfig) -> tuple[float, float]:
    where = f"click {k} (clicks[{k}])"
    xy = _point(raw)
    if xy is None:
        raise SketchError(
            f"{where}: expected [x, y] (two numbers, metres), got {_brief(raw)}", click=k
        )
    x, y = xy
    if not (math.isfinite(x) and math.isfinite(y)):
        raise SketchError(
            f"{where}: coordinates must be finite numbers, got {_brief(raw)}", click=k
        )
    tol = cfg.bounds_tolerance
    x0, y0, x1, y1 = smap.bounds
    if not (x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol):
        raise SketchError(
            f"{where}: point ({x:g}, {y:g}) lies outside map {smap.name!r} ({_extent(smap)})",
            click=k,
        )
    return x, y


class _Budget:
    """The CPU time one sketch may take, checked between steps: a request whose client has
    gone cannot keep a server busy for long."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        # Thread CPU time: what this request costs, whatever else the process is doing.
        self.start = time.thread_time()

    def check(self, stroke: int | None = None) -> None:
        if time.thread_time() - self.start > self.seconds:
            at = f" (at stroke {stroke})" if stroke is not None else ""
            raise SketchError(
                f"this sketch takes too long to read: more than {self.seconds:g} s of CPU"
                f"{at}; draw fewer or simpler strokes",
                stroke,
            )


# -- geometry helpers -------------------------------------------------------------------
def _arc_length(pts: FloatArray) -> FloatArray:
    steps = np.hypot(*np.diff(pts, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _resample(pts: FloatArray, cfg: SketchConfig) -> FloatArray:
    """Evenly spaced points along the stroke, then a moving average with fixed ends."""
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
    pts = pts[keep]
    s = _arc_length(pts)
    length = float(s[-1])
    step = max(cfg.spacing, length / (cfg.max_samples - 1))
    n = max(2, math.ceil(length / step) + 1)
    grid = np.linspace(0.0, length, n)
    out = np.stack([np.interp(grid, s, pts[:, 0]), np.interp(grid, s, pts[:, 1])], axis=1)
    w = min(cfg.smooth_window, n - 2 if n > 2 else 1)
    if w > 1:
        kernel = np.ones(w) / w
        half = w // 2
        smooth = out.copy()
        for d in range(2):
            smooth[half : n - (w - 1 - half), d] = np.convolve(out[:, d], kernel, mode="valid")
        # The ends stay where the pen went down and up: closure is judged on them.
        smooth[0], smooth[-1] = out[0], out[-1]
        out = smooth
    return out


def _crossings(pts: FloatArray) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """Self-intersections of a polyline: arrays (i, j, t, u), segment i crossing segment
    j > i+1 at parameters t and u along them, in order of (i, j)."""
    a, b = pts[:-1], pts[1:]
    n = len(a)
    if n < 3:
        none = np.zeros(0, dtype=np.intp)
        return none, none, np.zeros(0), np.zeros(0)
    # Only segments whose bounding boxes overlap can cross; an R-tree finds those pairs, so
    # a long stroke costs about its length, not its length squared.
    segments = shapely.linestrings(np.stack([a, b], axis=1))
    i, j = shapely.STRtree(segments).query(segments)
    keep = j >= i + 2
    i, j = i[keep], j[keep]
    order = np.lexsort((j, i))
    i, j = i[order], j[order]
    d = b - a
    di, dj = d[i], d[j]
    denom = di[:, 0] * dj[:, 1] - di[:, 1] * dj[:, 0]
    w = a[j] - a[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * dj[:, 1] - w[:, 1] * dj[:, 0]) / denom
        u = (w[:, 0] * di[:, 1] - w[:, 1] * di[:, 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return i[hit], j[hit], t[hit], u[hit]


@dataclass
class _Outline:
    """The loop a stroke closes, and what was cut off it."""

    points: FloatArray
    """The outline (k, 2)."""
    rest: FloatArray | None = None
    """Lead-in and overshoot joined at the crossing that closes the loop (None when the
    loop closes by a gap): a second loop there makes the stroke a figure-8."""


def _closed_loop(pts: FloatArray, cfg: SketchConfig) -> _Outline | None:
    """The loop a stroke closes, or None for an open stroke.

    A loop closes by crossing itself (an overshoot past the start) or by its ends coming
    within a small gap; a short lead-in before the loop and overshoot after it are cut off.
    """
    s = _arc_length(pts)
    length = float(s[-1])
    spare = cfg.overshoot_fraction * length
    best: _Outline | None = None
    seg = np.diff(s)
    ci, cj, ct, cu = _crossings(pts)
    if len(ci):
        head = s[ci] + ct * seg[ci]
        tail = length - (s[cj] + cu * seg[cj])
        loop_len = length - head - tail
        ok = (head <= spare) & (tail <= spare) & (loop_len > 0)
        if ok.any():
            k = int(np.argmax(np.where(ok, loop_len, -np.inf)))
            i, j, t = int(ci[k]), int(cj[k]), float(ct[k])
            cross = pts[i] + t * (pts[i + 1] - pts[i])
            best = _Outline(
                np.concatenate([[cross], pts[i + 1 : j + 1]]),
                np.concatenate([[cross], pts[j + 1 :], pts[: i + 1]]),
            )
    if best is None:
        head_idx = np.flatnonzero(s <= spare)
        tail_idx = np.flatnonzero(s >= length - spare)
        gaps = np.hypot(*(pts[head_idx][:, None, :] - pts[tail_idx][None, :, :]).transpose(2, 0, 1))
        spans = s[tail_idx][None, :] - s[head_idx][:, None]
        allowed = np.minimum(cfg.close_gap_max, cfg.close_gap_fraction * (spans + gaps))
        ok = gaps <= allowed
        if ok.any():
            score = np.where(ok, spans, -np.inf)
            a, b = np.unravel_index(int(np.argmax(score)), score.shape)
            best = _Outline(pts[head_idx[a] : tail_idx[b] + 1])
    if best is None or len(best.points) < 3:
        return None
    return best


def _polygons(geom: shapely.Geometry) -> list[Polygon]:
    """The polygons in a geometry (make_valid may nest them in collections)."""
    if isinstance(geom, Polygon):
        return [geom] if not geom.is_empty else []
    return [p for part in getattr(geom, "geoms", []) for p in _polygons(part)]


def _compactness(area: float, perimeter: float) -> float:
    """4πA/P²: 1 for a circle, near 0 for a sliver."""
    return 4 * math.pi * area / perimeter**2 if perimeter > 0 else 0.0


def _meant(poly: Polygon, cfg: SketchConfig) -> bool:
    """Whether an enclosed area is big and round enough to have been drawn as a loop."""
    return poly.area >= cfg.min_area and (
        _compactness(poly.area, poly.exterior.length) >= cfg.min_compactness
    )


def _figure_eight(where: str, stroke: int, areas: int) -> SketchError:
    return SketchError(
        f"{where}: the loop crosses itself and encloses {areas} separate areas (a "
        "figure-8); draw each area as a loop of its own that does not cross itself",
        stroke,
    )


def _winding(ring: FloatArray, point: Point) -> int:
    """How many times ``ring`` (k, 2, not repeating its first corner) winds round
    ``point``: positive counter-clockwise. The lobes of a figure-8 wind opposite ways; a
    loop drawn round twice winds the same way twice."""
    d = ring - np.array([point.x, point.y])
    angles = np.arctan2(d[:, 1], d[:, 0])
    turns = np.diff(np.append(angles, angles[0]))
    return round(float(np.sum((turns + math.pi) % math.tau - math.pi)) / math.tau)


def _areas(outline: FloatArray, cfg: SketchConfig) -> list[tuple[Polygon, int]] | None:
    """The areas an outline encloses, largest first, each with how the outline winds
    round it; None for a scribble (too many corners or crossings to be a loop)."""
    poly = Polygon(outline)
    if poly.is_valid:
        return [(poly, _winding(outline, poly.representative_point()))]
    ring = LineString(np.concatenate([outline, outline[:1]]))
    # Simplified first, and its crossings counted: repairing a polygon (make_valid) costs
    # far more than linear time in its crossings, and a scribble has thousands.
    simple = ring.simplify(cfg.outline_tolerance, preserve_topology=False)
    coords = np.asarray(simple.coords, dtype=np.float64)
    if len(coords) < 4 or len(coords) - 1 > cfg.max_outline_vertices:
        return None
    ci, cj, _, _ = _crossings(coords)
    # The ring's first and last sides meet where it closes: that is no crossing.
    crossings = int(np.count_nonzero(~((ci == 0) & (cj == len(coords) - 2))))
    if crossings > cfg.max_crossings:
        return None
    faces = sorted(_polygons(shapely.make_valid(Polygon(coords))), key=lambda g: -g.area)
    return [(g, _winding(coords[:-1], g.representative_point())) for g in faces]


def _other_lobes(
    main: tuple[Polygon, int], areas: list[tuple[Polygon, int]], cfg: SketchConfig
) -> int:
    """How many of ``areas`` are lobes of a figure-8 beside the ``main`` one: meant (big
    and round enough to be drawn as a loop), at least ``lobe_fraction`` of it, and wound
    the other way round."""
    poly, wind = main
    return sum(
        1
        for g, w in areas
        if w * wind < 0 and g.area >= cfg.lobe_fraction * poly.area and _meant(g, cfg)
    )


def _main_area(outline: FloatArray, cfg: SketchConfig, where: str, stroke: int) -> Polygon | None:
    """The area a self-crossing outline encloses: the largest one when the others are
    twists of the hand or more rounds of the same loop; None for a scribble; a
    SketchError for a figure-8."""
    areas = _areas(outline, cfg)
    if not areas:
        return None
    others = _other_lobes(areas[0], areas[1:], cfg)
    if others and _meant(areas[0][0], cfg):
        raise _figure_eight(where, stroke, 1 + others)
    return Polygon(areas[0][0].exterior)


def _loop_polygon(outline: _Outline, cfg: SketchConfig, where: str, stroke: int) -> Polygon | None:
    """A simple, counter-clockwise polygon of a closed outline, or None when the outline
    encloses too little (a line drawn there and back) or is a scribble; a SketchError for
    a figure-8."""
    pts = outline.points
    poly = Polygon(pts)
    if not poly.is_valid:
        # A hand-drawn loop may cross itself in small places; keep the main area.
        main = _main_area(pts, cfg, where, stroke)
        if main is None:
            return None
        poly = main
    perimeter = float(LineString(pts).length) + float(np.hypot(*(pts[-1] - pts[0])))
    if poly.area < cfg.min_area or _compactness(poly.area, perimeter) < cfg.min_compactness:
        return None
    if outline.rest is not None and len(outline.rest) >= 3:
        # A figure-8 started inside one lobe closes on its middle crossing: the other lobe
        # is what was cut off as lead-in and overshoot, wound the other way round.
        rest = _areas(outline.rest, cfg)
        main = (poly, _winding(pts, poly.representative_point()))
        if rest and _other_lobes(main, rest[:1], cfg):
            raise _figure_eight(where, stroke, 2)
    simple = poly.simplify(cfg.polygon_tolerance, preserve_topology=True)
    if (
        not isinstance(simple, Polygon)
        or not simple.is_valid
        or len(vertices(simple)) < 3
        or simple.area < cfg.min_area
    ):
        simple = poly
    return shapely.geometry.polygon.orient(simple, 1.0)


def _route_waypoints(pts: FloatArray, cfg: SketchConfig) -> tuple[tuple[float, float], ...]:
    """A route's waypoints in drawing order: simplified, thinned, long legs split."""
    simple = np.asarray(
        LineString(pts).simplify(cfg.route_tolerance, preserve_topology=False).coords,
        dtype=np.float64,
    )
    kept = [simple[0]]
    for p in simple[1:-1]:
        if math.dist(p, kept[-1]) >= cfg.waypoint_min_spacing:
            kept.append(p)
    end = simple[-1]
    if len(kept) > 1 and math.dist(end, kept[-1]) < cfg.waypoint_min_spacing:
        kept[-1] = end  # the end of the trace is where the robot should get to
    else:
        kept.append(end)
    out: list[FloatArray] = [kept[0]]
    for p in kept[1:]:
        parts = math.ceil(math.dist(p, out[-1]) / cfg.waypoint_max_spacing)
        start = out[-1]
        out += [start + (p - start) * (k / parts) for k in range(1, parts + 1)]
    return tuple((float(p[0]), float(p[1])) for p in out)


def _signed_distance(poly: Polygon, xy: FloatArray) -> float:
    """Distance from the outline, negative inside."""
    p = Point(float(xy[0]), float(xy[1]))
    d = float(poly.exterior.distance(p))
    return -d if poly.contains(p) else d


def _extension_of(st: _Stroke, loops: list[_Stroke], cfg: SketchConfig) -> _Stroke | None:
    """The closed outline that ``st`` extends outward from, if it is an extension line."""
    start, end = st.points[0], st.points[-1]
    chord = math.dist(start, end)
    if chord > cfg.extension_max_length or chord < cfg.extension_straightness * st.length:
        return None
    best: _Stroke | None = None
    best_d = math.inf
    for lp in loops:
        assert lp.loop is not None
        d0 = _signed_distance(lp.loop, start)
        d1 = _signed_distance(lp.loop, end)
        attached = abs(d0) <= cfg.extension_attach and abs(d0) < best_d
        if attached and d1 > 0 and d1 - d0 >= cfg.extension_outward * chord:
            best, best_d = lp, abs(d0)
    return best


def _name_for(poly: Polygon, smap: StaticMap, fallback: str, cfg: SketchConfig) -> str:
    """The map object (or region) a drawn outline circles, or ``fallback``."""
    best, best_iou = fallback, cfg.name_overlap
    places: list[MapObject | Region] = [*smap.objects, *smap.regions]
    for obj in places:
        shape = obj.shape
        union = poly.union(shape).area
        iou = poly.intersection(shape).area / union if union > 0 else 0.0
        if iou >= best_iou:
            best, best_iou = obj.name, iou
    return best


# -- the interpreter --------------------------------------------------------------------
def parse_sketch_json(data: Any) -> tuple[list[Any], list[Any]]:
    """``(strokes, clicks)`` from the DESIGN.md sketch JSON ``{"strokes": [...], "clicks":
    [...]}``; a SketchError says what is wrong with its shape."""
    if not isinstance(data, dict):
        raise SketchError(
            'sketch JSON must be an object {"strokes": [[[x, y], ...], ...], '
            '"clicks": [[x, y], ...]}'
        )
    unknown = [k for k in data if k not in ("strokes", "clicks")]
    if unknown:
        raise SketchError(
            f"sketch JSON: unknown key {_brief(unknown[0])}; expected 'strokes' and 'clicks'"
        )
    strokes = data.get("strokes")
    clicks = data.get("clicks")
    strokes = [] if strokes is None else strokes
    clicks = [] if clicks is None else clicks
    if not isinstance(strokes, list):
        raise SketchError("sketch JSON: 'strokes' must be a list of strokes (lists of [x, y])")
    if not isinstance(clicks, list):
        raise SketchError("sketch JSON: 'clicks' must be a list of [x, y]")
    return strokes, clicks


def interpret(
    sketch: Any,
    smap: StaticMap,
    config: SketchConfig | None = None,
) -> SketchResult:
    """Interpret a sketch (the DESIGN.md JSON: strokes and clicks in map metres) on ``smap``.

    Raises :class:`SketchError` naming the first stroke or click that cannot be read.
    """
    strokes, clicks = parse_sketch_json(sketch)
    return interpret_strokes(strokes, clicks, smap, config)


def interpret_strokes(
    strokes: list[Any],
    clicks: list[Any],
    smap: StaticMap,
    config: SketchConfig | None = None,
) -> SketchResult:
    """Strokes (lists of [x, y]) and clicks ([x, y]) in map metres to a :class:`SketchResult`.

    Raises :class:`SketchError` naming the first stroke or click that cannot be read, and
    when the sketch has more strokes or clicks than ``config`` allows or takes longer than
    its ``time_budget``.
    """
    cfg = config or SketchConfig()
    budget = _Budget(cfg.time_budget)
    for what, given, cap in (
        ("strokes", strokes, cfg.max_strokes),
        ("clicks", clicks, cfg.max_clicks),
    ):
        if not isinstance(given, list | tuple):
            raise SketchError(f"sketch: {what!r} must be a list, got {type(given).__name__}")
        if len(given) > cap:
            raise SketchError(
                f"sketch: {len(given)} {what}, more than the {cap} a sketch may have; "
                f"send fewer {what}"
            )
    parsed: list[_Stroke] = []
    for k, raw in enumerate(strokes):
        where = f"stroke {k} (strokes[{k}])"
        pts = _as_points(raw, where, k, cfg)
        if len(pts) < 2:
            raise SketchError(
                f"{where}: has {len(pts)} point{'s' if len(pts) != 1 else ''}; a stroke needs "
                "at least 2 (a single point is a click: put it in 'clicks')",
                k,
            )
        _check_inside(pts, smap, cfg.bounds_tolerance, where, k)
        length = float(_arc_length(pts)[-1])
        if length < cfg.min_length:
            raise SketchError(
                f"{where}: has length {length:.3f} m, under the {cfg.min_length:g} m a stroke "
                "needs (a tap is a click: put it in 'clicks')",
                k,
            )
        parsed.append(_Stroke(k, pts, _resample(pts, cfg), length))
        budget.check(k)
    goals = [_click(raw, k, smap, cfg) for k, raw in enumerate(clicks)]

    for st in parsed:
        outline = _closed_loop(st.points, cfg)
        if outline is not None:
            st.loop = _loop_polygon(
                outline, cfg, f"stroke {st.index} (strokes[{st.index}])", st.index
            )
        budget.check(st.index)
    loops = [st for st in parsed if st.loop is not None]
    consumed: set[int] = set()
    for st in parsed:
        if st.loop is None:
            owner = _extension_of(st, loops, cfg)
            if owner is not None:
                owner.extensions.append(st.index)
                consumed.add(st.index)
            budget.check(st.index)

    items: list[SketchItem] = []
    for st in parsed:
        if st.index in consumed:
            continue
        if st.loop is not None:
            name = _name_for(st.loop, smap, f"sketch_{st.index + 1}", cfg)
            if st.extensions:
                ext = [parsed[e] for e in st.extensions]
                margin = float(np.mean([math.dist(e.points[0], e.points[-1]) for e in ext]))
                zone = SafetyZone(name, st.loop, round(margin, 3))
                items.append(
                    SketchItem("safety_zone", name, (st.index, *st.extensions), constraint=zone)
                )
            else:
                obstacle = PotentialObstacle(name, st.loop)
                items.append(
                    SketchItem("potential_obstacle", name, (st.index,), constraint=obstacle)
                )
        else:
            name = f"route_{st.index + 1}"
            items.append(
                SketchItem("route", name, (st.index,), waypoints=_route_waypoints(st.points, cfg))
            )
        budget.check(st.index)
    for k, xy in enumerate(goals):
        items.append(SketchItem("goal", "goal", click=k, xy=xy))
    return SketchResult(tuple(items))


__all__ = [
    "ItemKind",
    "SketchConfig",
    "SketchError",
    "SketchItem",
    "SketchResult",
    "interpret",
    "interpret_strokes",
    "parse_sketch_json",
]
