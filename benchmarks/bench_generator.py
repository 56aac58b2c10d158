"""The procedural home generator: time per home, distinct layouts, redraws and contents.

Run: ``python benchmarks/bench_generator.py [--homes 1000]``. Generates seeds 0..N-1 (after
one warm-up home), and prints the time per home (generation with its validity check), how
many layouts are distinct, how many checks each home needed (1 = the first draw passed),
and what the homes hold: regions, laser-visible objects, hazards, wall segments, homes with
a hallway and L-shaped homes (rooms covering less than the whole rectangle).
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--homes", type=int, default=1000)
    args = parser.parse_args()

    import lim2n.envs.generator as gen

    checks: collections.Counter[str] = collections.Counter()
    check = gen.check_home

    def counting(home, rooms, cfg=None):  # type: ignore[no-untyped-def]
        checks[home.name] += 1
        return check(home, rooms, cfg)

    gen.check_home = counting  # count the draws without changing what is generated
    gen.generate_home(0)
    t = time.perf_counter()
    homes = [gen.generate_home(s) for s in range(args.homes)]
    dt = time.perf_counter() - t
    n = len(homes)
    print(f"{n} homes in {dt:.1f} s: {1000 * dt / n:.1f} ms per home")
    print(
        "checks per home:", dict(sorted(collections.Counter(checks[h.name] for h in homes).items()))
    )
    layouts = {
        (h.width, h.height, tuple(w.round(3).tobytes() for w in h.walls),
         tuple((o.name, o.polygon.round(3).tobytes()) for o in h.objects))
        for h in homes
    }  # fmt: skip
    print(f"distinct layouts: {len(layouts)} of {n}")
    print(
        "regions per home:",
        dict(sorted(collections.Counter(len(h.regions) for h in homes).items())),
    )
    visible = np.mean([sum(o.laser_visible for o in h.objects) for h in homes])
    hazards = np.mean([sum(not o.laser_visible for o in h.objects) for h in homes])
    walls = np.mean([len(h.walls) for h in homes])
    print(
        f"per home: {visible:.1f} laser-visible objects, {hazards:.1f} hazards, {walls:.1f} walls"
    )
    hall = sum(any(r.name == "hallway" for r in h.regions) for h in homes)
    covered = [
        sum(float(np.prod(r.polygon.max(0) - r.polygon.min(0))) for r in h.regions) for h in homes
    ]
    l_shaped = sum(c < h.width * h.height - 1e-6 for c, h in zip(covered, homes, strict=True))
    print(f"with a hallway: {hall}; L-shaped: {l_shaped}")


if __name__ == "__main__":
    main()
