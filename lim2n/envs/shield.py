"""The people monitor: slows the robot's command when it would come too close to a person.

A safety layer between the policy and the base, as a robot's collision monitor sits between
its controller and its motors (Nav2's collision monitor slows or stops on zones; this one
looks ahead in time). Each step it predicts, over ``horizon`` seconds, where the robot goes
under the commanded velocity scaled by each of ``scales`` (the base's acceleration limits
included) and where each tracked person goes at constant velocity. It keeps the fastest
scale whose predicted gap to every person stays above ``margin``; when none does, the scale
on the policy's turn rate, it tries turning aside (``turns``, fractions of ``w_max``) at each
speed, and takes the fastest, least turning one that keeps the margin to people and
``wall_margin`` to the points of the (merged) scan: the policy answers for the walls on its
own turn rate, the monitor on any other. When nothing keeps the margin, the command with the
largest smallest gap to people wins (so a person closing from behind does not freeze the
robot in their way).

It reads what a person tracker gives (positions, velocities, radii), the scan and the
robot's own velocity, so the hardware bridge can run the same function (:func:`shield_command`).
The env applies it when ``shield.enabled`` and reports the speed scale it let through as
``info["shield_scale"]`` (1 when untouched) and ``info["shield_turn"]`` (its turn command, in
rad/s, when it turned aside, else 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lim2n.config import ConfigError, num, validate
from lim2n.envs.robot import RobotConfig
from lim2n.envs.types import FloatArray


@dataclass(frozen=True)
class ShieldConfig:
    """The people monitor (off by default: the paper's robot has none)."""

    enabled: bool = False
    """Slow or turn the command when a person would come within ``margin`` in ``horizon`` s."""
    horizon: float = num(1.5, gt=0, le=10.0, unit="s")
    """How far ahead the robot and the people are predicted, in s."""
    margin: float = num(0.1, ge=0, le=5.0, unit="m")
    """The body-to-body gap in m a prediction must keep to every person."""
    wall_margin: float = num(0.05, ge=0, le=5.0, unit="m")
    """The gap in m a turn aside must keep to every scan point."""
    scales: tuple[float, ...] = (1.0, 0.75, 0.5, 0.25, 0.0)
    """The speed scales tried, fastest first."""
    turns: tuple[float, ...] = (0.0, 0.5, -0.5, 1.0, -1.0)
    """Turn rates tried instead of the policy's, as fractions of ``robot.w_max``, each at
    the speeds ``scales`` times ``robot.v_max`` (empty: the monitor only slows)."""

    def __post_init__(self) -> None:
        validate(self, "shield", recursive=False)
        scales = tuple(float(s) for s in self.scales)
        if not scales or any(not 0.0 <= s <= 1.0 for s in scales):
            raise ConfigError(
                f"shield.scales: give speed scales in [0, 1], fastest first, e.g. "
                f"[1.0, 0.5, 0.0]; got {list(self.scales)}"
            )
        if list(scales) != sorted(scales, reverse=True):
            raise ConfigError(
                f"shield.scales: list them fastest first, e.g. [1.0, 0.5, 0.0]; got {list(scales)}"
            )
        turns = tuple(float(t) for t in self.turns)
        if any(not -1.0 <= t <= 1.0 for t in turns):
            raise ConfigError(
                f"shield.turns: give fractions of robot.w_max in [-1, 1], e.g. [0.5, -0.5]; "
                f"got {list(self.turns)}"
            )
        object.__setattr__(self, "scales", scales)
        object.__setattr__(self, "turns", turns)


def candidates(
    cfg: ShieldConfig, robot: RobotConfig, command: tuple[float, float, float]
) -> tuple[FloatArray, FloatArray]:
    """The commands the monitor weighs, rows ``(vx, vy, w)``, and each one's speed scale:
    each scale of the policy's speed on its turn rate (the first ``len(cfg.scales)`` rows),
    then each turn of ``cfg.turns`` at each moving scale of the top speed, straight ahead
    (a robot the policy stopped can still step out of a person's way)."""
    vx, vy, w = (float(c) for c in command)
    rows = [(s * vx, s * vy, w) for s in cfg.scales]
    rows += [
        (s * robot.v_max, 0.0, t * robot.w_max) for t in cfg.turns for s in cfg.scales if s > 0.0
    ]
    scales = list(cfg.scales) + [s for _ in cfg.turns for s in cfg.scales if s > 0.0]
    return np.array(rows, dtype=np.float64), np.array(scales, dtype=np.float64)


def predict(
    robot: RobotConfig,
    pose: tuple[float, float, float],
    velocity: tuple[float, float, float],
    commands: FloatArray,
    steps: int,
    dt: float,
) -> FloatArray:
    """Predicted positions (c, steps, 2) under each command row ``(vx, vy, w)``, from
    ``pose`` and body-frame ``velocity``, limited by ``robot.a_max`` (on the planar velocity
    vector, as the holonomic base does; for a unicycle it is the limit on v) and
    ``robot.alpha_max``, as the base is."""
    n = len(commands)
    x = np.full(n, float(pose[0]))
    y = np.full(n, float(pose[1]))
    th = np.full(n, float(pose[2]))
    vx = np.full(n, float(velocity[0]))
    vy = np.full(n, float(velocity[1]))
    w = np.full(n, float(velocity[2]))
    dv, dw = robot.a_max * dt, robot.alpha_max * dt
    out = np.empty((n, steps, 2))
    for k in range(steps):
        ex, ey = commands[:, 0] - vx, commands[:, 1] - vy
        change = np.hypot(ex, ey)
        cut = np.where(change > dv, dv / np.maximum(change, 1e-12), 1.0)
        vx, vy = vx + ex * cut, vy + ey * cut
        w = np.minimum(w + dw, np.maximum(w - dw, commands[:, 2]))
        mid = th + 0.5 * w * dt
        c, s = np.cos(mid), np.sin(mid)
        x = x + (vx * c - vy * s) * dt
        y = y + (vx * s + vy * c) * dt
        th = th + w * dt
        out[:, k, 0], out[:, k, 1] = x, y
    return out


def shield_command(
    cfg: ShieldConfig,
    robot: RobotConfig,
    pose: tuple[float, float, float],
    velocity: tuple[float, float, float],
    command: tuple[float, float, float],
    people_xy: FloatArray,
    people_v: FloatArray,
    people_r: FloatArray,
    scan_xy: FloatArray,
    dt: float,
) -> tuple[tuple[float, float, float], float, bool]:
    """The command the monitor lets through for the policy's body-frame ``command``
    ``(vx, vy, w)`` (see the module's doc), its speed scale, and whether it turned aside.

    ``people_xy``, ``people_v`` (n, 2) and ``people_r`` (n,) are the tracked persons in the
    map frame; ``scan_xy`` (m, 2) the scan's hit points in the map frame."""
    cands, scale_of = candidates(cfg, robot, command)
    own = len(cfg.scales)
    if len(people_xy) == 0:
        return (float(command[0]), float(command[1]), float(command[2])), 1.0, False
    steps = max(1, math.ceil(cfg.horizon / dt - 1e-9))
    path = predict(robot, pose, velocity, cands, steps, dt)  # (c, k, 2)
    t = dt * np.arange(1, steps + 1)
    people = (
        np.asarray(people_xy, np.float64)[None]
        + t[:, None, None] * np.asarray(people_v, np.float64)[None]
    )  # (k, n, 2)
    reach = robot.radius + np.asarray(people_r, np.float64)
    gap = (
        np.hypot(
            path[:, :, None, 0] - people[None, :, :, 0], path[:, :, None, 1] - people[None, :, :, 1]
        )
        - reach
    )  # (c, k, n)
    person_gap = gap.min(axis=(1, 2))
    wall_ok = np.ones(len(cands), dtype=bool)
    pts = np.asarray(scan_xy, np.float64).reshape(-1, 2)
    if len(cands) > own and len(pts):
        turned = path[own:].reshape(-1, 2)
        near = np.hypot(turned[:, None, 0] - pts[None, :, 0], turned[:, None, 1] - pts[None, :, 1])
        near = near.min(axis=1)  # each predicted position's nearest scan point
        wall_gap = near.reshape(len(cands) - own, steps).min(axis=1) - robot.radius
        wall_ok[own:] = wall_gap >= cfg.wall_margin
    safe = np.flatnonzero((person_gap >= cfg.margin) & wall_ok)
    if len(safe):
        # The policy's own turn rate first, fastest first; else the step aside nearest the
        # policy's command (speed and turn rate each as a share of its range).
        mine = safe[safe < own]
        if len(mine):
            index = int(mine[0])
        else:
            off = np.abs(cands[safe, 0] - command[0]) / robot.v_max
            off += np.abs(cands[safe, 2] - command[2]) / robot.w_max
            index = int(safe[np.argmin(off)])
    else:
        pool = np.flatnonzero(wall_ok)
        index = int(pool[np.argmax(person_gap[pool])])
    row = cands[index]
    return (float(row[0]), float(row[1]), float(row[2])), float(scale_of[index]), index >= own


def scan_points(state: Any) -> FloatArray:
    """The hit points (m, 2) of ``state``'s (merged) scan in the map frame: ``state`` is a
    :class:`~lim2n.envs.nav_env.NavEnv` or the hardware bridge's adapter, both of which
    hold ``scan`` (ranges at ``lidar.angles`` from the robot's heading) and ``robot``."""
    x, y, theta = state.robot.pose
    ranges = np.asarray(state.scan, dtype=np.float64)
    hit = ranges < state.lidar.config.range_max
    bearing = theta + state.lidar.angles[hit]
    return np.stack([x + ranges[hit] * np.cos(bearing), y + ranges[hit] * np.sin(bearing)], 1)


def shield_state(
    cfg: ShieldConfig, state: Any, command: tuple[float, float, float], dt: float
) -> tuple[tuple[float, float, float], float, bool]:
    """:func:`shield_command` on what ``state`` knows: its robot (pose, velocity, config),
    its crowd (tracked persons, map frame) and its scan; ``dt`` is the control period."""
    r, crowd = state.robot, state.crowd
    return shield_command(
        cfg,
        r.config,
        r.pose,
        (r.v, r.vy, r.w),
        command,
        crowd.positions,
        crowd.velocities,
        crowd.radii,
        scan_points(state),
        dt,
    )


__all__ = [
    "ShieldConfig",
    "candidates",
    "predict",
    "scan_points",
    "shield_command",
    "shield_state",
]
