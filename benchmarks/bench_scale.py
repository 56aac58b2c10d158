"""The same benchmark sweep three ways: the local process pool, a local Ray runtime, and a
two-CPU Ray cluster on this machine (``ray start --head``, stopped after).

Run: ``python benchmarks/bench_scale.py [--episodes 4] [--workers 2]``. Each way runs
``evaluate.py`` as its own process, start-up included, on the same sweep (apartment and
studio, Static and Pedestrian, the eight tests, the three methods); printed: wall time of
each, its ratio to the pool, and whether its ``summary.json`` is the pool's, byte for byte.
It refuses to run while another Ray cluster runs here (its ``ray stop`` would end it).
"""

from __future__ import annotations

import argparse
import filecmp
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lim2n.cluster import cannot_start_here, cluster_here  # noqa: E402


def run(argv: list[str]) -> float:
    """Wall seconds of ``evaluate.py argv`` (which must succeed)."""
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), *argv, "--no-progress"],
        check=True,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4, help="per map, scenario, test, method")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    refused = cannot_start_here()  # before the pool's and the local runtime's runs
    if refused:
        print(f"bench_scale.py: {refused}")
        return 2
    sweep = [
        "--map", "apartment", "studio", "--scenario", "static", "pedestrian",
        "--episodes", str(args.episodes), "--workers", str(args.workers),
    ]  # fmt: skip
    n = 2 * 2 * 8 * 3 * args.episodes
    print(f"sweep: {n} episodes (2 maps x 2 scenarios x 8 tests x 3 methods x {args.episodes})")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        times = {"process pool": run([*sweep, "--out", str(out / "pool")])}
        times["Ray, local runtime"] = run([*sweep, "--out", str(out / "local"), "--ray", "local"])
        t0 = time.perf_counter()
        with cluster_here(cpus=args.workers) as (address, _):
            started = time.perf_counter() - t0
            times[f"Ray cluster ({args.workers} CPUs)"] = run(
                [*sweep, "--out", str(out / "cluster"), "--ray", address]
            )
        base = times["process pool"]
        for (name, wall), folder in zip(times.items(), ("pool", "local", "cluster"), strict=True):
            same = filecmp.cmp(out / "pool" / "summary.json", out / folder / "summary.json", False)
            print(
                f"  {name:26s} {wall:7.1f} s  {wall / base:5.2f}x the pool  "
                f"{n / wall:5.1f} episodes/s  summary {'identical' if same else 'DIFFERS'}"
            )
        print(f"  (starting the cluster, before its run: {started:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
