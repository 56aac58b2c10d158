"""Writes doorway_flat.pgm / doorway_flat.yaml: the Nav2 occupancy map of the doorway_flat.

A 12 x 8 m flat at 0.05 m, lower-left corner at (0, 0): 0.1 m outer walls, a 0.1 m wall at
x = 6 between the living room and the bedroom with a 0.9 m door at y 3.55..4.45, and the
laser-visible objects of ../doorway_flat.yaml painted in as occupied. Run from anywhere:
python lim2n/envs/maps/nav2/make_doorway_flat.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from PIL import Image

RES, W, H = 0.05, 12.0, 8.0
FREE, OCC = 254, 0
WALL = 0.1
DOOR = (3.55, 4.45)  # y range of the doorway in the x = 6 wall, m
HERE = Path(__file__).parent


def box(img: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> None:
    """Mark map-frame box [x0, x1] x [y0, y1] occupied (row 0 at the top of the image)."""
    rows = img.shape[0]
    c0, c1 = round(x0 / RES), round(x1 / RES)
    r0, r1 = rows - round(y1 / RES), rows - round(y0 / RES)
    img[r0:r1, c0:c1] = OCC


def main() -> None:
    img = np.full((round(H / RES), round(W / RES)), FREE, dtype=np.uint8)
    walls = [
        (0.0, 0.0, W, WALL),
        (0.0, H - WALL, W, H),
        (0.0, 0.0, WALL, H),
        (W - WALL, 0.0, W, H),
        (6.0 - WALL / 2, 0.0, 6.0 + WALL / 2, DOOR[0]),
        (6.0 - WALL / 2, DOOR[1], 6.0 + WALL / 2, H),
    ]
    for wall in walls:
        box(img, *wall)
    overlay = yaml.safe_load((HERE.parent / "doorway_flat.yaml").read_text())
    for obj in overlay["objects"]:
        if obj.get("laser_visible", True):
            (cx, cy), (sx, sy) = obj["center"], obj["size"]
            box(img, cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2)
    Image.fromarray(img).save(HERE / "doorway_flat.pgm")
    (HERE / "doorway_flat.yaml").write_text(
        "image: doorway_flat.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )


if __name__ == "__main__":
    main()
