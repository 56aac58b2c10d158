"""The people monitor: slows or turns the robot's command before a person comes too close.

A safety layer between the policy and the base, as a robot's collision monitor sits between
its controller and its motors (Nav2's collision monitor slows or stops on zones; this one
looks ahead in time). Each step it predicts, over ``horizon`` seconds, where the robot goes
under a few candidate commands (the base's acceleration limits included) and where each
tracked person goes at constant velocity, and keeps:

1. the policy's command, or the policy's speed scaled by the first of ``scales`` (fastest
   first, 1 first) on the policy's turn rate, whose predicted gap to every person stays at
   least ``margin``; the policy answers for the walls on its own turn rate;
2. else a step aside: one of ``turns`` (fractions of ``w_max``) at one of ``scales`` times
   the top speed, the one nearest the policy's command (speed over ``v_max``, turn rate over
   ``w_max``; between equals, the turn away from the nearest person), that keeps ``margin``
   to people and ``wall_margin`` to the points of the (merged) scan;
3. else the candidate with the largest smallest gap to people among those clear of the scan
   (so a person closing from behind does not freeze the robot in their way).

With ``stand_last`` (the default) a halt the monitor would make (the policy's command slowed
to 0) moves from 1. to after the turns aside of 2.: the robot steps round a person who stands
still for it rather than waiting for them for ever.

With ``reverse`` above 0 the steps aside include backing away at up to ``reverse`` m/s on
each of ``turns`` (a base that reverses, a scanner that sees behind): the policy itself
still drives as ``robot.v_min`` says, so only the monitor ever backs the robot up, and it
steps back only where no forward step aside keeps the margin (or, in 3., where backing keeps
the largest gap).

It reads what a person tracker gives (positions, velocities, radii), the scan and the
robot's own velocity, so the hardware bridge runs the same function (:func:`shield_state`).
The env applies it when ``shield.enabled`` and reports ``info["shield"]`` (``""``, ``"slowed"``,
``"turned"`` or ``"backed"``) and ``info["executed_action"]``, the normalised action the base
got (a step back shows as the slowest action the policy has).
A run may train with it on (``configs/sac_general_monitor.yaml``): ``reward.monitor`` is
paid for each step it changed, and ``sac.store_action`` says whether the replay buffer keeps
the policy's action or the executed one.
"""

from __future__ import annotations

import itertools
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
    horizon: float = num(2.0, gt=0, le=10.0, unit="s")
    """How far ahead the robot and the people are predicted, in s."""
    margin: float = num(0.3, ge=0, le=5.0, unit="m")
    """The body-to-body gap in m a prediction must keep to every person."""
    wall_margin: float = num(0.05, ge=0, le=5.0, unit="m")
    """The gap in m a turn aside must keep to every scan point."""
    scales: tuple[float, ...] = (1.0, 0.75, 0.5, 0.25, 0.0)
    """The speed scales tried, 1 first, then slower ones."""
    turns: tuple[float, ...] = (0.0, 0.5, -0.5, 1.0, -1.0)
    """Turn rates tried instead of the policy's, as fractions of ``robot.w_max``, each at
    the speeds ``scales`` times ``robot.v_max`` (empty: the monitor only slows, or, with
    ``reverse``, slows or backs straight away)."""
    reverse: float = num(0.0, ge=0, le=10.0, unit="m/s")
    """Top speed in m/s at which a step aside may back the robot away (0: never; it needs
    a base that reverses and a 360-degree scan, which the env checks)."""
    stand_last: bool = True
    """Halt the robot only where no step aside keeps the margin: the order is the policy's
    command slowed but moving, then a turn aside (at one of ``scales`` times ``v_max``, so
    it may be faster than a creeping policy asked), then a halt, then (with ``reverse``) a
    step back. False (the monitor before issue 20's
    session 6): the policy's command slowed down to a halt comes before any turn aside, and
    a halt beside a person who waits for the robot (a guided VIP stands while the robot is
    near) is kept for ever. Tuned on the evaluation homes (docs/training.md, "The people
    monitor"). A run config written before it has no such key and loads with this default."""

    def __post_init__(self) -> None:
        validate(self, "shield", recursive=False)
        scales = _numbers("shield.scales", self.scales, "[1.0, 0.5, 0.0]")
        if not scales or any(not 0.0 <= s <= 1.0 for s in scales):
            raise ConfigError(
                f"shield.scales: give speed scales in [0, 1], 1 first, e.g. "
                f"[1.0, 0.5, 0.0]; got {list(self.scales)}"
            )
        if scales[0] != 1.0 or any(b >= a for a, b in itertools.pairwise(scales)):
            raise ConfigError(
                f"shield.scales: start at 1 (the policy's own speed) and go down, each slower "
                f"than the last, e.g. [1.0, 0.5, 0.0]; got {list(scales)}"
            )
        turns = _numbers("shield.turns", self.turns, "[0.5, -0.5]")
        if any(not -1.0 <= t <= 1.0 for t in turns):
            raise ConfigError(
                f"shield.turns: give fractions of robot.w_max in [-1, 1], e.g. [0.5, -0.5]; "
                f"got {list(self.turns)}"
            )
        object.__setattr__(self, "scales", scales)
        object.__setattr__(self, "turns", turns)


def reverse_problem(cfg: ShieldConfig, robot: RobotConfig, fov: float) -> str:
    """Why ``cfg.reverse`` cannot back up this robot with a scan of ``fov`` rad ("": it
    can). The env's config and the hardware bridge both check it."""
    if cfg.reverse > robot.v_max:
        return (
            f"shield.reverse {cfg.reverse:g} m/s is faster than the robot's v_max "
            f"({robot.v_max:g} m/s); at most robot.v_max, the base's top speed backwards too"
        )
    if cfg.reverse > 0 and fov < 2 * math.pi - 1e-6:
        return (
            f"shield.reverse: backing up needs a scan that sees behind the robot (lidar.fov "
            f"2*pi), got lidar.fov {fov:g}; a robot that cannot see behind must not back up: "
            "set shield.reverse: 0"
        )
    return ""


def _numbers(key: str, value: Any, example: str) -> tuple[float, ...]:
    """``value`` as a tuple of finite floats; ConfigError naming ``key`` otherwise."""
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(
            f"{key}: expected a list of numbers, e.g. {example}; got {value!r}"
        ) from None
    if not all(math.isfinite(v) for v in out):
        raise ConfigError(f"{key}: every number must be finite; got {list(value)}")
    return out


def candidates(
    cfg: ShieldConfig, robot: RobotConfig, command: tuple[float, float, float]
) -> tuple[FloatArray, FloatArray]:
    """The commands the monitor weighs, rows ``(vx, vy, w)``, and each one's speed scale:
    each scale of the policy's speed on its turn rate (the first ``len(cfg.scales)`` rows),
    then each turn of ``cfg.turns`` at each moving scale of the top speed, straight ahead
    (a robot the policy stopped can still step out of a person's way), then, with
    ``cfg.reverse``, each turn at each moving scale of ``-cfg.reverse`` (scale negative)."""
    vx, vy, w = (float(c) for c in command)
    moving = [s for s in cfg.scales if s > 0.0]
    rows = [(s * vx, s * vy, w) for s in cfg.scales]
    rows += [(s * robot.v_max, 0.0, t * robot.w_max) for t in cfg.turns for s in moving]
    scales = list(cfg.scales) + [s for _ in cfg.turns for s in moving]
    if cfg.reverse > 0.0:
        back = [(t * robot.w_max, s) for t in (cfg.turns or (0.0,)) for s in moving]
        rows += [(-s * cfg.reverse, 0.0, w_t) for w_t, s in back]
        scales += [-s for _, s in back]
    return np.array(rows, dtype=np.float64), np.array(scales, dtype=np.float64)


def predict(
    robot: RobotConfig,
    pose: tuple[float, float, float],
    velocity: tuple[float, float, float],
    commands: FloatArray,
    steps: int,
    dt: float,
) -> FloatArray:
    """Predicted positions (c, steps, 2) under each command row ``(vx, vy, w)`` (or, with
    ``commands`` of shape (c, steps, 3), each row's command at each step), from ``pose`` and
    body-frame ``velocity``, limited by ``robot.a_max`` (on the planar velocity vector, as
    the holonomic base does; for a unicycle it is the limit on v) and ``robot.alpha_max``,
    as the base is."""
    commands = np.asarray(commands, np.float64)
    per_step = commands.ndim == 3
    if (
        commands.shape[-1:] != (3,)
        or commands.ndim not in (2, 3)
        or (per_step and commands.shape[1] != steps)
    ):
        raise ValueError(
            f"predict: commands must be (c, 3) or (c, {steps}, 3) rows (vx, vy, w), got shape "
            f"{commands.shape}"
        )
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
        now = commands[:, k] if per_step else commands
        ex, ey = now[:, 0] - vx, now[:, 1] - vy
        change = np.hypot(ex, ey)
        cut = np.where(change > dv, dv / np.maximum(change, 1e-12), 1.0)
        vx, vy = vx + ex * cut, vy + ey * cut
        w = np.minimum(w + dw, np.maximum(w - dw, now[:, 2]))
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
) -> tuple[tuple[float, float, float], str]:
    """The command the monitor lets through for the policy's body-frame ``command``
    ``(vx, vy, w)`` (see the module's doc), and what it did: ``""`` (let it through),
    ``"slowed"``, ``"turned"`` or ``"backed"``.

    ``people_xy``, ``people_v`` (n, 2) and ``people_r`` (n,) are the tracked persons in the
    map frame; ``scan_xy`` (m, 2) the scan's hit points in the map frame. Non-finite input
    raises ValueError: a monitor that cannot see must not pass the command on as safe."""
    own = (float(command[0]), float(command[1]), float(command[2]))
    people_xy = np.asarray(people_xy, np.float64).reshape(-1, 2)
    people_v = np.asarray(people_v, np.float64).reshape(-1, 2)
    people_r = np.asarray(people_r, np.float64).reshape(-1)
    if not len(people_xy):
        return own, ""
    for what, values in (
        ("pose", np.asarray(pose, np.float64)),
        ("velocity", np.asarray(velocity, np.float64)),
        ("command", np.asarray(own)),
        ("people positions", people_xy),
        ("people velocities", people_v),
        ("people radii", people_r),
    ):
        if not np.all(np.isfinite(values)):
            raise ValueError(f"people monitor: the {what} must be finite, got {values.tolist()}")
    reach = robot.radius + people_r
    # Nobody within what any command could close in the horizon: the policy's command goes
    # through (the answer the full prediction would give, at a fraction of its cost).
    top = max(robot.v_max, -robot.v_min, cfg.reverse, math.hypot(velocity[0], velocity[1]))
    top += robot.vy_max if robot.kind == "holonomic" else 0.0
    closing = (top + np.hypot(people_v[:, 0], people_v[:, 1])) * cfg.horizon
    gap_now = np.hypot(*(people_xy - np.asarray(pose[:2], np.float64)).T) - reach
    if np.all(gap_now - closing >= cfg.margin):
        return own, ""
    cands, scale = candidates(cfg, robot, own)
    mine = len(cfg.scales)  # the first rows: the policy's turn rate
    people = people_ahead(cfg.horizon, dt, people_xy, people_v)  # (k, n, 2)
    steps = len(people)
    path = predict(robot, pose, velocity, cands, steps, dt)  # (c, k, 2)
    person_gap = _person_gaps(path, people, reach).min(axis=1)  # (c,)
    clear = person_gap >= cfg.margin
    # With stand_last a halt the monitor would make (scale 0) waits for the turns aside.
    first = clear[:mine] & ((scale[:mine] > 0.0) | (not cfg.stand_last))
    if first.any():
        return _pick(cands, int(np.flatnonzero(first)[0]), mine, scale)
    # Only a turn aside can keep the margin: check those against the scan (the policy
    # answers for the walls on its own turn rate).
    wall_ok = np.ones(len(cands), dtype=bool)
    pts = np.asarray(scan_xy, np.float64).reshape(-1, 2)
    if len(pts) and len(cands) > mine:
        wall_ok[mine:] = _wall_gaps(path[mine:], pts) - robot.radius >= cfg.wall_margin
    safe = np.flatnonzero(clear & wall_ok)
    # Backing up is the last resort: behind the robot the policy has no say.
    if (scale[safe] >= 0.0).any():
        safe = safe[scale[safe] >= 0.0]
    if cfg.stand_last and (scale[safe] > 0.0).any():
        # A turn aside instead of a halt, at 0.25 v_max or more even where the policy asked
        # for less: a robot halted beside a walker who does not give way is walked into.
        # (Capping the turn at the policy's speed measured worse on the evaluation homes.)
        safe = safe[scale[safe] > 0.0]
    if len(safe):
        off = np.abs(cands[safe, 0] - own[0]) / robot.v_max
        off += np.abs(cands[safe, 2] - own[2]) / robot.w_max
        # Between equals, turn away from the nearest person: a turn towards the side they
        # are on costs a little more (backing up, a left turn swings the body right).
        nearest = int(np.argmin(gap_now))
        rel = people_xy[nearest] - np.asarray(pose[:2])
        side = math.remainder(math.atan2(rel[1], rel[0]) - float(pose[2]), math.tau)
        swing = np.sign(cands[safe, 2]) * np.where(scale[safe] < 0.0, -1.0, 1.0)
        off += 1e-3 * (swing == np.sign(side))
        index = int(safe[np.argmin(off)])
    else:
        pool = np.flatnonzero(wall_ok)
        index = int(pool[np.argmax(person_gap[pool])])
    return _pick(cands, index, mine, scale)


def people_ahead(horizon: float, dt: float, xy: FloatArray, v: FloatArray) -> FloatArray:
    """The monitor's guess of the people (k, n, 2): each of ``xy`` (n, 2) walking on at its
    velocity ``v`` (n, 2), at each step of ``dt`` over ``horizon`` (k steps, at least 1)."""
    t = dt * np.arange(1, max(1, math.ceil(horizon / dt - 1e-9)) + 1)
    return np.asarray(xy[None] + t[:, None, None] * v[None])


def _person_gaps(path: FloatArray, people: FloatArray, reach: FloatArray) -> FloatArray:
    """Body-to-body gap (c, k) from each predicted robot position of ``path`` (c, k, 2) to
    the nearest of ``people`` (k, n, 2) at that step, whose bodies reach ``reach`` (n,)."""
    dx = path[:, :, None, 0] - people[None, :, :, 0]
    dy = path[:, :, None, 1] - people[None, :, :, 1]
    return np.asarray((np.hypot(dx, dy) - reach).min(axis=2))


def _wall_gaps(path: FloatArray, pts: FloatArray) -> FloatArray:
    """Smallest distance (c,) from each path of ``path`` (c, k, 2) to the points ``pts``."""
    flat = path.reshape(-1, 2)
    near = np.hypot(flat[:, None, 0] - pts[None, :, 0], flat[:, None, 1] - pts[None, :, 1])
    return np.asarray(near.min(axis=1).reshape(path.shape[0], -1).min(axis=1))


def _pick(
    cands: FloatArray, index: int, mine: int, scale: FloatArray
) -> tuple[tuple[float, float, float], str]:
    """Candidate ``index`` as a command, and what it is: the policy's own (row 0), a
    slowing of it (rows below ``mine``), a turn aside or a step back (negative scale)."""
    out = (float(cands[index, 0]), float(cands[index, 1]), float(cands[index, 2]))
    if scale[index] < 0.0:
        return out, "backed"
    if index >= mine:
        return out, "turned"
    return out, "" if index == 0 else "slowed"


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
) -> tuple[tuple[float, float, float], str]:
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
    "reverse_problem",
    "scan_points",
    "shield_command",
    "shield_state",
]
