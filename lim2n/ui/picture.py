"""The UI's map: a picture of the map as the robot sees it, and its labelled contents."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import cv2
import numpy as np

from lim2n.envs.world import World, WorldConfig
from lim2n.ui.picker import Choice


@lru_cache(maxsize=32)
def _world(map_name: str, obstacles: tuple[tuple[tuple[float, float], ...], ...]) -> World:
    world = World(WorldConfig(map=map_name))
    world.reset(
        np.random.default_rng(0),
        randomize=False,
        extra=[np.asarray(o, dtype=np.float64) for o in obstacles],
    )
    return world


def map_picture(c: Choice, pixels_per_metre: int) -> bytes:
    """PNG of the map as the robot sees it: the world's occupancy raster (with the test's
    clutter), scaled up without smoothing, and a light one-metre grid."""
    world = _world(c.map, c.obstacles)
    occ = world.occupancy
    gray = np.where(occ > 0, 70, 250).astype(np.uint8)
    scale = pixels_per_metre * world.config.resolution
    w = round(world.map.width * pixels_per_metre)
    h = round(world.map.height * pixels_per_metre)
    img = cv2.resize(
        gray, (w, h), interpolation=cv2.INTER_NEAREST if scale >= 1 else cv2.INTER_AREA
    )
    rgb = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    grid = (232, 232, 232)
    for x in range(1, math.ceil(world.map.width)):
        col = round(x * pixels_per_metre)
        rgb[:, col][img[:, col] > 128] = grid
    for y in range(1, math.ceil(world.map.height)):
        row = h - round(y * pixels_per_metre)
        rgb[row][img[row] > 128] = grid
    # The enclosing walls lie on the raster's outer edge; draw them so the room is closed.
    cv2.rectangle(rgb, (0, 0), (w - 1, h - 1), (70, 70, 70), 2)
    ok, png = cv2.imencode(".png", rgb)
    if not ok:
        raise RuntimeError("could not encode the map picture")
    return bytes(png.tobytes())


def map_info(c: Choice, pixels_per_metre: int) -> dict[str, Any]:
    """The semantic map for the page: size, labelled objects, walls, people, start pose."""
    smap = _world(c.map, c.obstacles).map
    return {
        "name": smap.name,
        "width": smap.width,
        "height": smap.height,
        "pixels_per_metre": pixels_per_metre,
        "objects": [
            {
                "name": o.name,
                "polygon": o.polygon.round(3).tolist(),
                "laser_visible": o.laser_visible,
            }
            for o in smap.objects
        ],
        "clutter": [list(map(list, o)) for o in c.obstacles],
        "people": [{"name": p.name, "id": p.id} for p in smap.people],
        **c.to_dict(),
    }
