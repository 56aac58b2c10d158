"""Render generated homes (lim2n.envs.generator) in a grid, each titled by its name and size.

.venv/bin/python scripts/generator_gallery.py --out docs/images/generated_homes.png --seeds 0..15
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lim2n.envs.config import RenderConfig
from lim2n.envs.generator import generate_home
from lim2n.envs.render import Renderer
from lim2n.envs.world import World, WorldConfig


def seeds_of(text: str) -> list[int]:
    """``0..15`` or ``1,5,9`` as a list of seeds."""
    if ".." in text:
        lo, hi = text.split("..")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def panel(seed: int) -> tuple[np.ndarray, str]:
    """Home ``seed`` drawn by the env's renderer (RGB) and its title."""
    m = generate_home(seed)
    world = World(WorldConfig(num_squares=0, num_segments=0), m)
    renderer = Renderer(world, RenderConfig(pixels_per_metre=40))
    renderer._draw_background()
    img = np.ascontiguousarray(renderer._background[:, :, ::-1])
    people = ", ".join(p.name for p in m.people)
    title = f"{m.name}: {m.width:g} x {m.height:g} m, {len(m.regions)} rooms ({people})"
    return img, title


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs/images/generated_homes.png"))
    ap.add_argument("--seeds", default="0..15")
    args = ap.parse_args()
    seeds = seeds_of(args.seeds)
    t = time.perf_counter()
    panels = [panel(s) for s in seeds]
    print(f"{len(seeds)} homes generated and drawn in {time.perf_counter() - t:.2f} s")
    cols = math.ceil(math.sqrt(len(panels)))
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 5.5 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (img, title) in zip(axes.flat, panels, strict=False):
        ax.imshow(img)
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=80)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
