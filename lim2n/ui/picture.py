"""The UI's map: a picture of the map as the robot knows it, and its labelled contents.

Whatever map the UI was started with is drawn from the map itself (:class:`StaticMap`), in
the map frame: a Nav2 map's occupancy grid (free, occupied, unknown) with its origin, the
walls and laser-visible objects of a lim2n map, and a benchmark test's clutter. Picture
pixel ``(0, 0)`` is the map's top-left corner ``(x_min, y_max)``; :func:`map_info` tells the
page the bounds, so it turns metres into pixels the same way.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lim2n.envs.occupancy import OCCUPIED
from lim2n.envs.static_map import StaticMap
from lim2n.ui.picker import Choice

FREE_SHADE, SOLID_SHADE, UNKNOWN_SHADE = 250, 70, 196
"""Grey levels of free space, obstacles and never-seen cells in the picture."""


def load_map(name_or_path: str) -> StaticMap:
    """The map of a picker entry (cached; an edited map file is read again)."""
    path = Path(name_or_path)
    stamp = path.stat().st_mtime_ns if path.is_file() else 0
    return _load(name_or_path, stamp)


@lru_cache(maxsize=16)
def _load(name_or_path: str, stamp: int) -> StaticMap:
    return StaticMap.load(name_or_path)


def picture_scale(smap: StaticMap, pixels_per_metre: int, max_side: int = 4000) -> float:
    """Pixels per metre of the picture: ``pixels_per_metre``, or less for a map so large
    that its picture would be over ``max_side`` pixels on its longer side."""
    longest = max(smap.width, smap.height)
    if longest * pixels_per_metre <= max_side:
        return pixels_per_metre
    return max_side / longest


def _grey(smap: StaticMap, w: int, h: int) -> np.ndarray:
    """The map's static occupancy at picture size: the grid's cells, or free space."""
    grid = smap.grid
    if grid is None:
        return np.full((h, w), FREE_SHADE, dtype=np.uint8)
    cells = grid.cells.astype(np.float64)
    shade = FREE_SHADE - np.clip(cells, 0, OCCUPIED) / OCCUPIED * (FREE_SHADE - SOLID_SHADE)
    shade[cells < 0] = UNKNOWN_SHADE
    # The grid spans the map's rectangle (an occupancy map's bounds are its grid's).
    return np.asarray(cv2.resize(shade.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST))


def map_picture(c: Choice, pixels_per_metre: int, max_side: int = 4000) -> bytes:
    """PNG of the map as the robot knows it (with the test's clutter), one pixel per
    ``1 / pixels_per_metre`` m (less for a large map, :func:`picture_scale`), and a light
    one-metre grid over the free space."""
    smap = load_map(c.map)
    x0, y0, x1, y1 = smap.bounds
    ppm = float(picture_scale(smap, pixels_per_metre, max_side))
    w, h = max(1, round(smap.width * ppm)), max(1, round(smap.height * ppm))
    img = _grey(smap, w, h)
    shift = 4  # sub-pixel precision for OpenCV's integer drawing
    scale = float(1 << shift)

    def px(points: Any) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.stack([(p[:, 0] - x0) * ppm, (y1 - p[:, 1]) * ppm], axis=1)
        return np.round(out * scale).astype(np.int32)

    solid = [*smap.obstacle_polygons(), *(np.asarray(o, dtype=np.float64) for o in c.obstacles)]
    if solid:
        cv2.fillPoly(img, [px(p) for p in solid], SOLID_SHADE, cv2.LINE_AA, shift)
    thick = max(2, round(0.05 * ppm))
    for wall in smap.walls:
        cv2.polylines(img, [px(wall)], False, SOLID_SHADE, thick, cv2.LINE_AA, shift)
    rgb = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    grid = (232, 232, 232)
    for x in range(math.floor(x0) + 1, math.ceil(x1)):
        col = min(round((x - x0) * ppm), w - 1)
        rgb[:, col][img[:, col] > 200] = grid
    for y in range(math.floor(y0) + 1, math.ceil(y1)):
        row = min(round((y1 - y) * ppm), h - 1)
        rgb[row][img[row] > 200] = grid
    # The enclosing walls lie on the picture's edge; draw them so the map is closed.
    cv2.rectangle(rgb, (0, 0), (w - 1, h - 1), (SOLID_SHADE,) * 3, 2)
    ok, png = cv2.imencode(".png", rgb)
    if not ok:
        raise RuntimeError("could not encode the map picture")
    return bytes(png.tobytes())


def map_info(c: Choice, pixels_per_metre: int, max_side: int = 4000) -> dict[str, Any]:
    """The semantic map for the page: its rectangle (bounds and origin in the map frame),
    the picture's scale, labelled objects and regions, walls, people, and the test's start
    and clutter."""
    smap = load_map(c.map)
    return {
        "name": smap.name,
        "width": smap.width,
        "height": smap.height,
        "origin": list(smap.origin),
        "bounds": list(smap.bounds),
        "occupancy": smap.grid is not None,
        "pixels_per_metre": picture_scale(smap, pixels_per_metre, max_side),
        "objects": [
            {
                "name": o.name,
                "polygon": o.polygon.round(3).tolist(),
                "laser_visible": o.laser_visible,
            }
            for o in smap.objects
        ],
        "regions": [
            {"name": r.name, "polygon": r.polygon.round(3).tolist(), "aliases": list(r.aliases)}
            for r in smap.regions
        ],
        "clutter": [list(map(list, o)) for o in c.obstacles],
        "people": [{"name": p.name, "id": p.id} for p in smap.people],
        **c.to_dict(),
    }
