"""Benchmark lim2n's pedestrian cores (SFM, ORCA) against PySocialForce on one shared scene."""

from __future__ import annotations

import argparse
import contextlib
import io
import logging
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lim2n.envs.orca import OrcaCrowd, segments_to_obstacles
from lim2n.envs.sfm import SocialForceModel

FloatArray = npt.NDArray[np.float64]

DT = 0.1
RADIUS = 0.3
V_PREF = 1.2
ARRIVED = 0.5  # m; PySocialForce stops an agent within 0.5 m of its goal, so both use that

# A 10 x 8 m room centred on the origin plus a few interior walls, as x0, y0, x1, y1.
ROOM = np.array([[-5, -4, 5, -4], [5, -4, 5, 4], [5, 4, -5, 4], [-5, 4, -5, -4]], dtype=float)
INTERIOR = np.array(
    [[-2.0, 2.5, -0.5, 2.5], [0.5, -2.5, 2.0, -2.5], [0.0, -0.6, 0.0, 0.6], [3.0, 1.0, 3.8, 1.8]]
)
SEGMENTS = np.vstack([ROOM, INTERIOR])

# PySocialForce reads its settings from a TOML file. Its pedestrian state reads step_width
# (its time step, 0.4 s if unset), agent_radius, tau and max_speed_multiplier from the top
# level of the file, not from [scene] where its own default file lists them, so they go at
# the top. Groups off (we have none); its default forces otherwise.
PSF_CONFIG = f"""
step_width = {DT}
agent_radius = {RADIUS}
max_speed_multiplier = 1.3
tau = 0.5
resolution = 10

[scene]
enable_group = false
"""


def _segment_distance(points: FloatArray, seg: FloatArray) -> FloatArray:
    a = seg[None, :, :2]
    ab = seg[None, :, 2:] - seg[None, :, :2]
    t = np.clip(np.sum((points[:, None] - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0, 1)
    closest = a + t[..., None] * ab
    dist: FloatArray = np.linalg.norm(points[:, None] - closest, axis=-1).min(axis=1)
    return dist


def make_scene(n: int, seed: int) -> tuple[FloatArray, FloatArray]:
    """Two crossing flows: starts near the west/east walls, goals on the opposite side.

    The start and goal bands widen with n (2.3 m up to 4 m) so that larger crowds still fit
    with 0.7 m between centres; raises ValueError when they cannot.
    """
    rng = np.random.default_rng(seed)
    width = min(4.0, max(2.3, 0.115 * n))

    def sample(west: bool, taken: list[FloatArray]) -> None:
        for _ in range(20_000):
            x = rng.uniform(-4.5, -4.5 + width) if west else rng.uniform(4.5 - width, 4.5)
            p = np.array([x, rng.uniform(-3.5, 3.5)])
            if _segment_distance(p[None], SEGMENTS)[0] < 0.6:
                continue
            if all(np.linalg.norm(p - q) > 0.7 for q in taken):
                taken.append(p)
                return
        raise ValueError(f"cannot place {n} agents 0.7 m apart in the room; use fewer --agents")

    starts: list[FloatArray] = []
    goals: list[FloatArray] = []
    for i in range(n):
        west = i % 2 == 0
        sample(west, starts)
        sample(not west, goals)
    return np.array(starts), np.array(goals)


def _unit(v: FloatArray) -> FloatArray:
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    out: FloatArray = v / np.maximum(norm, 1e-12)
    return out


def import_pysocialforce() -> Any:
    """Import PySocialForce without its side effects, or return None if it is missing.

    On import it opens ``file.log`` in the working directory and sets the root logger to
    DEBUG with a console handler (which floods stderr with numba's compiler log), so import
    it from a scratch directory and undo the logging changes.
    """
    if "pysocialforce" in sys.modules:
        return sys.modules["pysocialforce"]
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    cwd = os.getcwd()
    try:
        with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stderr(io.StringIO()):
            os.chdir(tmp)
            try:
                import pysocialforce
            finally:
                os.chdir(cwd)
                for h in root.handlers[:]:
                    if h not in handlers:
                        root.removeHandler(h)
                        h.close()
                root.setLevel(level)
    except ImportError as exc:
        print(f"PySocialForce not importable ({exc}); pip install pysocialforce", file=sys.stderr)
        return None
    return pysocialforce


def run_ours(kind: str, starts: FloatArray, goals: FloatArray, steps: int) -> FloatArray:
    """Trajectory (steps + 1, N, 2) of our SFM or ORCA from the shared initial state."""
    n = len(starts)
    vel0 = _unit(goals - starts) * (V_PREF / 1.3)
    if kind == "sfm":
        sfm = SocialForceModel()

        def step(p: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
            return sfm.step(p, v, goals, np.full(n, V_PREF), np.full(n, RADIUS), SEGMENTS, DT)
    else:
        orca = OrcaCrowd(segments_to_obstacles(SEGMENTS))

        def step(p: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
            return orca.step(p, v, goals, np.full(n, V_PREF), np.full(n, RADIUS), DT)

    pos, vel = starts.copy(), vel0
    traj = [pos]
    for _ in range(steps):
        pos, vel = step(pos, vel)
        traj.append(pos)
    return np.stack(traj)


def run_psf(starts: FloatArray, goals: FloatArray, steps: int) -> FloatArray | None:
    """Trajectory of PySocialForce's default model on the same scene, or None if missing."""
    psf = import_pysocialforce()
    if psf is None:
        return None
    # PySocialForce's desired speed is max_speed_multiplier x the initial speed, so start at
    # V_PREF / 1.3 to give it the same desired speed as ours.
    vel0 = _unit(goals - starts) * (V_PREF / 1.3)
    state = np.hstack([starts, vel0, goals])
    # Its obstacles are (x_start, x_end, y_start, y_end): note the order.
    obstacles = [[s[0], s[2], s[1], s[3]] for s in SEGMENTS.tolist()]
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "psf.toml"
        cfg.write_text(PSF_CONFIG)
        with contextlib.redirect_stdout(io.StringIO()):
            sim = psf.Simulator(state, groups=None, obstacles=obstacles, config_file=str(cfg))
    traj = [starts.copy()]
    for _ in range(steps):
        sim.step()
        traj.append(sim.peds.pos().copy())
    return np.stack(traj)


def time_it(fn: Callable[[], Any], min_seconds: float) -> float:
    """Best wall-clock seconds of one call, repeating until min_seconds have passed."""
    best = math.inf
    spent = 0.0
    while spent < min_seconds or best is math.inf:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        spent += dt
    return best


def summary(name: str, traj: FloatArray, goals: FloatArray) -> dict[str, float]:
    travelled = np.linalg.norm(np.diff(traj, axis=0), axis=-1).sum(axis=0)
    dist = np.linalg.norm(traj - goals[None], axis=-1)
    arrived = dist < ARRIVED
    first = np.where(arrived.any(axis=0), arrived.argmax(axis=0), -1)
    reached = first >= 0
    t_goal = float(first[reached].mean() * DT) if reached.any() else math.nan
    centre = np.linalg.norm(traj[:, :, None] - traj[:, None], axis=-1)
    n = traj.shape[1]
    centre[:, np.arange(n), np.arange(n)] = np.inf
    wall = np.array([_segment_distance(p, SEGMENTS).min() for p in traj])
    out = {
        "travelled": float(travelled.mean()),
        "reached": float(reached.mean()),
        "t_goal": t_goal,
        "min_centre": float(centre.min()),
        "min_wall": float(wall.min()),
    }
    print(
        f"  {name:<14} mean path {out['travelled']:5.2f} m | reached {100 * out['reached']:5.1f} %"
        f" | mean time to goal {out['t_goal']:5.2f} s | closest pair {out['min_centre']:.2f} m"
        f" (2r = {2 * RADIUS:.2f}) | closest wall {out['min_wall']:.2f} m (r = {RADIUS:.2f})"
    )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--agents", type=int, default=20, help="pedestrians (default 20)")
    parser.add_argument("--steps", type=int, default=300, help="steps of dt = 0.1 s (300)")
    parser.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    parser.add_argument("--compare-steps", type=int, default=50, help="steps for deviation")
    parser.add_argument("--min-seconds", type=float, default=3.0, help="timing budget per model")
    args = parser.parse_args(argv)
    if args.agents < 1 or args.steps < 1:
        parser.error("--agents and --steps must be >= 1")

    try:
        starts, goals = make_scene(args.agents, args.seed)
    except ValueError as exc:
        parser.error(str(exc))
    print(
        f"scene: {args.agents} agents, 10 x 8 m room + {len(INTERIOR)} interior walls "
        f"({len(SEGMENTS)} segments), dt = {DT} s, {args.steps} steps, r = {RADIUS} m, "
        f"v_pref = {V_PREF} m/s"
    )

    # Warm up: numba compiles (or loads its cache) on the first call; PySocialForce jits too.
    run_ours("sfm", starts, goals, 2)
    run_ours("orca", starts, goals, 2)
    have_psf = run_psf(starts, goals, 2) is not None

    results: dict[str, FloatArray] = {}

    def timed(name: str, fn: Callable[[], FloatArray | None]) -> float:
        holder: list[FloatArray | None] = []
        seconds = time_it(lambda: holder.append(fn()), args.min_seconds)
        traj = holder[-1]
        if traj is not None:
            results[name] = traj
        return float(args.steps / seconds)

    sfm_rate = timed("lim2n SFM", lambda: run_ours("sfm", starts, goals, args.steps))
    orca_rate = timed("lim2n ORCA", lambda: run_ours("orca", starts, goals, args.steps))
    psf_rate = (
        timed("PySocialForce", lambda: run_psf(starts, goals, args.steps)) if have_psf else math.nan
    )

    print("\nsteps per second (whole crowd per step, best run; shared machine, so indicative):")
    print(f"  lim2n SFM      {sfm_rate:10.0f}")
    if have_psf:
        print(f"  PySocialForce  {psf_rate:10.0f}")
        ratio = sfm_rate / psf_rate
        verdict = "meets" if ratio >= 5.0 else "MISSES"
        print(f"  ratio SFM / PySocialForce = {ratio:.1f}x ({verdict} the 5x target)")
    print(f"  lim2n ORCA     {orca_rate:10.0f}  (RVO2 via pyrvo)")

    print(
        f"\ntrajectories over {args.steps} steps ({args.steps * DT:.0f} s), goal reached = "
        f"within {ARRIVED} m:"
    )
    for name, traj in results.items():
        summary(name, traj, goals)

    if have_psf:
        k = min(args.compare_steps, args.steps)
        ours, theirs = results["lim2n SFM"], results["PySocialForce"]
        dev = np.linalg.norm(ours[: k + 1] - theirs[: k + 1], axis=-1)
        path = np.linalg.norm(np.diff(theirs[: k + 1], axis=0), axis=-1).sum(axis=0).mean()
        print(
            f"\nSFM vs PySocialForce over the first {k} steps ({k * DT:.1f} s): mean position "
            f"deviation {dev.mean():.3f} m, max {dev.max():.3f} m, final mean "
            f"{dev[-1].mean():.3f} m (PySocialForce walked {path:.2f} m on average)."
        )
        print(
            "  Different models (ours: circular exponential repulsion with anisotropy and a\n"
            "  keep-right bias; PySocialForce: Moussaïd et al.'s velocity-dependent social\n"
            "  force and sampled-point walls), so similar paths are expected, not equal ones."
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
