"""Episode metrics: one episode's outcome from the env's ``info``, and rates over episodes.

This is the one place that maps the env's ``info`` flags to the paper's outcomes (success,
collision, and the failures alpha, beta, gamma): the benchmark, the held-out evaluation of
training, ``evaluate.py --policy`` and the browser UI all read them from here. It sits below
the policies: it runs any callable from observation to action, and imports no policy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

Policy = Callable[[Any], np.ndarray]
"""Observation in, action out."""

OUTCOME_FLAGS: dict[str, str] = {
    "success": "is_success",
    "completed": "task_completed",
    "collision": "collision",
    "collision_pedestrian": "collision_pedestrian",
    "alpha": "touched_potential_obstacle",
    "beta": "entered_safety_zone",
    "gamma": "missed_waypoint",
}
"""Outcome name -> the ``info`` key it is read from (episode-cumulative flags)."""

FAILURES: dict[str, str] = {
    "alpha": "touched a potential obstacle (α)",
    "beta": "entered a safety zone (β)",
    "gamma": "missed a point to pass (γ)",
}
"""The paper's three failure reasons, as a person reads them."""

RATE_KEYS = (
    "success",
    "completed",
    "collision",
    "collision_pedestrian",
    "alpha",
    "beta",
    "gamma",
    "timeout",
)
"""The per-episode flags that :func:`summarise` turns into rates."""


def outcome(info: Mapping[str, Any], truncated: bool) -> dict[str, bool]:
    """The outcome flags of an episode from its last ``info``: :data:`OUTCOME_FLAGS` and
    ``timeout`` (truncated without a collision)."""
    flags = {name: bool(info[key]) for name, key in OUTCOME_FLAGS.items()}
    flags["timeout"] = bool(truncated and not flags["collision"])
    return flags


def reason(flags: Mapping[str, bool], stopped: bool = False) -> str:
    """Why an episode ended, in words, from its :func:`outcome` flags."""
    if stopped:
        return "stopped"
    if flags["success"]:
        return "task completed"
    if flags["collision"]:
        return "collision with a " + (
            "person" if flags["collision_pedestrian"] else "laser-visible obstacle"
        )
    if flags["completed"]:
        return "reached the goal but " + ", ".join(
            label for key, label in FAILURES.items() if flags[key]
        )
    if flags["timeout"]:
        return "timed out"
    return "ended"


def run_episode(
    env: gym.Env[Any, Any],
    act: Policy,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    trail: bool = False,
) -> dict[str, Any]:
    """One episode of ``act`` in ``env``: the outcome, the failure flags, the path, and the
    social and task metrics; with ``trail``, also the robot's positions ``[[x, y], ...]``
    from the start on. Everything is read from ``info`` (and, for SPL, the env's
    ``shortest_path_length`` where it has one), so any env with the keys of
    ``lim2n/Nav-v0``'s info works.

    The metrics beside the outcome (Francis et al. 2023, "Principles and Guidelines for
    Evaluating Social Robot Navigation Algorithms"): ``spl`` (success weighted by the
    shortest path over the path driven; None without a reference), ``min_pedestrian_distance``
    (body to body, m), ``personal_space_s`` (time a person's body was within the personal
    space of the robot's), ``jerk`` (mean magnitude of the third time derivative of the
    robot's position, m/s³), ``follow_band_fraction`` and ``guide_lead_fraction`` (share of
    the steps, from the first time the robot reached the VIP, in which it led the VIP),
    ``monitor_share`` (share of the steps the people monitor changed the command), and at a
    collision with a person ``contact_robot_closing`` and ``contact_person_closing``
    (how fast each closed the gap, m/s: who walked into whom; None without one).
    """
    obs, info = env.reset(seed=seed, options=options)
    dt = float(env.get_wrapper_attr("config").dt)
    try:
        shortest = env.get_wrapper_attr("shortest_path_length")()
    except AttributeError:
        shortest = None
    steps, intrusions, leading, since_lead, monitored = 0, 0, 0, 0, 0
    min_ped = math.inf
    vip: list[float] = []
    positions = [list(info["pose"][:2])]
    truncated = False
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        steps += 1
        positions.append(list(info["pose"][:2]))
        min_ped = min(min_ped, float(info["pedestrian_distance"]))
        intrusions += bool(info["personal_space_intrusion"])
        monitored += bool(info.get("shield"))
        if info["guide_leading"] or since_lead:
            since_lead += 1
            leading += bool(info["guide_leading"])
        if math.isfinite(info["vip_distance"]):
            vip.append(float(info["vip_distance"]))
        if terminated or truncated:
            break
    flags = outcome(info, truncated)
    path = float(info["path_length"])
    contact = info.get("pedestrian_contact") if info["collision_pedestrian"] else None
    result: dict[str, Any] = {
        "seed": seed,
        "task": info["task"],
        **flags,
        "time_s": steps * dt,
        "path_m": path,
        "shortest_path_m": shortest,
        "spl": (
            None
            if shortest is None
            else float(flags["success"]) * shortest / max(shortest, path, 1e-9)
        ),
        "min_pedestrian_distance": min_ped,
        "intrusion_share": intrusions / steps,
        "personal_space_s": intrusions * dt,
        "jerk": mean_jerk(np.asarray(positions), dt),
        "follow_band_fraction": float(info["follow_band_fraction"]),
        "guide_lead_fraction": leading / since_lead if since_lead else None,
        "mean_vip_distance": float(np.mean(vip)) if vip else None,
        "monitor_share": monitored / steps,
        "contact_robot_closing": float(contact[0]) if contact else None,
        "contact_person_closing": float(contact[1]) if contact else None,
    }
    if trail:
        result["trail"] = positions
    return result


def mean_jerk(positions: np.ndarray, dt: float) -> float:
    """Mean magnitude of the third finite difference of ``positions`` (N, 2) sampled every
    ``dt`` s, in m/s³ (0 for fewer than four samples)."""
    if len(positions) < 4:
        return 0.0
    j = np.diff(positions, n=3, axis=0) / dt**3
    return float(np.mean(np.hypot(j[:, 0], j[:, 1])))


def _mean(values: list[Any]) -> float | None:
    known = [float(v) for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(known)) if known else None


def summarise(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates in [0, 1] over ``episodes``; time and path length of the successful ones; and
    the means of the other metrics of :func:`run_episode` over the episodes that have them
    (``min_pedestrian_distance``: the mean of each episode's least distance, over episodes
    with people; None where no episode has the metric)."""
    n = len(episodes)
    out: dict[str, Any] = {"episodes": n}
    for key in RATE_KEYS:
        out["success_rate" if key == "success" else key] = (
            sum(e[key] for e in episodes) / n if n else 0.0
        )
    ok = [e for e in episodes if e["success"]]
    out["time_to_goal_s"] = float(np.mean([e["time_s"] for e in ok])) if ok else None
    out["path_length_m"] = float(np.mean([e["path_m"] for e in ok])) if ok else None
    for key in MEAN_KEYS:
        if key == "follow_band_fraction":
            out[key] = _mean([e.get(key) for e in episodes if e.get("task") == "follow"])
        else:
            out[key] = _mean([e.get(key) for e in episodes])
    return out


MEAN_KEYS = (
    "spl",
    "min_pedestrian_distance",
    "personal_space_s",
    "jerk",
    "follow_band_fraction",
    "guide_lead_fraction",
    "monitor_share",
)
"""The per-episode metrics that :func:`summarise` averages."""


__all__ = [
    "FAILURES",
    "MEAN_KEYS",
    "OUTCOME_FLAGS",
    "RATE_KEYS",
    "Policy",
    "mean_jerk",
    "outcome",
    "reason",
    "run_episode",
    "summarise",
]
