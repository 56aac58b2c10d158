"""Writes flat.pgm / flat.yaml (and the negated pair): a hand-made Nav2 map for the tests.

A 6 x 3 m flat at 0.05 m with its lower-left corner at (-1.0, -0.5) in the map frame: a
corridor along the bottom (y -0.5..0.7) and two rooms above it, a kitchen (x -1..2) and a
bedroom (x 2..5), each with a 0.8 m door onto the corridor. Walls are 0.1 m thick. The
top-right corner (x 4..5, y 2..2.5) was never explored: unknown. Run: python make_flat.py
"""

from pathlib import Path

import numpy as np
from PIL import Image

RES, X0, Y0, W, H = 0.05, -1.0, -0.5, 6.0, 3.0
FREE, OCC, UNKNOWN = 254, 0, 205


def box(img: np.ndarray, x0: float, y0: float, x1: float, y1: float, value: int) -> None:
    """Fill map-frame box [x0, x1] x [y0, y1] (row 0 at the top of the image)."""
    rows = img.shape[0]
    c0, c1 = round((x0 - X0) / RES), round((x1 - X0) / RES)
    r0, r1 = rows - round((y1 - Y0) / RES), rows - round((y0 - Y0) / RES)
    img[r0:r1, c0:c1] = value


def main() -> None:
    img = np.full((round(H / RES), round(W / RES)), FREE, dtype=np.uint8)
    t = 0.1
    for x0, y0, x1, y1 in [
        (-1.0, -0.5, 5.0, -0.5 + t),  # outer walls
        (-1.0, 2.5 - t, 5.0, 2.5),
        (-1.0, -0.5, -1.0 + t, 2.5),
        (5.0 - t, -0.5, 5.0, 2.5),
        (-1.0, 0.7, 0.2, 0.7 + t),  # corridor wall, kitchen door x 0.2..1.0
        (1.0, 0.7, 3.0, 0.7 + t),  # bedroom door x 3.0..3.8
        (3.8, 0.7, 5.0, 0.7 + t),
        (2.0 - t / 2, 0.7, 2.0 + t / 2, 2.5),  # between the rooms
    ]:
        box(img, x0, y0, x1, y1, OCC)
    box(img, 4.0, 2.0, 5.0, 2.5, UNKNOWN)
    here = Path(__file__).parent
    Image.fromarray(img).save(here / "flat.pgm")
    Image.fromarray(255 - img).save(here / "flat_negate.pgm")
    meta = "resolution: 0.05\norigin: [-1.0, -0.5, 0.0]\n"
    meta += "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    (here / "flat.yaml").write_text(f"image: flat.pgm\nmode: trinary\n{meta}negate: 0\n")
    (here / "flat_negate.yaml").write_text(f"image: flat_negate.pgm\n{meta}negate: 1\n")


if __name__ == "__main__":
    main()
