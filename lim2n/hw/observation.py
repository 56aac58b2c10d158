"""The policy's observation built from real robot data: a LaserScan, odometry, tracked persons.

:class:`NavEnvAdapter` is a :class:`~lim2n.envs.state.NavState`, the state the simulator's
code reads to turn it into an observation, so the real robot reuses that code, not a copy:
the observation types of :mod:`lim2n.envs.observation`, :func:`~lim2n.envs.merged_scan.merge_scan`
with the told constraints (:class:`~lim2n.envs.merged_scan.RegionSet`) as virtual obstacles,
and Task Mode Processing (:data:`~lim2n.envs.tasks.TASK_MODES`) for the goal g^t.

Frames. The mission and the constraints are in the ``map`` frame, odometry in ``odom``; the
adapter works in ``map``, placing the robot there through the map→odom transform (the pose
of ``odom`` in ``map``: identity by default, set it from localisation with
:meth:`NavEnvAdapter.set_map_to_odom`). Tracked persons come in the robot frame (``robot``:
x ahead, y left) or in ``odom``; their velocities are absolute, expressed in that frame.

The map. A policy that observes the ``path`` subgoal needs the robot's own map, in that same
``map`` frame: ``NavEnvAdapter(config, map=...)`` or :meth:`NavEnvAdapter.set_map` (a Nav2
map YAML, a lim2n map YAML, a built-in name, or a :class:`StaticMap`, e.g. one made from a
``nav_msgs/OccupancyGrid``). Without one it does not fall back on the map the run config
names (a simulated apartment, not where the robot is): it is not ready, and
:meth:`NavEnvAdapter.require_map` says how to give one; ``map="config"`` asks for the run
config's map explicitly.

Scans (REP 117). A ``sensor_msgs/LaserScan`` beam is read as REP 117 defines it, never as
open space unless it says so:

==========================================  ============================================
beam value                                  read as
==========================================  ============================================
``range_min <= r <= range_max``             an echo at ``r``
``-inf``, or finite ``r < range_min``       too close to measure: an obstacle at
(0 and negative values included)            ``range_min``
``+inf``                                    nothing within ``range_max``: free
NaN, or finite ``r > range_max``            invalid: no information
==========================================  ============================================

An invalid beam takes the nearer of its two valid neighbours (wrapping round on a full-turn
scan), so a gap in the data never opens free space; with no valid beam at all every beam
reads ``range_min``. (The safety stop, :mod:`lim2n.hw.safety`, reads a too-close beam as
0 m: it is somewhere below ``range_min``.) :class:`ScanResampler` keeps the share of
invalid beams and their widest run ahead, and
:class:`~lim2n.hw.controller.BridgeController` stops the robot when the scan is not
trusted (``max_invalid_fraction``, ``max_invalid_gap``). A message whose
numbers cannot describe a scan (no ranges, a NaN, zero or infinite ``angle_increment``,
``angle_max`` or the intensities disagreeing with the number of ranges, a fan of more than
one turn, ``range_max <= range_min``) is refused with a :class:`BridgeError` naming the field.

Example:
    >>> import math, numpy as np
    >>> from lim2n.envs.config import EnvConfig
    >>> from lim2n.hw.observation import LaserScanData, NavEnvAdapter
    >>> adapter = NavEnvAdapter(EnvConfig())
    >>> adapter.set_mission({"task": "goto", "goal": {"xy": [2.0, 0.0]}})
    >>> adapter.update_scan(LaserScanData(np.full(720, 3.0), -math.pi, math.pi / 360))
    >>> adapter.update_odometry(0.0, 0.0, 0.0)
    >>> obs = adapter.observe()
    >>> obs["scan"].shape, [round(float(v), 3) for v in obs["goal"]]
    ((360,), [0.167, 0.0, 1.0])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lim2n.config import parse_json
from lim2n.envs.config import EnvConfig
from lim2n.envs.constraints import (
    Constraint,
    Mission,
    constraints_from,
)
from lim2n.envs.guidance import Guidance
from lim2n.envs.lidar import Lidar, LidarConfig
from lim2n.envs.merged_scan import RegionSet, merge_scan
from lim2n.envs.observation import build_observation
from lim2n.envs.robot import make_robot
from lim2n.envs.static_map import StaticMap
from lim2n.envs.tasks import TASK_MODES, TaskMode
from lim2n.envs.types import Array, FloatArray
from lim2n.envs.world import World
from lim2n.errors import InputError
from lim2n.plan import Plan

if TYPE_CHECKING:
    from lim2n.envs.state import NavState

Frame = Literal["robot", "odom"]

# Observation params that simulate sensing errors in training; real data brings its own.
_TRAINING_NOISE = ("position_noise", "velocity_noise", "miss_prob")

MAP_FROM_CONFIG = "config"
"""The ``map`` that asks for the map the run config names (``world.map``), explicitly."""
MAP_OBSERVATIONS = ("path",)
"""Observation types computed on the robot's map."""


MAX_SCAN_BEAMS = 100_000
"""The most ranges a scan may have (the finest scanners give a few thousand)."""
MAX_PERSONS = 1_000
"""The most tracked persons one message may carry."""
MAX_MISSION_CHARS = 1_000_000
"""The longest mission JSON text read."""


class BridgeError(InputError):
    """Real-robot input cannot give an observation; the message says what is wrong."""


class NotReady(BridgeError):
    """Something the observation needs has not arrived yet (a scan, odometry, the VIP)."""


class NonFiniteInput(BridgeError):
    """A NaN or infinity where a finite number is needed (pose, velocity, a person)."""


@dataclass(frozen=True)
class LaserScanData:
    """A ``sensor_msgs/LaserScan`` as plain data: beam ``i`` looks at ``angle_min + i *
    angle_increment`` rad in the laser frame (counter-clockwise; a negative increment is a
    clockwise scanner). The ranges are read as REP 117 has them (the module docstring).
    ``angle_max``, when given, must agree with the number of ranges; a message that cannot
    describe a scan is a :class:`BridgeError` naming the field."""

    ranges: FloatArray
    angle_min: float
    angle_increment: float
    range_min: float = 0.0
    range_max: float = math.inf
    angle_max: float | None = None

    def __post_init__(self) -> None:
        try:
            ranges = np.asarray(self.ranges, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError, OverflowError) as exc:
            raise BridgeError(f"scan ranges must be numbers, got {self.ranges!r:.80}") from exc
        n = ranges.shape[0]
        if n < 1:
            raise BridgeError("scan has no ranges")
        if n > MAX_SCAN_BEAMS:
            raise BridgeError(f"scan has {n} ranges; at most {MAX_SCAN_BEAMS} are read")
        object.__setattr__(self, "ranges", ranges)
        for name in ("angle_min", "angle_increment", "range_min", "range_max", "angle_max"):
            raw = getattr(self, name)
            if raw is None:
                continue
            try:
                value = float(raw)
            except (TypeError, ValueError, OverflowError) as exc:
                raise BridgeError(f"scan {name} must be a number, got {raw!r:.80}") from exc
            finite_needed = name != "range_max"
            if math.isnan(value) or (finite_needed and not math.isfinite(value)):
                raise NonFiniteInput(f"scan {name} must be finite, got {value}")
            object.__setattr__(self, name, value)
        inc = self.angle_increment
        if inc == 0.0 and n > 1:
            raise BridgeError("scan angle_increment is 0 with more than one beam")
        if abs(self.angle_min) > 2 * math.tau:
            raise BridgeError(
                f"scan angle_min {self.angle_min:g} rad is not an angle in [-4 pi, 4 pi]"
            )
        span = abs(inc) * (n - 1)
        # One duplicate beam closing a full turn is common; more than a turn is not a scan.
        if span > math.tau + abs(inc) + 1e-6:
            raise BridgeError(
                f"scan spans {span:g} rad ({n} beams of angle_increment {inc:g}): more than one "
                "turn"
            )
        if self.angle_max is not None:
            end = self.angle_min + inc * (n - 1)
            slack = max(2 * abs(inc), 0.02 * span, 1e-6)
            if abs(end - self.angle_max) > slack:
                raise BridgeError(
                    f"scan angle_max {self.angle_max:g} rad disagrees with {n} ranges from "
                    f"angle_min {self.angle_min:g} rad by angle_increment {inc:g} rad (the last "
                    f"beam is at {end:g} rad)"
                )
        if self.range_min < 0.0:
            raise BridgeError(f"scan range_min must be >= 0 m, got {self.range_min:g}")
        if not self.range_max > self.range_min:
            raise BridgeError(
                f"scan range_max {self.range_max:g} m must be above range_min {self.range_min:g} m"
            )

    @property
    def full_turn(self) -> bool:
        """Whether the beams go all the way round (the first and last are neighbours)."""
        n = int(self.ranges.shape[0])
        step = abs(float(self.angle_increment))
        return step * n >= math.tau - 0.5 * step


def rep117(
    ranges: FloatArray, range_min: float, range_max: float
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """REP 117 beam semantics: ``(values, invalid, too_close)``. ``values`` holds each echo,
    ``range_min`` where ``too_close`` (``-inf`` or below ``range_min``), ``inf`` for nothing
    within ``range_max`` and NaN where ``invalid`` (NaN, or above ``range_max``)."""
    r = np.asarray(ranges, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        too_close = (r == -np.inf) | (np.isfinite(r) & (r < range_min))
        echo = np.isfinite(r) & (r >= range_min) & (r <= range_max)
        free = r == np.inf
    invalid = ~(too_close | echo | free)
    values = np.where(echo, r, np.nan)
    values[too_close] = range_min
    values[free] = np.inf
    return values, invalid, too_close


def fill_invalid(
    values: FloatArray, invalid: np.ndarray, full_turn: bool, fallback: float
) -> FloatArray:
    """``values`` with each invalid beam set to the nearer of its nearest valid neighbours on
    either side (round the turn when ``full_turn``); ``fallback`` when no beam is valid."""
    out = np.array(values, dtype=np.float64)
    if not invalid.any():
        return out
    n = out.shape[0]
    good = np.flatnonzero(~invalid)
    if good.size == 0:
        out[:] = fallback
        return out
    idx = np.arange(n)
    prev = np.maximum.accumulate(np.where(~invalid, idx, -1))
    nxt = np.minimum.accumulate(np.where(~invalid, idx, n)[::-1])[::-1]
    if full_turn:
        prev = np.where(prev < 0, good[-1], prev)
        nxt = np.where(nxt >= n, good[0], nxt)
    left = np.where(prev >= 0, out[np.clip(prev, 0, n - 1)], np.inf)
    right = np.where(nxt < n, out[np.clip(nxt, 0, n - 1)], np.inf)
    out[invalid] = np.minimum(left, right)[invalid]
    return out


def longest_run(mask: np.ndarray, circular: bool) -> int:
    """The most consecutive True values in ``mask`` (round the end when ``circular``)."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return 0
    if m.all():
        return int(m.shape[0])
    if circular:
        m = np.roll(m, -int(np.flatnonzero(~m)[0]))  # start on a False: no run crosses the end
    edges = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return int((ends - starts).max())


class ScanResampler:
    """Resample any LaserScan to the policy lidar's beams, min-pooling, so thin obstacles
    survive: each policy beam takes the nearest range among the source beams whose angle
    falls in its sector (its angle ± half an increment), after the REP 117 reading of the
    module docstring (too close is an obstacle at ``range_min``, an invalid beam the nearer of
    its valid neighbours).

    A sector no source beam falls in (a source sparser than the policy's lidar) takes its
    nearest source beam; a sector outside the source's field of view takes ``unseen_range``
    (default: the policy's ``range_max``, what the simulator reports for "no echo"). A sector
    whose source beams are all free (``+inf``) reads ``range_max``. ``laser_yaw`` is the
    scanner's mounting yaw on the robot in rad (pi for a scanner mounted backwards).

    After each call it keeps what the controller's stop rules read: ``valid_fraction``,
    ``invalid_fraction``, :meth:`widest_invalid`, and the source beams themselves, read and
    filled (``raw_ranges``, m: ``inf`` free, 0 too close, since that is somewhere below
    ``range_min``) at their angles in the robot frame (``raw_angles``, rad), and which of them
    were invalid (``raw_invalid``), for the safety stop.
    """

    def __init__(
        self, lidar: LidarConfig, laser_yaw: float = 0.0, unseen_range: float | None = None
    ) -> None:
        if not math.isfinite(laser_yaw):
            raise BridgeError(f"laser_yaw must be finite, got {laser_yaw}")
        self.lidar = lidar
        self.laser_yaw = float(laser_yaw)
        self.unseen_range = lidar.range_max if unseen_range is None else float(unseen_range)
        self.valid_fraction = 0.0
        """Share of source beams that saw something (an echo or too close) in the last scan."""
        self.invalid_fraction = 1.0
        """Share of source beams that were invalid (NaN or beyond range_max) in the last scan."""
        self.raw_ranges: FloatArray = np.zeros(0)
        self.raw_angles: FloatArray = np.zeros(0)
        self.raw_invalid = np.zeros(0, dtype=bool)
        self.raw_step = 0.0
        """Angle between source beams in rad."""
        self.raw_full_turn = False
        self._layout: tuple[int, float, float] | None = None
        self._sector = np.zeros(0, dtype=np.int64)
        self._fill = np.zeros(0, dtype=np.int64)
        self._unseen = np.zeros(0, dtype=bool)

    def _plan(self, n: int, angle_min: float, inc: float) -> None:
        """Which policy sector each source beam falls in, and how empty sectors fill."""
        cfg = self.lidar
        m = cfg.num_beams
        t_inc = cfg.angle_increment
        start = cfg.angle_min - 0.5 * t_inc
        src = angle_min + self.laser_yaw + inc * np.arange(n, dtype=np.float64)
        rel = np.mod(src - start, 2 * math.pi)
        sector = np.floor(rel / t_inc).astype(np.int64)
        if cfg.fov >= 2 * math.pi - 1e-9:
            sector %= m  # rounding may put a beam just past the last sector: it wraps to 0
        sector[(sector < 0) | (sector >= m)] = -1
        covered = np.zeros(m, dtype=bool)
        covered[sector[sector >= 0]] = True
        # Empty sectors: the source beam nearest in angle, if it is within one source step.
        target = cfg.angle_min + t_inc * np.arange(m, dtype=np.float64)
        nearest, gap = _nearest_beam(src, target)
        near_ok = gap <= max(abs(inc), 1e-12) * (1 + 1e-9)
        self._sector = sector
        self._fill = np.where(~covered & near_ok, nearest, -1)
        self._unseen = ~covered & ~near_ok
        self._layout = (n, angle_min, inc)
        self.raw_angles = np.remainder(src + math.pi, 2 * math.pi) - math.pi

    def __call__(self, scan: LaserScanData) -> FloatArray:
        """The policy-layout ranges in m, in ``[range_min, range_max]`` of the policy lidar."""
        cfg = self.lidar
        r = scan.ranges
        layout = (r.shape[0], scan.angle_min, scan.angle_increment)
        if layout != self._layout:
            self._plan(*layout)
        values, invalid, too_close = rep117(r, scan.range_min, scan.range_max)
        self.valid_fraction = float(np.mean(too_close | (~invalid & np.isfinite(values))))
        self.invalid_fraction = float(invalid.mean())
        full = scan.full_turn
        # The safety stop reads "too close" as touching (0 m): it is somewhere below
        # range_min, however large that is; the policy reads it at range_min, as trained.
        raw = fill_invalid(np.where(too_close, 0.0, values), invalid, full, 0.0)
        src = np.maximum(raw, scan.range_min)
        self.raw_ranges, self.raw_invalid = raw, invalid
        self.raw_step, self.raw_full_turn = abs(scan.angle_increment), full
        out = np.full(cfg.num_beams, np.inf)
        inside = self._sector >= 0
        np.minimum.at(out, self._sector[inside], src[inside])
        fill = self._fill >= 0
        out[fill] = src[self._fill[fill]]
        out[~np.isfinite(out)] = cfg.range_max
        out[self._unseen] = self.unseen_range
        np.clip(out, cfg.range_min, cfg.range_max, out=out)
        return out

    def widest_invalid(self, center: float = 0.0, half_width: float = math.pi) -> float:
        """The widest run of invalid beams (rad) within ``half_width`` of the robot-frame
        bearing ``center`` in the last scan: where an obstacle could hide unseen."""
        if self.raw_invalid.shape[0] == 0:
            return 0.0
        rel = np.abs(np.remainder(self.raw_angles - center + math.pi, 2 * math.pi) - math.pi)
        mask = self.raw_invalid & (rel <= half_width)
        return longest_run(mask, self.raw_full_turn) * self.raw_step


def _nearest_beam(src: FloatArray, target: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """For each ``target`` angle, the index of the ``src`` angle nearest round the circle
    (the lowest index on a tie) and its distance in rad; O((n + m) log n), so a scan of
    many beams cannot cost a beams-by-beams table."""
    n = src.shape[0]
    key = np.mod(src, 2 * math.pi)
    order = np.argsort(key, kind="stable")
    pos = np.searchsorted(key[order], np.mod(target, 2 * math.pi))
    # The nearest lies next to the insertion point; two each side cover a beam repeated at
    # the same angle (the closing beam of a full turn).
    cand = order[(pos[:, None] + np.arange(-2, 2)[None, :]) % n]
    gap = np.abs(np.remainder(src[cand] - target[:, None] + math.pi, 2 * math.pi) - math.pi)
    best = gap.min(axis=1)
    index = np.where(gap == best[:, None], cand, n).min(axis=1)
    return index, best


class TrackedCrowd:
    """The tracked persons as Task Mode Processing and the ``pedestrians`` observation read
    a crowd (a :class:`~lim2n.envs.state.TaskCrowd`; map frame, arrays indexed by slot).

    The VIP of the mission, once seen, keeps slot 0 (a task mode holds on to its slot) and
    its last seen position while the tracker loses it; ``vip_age`` says for how long.
    """

    def __init__(self, radius: float, vip: int | None = None) -> None:
        self.radius = radius
        self.vip = vip
        self.vip_seen_at = -math.inf
        self.now = 0.0
        self._vip_state: tuple[FloatArray, FloatArray] | None = None
        self.set(np.zeros(0, dtype=np.int64), np.zeros((0, 2)), np.zeros((0, 2)), 0.0)

    def set(self, ids: Array, positions: FloatArray, velocities: FloatArray, now: float) -> None:
        """Replace the persons (map frame) with these, observed at time ``now`` (s)."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
        self.now = now
        if self.vip is not None:
            hit = np.flatnonzero(ids == self.vip)
            if hit.size:
                i = int(hit[0])
                self._vip_state = (positions[i].copy(), velocities[i].copy())
                self.vip_seen_at = now
                keep = np.arange(ids.shape[0]) != i
                ids, positions, velocities = ids[keep], positions[keep], velocities[keep]
            if self._vip_state is not None:
                # A lost VIP stays where it was last seen, standing still.
                p, v = self._vip_state
                moving = self.vip_seen_at == now
                ids = np.concatenate([[self.vip], ids])
                positions = np.concatenate([p[None], positions])
                velocities = np.concatenate([(v if moving else np.zeros(2))[None], velocities])
        n = ids.shape[0]
        self.ids: np.ndarray = ids
        self.positions: FloatArray = positions
        self.velocities: FloatArray = velocities
        self.radii: FloatArray = np.full(n, self.radius)

    @property
    def vip_age(self) -> float:
        """Seconds since the VIP was last tracked (inf: never, or no VIP)."""
        return self.now - self.vip_seen_at

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    def index_of(self, pid: int) -> int:
        """The slot of the person with id ``pid``."""
        hits = np.flatnonzero(self.ids == pid)
        if hits.size == 0:
            raise KeyError(f"no tracked person with id {pid}; ids now: {self.ids.tolist()}")
        return int(hits[0])

    def circles(self) -> FloatArray:
        """The bodies as circles (n, 3): cx, cy, r."""
        return np.concatenate([self.positions, self.radii[:, None]], axis=1)

    # The guiding task mode steers the VIP through these. A real person walks on their own:
    # the robot guides them by where it drives, and the task reads where they are tracked.
    def steer(self, slot: int, goal: FloatArray) -> None:
        """Nothing: a tracked person cannot be told where to walk."""

    def hold(self, slot: int) -> None:
        """Nothing: a tracked person cannot be told to stop."""


@dataclass
class _PersonMemory:
    """Last positions of persons by id, to estimate velocities a tracker does not give."""

    positions: dict[int, FloatArray] = field(default_factory=dict)
    time: float = -math.inf


def _transform(pose: tuple[float, float, float], xy: FloatArray) -> FloatArray:
    """Points ``xy`` (k, 2) given in the frame whose pose in the parent is ``pose``, in the
    parent frame."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.stack(
        [pose[0] + c * xy[:, 0] - s * xy[:, 1], pose[1] + s * xy[:, 0] + c * xy[:, 1]], 1
    )


def _finite(what: str, names: tuple[str, ...], values: tuple[Any, ...]) -> tuple[float, ...]:
    """``values`` as floats, or a :class:`BridgeError` naming the ones that are not finite
    numbers."""
    out = []
    bad = []
    for name, value in zip(names, values, strict=True):
        try:
            f = float(value)
        except (TypeError, ValueError, OverflowError):
            raise BridgeError(f"{what} {name} must be a number, got {value!r:.40}") from None
        if not math.isfinite(f):
            bad.append(name)
        out.append(f)
    if bad:
        shown = ", ".join(f"{n}={v:g}" for n, v in zip(names, out, strict=True))
        raise NonFiniteInput(f"{what} {', '.join(bad)} not finite: {shown}")
    return tuple(out)


def _points(what: str, data: Any) -> FloatArray:
    """``data`` as (k, 2) floats, or a :class:`BridgeError` naming ``what``."""
    try:
        arr = np.asarray(data, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise BridgeError(f"{what} must be numbers, [x, y] each") from None
    if arr.size % 2:
        raise BridgeError(f"{what} must be [x, y] pairs, got {arr.size} numbers")
    return arr.reshape(-1, 2)


def _ids(data: Any) -> np.ndarray:
    """Person ids as int64, or a :class:`BridgeError`: whole numbers, each once."""
    arr = np.asarray(data).reshape(-1)
    if arr.dtype.kind == "f":
        if not (np.all(np.isfinite(arr)) and np.all(arr == np.round(arr))):
            raise BridgeError(f"person ids must be whole numbers, got {arr.tolist()[:10]}")
    elif arr.dtype.kind not in "iu" and arr.size:
        raise BridgeError(f"person ids must be whole numbers, got {arr.tolist()[:10]}")
    if arr.size and (np.abs(arr.astype(np.float64)).max() >= 2.0**62):
        raise BridgeError("person ids are too large")
    ids = arr.astype(np.int64)
    if np.unique(ids).size != ids.size:
        raise BridgeError(f"person ids repeat: {ids.tolist()[:10]}")
    return ids


def _rotate(yaw: float, v: FloatArray) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], 1)


class NavEnvAdapter:
    """A real robot's state presented as the env a policy was trained in.

    It is a :class:`~lim2n.envs.state.NavState`, what the observation types and task modes
    read of a :class:`~lim2n.envs.nav_env.NavEnv` (``config``, ``scan``, ``robot``, ``crowd``,
    ``lidar``, ``target``, ``goal``, ``np_random``, ``guidance``), and fills it from
    :meth:`update_scan`, :meth:`update_odometry`, :meth:`update_persons` and
    :meth:`set_mission`; :meth:`observe` then gives the observation the policy expects.
    Training-only noise in the observation config (pedestrian position and velocity noise,
    missed detections) is switched off: real data is noisy on its own.
    """

    def __init__(
        self,
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        *,
        laser_yaw: float = 0.0,
        unseen_range: float | None = None,
        map_to_odom: tuple[float, float, float] = (0.0, 0.0, 0.0),
        person_gate: float = 0.6,
        map: StaticMap | str | Path | None = None,
    ) -> None:
        self.config = EnvConfig.load(config)
        cfg = self.config
        self.lidar = Lidar(cfg.lidar)
        self.robot = make_robot(cfg.robot)
        self.crowd = TrackedCrowd(cfg.pedestrians.radius)
        self.np_random = np.random.default_rng(0)
        self.resampler = ScanResampler(cfg.lidar, laser_yaw, unseen_range)
        self.real_scan: FloatArray = np.full(self.lidar.num_beams, cfg.lidar.range_max)
        self.scan: FloatArray = self.real_scan.copy()
        self.goal: FloatArray = np.zeros(2)
        self.mission: Mission | None = None
        self.constraints: tuple[Constraint, ...] = ()
        self._told = RegionSet.of(())
        self.task: TaskMode | None = None
        # The path observation descends a distance field on the robot's map (set_map; no
        # random clutter) with the told constraints drawn in.
        self.guidance: Guidance | None = None
        self.map: StaticMap | None = None
        """The robot's map (map frame), None until given."""
        self._world: World | None = None
        self.person_gate = person_gate
        self._memory = _PersonMemory()
        self._next_id = 0
        self.has_scan = self.has_odometry = False
        self.map_to_odom = (0.0, 0.0, 0.0)
        self.set_map_to_odom(*map_to_odom)
        types = {
            name: {k: (0.0 if k in _TRAINING_NOISE else v) for k, v in params.items()}
            for name, params in cfg.observation.types.items()
        }
        self.observation_type = build_observation(self, types, cfg.observation.flatten)
        self.observation_space = self.observation_type.space()
        self.action_space = self.robot.action_space()
        if map is not None:
            self.set_map(map)

    @classmethod
    def from_run(cls, model: str | Path, **kwargs: Any) -> NavEnvAdapter:
        """The adapter for a trained model, with the env config of its run folder."""
        from lim2n.policies.sac import run_env_config

        cfg = run_env_config(Path(model))
        if cfg is None:
            raise BridgeError(
                f"no config.yaml beside {model} or in its parent folder; the observation must "
                "match training, so use a model inside the run folder lim2n train wrote"
            )
        return cls(cfg, **kwargs)

    # -- what the observation types and task modes read --------------------------------
    @property
    def target(self) -> FloatArray:
        """The task goal g^t in the map frame (Task Mode Processing)."""
        if self.task is None:
            raise NotReady("no task yet: set a mission and call observe()")
        return self.task.target

    @property
    def told_segments(self) -> FloatArray:
        """Outline edges (k, 4) of the told constraints in the map frame: the virtual
        obstacles merged into the scan."""
        return self._told.segments

    @property
    def needs_map(self) -> bool:
        """Whether the observation is computed on the robot's map (the ``path`` subgoal)."""
        return any(t in self.config.observation.types for t in MAP_OBSERVATIONS)

    def no_map_message(self) -> str:
        """Why there is no observation without a map, and how to give one."""
        types = ", ".join(t for t in MAP_OBSERVATIONS if t in self.config.observation.types)
        return (
            f"the policy observes the {types} subgoal, computed on the robot's map, and no map "
            f"was given: pass --map MAP (lim2n replay) or the ROS parameter map:=MAP or "
            f"map_topic:=/map (a Nav2 map YAML, a lim2n map YAML or a built-in map name); "
            f"--map {MAP_FROM_CONFIG} / map:={MAP_FROM_CONFIG} uses the map the run config "
            f"names ({self.config.world.map!r}), which is only right if the robot is there"
        )

    def require_map(self) -> None:
        """Raise :class:`BridgeError` when the observation needs a map and none is set."""
        if self.needs_map and self.map is None:
            raise BridgeError(self.no_map_message())

    # -- inputs ------------------------------------------------------------------------
    def set_map(self, map: StaticMap | str | Path) -> None:
        """The robot's map, in the map frame: a :class:`StaticMap` (e.g. from a
        ``nav_msgs/OccupancyGrid``), a Nav2 map YAML, a lim2n map YAML, a built-in map name,
        or ``"config"`` for the map the run config names. The path subgoal is computed on
        it from now on (a mission's guidance is rebuilt)."""
        if isinstance(map, StaticMap):
            smap = map
        else:
            name = self.config.world.map if str(map) == MAP_FROM_CONFIG else map
            try:
                smap = StaticMap.load(name)
            except ValueError as exc:  # MapError: names the file, the entry and the field
                raise BridgeError(f"robot map: {exc}") from exc
        self.map = smap
        self._world = None
        if self.mission is not None:
            self._update_guidance()

    def _update_guidance(self) -> None:
        """The path observation's field on the robot's map with the told constraints."""
        if not self.needs_map or self.map is None:
            self.guidance = None
            return
        if self._world is None:
            self._world = World(self.config.world, static_map=self.map)
        self.guidance = Guidance.for_world(self._world, self.constraints, self.config.robot.radius)

    def set_map_to_odom(self, x: float, y: float, yaw: float) -> None:
        """The pose of the odometry frame in the map frame (from localisation)."""
        a, b, c = _finite("map->odom transform", ("x", "y", "yaw"), (x, y, yaw))
        self.map_to_odom = (a, b, c)

    def set_mission(
        self,
        plan: Mission | dict[str, Any] | str,
        constraints: Any = None,
    ) -> None:
        """A new mission: a :class:`Mission`, a ``lim2n parse`` plan (dict or JSON text), with
        its constraints (map frame); ``constraints`` replaces the plan's own when given."""
        try:
            if isinstance(plan, str):
                if len(plan) > MAX_MISSION_CHARS:
                    raise BridgeError(
                        f"mission: {len(plan):,} characters; at most {MAX_MISSION_CHARS:,} are read"
                    )
                plan = parse_json(plan, "mission")  # depth-limited, unlike json.loads
            told_plan = (
                Plan.of(plan)
                if isinstance(plan, Mission)
                else Plan.from_json(plan, "mission", self.config.task.via_radius)
            )
            mission = told_plan.mission()
            told = told_plan.constraints
            if constraints is not None:
                told = constraints_from(constraints, "constraints")
        except BridgeError:
            raise
        except ValueError as exc:  # PlanError, ConfigError, ConstraintError: they name the field
            raise BridgeError(str(exc)) from exc
        self.mission = mission
        self.constraints = told
        self._told = RegionSet.of(told)
        self._update_guidance()
        # Following with no destination never completes.
        self.goal = np.array(mission.goal if mission.goal is not None else (math.inf, math.inf))
        old = self.crowd
        self.crowd = TrackedCrowd(self.config.pedestrians.radius, mission.vip)
        self.crowd.set(old.ids, old.positions, old.velocities, old.now)
        self.task = None

    def update_scan(self, scan: LaserScanData) -> None:
        """A new laser scan (laser frame), resampled to the policy's beams."""
        self.real_scan = self.resampler(scan)
        self.has_scan = True

    def update_odometry(
        self, x: float, y: float, yaw: float, v: float = 0.0, w: float = 0.0, vy: float = 0.0
    ) -> None:
        """The odometry pose (odom frame, m and rad) and body velocity (forward ``v`` and
        sideways ``vy`` in m/s, turn rate ``w`` in rad/s)."""
        x, y, yaw, v, w, vy = _finite(
            "odometry", ("x", "y", "yaw", "v", "w", "vy"), (x, y, yaw, v, w, vy)
        )
        t = self.map_to_odom
        xy = _transform(t, np.array([[x, y]]))[0]
        if not np.all(np.isfinite(xy)):
            raise NonFiniteInput(f"odometry position ({x:g}, {y:g}) m is too far out to place")
        r = self.robot
        r.x, r.y = float(xy[0]), float(xy[1])
        r.theta = math.remainder(float(yaw) + t[2], math.tau)
        r.v, r.w = float(v), float(w)
        r.vy = float(vy) if self.config.robot.kind == "holonomic" else 0.0
        self.has_odometry = True

    def update_persons(
        self,
        positions: Array,
        velocities: Array | None = None,
        ids: Array | None = None,
        frame: Frame = "robot",
        stamp: float | None = None,
    ) -> None:
        """Tracked persons (k, 2) in the robot or odom frame, with absolute velocities in that
        frame. Without ``ids`` (a ``PoseArray``) persons are matched to the last update by
        the nearest position within ``person_gate`` m; without ``velocities`` these come
        from the change of position since the last update at time ``stamp`` (s)."""
        if frame not in ("robot", "odom"):
            raise BridgeError(f"persons frame must be 'robot' or 'odom', got {frame!r}")
        pos = _points("person positions", positions)
        if pos.shape[0] > MAX_PERSONS:
            raise BridgeError(f"{pos.shape[0]} persons in one message; at most {MAX_PERSONS}")
        if not np.all(np.isfinite(pos)):
            raise NonFiniteInput("a tracked person's position is not finite")
        if frame == "robot":
            r = self.robot
            pose = (r.x, r.y, r.theta)
            # The robot's pose is only known in map once odometry arrived.
            if not self.has_odometry:
                raise NotReady("persons in the robot frame need odometry first")
        else:
            pose = self.map_to_odom
        world = _transform(pose, pos)
        if not np.all(np.isfinite(world)):
            raise NonFiniteInput("a tracked person's position is too far out to place")
        if stamp is not None:
            (now,) = _finite("persons", ("stamp",), (stamp,))
        else:
            now = self._memory.time
        idx = self._associate(world) if ids is None else _ids(ids)
        if idx.shape[0] != world.shape[0]:
            raise BridgeError(f"{idx.shape[0]} person ids for {world.shape[0]} positions")
        if velocities is not None:
            vel = _points("person velocities", velocities)
            if vel.shape != world.shape or not np.all(np.isfinite(vel)):
                raise NonFiniteInput("person velocities must be finite, one [vx, vy] per person")
            vel = _rotate(pose[2], vel)
        else:
            vel = np.zeros_like(world)
            dt = now - self._memory.time
            if 0.0 < dt < 1.0:
                for k, pid in enumerate(idx.tolist()):
                    prev = self._memory.positions.get(pid)
                    if prev is not None:
                        vel[k] = (world[k] - prev) / dt
        self._memory = _PersonMemory({int(p): world[k] for k, p in enumerate(idx)}, now)
        self.crowd.set(idx, world, vel, now)

    def _associate(self, world: FloatArray) -> np.ndarray:
        """Ids for untracked detections: the nearest previous person within the gate, else a
        new id (greedy, nearest pairs first)."""
        prev_ids = list(self._memory.positions)
        out = np.full(world.shape[0], -1, dtype=np.int64)
        if prev_ids:
            prev = np.array([self._memory.positions[i] for i in prev_ids])
            d = np.hypot(*(world[:, None, :] - prev[None, :, :]).transpose(2, 0, 1))
            used: set[int] = set()
            for flat in np.argsort(d, axis=None):
                k, j = divmod(int(flat), len(prev_ids))
                if d[k, j] > self.person_gate:
                    break
                if out[k] < 0 and j not in used:
                    out[k] = prev_ids[j]
                    used.add(j)
        for slot in np.flatnonzero(out < 0):
            self._next_id = int(max([self._next_id, *prev_ids])) + 1
            out[slot] = self._next_id
        return out

    def clear_persons(self, now: float = 0.0) -> None:
        """No persons tracked (the tracker went silent); a lost VIP keeps its last place."""
        self.crowd.set(np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros((0, 2)), now)

    # -- output ------------------------------------------------------------------------
    def ready(self) -> str:
        """Empty when :meth:`observe` can run; else what is missing."""
        if self.mission is None:
            return "no mission"
        if self.needs_map and self.map is None:
            return self.no_map_message()
        if not self.has_scan:
            return "no scan yet"
        if not self.has_odometry:
            return "no odometry yet"
        vip = self.mission.vip
        if vip is not None and self.task is None and vip not in self.crowd.ids:
            return f"VIP {vip} not tracked yet"
        return ""

    def completed(self) -> bool:
        """Whether the mission's task is done."""
        return self.task is not None and bool(self.task.completed())

    def observe(self) -> Any:
        """The observation for the current state; advances the task first (call once per
        control step). Raises :class:`NotReady` or :class:`NonFiniteInput`, never returns
        a non-finite value."""
        missing = self.ready()
        if missing:
            raise NotReady(missing)
        assert self.mission is not None
        if self.task is None:
            self.task = TASK_MODES[self.mission.task](self, self.mission, self.config.task)
        else:
            self.task.update()
        self.scan = merge_scan(self.real_scan, self.robot.pose, self._told.segments, self.lidar)
        obs = self.observation_type.observe()
        parts = obs.values() if isinstance(obs, dict) else [obs]
        for part in parts:
            if not np.all(np.isfinite(part)):
                raise NonFiniteInput("the observation has a non-finite value; check the inputs")
        return obs


if TYPE_CHECKING:
    # mypy: the adapter is what task modes and observation types read of an env.
    _IS_NAV_STATE: type[NavState] = NavEnvAdapter
