"""Compiled distance queries between points, segments and circles (the collision checks)."""

from __future__ import annotations

import math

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
