"""Could the robot have kept off the person who hit it? A benchmark run's collisions, replayed.

Run: ``python benchmarks/people_avoidable.py OUT [--scenario crowd] [--seeds 5] [--env
KEY=VALUE]`` with OUT a folder that ``python evaluate.py --out OUT --method lim2n --env
shield.enabled=true`` wrote (``--env`` as OUT was run; the default is that monitor).
Each ``lim2n`` episode of OUT that ended in a collision with a person (seeds below
``--seeds``) is played again as the benchmark played it (the same env, settings and seed;
an episode that does not end the same way is counted and skipped), recording every step.
For each collision it prints, and then tallies:

- what the people monitor did over the last 3 s: ``-`` let the policy's command through,
  ``s`` slowed it, ``t`` turned aside, ``b`` backed up, ``X`` no command it weighs kept
  ``shield.margin`` to everyone in its constant-velocity prediction (it then drives the
  command with the largest predicted gap);
- how far the person who was hit ended from where the monitor predicted them 1 s and 2 s
  before (constant velocity);
- whether, from 1, 2 and 3 s before the contact, some command the robot can drive
  (``v`` in 0, 1/4 .. 1 of ``v_max`` and ``w`` in -1, -1/2 .. 1 of ``w_max``), held, or
  changed once half way, keeps every body clear (gap above 0) of the people's *recorded*
  paths (extrapolated at their last velocity for 1 s past the contact) and of the scan
  points of that moment. The recorded paths are the people's answer to what the robot
  really did; their model would have reacted to another path, so this says whether the
  contact was physically avoidable, not what a monitor could have known.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

import lim2n  # noqa: F401  (registers the envs)
from lim2n.bench.runner import _episode_env, method_policy, told_options
from lim2n.envs.robot import RobotConfig
from lim2n.envs.scenarios import Scenario
from lim2n.envs.shield import predict, scan_points, shield_state

LEADS = (10, 20, 30)  # steps before the contact the escape search starts from
TAIL = 10  # steps past the contact an escape must stay clear


def commands(robot: RobotConfig) -> np.ndarray:
    """The constant commands the escape search drives, rows ``(v, 0, w)``."""
    v = [s * robot.v_max for s in (0.0, 0.25, 0.5, 0.75, 1.0)]
    if robot.v_min < 0:
        v += [s * robot.v_min for s in (0.5, 1.0)]
    w = [s * robot.w_max for s in (-1.0, -0.5, 0.0, 0.5, 1.0)]
    return np.array([(a, 0.0, b) for a in v for b in w])


def escapes(rec: list[dict[str, Any]], c: int, lead: int, robot: RobotConfig, dt: float) -> dict:
    """From step ``c - lead``: does a held command, or one changed once half way, keep clear
    of the recorded people (to ``TAIL`` steps past ``c``) and of that step's scan?"""
    start = rec[c - lead]
    steps = lead + TAIL
    n = len(start["pxy"])
    people = []
    for k in range(c - lead + 1, c - lead + 1 + steps):
        if k < len(rec) and len(rec[k]["pxy"]) == n:
            people.append(rec[k]["pxy"])
        else:  # past the record: the people walk on at their last velocity
            last = rec[min(k, len(rec) - 1)]
            over = k - min(k, len(rec) - 1)
            people.append(last["pxy"] + over * dt * last["pv"])
    crowd = np.array(people)  # (k, n, 2)
    cmds = commands(robot)
    half = lead // 2
    pairs = list(itertools.product(range(len(cmds)), repeat=2))
    plan = np.empty((len(pairs), steps, 3))
    for i, (a, b) in enumerate(pairs):
        plan[i, :half], plan[i, half:] = cmds[a], cmds[b]
    path = predict(robot, start["pose"], start["vel"], plan, steps, dt)
    dx = path[:, :, None, 0] - crowd[None, :, :, 0]
    dy = path[:, :, None, 1] - crowd[None, :, :, 1]
    people_gap = (np.hypot(dx, dy) - (robot.radius + start["pr"])).min(axis=(1, 2))
    pts = start["scan"]
    if len(pts):
        flat = path.reshape(-1, 2)
        near = np.hypot(flat[:, None, 0] - pts[None, :, 0], flat[:, None, 1] - pts[None, :, 1])
        wall_gap = near.min(axis=1).reshape(len(pairs), steps).min(axis=1) - robot.radius
    else:
        wall_gap = np.full(len(pairs), np.inf)
    ok = (people_gap > 0.0) & (wall_gap > 0.0)
    held = np.array([a == b for a, b in pairs])
    return {"held": bool(ok[held].any()), "changed": bool(ok.any())}


def replay(job: dict[str, Any], seed: int, options: dict[str, Any], model: str) -> tuple:
    """The episode of ``job`` at ``seed``, every step recorded; and its last info."""
    env, act = _episode_env(job, method_policy("lim2n", model))
    u = env.unwrapped
    cfg, robot, dt = u.config.shield, u.config.robot, u.config.dt
    obs, info = env.reset(seed=seed, options=options)
    rec: list[dict[str, Any]] = []
    steps = max(1, int(np.ceil(cfg.horizon / dt - 1e-9)))
    t = dt * np.arange(1, steps + 1)
    while True:
        action = act(obs)
        r, crowd = u.robot, u.crowd
        pxy = np.asarray(crowd.positions, np.float64).reshape(-1, 2)
        pv = np.asarray(crowd.velocities, np.float64).reshape(-1, 2)
        pr = np.asarray(crowd.radii, np.float64).reshape(-1)
        kept = True
        if cfg.enabled and len(pxy):
            # The monitor's own answer (a pure function of this state, as the env calls it),
            # and whether it keeps the margin in the monitor's prediction.
            out, _ = shield_state(cfg, u, r.twist(np.asarray(action)), dt)
            path = predict(robot, r.pose, (r.v, r.vy, r.w), np.array([out]), steps, dt)[0]
            ahead = pxy[None] + t[:, None, None] * pv[None]
            d = np.hypot(path[:, None, 0] - ahead[:, :, 0], path[:, None, 1] - ahead[:, :, 1])
            kept = bool((d - (robot.radius + pr)).min() >= cfg.margin)
        rec.append(
            {
                "pose": tuple(r.pose),
                "vel": (r.v, r.vy, r.w),
                "pxy": pxy,
                "pv": pv,
                "pr": pr,
                "scan": scan_points(u),
                "kept": kept,
            }
        )
        obs, _, terminated, truncated, info = env.step(action)
        rec[-1]["shield"] = info.get("shield", "")
        if terminated or truncated:
            return rec, info, robot, dt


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
    errors: dict[int, list[float]] = {10: [], 20: []}
    stretches: list[float] = []
    for e in hits:
        sc = Scenario.load(args.scenario, e["map"])
        test = sc.test(e["test"])
        options = told_options("lim2n", test, sc.map, "parsed", "rules")
        job = {
            "scenario": args.scenario,
            "map": sc.map,
            "test": test.id,
            "method": "lim2n",
            "model": args.model,
            "env": list(settings),
        }
        rec, info, robot, dt = replay(job, int(e["seed"]), options, args.model)
        if not info.get("collision_pedestrian"):
            tally["replayed differently (skipped)"] += 1
            continue
        tally["collisions"] += 1
        c = len(rec) - 1
        did = "".join(
            ((x.get("shield") or "-")[0] if x["kept"] else "X") for x in rec[max(0, c - 29) :]
        )
        tally["no command kept the margin in the last 1 s"] += "X" in did[-10:]
        tally["nor for the whole last 3 s"] += did == "X" * 30
        # The unbroken stretch before the contact in which nothing kept the margin.
        stretch = next((k for k in range(c, -1, -1) if rec[k]["kept"]), -1)
        stretches.append((c - stretch) * dt)
        where = rec[c]["pxy"]
        hit = int(np.argmin(np.hypot(*(where - np.asarray(rec[c]["pose"][:2])).T)))
        err = {}
        for lead in errors:
            if c >= lead and len(rec[c - lead]["pxy"]) == len(where):
                guess = rec[c - lead]["pxy"][hit] + lead * dt * rec[c - lead]["pv"][hit]
                err[lead] = float(np.hypot(*(guess - where[hit])))
                errors[lead].append(err[lead])
        found = {lead: escapes(rec, c, lead, robot, dt) for lead in LEADS if c >= lead}
        for lead, f in found.items():
            tally[f"from {lead * dt:g} s: avoidable held"] += f["held"]
            tally[f"from {lead * dt:g} s: avoidable changed once"] += f["changed"]
            tally[f"from {lead * dt:g} s: episodes"] += 1
        cells = " ".join(
            f"{lead * dt:g}s:{'H' if f['held'] else ('C' if f['changed'] else '-')}"
            for lead, f in found.items()
        )
        errs = " ".join(f"{lead * dt:g}s {v:.2f} m" for lead, v in err.items())
        print(
            f"{e['map']:13s} {test.id:6s} seed {e['seed']:3d}  {did:30s}  "
            f"error {errs:20s}  escape {cells}",
            flush=True,
        )
    print(", ".join(f"{k}: {v}" for k, v in tally.items()))
    if stretches:
        print(
            f"the last stretch in which no command kept the margin, up to the contact: median "
            f"{statistics.median(stretches):.1f} s, shortest {min(stretches):.1f} s"
        )
    for lead, v in errors.items():
        if v:
            print(
                f"the person's distance from the monitor's {lead * dt:g} s prediction: median "
                f"{statistics.median(v):.2f} m, 90th pct {np.percentile(v, 90):.2f} m"
            )


if __name__ == "__main__":
    main()
