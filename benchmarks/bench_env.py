"""Env and lidar speed: steps/s through gym.make, scans/s for numba vs numpy vs IR-SIM.

Run: ``python benchmarks/bench_env.py`` (one process, one core; about a minute).
Every peer runs in this same process on the same scene, so the ratios are like for like.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

# One core, like one training worker; must be set before numpy/numba load.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import lim2n  # noqa: E402
from lim2n.envs.lidar import Lidar, LidarConfig, cast_rays_reference  # noqa: E402
from lim2n.envs.world import World, WorldConfig  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))


def rate(fn: Callable[[], object], seconds: float) -> float:
    """Calls per second of ``fn`` over about ``seconds`` (after a warm-up call)."""
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        for _ in range(20):
            fn()
        n += 20
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return n / elapsed


def random_scene(n_segments: int, seed: int = 0) -> np.ndarray:
    """A 10 x 8 m room (4 walls) plus random segments 0.3-1.5 m long."""
    rng = np.random.default_rng(seed)
    walls = np.array([[0, 0, 10, 0], [10, 0, 10, 8], [10, 8, 0, 8], [0, 8, 0, 0]], float)
    centre = rng.uniform([0.5, 0.5], [9.5, 7.5], (n_segments - 4, 2))
    angle = rng.uniform(0, np.pi, n_segments - 4)
    half = 0.5 * rng.uniform(0.3, 1.5, n_segments - 4)
    d = np.stack([np.cos(angle), np.sin(angle)], 1) * half[:, None]
    return np.concatenate([walls, np.concatenate([centre - d, centre + d], 1)])


def bench_scans(name: str, segments: np.ndarray, seconds: float) -> dict[str, float]:
    cfg = LidarConfig()
    lidar = Lidar(cfg)
    rng = np.random.default_rng(1)
    poses = [(rng.uniform(1, 9), rng.uniform(1, 7), rng.uniform(-3, 3)) for _ in range(64)]
    it = iter(range(10**12))

    def pose() -> tuple[float, float, float]:
        return poses[next(it) % len(poses)]

    out = {
        "numba": rate(lambda: lidar.scan(pose(), segments), seconds),
        "numpy": rate(
            lambda: cast_rays_reference(
                pose(), segments, num_beams=cfg.num_beams, range_max=cfg.range_max
            ),
            seconds,
        ),
    }
    try:
        from irsim_peer import make_irsim_scan

        irsim = make_irsim_scan(
            segments, np.zeros((0, 3)), cfg.num_beams, cfg.range_min, cfg.range_max
        )
    except Exception as exc:  # a peer that cannot run is reported, not fatal
        print(f"  IR-SIM peer failed: {exc}", file=sys.stderr)
        irsim = None
    if irsim is not None:
        out["ir-sim"] = rate(lambda: irsim(pose()), seconds)
    print(f"\nLidar scans/s, 360 beams, {name} ({segments.shape[0]} segments)")
    for k, v in out.items():
        print(f"  {k:8s} {v:10.0f} scans/s  {1e6 / v:8.1f} us/scan  {out['numba'] / v:6.1f}x")
    return out


def bench_env(
    seconds: float, pedestrians: int, constraints: bool = True, shield: bool = False
) -> dict[str, float]:
    cfg: dict[str, Any] = {"pedestrians": {"count": pedestrians}}
    if not constraints:
        cfg["constraints"] = {"probability": 0.0}
    if shield:
        cfg["shield"] = {"enabled": True}
    env = gym.make("lim2n/Nav-v0", config=cfg)
    env.reset(seed=0)
    # Random actions drawn up front: the figure is the env's cost, not the sampler's.
    actions = np.random.default_rng(0).uniform(-1, 1, (4096, 2)).astype(np.float32)
    state = {"episodes": 0, "steps": 0}

    def step() -> None:
        action = actions[state["steps"] % len(actions)]
        _, _, terminated, truncated, _ = env.step(action)
        state["steps"] += 1
        if terminated or truncated:
            state["episodes"] += 1
            env.reset()

    steps = rate(step, seconds)
    resets = rate(env.reset, seconds / 2)
    forward = gym.make("lim2n/Nav-v0", config={**cfg, "max_steps": 10**9})
    forward.reset(seed=0)
    still = np.array([-1.0, 0.0], np.float32)  # standing still: no resets, the pure step cost
    pure = rate(lambda: forward.step(still), seconds)
    length = state["steps"] / max(1, state["episodes"])
    what = "random constraints" if constraints else "no constraints"
    what += ", people monitor on" if shield else ""
    print(
        f"\nEnv lim2n/Nav-v0 through gym.make, {pedestrians} pedestrians, {what}"
        " (360-beam scan, Dict obs)"
    )
    print(
        f"  random actions, resets included   {steps:10.0f} steps/s  {1e6 / steps:7.1f} us/step"
        f"  (mean episode {length:.0f} steps)"
    )
    print(f"  step alone (no episode ends)      {pure:10.0f} steps/s  {1e6 / pure:7.1f} us/step")
    print(f"  reset (new random obstacles)      {resets:10.0f} resets/s {1e6 / resets:7.1f} us")
    return {"steps": steps, "pure": pure, "resets": resets}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    args = parser.parse_args()
    print(f"lim2n {lim2n.__version__} | Python {platform.python_version()} | {platform.machine()}")
    print(f"CPU: {_cpu_name()} | numpy {np.__version__} | one thread")
    synthetic = bench_scans("random scene", random_scene(60), args.seconds)
    world = World(WorldConfig())
    layout = world.reset(np.random.default_rng(0))
    bench_scans("apartment map + random obstacles", layout.segments, args.seconds)
    # The foundation's world (no people, no constraints), then the default and a crowd.
    bare = bench_env(args.seconds, 0, constraints=False)
    envs = {n: bench_env(args.seconds, n) for n in (0, 4, 20)}
    numpy_scan_us = 1e6 / synthetic["numpy"]
    print(
        f"\nCost of one env step relative to one numpy 360-beam scan of 60 segments "
        f"({numpy_scan_us:.0f} us; the foundation's target: < 0.25 without people or "
        "constraints):"
    )
    rows = [("0 pedestrians, no constraints", bare)]
    rows += [(f"{n} pedestrians, random constraints", e) for n, e in envs.items()]
    for name, e in rows:
        print(
            f"  {name:34s} random actions {(1e6 / e['steps']) / numpy_scan_us:.3f}, "
            f"step alone {(1e6 / e['pure']) / numpy_scan_us:.3f}"
        )
    base = 1e6 / envs[0]["pure"]
    print(
        "How the step cost grows with pedestrians (step alone): "
        + ", ".join(f"{n}: +{1e6 / e['pure'] - base:.0f} us" for n, e in envs.items() if n)
    )
    watched = {n: bench_env(args.seconds, n, shield=True) for n in (4, 10)}
    plain = {4: envs[4], 10: bench_env(args.seconds, 10)}
    print(
        "What the people monitor (shield.enabled) adds to a step (step alone): "
        + ", ".join(
            f"{n} pedestrians: +{1e6 / w['pure'] - 1e6 / plain[n]['pure']:.0f} us "
            f"({plain[n]['pure'] / w['pure']:.2f}x the step time)"
            for n, w in watched.items()
        )
    )


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


if __name__ == "__main__":
    main()
