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
(fewer than two points, zero length, NaN or infinite coordinates, points off the map) is
refused with a :class:`SketchError` naming the stroke, never dropped.

Example:
    >>> from lim2n.envs.static_map import StaticMap
    >>> loop = [[5.0, 3.6], [6.0, 3.6], [6.0, 4.4], [5.0, 4.4], [5.0, 3.7]]
    >>> result = interpret({"strokes": [loop], "clicks": [[9.0, 6.4]]}, StaticMap.load("apartment"))
    >>> [item.kind for item in result.items]
    ['potential_obstacle', 'goal']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from lim2n.envs.constraints import (
    Constraint,
    PotentialObstacle,
    SafetyZone,
    ViaPoint,
    vertices,
)
from lim2n.envs.static_map import MapObject, Region, StaticMap
from lim2n.envs.types import FloatArray

ItemKind = Literal["potential_obstacle", "route", "safety_zone", "goal"]


class SketchError(ValueError):
    """A stroke or click cannot be interpreted; the message names it and says what to do."""

    def __init__(self, message: str, stroke: int | None = None, click: int | None = None):
        super().__init__(message)
        self.stroke = stroke
        """Index of the offending stroke in ``strokes`` (None when it is not a stroke)."""
        self.click = click
        """Index of the offending click in ``clicks``."""


@dataclass(frozen=True)
class SketchConfig:
    """Thresholds of stroke interpretation (metres unless noted)."""

    spacing: float = 0.05
    """Strokes are resampled to points this far apart along their length."""
    max_samples: int = 1000
    """At most this many resampled points per stroke (long strokes get a coarser spacing)."""
    smooth_window: int = 3
    """Points in the moving average that removes hand jitter (1: no smoothing)."""
    min_length: float = 0.1
    """Strokes shorter than this are refused as zero-length (a tap belongs in ``clicks``)."""
    close_gap_fraction: float = 0.15
    """A loop counts as closed when its ends are within this share of its length..."""
    close_gap_max: float = 1.0
    """...and no further apart than this."""
    overshoot_fraction: float = 0.25
    """Share of the length that may run past the closing point (or lead in before it) and
    be cut off; an overshoot that crosses the start is found by the crossing."""
    min_compactness: float = 0.08
    """Least 4πA/P² (1 for a circle) of a closed loop; thinner "loops" (a line drawn there
    and back) are routes."""
    min_area: float = 0.01
    """Least area in m² a closed loop must enclose."""
    polygon_tolerance: float = 0.03
    """Douglas-Peucker tolerance of obstacle outlines."""
    route_tolerance: float = 0.12
    """Douglas-Peucker tolerance of routes."""
    waypoint_min_spacing: float = 0.4
    """Route waypoints closer than this to the previous one are dropped (the last is kept)."""
    waypoint_max_spacing: float = 1.5
    """Long straight route legs get intermediate waypoints this far apart at most, so the
    robot follows the traced line rather than cutting corners between far points."""
    extension_max_length: float = 2.5
    """Longest stroke (start to end) read as a safety-zone extension line."""
    extension_attach: float = 0.3
    """An extension line starts within this distance of its outline."""
    extension_outward: float = 0.6
    """An extension line gains at least this share of its length in distance from the
    outline (1: exactly perpendicular, 0.6: up to about 53° off the normal)."""
    extension_straightness: float = 0.8
    """Least ratio of start-to-end distance to drawn length of an extension line."""
    bounds_tolerance: float = 0.05
    """Points may lie this far outside the map rectangle (a pen leaving the edge)."""
    name_overlap: float = 0.3
    """A drawn outline that overlaps a map object by this share (intersection over union)
    takes the object's name; otherwise it is called ``sketch_<stroke number>``."""

    def __post_init__(self) -> None:
        positive = (
            "spacing",
            "min_length",
            "close_gap_max",
            "polygon_tolerance",
            "route_tolerance",
            "waypoint_max_spacing",
            "extension_max_length",
        )
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"SketchConfig.{name} must be > 0, got {getattr(self, name)}")
        fractions = (
            "close_gap_fraction",
            "overshoot_fraction",
            "min_compactness",
            "extension_outward",
            "extension_straightness",
            "name_overlap",
        )
        for name in fractions:
            value = getattr(self, name)
            if not 0 <= value <= 1:
                raise ValueError(f"SketchConfig.{name} must be in [0, 1], got {value}")
        if self.overshoot_fraction >= 0.5:
            raise ValueError("SketchConfig.overshoot_fraction must be < 0.5")
        if self.smooth_window < 1 or self.max_samples < 8:
            raise ValueError("SketchConfig needs smooth_window >= 1 and max_samples >= 8")
        if not 0 <= self.waypoint_min_spacing < self.waypoint_max_spacing:
            raise ValueError("SketchConfig needs 0 <= waypoint_min_spacing < waypoint_max_spacing")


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
def _as_points(value: Any, where: str, stroke: int) -> FloatArray:
    """A (k, 2) float array from a list of [x, y], or a SketchError naming ``where``."""
    if not isinstance(value, list | tuple):
        raise SketchError(
            f"{where}: expected a list of [x, y] points in metres, got {type(value).__name__}",
            stroke,
        )
    for k, p in enumerate(value):
        ok = isinstance(p, list | tuple) and len(p) == 2
        if ok:
            ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
        if not ok:
            raise SketchError(
                f"stroke {stroke}, point {k} (strokes[{stroke}][{k}]): expected [x, y] "
                f"(two numbers, metres), got {p!r}",
                stroke,
            )
    pts = np.asarray(value, dtype=np.float64).reshape(-1, 2)
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise SketchError(
            f"stroke {stroke}, point {k} (strokes[{stroke}][{k}]): coordinates must be finite "
            f"numbers, got {value[k]!r}",
            stroke,
        )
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
    ok = isinstance(raw, list | tuple) and len(raw) == 2
    if ok:
        ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in raw)
    if not ok:
        raise SketchError(f"{where}: expected [x, y] (two numbers, metres), got {raw!r}", click=k)
    x, y = float(raw[0]), float(raw[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise SketchError(f"{where}: coordinates must be finite numbers, got {raw!r}", click=k)
    tol = cfg.bounds_tolerance
    x0, y0, x1, y1 = smap.bounds
    if not (x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol):
        raise SketchError(
            f"{where}: point ({x:g}, {y:g}) lies outside map {smap.name!r} ({_extent(smap)})",
            click=k,
        )
    return x, y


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


def _crossings(pts: FloatArray) -> list[tuple[int, int, float, float]]:
    """Self-intersections of a polyline: (i, j, t, u) with segment i crossing segment j > i+1
    at parameters t and u along them."""
    a, b = pts[:-1], pts[1:]
    d = b - a
    n = len(a)
    if n < 3:
        return []
    i, j = np.triu_indices(n, k=2)
    di, dj = d[i], d[j]
    denom = di[:, 0] * dj[:, 1] - di[:, 1] * dj[:, 0]
    w = a[j] - a[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * dj[:, 1] - w[:, 1] * dj[:, 0]) / denom
        u = (w[:, 0] * di[:, 1] - w[:, 1] * di[:, 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return [(int(i[k]), int(j[k]), float(t[k]), float(u[k])) for k in np.flatnonzero(hit)]


def _closed_loop(pts: FloatArray, cfg: SketchConfig) -> FloatArray | None:
    """The loop a stroke closes, as an outline (k, 2), or None for an open stroke.

    A loop closes by crossing itself (an overshoot past the start) or by its ends coming
    within a small gap; a short lead-in before the loop and overshoot after it are cut off.
    """
    s = _arc_length(pts)
    length = float(s[-1])
    spare = cfg.overshoot_fraction * length
    best: FloatArray | None = None
    best_len = 0.0
    seg = np.diff(s)
    for i, j, t, u in _crossings(pts):
        head = s[i] + t * seg[i]
        tail = length - (s[j] + u * seg[j])
        loop_len = length - head - tail
        if head <= spare and tail <= spare and loop_len > best_len:
            cross = pts[i] + t * (pts[i + 1] - pts[i])
            best = np.concatenate([[cross], pts[i + 1 : j + 1]])
            best_len = loop_len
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
            best = pts[head_idx[a] : tail_idx[b] + 1]
    if best is None or len(best) < 3:
        return None
    return best


def _loop_polygon(outline: FloatArray, cfg: SketchConfig) -> Polygon | None:
    """A simple, counter-clockwise polygon of a closed outline, or None when the outline
    encloses too little (a line drawn there and back)."""
    poly = Polygon(outline)
    if not poly.is_valid:
        # A hand-drawn loop may cross itself in small places; keep the main area.
        fixed = shapely.make_valid(poly)
        parts = [g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon)]
        if not parts:
            return None
        poly = max(parts, key=lambda g: g.area)
        poly = Polygon(poly.exterior)
    perimeter = float(LineString(outline).length) + float(np.hypot(*(outline[-1] - outline[0])))
    if poly.area < cfg.min_area or 4 * math.pi * poly.area / perimeter**2 < cfg.min_compactness:
        return None
    simple = poly.simplify(cfg.polygon_tolerance, preserve_topology=True)
    if not isinstance(simple, Polygon) or not simple.is_valid or len(vertices(simple)) < 3:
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
    unknown = sorted(set(data) - {"strokes", "clicks"})
    if unknown:
        raise SketchError(
            f"sketch JSON: unknown key {unknown[0]!r}; expected 'strokes' and 'clicks'"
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
    """Strokes (lists of [x, y]) and clicks ([x, y]) in map metres to a :class:`SketchResult`."""
    cfg = config or SketchConfig()
    parsed: list[_Stroke] = []
    for k, raw in enumerate(strokes):
        where = f"stroke {k} (strokes[{k}])"
        pts = _as_points(raw, where, k)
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
    goals = [_click(raw, k, smap, cfg) for k, raw in enumerate(clicks)]

    for st in parsed:
        outline = _closed_loop(st.points, cfg)
        if outline is not None:
            st.loop = _loop_polygon(outline, cfg)
    loops = [st for st in parsed if st.loop is not None]
    consumed: set[int] = set()
    for st in parsed:
        if st.loop is None:
            owner = _extension_of(st, loops, cfg)
            if owner is not None:
                owner.extensions.append(st.index)
                consumed.add(st.index)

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
