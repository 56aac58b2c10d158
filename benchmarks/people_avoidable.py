"""Replay a benchmark run's collisions with people, and say whether the robot could have kept clear.

Run: ``python benchmarks/people_avoidable.py OUT [--scenario crowd] [--seeds 5] [--env
KEY=VALUE]`` with OUT a folder that ``python evaluate.py --out OUT --method lim2n --env
shield.enabled=true`` wrote (``--env`` as OUT was run; the default is that monitor).
Each ``lim2n`` episode of OUT that ended in a collision with a person (seeds below
``--seeds``) is played again as the benchmark played it (the same env, settings and seed;
an episode that does not end the same way is counted and skipped), recording every step.
For each collision it prints, and then tallies:

- what the people monitor did over the last 3 s: ``-`` let the policy's command through,
  ``s`` slowed it, ``t`` turned aside, ``b`` backed up, ``X`` none of the commands it weighs
  kept ``shield.margin`` to everyone in its constant-velocity prediction and (for a turn
  aside) ``shield.wall_margin`` to the scan, so it drove the one with the largest predicted
  gap;
- how far the person who was hit ended from where the monitor predicted them 1 s and 2 s
  before (constant velocity);
- whether, from 1, 2 and 3 s before the contact, some command the robot can drive
  (``v`` in 0, 1/4 .. 1 of ``v_max`` and ``w`` in -1, -1/2 .. 1 of ``w_max``), held, or
  changed once half way, keeps every body clear (gap above 0) of the people's *recorded*
  paths (extrapolated at their last velocity for 1 s past the contact) and of the points of
  that moment's merged scan that are not on a person (walls, furniture and the told
  constraints, which the robot must keep out of too). The recorded paths are the people's
  answer to what the robot really did; their model would have reacted to another path, so
  this says whether the contact was physically avoidable, not what a monitor could have
  known. The scan sees only what is in view, so walls hidden from it do not count.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from monitor_traces import benchmark_episode  # beside this script: the benchmark's episode

import lim2n  # noqa: F401  (registers the envs)
from lim2n.envs.robot import RobotConfig
from lim2n.envs.shield import (
    _person_gaps,
    _wall_gaps,
    people_ahead,
    predict,
    scan_points,
    shield_state,
)

LEADS = (1.0, 2.0, 3.0)  # s before the contact the escape search starts from
TAIL = 1.0  # s past the contact an escape must stay clear
ERRORS = (1.0, 2.0)  # s ahead of the contact the monitor's guess of the person is checked
WINDOW = 3.0  # s of the monitor's doings printed before each contact


@dataclass
class Replay:
    """One episode played again: every step's record, and how it ended."""

    rec: list[dict[str, Any]]
    info: dict[str, Any]
    robot: RobotConfig
    dt: float


def commands(robot: RobotConfig) -> np.ndarray:
    """The constant commands the escape search drives, rows ``(v, 0, w)``."""
    v = [s * robot.v_max for s in (0.0, 0.25, 0.5, 0.75, 1.0)]
    if robot.v_min < 0:
        v += [s * robot.v_min for s in (0.5, 1.0)]
    w = [s * robot.w_max for s in (-1.0, -0.5, 0.0, 0.5, 1.0)]
    return np.array([(a, 0.0, b) for a in v for b in w])


def escapes(rec: list[dict[str, Any]], c: int, lead: int, robot: RobotConfig, dt: float) -> dict:
    """From step ``c - lead``: does a held command, or one changed once half way, keep clear
    of the recorded people (to ``TAIL`` s past ``c``) and of that step's walls?"""
    start = rec[c - lead]
    steps = lead + max(1, round(TAIL / dt))
    last = rec[-1]
    people = [
        rec[k]["pxy"] if k < len(rec) else last["pxy"] + (k - len(rec) + 1) * dt * last["pv"]
        for k in range(c - lead + 1, c - lead + 1 + steps)
    ]  # past the record the people walk on at their last velocity
    cmds = commands(robot)
    half = lead // 2
    pairs = list(itertools.product(range(len(cmds)), repeat=2))
    plan = np.empty((len(pairs), steps, 3))
    for i, (a, b) in enumerate(pairs):
        plan[i, :half], plan[i, half:] = cmds[a], cmds[b]
    path = predict(robot, start["pose"], start["vel"], plan, steps, dt)
    clear = _person_gaps(path, np.array(people), robot.radius + start["pr"]).min(axis=1) > 0.0
    if len(start["walls"]):
        clear &= _wall_gaps(path, start["walls"]) - robot.radius > 0.0
    held = np.array([a == b for a, b in pairs])
    return {"held": bool(clear[held].any()), "changed": bool(clear.any())}


def replay(env: Any, act: Any, seed: int, options: dict[str, Any]) -> Replay:
    """The episode of ``env`` at ``seed`` with reset ``options``, driven by ``act``, every
    step recorded."""
    u = env.unwrapped
    cfg, robot, dt = u.config.shield, u.config.robot, u.config.dt
    obs, info = env.reset(seed=seed, options=options)
    rec: list[dict[str, Any]] = []
    while True:
        action = act(obs)
        r, crowd = u.robot, u.crowd
        pxy = np.asarray(crowd.positions, np.float64).reshape(-1, 2)
        pv = np.asarray(crowd.velocities, np.float64).reshape(-1, 2)
        pr = np.asarray(crowd.radii, np.float64).reshape(-1)
        if rec and len(pxy) != len(rec[0]["pxy"]):
            raise SystemExit(
                f"people_avoidable: the head count changed mid-episode ({len(rec[0]['pxy'])} "
                f"-> {len(pxy)}) at seed {seed}; it assumes a "
                "fixed crowd, as the benchmark's"
            )
        kept = True
        if cfg.enabled and len(pxy):
            # The monitor's own answer (a pure function of this state, as the env calls it),
            # and whether it keeps the margin in the monitor's prediction.
            out, _ = shield_state(cfg, u, r.twist(np.asarray(action)), dt)
            ahead = people_ahead(cfg.horizon, dt, pxy, pv)
            path = predict(robot, r.pose, (r.v, r.vy, r.w), np.array([out]), len(ahead), dt)
            kept = bool(_person_gaps(path, ahead, robot.radius + pr).min() >= cfg.margin)
        pts = scan_points(u)
        if len(pxy) and len(pts):
            # The scan's hits on people are not walls: the people are checked on their paths.
            d = np.hypot(pts[:, None, 0] - pxy[None, :, 0], pts[:, None, 1] - pxy[None, :, 1])
            pts = pts[(d > pr[None, :] + 0.05).all(axis=1)]
        rec.append(
            {"pose": tuple(r.pose), "vel": (r.v, r.vy, r.w), "pxy": pxy, "pv": pv, "pr": pr,
             "walls": pts, "kept": kept}
        )  # fmt: skip
        obs, _, terminated, truncated, info = env.step(action)
        rec[-1]["shield"] = info.get("shield", "")
        if terminated or truncated:
            return Replay(rec, info, robot, dt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="a folder evaluate.py wrote")
    parser.add_argument("--scenario", default="crowd")
    parser.add_argument("--seeds", type=int, default=5, help="episodes with seed below this")
    parser.add_argument("--model", default="models/sac_lim2n.zip")
    parser.add_argument(
        "--env",
        action="append",
        metavar="KEY=VALUE",
        help="the --env settings OUT was run with (default: shield.enabled=true)",
    )
    args = parser.parse_args()
    settings = args.env or ["shield.enabled=true"]
    episodes = json.loads((args.out / "episodes.json").read_text())
    if isinstance(episodes, dict):
        episodes = episodes.get("episodes", [])
    hits = [
        e
        for e in episodes
        if e.get("scenario") == args.scenario
        and e.get("method") == "lim2n"
        and e.get("collision_pedestrian")
        and int(e.get("seed", 0)) < args.seeds
    ]
    print(
        f"{len(hits)} collisions with people in {args.out} ({args.scenario}, seeds < "
        f"{args.seeds}); env settings {settings}"
    )
    tally: Counter[str] = Counter()
    errors: dict[float, list[float]] = {ahead: [] for ahead in ERRORS}
    stretches: list[float] = []
    for e in hits:
        env, act, options = benchmark_episode(
            args.model, args.scenario, e["map"], str(e["test"]), settings
        )
        played = replay(env, act, int(e["seed"]), options)
        rec, robot, dt = played.rec, played.robot, played.dt
        if not played.info.get("collision_pedestrian"):
            tally["replayed differently (skipped)"] += 1
            continue
        tally["collisions"] += 1
        c = len(rec) - 1
        window, second = round(WINDOW / dt), round(1.0 / dt)
        did = "".join(
            ((x.get("shield") or "-")[0] if x["kept"] else "X")
            for x in rec[max(0, c + 1 - window) :]
        )
        tally["no command kept the margin in the last 1 s"] += "X" in did[-second:]
        tally[f"nor at any step of the last {WINDOW:g} s"] += did == "X" * window
        # The unbroken stretch before the contact in which nothing kept the margin.
        stretch = next((k for k in range(c, -1, -1) if rec[k]["kept"]), -1)
        stretches.append((c - stretch) * dt)
        where = rec[c]["pxy"]
        hit = int(np.argmin(np.hypot(*(where - np.asarray(rec[c]["pose"][:2])).T)))
        err = {}
        for ahead in errors:
            k = c - round(ahead / dt)
            if k >= 0:
                guess = rec[k]["pxy"][hit] + (c - k) * dt * rec[k]["pv"][hit]
                err[ahead] = float(np.hypot(*(guess - where[hit])))
                errors[ahead].append(err[ahead])
        found = {s: escapes(rec, c, round(s / dt), robot, dt) for s in LEADS if c >= round(s / dt)}
        for lead, f in found.items():
            tally[f"from {lead:g} s: avoidable held"] += f["held"]
            tally[f"from {lead:g} s: avoidable changed once"] += f["changed"]
            tally[f"from {lead:g} s: episodes"] += 1
        cells = " ".join(
            f"{lead:g}s:{'H' if f['held'] else ('C' if f['changed'] else '-')}"
            for lead, f in found.items()
        )
        errs = " ".join(f"{ahead:g}s {v:.2f} m" for ahead, v in err.items())
        print(
            f"{e['map']:13s} {e['test']!s:6s} seed {e['seed']:3d}  {did:30s}  "
            f"error {errs:20s}  escape {cells}",
            flush=True,
        )
    print(", ".join(f"{k}: {v}" for k, v in tally.items()))
    if stretches:
        print(
            f"the last stretch in which no command kept the margin, up to the contact: median "
            f"{statistics.median(stretches):.1f} s, shortest {min(stretches):.1f} s"
        )
    for ahead, v in errors.items():
        if v:
            print(
                f"the person's distance from the monitor's {ahead:g} s prediction: median "
                f"{statistics.median(v):.2f} m, 90th pct {np.percentile(v, 90):.2f} m"
            )


if __name__ == "__main__":
    main()
