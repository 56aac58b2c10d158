"""Compiled distance queries between points, segments and circles (the collision checks).

:class:`SegmentIndex` buckets many segments (an occupancy grid's outline) so that the same
exact queries visit only the segments near the query.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lim2n.envs.types import FloatArray


@njit(cache=True, nogil=True)
def point_segment_distance(
    px: float, py: float, x0: float, y0: float, x1: float, y1: float
) -> float:
    """Distance in m from point ``(px, py)`` to the segment ``(x0, y0)-(x1, y1)``."""
    ex = x1 - x0
    ey = y1 - y0
    ll = ex * ex + ey * ey
    t = 0.0
    if ll > 0.0:
        t = ((px - x0) * ex + (py - y0) * ey) / ll
        t = min(1.0, max(0.0, t))
    dx = x0 + t * ex - px
    dy = y0 + t * ey - py
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True, nogil=True)
def point_segments_distance(px: float, py: float, segments: FloatArray) -> float:
    """Smallest distance in m from point ``(px, py)`` to any of ``segments`` (m, 4); inf if none."""
    best = np.inf
    for j in range(segments.shape[0]):
        d = point_segment_distance(
            px, py, segments[j, 0], segments[j, 1], segments[j, 2], segments[j, 3]
        )
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True)
def point_circles_distance(px: float, py: float, circles: FloatArray) -> float:
    """Smallest distance in m from a point to the rim of any circle (k, 3); negative inside."""
    best = np.inf
    for k in range(circles.shape[0]):
        dx = circles[k, 0] - px
        dy = circles[k, 1] - py
        d = math.sqrt(dx * dx + dy * dy) - circles[k, 2]
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True)
def _segments_cross(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, dx: float, dy: float
) -> bool:
    d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


@njit(cache=True, nogil=True)
def segment_segments_distance(seg: FloatArray, segments: FloatArray) -> float:
    """Smallest distance in m between segment ``seg`` (4,) and any of ``segments`` (m, 4)."""
    ax, ay, bx, by = seg[0], seg[1], seg[2], seg[3]
    best = np.inf
    for j in range(segments.shape[0]):
        cx, cy, dx, dy = segments[j, 0], segments[j, 1], segments[j, 2], segments[j, 3]
        if _segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
            return 0.0
        # Two segments that do not cross are closest at one of the four endpoints.
        d = min(
            point_segment_distance(ax, ay, cx, cy, dx, dy),
            point_segment_distance(bx, by, cx, cy, dx, dy),
            point_segment_distance(cx, cy, ax, ay, bx, by),
            point_segment_distance(dx, dy, ax, ay, bx, by),
        )
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True)
def point_polygon_distance(px: float, py: float, vertices: FloatArray) -> float:
    """Distance in m from a point to a closed polygon (k, 2); 0 inside it."""
    n = vertices.shape[0]
    inside = False
    best = np.inf
    for i in range(n):
        x0, y0 = vertices[i, 0], vertices[i, 1]
        x1, y1 = vertices[(i + 1) % n, 0], vertices[(i + 1) % n, 1]
        # Even-odd rule: count edges crossed by a ray toward +x.
        if (y0 > py) != (y1 > py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
        d = point_segment_distance(px, py, x0, y0, x1, y1)
        if d < best:
            best = d
    return 0.0 if inside else best


@njit(cache=True, nogil=True)
def _bucket_range(v0: float, v1: float, o: float, inv: float, n: int) -> tuple[int, int]:
    """The buckets ``[lo, hi]`` (clamped to ``0..n-1``) that the interval ``v0..v1`` meets."""
    lo = int(math.floor((min(v0, v1) - o) * inv))
    hi = int(math.floor((max(v0, v1) - o) * inv))
    return min(max(lo, 0), n - 1), min(max(hi, 0), n - 1)


@njit(cache=True, nogil=True)
def _bucket_counts(
    segments: FloatArray, x0: float, y0: float, inv: float, nx: int, ny: int
) -> np.ndarray:
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    for k in range(segments.shape[0]):
        c0, c1 = _bucket_range(segments[k, 0], segments[k, 2], x0, inv, nx)
        r0, r1 = _bucket_range(segments[k, 1], segments[k, 3], y0, inv, ny)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                counts[r * nx + c + 1] += 1
    return counts


@njit(cache=True, nogil=True)
def _bucket_fill(
    segments: FloatArray,
    x0: float,
    y0: float,
    inv: float,
    nx: int,
    ny: int,
    starts: np.ndarray,
) -> np.ndarray:
    items = np.empty(starts[-1], dtype=np.int64)
    fill = starts[:-1].copy()
    for k in range(segments.shape[0]):
        c0, c1 = _bucket_range(segments[k, 0], segments[k, 2], x0, inv, nx)
        r0, r1 = _bucket_range(segments[k, 1], segments[k, 3], y0, inv, ny)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                items[fill[r * nx + c]] = k
                fill[r * nx + c] += 1
    return items


@njit(cache=True, nogil=True)
def indexed_distance(
    px: float,
    py: float,
    segments: FloatArray,
    starts: np.ndarray,
    items: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
) -> float:
    """:func:`point_segments_distance` over bucketed ``segments``: the buckets are visited in
    rings round the point's until no unvisited one can hold anything nearer; inf if none."""
    best = np.inf
    if segments.shape[0] == 0:
        return best
    inv = 1.0 / cell
    bx = min(max(int(math.floor((px - x0) * inv)), 0), nx - 1)
    by = min(max(int(math.floor((py - y0) * inv)), 0), ny - 1)
    for k in range(max(nx, ny) + 1):
        if k > 0:
            # Anything not yet visited lies outside the (2k - 1)-bucket square round the
            # point's bucket: at least this far away.
            left = px - (x0 + (bx - k + 1) * cell)
            right = x0 + (bx + k) * cell - px
            below = py - (y0 + (by - k + 1) * cell)
            above = y0 + (by + k) * cell - py
            bound = min(min(left, right), min(below, above))
            if bound >= best:
                break
        for r in range(by - k, by + k + 1):
            if r < 0 or r >= ny:
                continue
            # The ring: whole rows at its top and bottom, the two end buckets in between.
            edge = r == by - k or r == by + k
            c = bx - k
            while c <= bx + k:
                if 0 <= c < nx:
                    b = r * nx + c
                    for m in range(starts[b], starts[b + 1]):
                        s = items[m]
                        d = point_segment_distance(
                            px, py, segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3]
                        )
                        if d < best:
                            best = d
                c += 1 if edge or k == 0 else 2 * k
    return best


@njit(cache=True, nogil=True)
def indexed_within(
    seg: FloatArray,
    gap: float,
    segments: FloatArray,
    starts: np.ndarray,
    items: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
) -> bool:
    """Whether any of the bucketed ``segments`` lies closer than ``gap`` to segment ``seg``
    (4,): :func:`segment_segments_distance` ``< gap``, over the buckets near ``seg`` only."""
    if segments.shape[0] == 0:
        return False
    inv = 1.0 / cell
    c0, c1 = _bucket_range(min(seg[0], seg[2]) - gap, max(seg[0], seg[2]) + gap, x0, inv, nx)
    r0, r1 = _bucket_range(min(seg[1], seg[3]) - gap, max(seg[1], seg[3]) + gap, y0, inv, ny)
    for r in range(r0, r1 + 1):
        for c in range(c0, c1 + 1):
            b = r * nx + c
            for m in range(starts[b], starts[b + 1]):
                if segment_segments_distance(seg, segments[items[m] : items[m] + 1]) < gap:
                    return True
    return False


@njit(cache=True, nogil=True)
def indexed_near(
    points: FloatArray,
    margin: float,
    head: FloatArray,
    segments: FloatArray,
    starts: np.ndarray,
    items: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
) -> FloatArray:
    """``head`` (h, 4), then (in their order) the bucketed ``segments`` listed in a bucket
    within ``margin`` m (per axis) of any of ``points`` (k, 2): every segment that comes that
    close, and some more."""
    seen = np.zeros(segments.shape[0], dtype=np.bool_)
    inv = 1.0 / cell
    count = 0
    for k in range(points.shape[0]):
        c0, c1 = _bucket_range(points[k, 0] - margin, points[k, 0] + margin, x0, inv, nx)
        r0, r1 = _bucket_range(points[k, 1] - margin, points[k, 1] + margin, y0, inv, ny)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                b = r * nx + c
                for m in range(starts[b], starts[b + 1]):
                    if not seen[items[m]]:
                        seen[items[m]] = True
                        count += 1
    out = np.empty((head.shape[0] + count, 4))
    out[: head.shape[0]] = head
    row = head.shape[0]
    for s in range(segments.shape[0]):
        if seen[s]:
            out[row] = segments[s]
            row += 1
    return out


@dataclass(frozen=True, eq=False)
class SegmentIndex:
    """Segments (m, 4) bucketed on square cells ``cell`` m wide over ``bounds``: the exact
    :func:`point_segments_distance` and ``segment_segments_distance(...) < gap`` of all of
    them, visiting only the buckets near the query. Build it once per map with
    :meth:`build`; a segment is listed in every bucket its bounding box meets."""

    segments: FloatArray
    starts: np.ndarray
    """int64 (nx * ny + 1,): bucket ``b`` lists ``items[starts[b]:starts[b + 1]]``."""
    items: np.ndarray
    """int64: rows of ``segments``."""
    origin: tuple[float, float]
    cell: float
    nx: int
    ny: int

    @classmethod
    def build(
        cls, segments: FloatArray, bounds: tuple[float, float, float, float], cell: float = 0.5
    ) -> SegmentIndex:
        """Bucket ``segments`` over ``bounds = (x_min, y_min, x_max, y_max)`` (m)."""
        segs = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
        x0, y0, x1, y1 = (float(v) for v in bounds)
        nx = max(1, math.ceil((x1 - x0) / cell))
        ny = max(1, math.ceil((y1 - y0) / cell))
        counts = _bucket_counts(segs, x0, y0, 1.0 / cell, nx, ny)
        starts = np.cumsum(counts)
        items = _bucket_fill(segs, x0, y0, 1.0 / cell, nx, ny, starts)
        return cls(segs, starts, items, (x0, y0), float(cell), nx, ny)

    def distance(self, x: float, y: float) -> float:
        """Smallest distance in m from ``(x, y)`` to any segment; inf if there is none."""
        return float(
            indexed_distance(
                float(x),
                float(y),
                self.segments,
                self.starts,
                self.items,
                self.origin[0],
                self.origin[1],
                self.cell,
                self.nx,
                self.ny,
            )
        )

    def near(self, points: FloatArray, margin: float, head: FloatArray | None = None) -> FloatArray:
        """``head`` (m, 4) if given, then the segments (in their order) that may come within
        ``margin`` m of any of ``points`` (k, 2): a superset of those that do."""
        return np.asarray(
            indexed_near(
                np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2),
                float(margin),
                np.zeros((0, 4)) if head is None else head,
                self.segments,
                self.starts,
                self.items,
                self.origin[0],
                self.origin[1],
                self.cell,
                self.nx,
                self.ny,
            )
        )
