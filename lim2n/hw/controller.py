"""The real-robot control loop as plain Python: inputs in, a velocity command out, and every
reason to stop the robot decided here (stale scan or odometry, NaN, an untrusted scan, an
obstacle in the way, no mission, shutdown).

The ROS 2 node (:mod:`lim2n.hw.ros_node`) and bag replay (:mod:`lim2n.hw.replay`) only feed
:class:`BridgeController` with messages and a clock and send on what :meth:`~BridgeController.
tick` returns, so tests exercise all of the decisions without ROS.

Time. ``now`` is the receive time on one monotonic clock (the node's ``time.monotonic()``),
never a clock that can be set back: an input is fresh while ``0 <= now - received <=
timeout``, so data received before the clock went back is stale, not new. A message may also
carry its header ``stamp`` (s): it is dropped as stale when it is not newer than the last of
its kind, or older than its timeout compared with the newest stamp of any input (or with
``stamp_clock``, the ROS clock: ``stamp_check``). When the stamps of every input go back together
for ``stamp_resync`` s (a restarted simulator or bag), the new time line is followed.

Safety. Whatever the policy says, :class:`~lim2n.hw.safety.SafetyStop` zeroes the linear
command towards an obstacle nearer than the robot's radius plus ``stop_distance`` on the
raw scan; a scan with too many invalid beams (``max_invalid_fraction``) or a wide invalid
gap ahead (``max_invalid_gap``) is not trusted and stops the robot.
"""

from __future__ import annotations

import logging
import math
import traceback
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lim2n.config import num, validate
from lim2n.envs.constraints import Mission
from lim2n.envs.shield import ShieldConfig, reverse_problem, shield_state
from lim2n.envs.static_map import StaticMap
from lim2n.errors import InputError
from lim2n.hw.messages import Odometry, Persons, map_from_msg
from lim2n.hw.observation import BridgeError, Frame, LaserScanData, NavEnvAdapter
from lim2n.hw.safety import SafetyStop, Throttle

Policy = Callable[[Any], Any]
"""Observation -> normalised action (SB3's ``predict``, deterministic)."""

StampCheck = Literal["newest", "clock", "order"]
STAMP_CHECKS: tuple[StampCheck, ...] = ("newest", "clock", "order")

LOG = logging.getLogger("lim2n.hw")
WARN_INTERVAL = 2.0
"""Seconds between two warnings of one kind (the rest are counted, not logged)."""


@dataclass(frozen=True)
class ControllerConfig:
    """When to stop and how fast to go. Times in s, speeds in m/s and rad/s, angles in rad."""

    rate_hz: float = num(10.0, gt=0, le=1000, unit="Hz")
    """Control rate; the acceleration limits use the time between ticks."""
    scan_timeout: float = num(0.5, gt=0, unit="s")
    """Stop when the last scan is older than this."""
    odom_timeout: float = num(0.5, gt=0, unit="s")
    """Stop when the last odometry is older than this."""
    persons_timeout: float = num(1.0, gt=0, unit="s")
    """Forget tracked persons older than this (the tracker stopped publishing)."""
    vip_timeout: float = num(3.0, gt=0, unit="s")
    """Stop a follow or guide mission when its VIP has not been tracked for this long."""
    max_linear: float = num(0.0, ge=0, unit="m/s")
    """Cap on the forward (and backward) speed, below the training limit; 0: none."""
    max_lateral: float = num(0.0, ge=0, unit="m/s")
    """Cap on the sideways speed of a holonomic base; 0: none."""
    max_angular: float = num(0.0, ge=0, unit="rad/s")
    """Cap on the turn rate; 0: none."""
    accel_limits: bool = True
    """Ramp commands with the training robot's a_max and alpha_max (the dynamics the policy
    learned); a stop is always immediate."""
    min_valid_fraction: float = num(0.05, ge=0, lt=1)
    """Stop when fewer beams than this share see anything (a blocked or stalled scanner
    reads as open space everywhere)."""
    max_invalid_fraction: float = num(0.5, ge=0, le=1)
    """Stop when more than this share of the beams is invalid (NaN, beyond range_max): the
    scan is not trusted."""
    max_invalid_gap: float = num(0.35, gt=0, unit="rad")
    """Stop when a run of invalid beams at least this wide lies within front_half_width of
    ahead: an obstacle could hide in it (0.35 rad: 20 deg)."""
    front_half_width: float = num(math.pi / 2, gt=0, le=math.pi, unit="rad")
    """Half-width of the front searched for invalid gaps (pi/2: the front half)."""
    stop_distance: float = num(0.3, ge=0, unit="m")
    """The safety stop: no linear command towards an obstacle nearer than the robot's
    radius plus this, on the raw scan, whatever the policy says."""
    stop_half_width: float = num(0.5, gt=0, le=math.pi, unit="rad")
    """Half-width of the sector round the direction of travel that the safety stop checks."""
    stamp_check: StampCheck = "newest"
    """What a header stamp is checked against, besides going forward for its input:
    ``newest``: the newest stamp of any input (the sensors share one clock); ``clock``: the
    controller's ``stamp_clock``, the ROS clock (sim time, or clocks kept in sync; the newest
    stamp while it reads nothing); ``order``: nothing more (sensors on machines whose clocks
    differ)."""
    stamp_resync: float = num(2.0, gt=0, unit="s")
    """Follow the new time line when the header stamps of every input have gone back for
    this long (a restarted simulator or bag)."""
    persons_frame: Frame = "robot"
    """Frame of the tracked persons: ``robot`` or ``odom``."""
    shield: ShieldConfig | None = None
    """The people monitor (:mod:`lim2n.envs.shield`) on the tracked persons and the scan:
    it slows or turns the policy's command aside before a person comes too close.
    ``None`` (the default): the model's run config's ``shield`` section where it is on (a
    model trained with its own monitor keeps its settings), else the default monitor, on
    (on Benchmark v2 it cuts the shipped policy's collisions with people from 18% to 3% in
    Pedestrian). A section given here with ``enabled: true`` is used as it is; with
    ``enabled: false`` the model's run config decides (off unless it trained with one). A
    lost VIP counts as a person standing where it was last seen."""

    def __post_init__(self) -> None:
        validate(self)
        if self.shield is not None and not isinstance(self.shield, ShieldConfig):
            raise BridgeError(
                f"shield: expected a ShieldConfig (from a mapping, via the config loader), got "
                f"{self.shield!r}"
            )
        if self.persons_frame not in ("robot", "odom"):
            raise BridgeError(
                f"persons_frame must be 'robot' or 'odom', got {self.persons_frame!r}"
            )
        if self.stamp_check not in STAMP_CHECKS:
            raise BridgeError(
                f"stamp_check must be one of {STAMP_CHECKS}, got {self.stamp_check!r}"
            )


@dataclass(frozen=True)
class Command:
    """One tick's output: body-frame velocity (a ``geometry_msgs/Twist``: ``linear.x = vx``,
    ``linear.y = vy``, ``angular.z = w``) and why it is what it is."""

    vx: float
    vy: float
    w: float
    reason: str = ""
    """Empty while the policy drives; else why the robot is stopped."""
    action: tuple[float, ...] | None = None
    """The policy's normalised action (None when stopped before the policy ran)."""
    target: tuple[float, float] | None = None
    """g^t in the map frame, when known."""
    safety: str = ""
    """Why the safety stop zeroed the linear speed of this driving command (empty: it did
    not); the turn is the policy's, or the people monitor's when it turned aside."""
    monitor: str = ""
    """What the people monitor changed in this driving command (empty: nothing)."""

    @property
    def stopped(self) -> bool:
        """Whether this command holds the robot still for a reason."""
        return bool(self.reason)


def stop(reason: str) -> Command:
    """A zero command, for ``reason``."""
    return Command(0.0, 0.0, 0.0, reason)


class BridgeController:
    """Feeds real inputs to a :class:`NavEnvAdapter`, runs the policy, returns commands.

    Call ``on_*`` as messages arrive, with the receive time ``now`` (s, one monotonic clock)
    and, where the message has one, its header ``stamp`` (s), and :meth:`tick` at
    ``rate_hz``. Any problem gives a zero command with the reason, never an exception or a
    NaN. ``logger`` takes the warnings and errors, rate-limited (anything with ``warning``
    and ``error``, a :class:`logging.Logger` or a ROS node's logger; default: ``lim2n.hw``);
    ``stamp_clock`` (s, e.g. the ROS clock) is what header stamps are checked against when
    ``stamp_check`` is ``clock``.
    """

    def __init__(
        self,
        adapter: NavEnvAdapter,
        policy: Policy,
        config: ControllerConfig | None = None,
        *,
        logger: Any = None,
        stamp_clock: Callable[[], float] | None = None,
    ) -> None:
        self.adapter = adapter
        self.policy = policy
        self.config = cfg = config or ControllerConfig()
        radius = adapter.config.robot.radius
        self.safety = SafetyStop(radius, cfg.stop_distance, cfg.stop_half_width)
        self.shield = people_monitor(cfg.shield, adapter.config.shield)
        problem = reverse_problem(self.shield, adapter.config.robot, adapter.config.lidar.fov)
        if self.shield.enabled and problem:
            raise BridgeError(f"people monitor: {problem}")
        self.logger = logger or LOG
        self.warn = Throttle(self.logger.warning, WARN_INTERVAL)
        self._errors = Throttle(self.logger.error, WARN_INTERVAL)
        self.stamp_clock = stamp_clock
        self.scan_time = -math.inf
        self.odom_time = -math.inf
        self.persons_time = -math.inf
        self.faults: dict[str, str] = {}
        """Input kind -> why its last message was rejected (cleared by a good one)."""
        self.dropped: dict[str, str] = {}
        """Input kind -> why its last message was dropped as stale (cleared by a fresh one)."""
        self._stamps: dict[str, float] = {}
        self._back_since: dict[str, float] = {}
        self._heard: dict[str, float] = {}
        self.last = stop("not started")
        self.last_time = -math.inf
        self.is_shut_down = False
        self.last_observation: Any = None
        """What the policy saw on the last tick it drove (None before)."""

    # -- inputs ------------------------------------------------------------------------
    def reject(self, kind: str, message: str, now: float = math.nan) -> None:
        """Record that a ``kind`` message was refused (``message`` says why): the robot stops
        until a good one comes. For messages refused before they reach the controller (a
        conversion from ROS that failed)."""
        self.faults[kind] = message
        if kind == "persons" and math.isfinite(now):
            self.persons_time = now  # the fault clears when the persons go stale
        self.warn(f"bad:{kind}", f"dropped a message: {message}", _or0(now))

    def _guard(self, kind: str, update: Callable[[], None], now: float = math.nan) -> bool:
        try:
            update()
        except InputError as exc:
            self.reject(kind, f"bad {kind}: {exc}", now)
            return False
        except Exception as exc:  # a bug must stop the robot, not the node
            self._errors(
                f"error:{kind}",
                f"unexpected error on a {kind} message:\n{traceback.format_exc()}",
                _or0(now),
            )
            self.reject(kind, f"internal error on a {kind} message: {exc!r}", now)
            return False
        self.faults.pop(kind, None)
        return True

    def _fresh(self, kind: str, now: float, stamp: float | None, timeout: float) -> bool:
        """Whether a ``kind`` message received at ``now`` with header ``stamp`` is to be used;
        a stale one is noted in :attr:`dropped` and warned about."""
        if not math.isfinite(now):
            self.reject(kind, f"bad {kind}: receive time {now} is not finite")
            return False
        if stamp is None:
            return True
        if not math.isfinite(stamp):
            self.reject(kind, f"bad {kind}: header stamp {stamp} is not finite", now)
            return False
        why = self._stamp_problem(kind, float(stamp), now, timeout)
        if why:
            self.dropped[kind] = why
            self.warn(f"stale:{kind}", f"dropped a stale {kind} message: {why}", now)
            return False
        self.dropped.pop(kind, None)
        return True

    def _stamp_problem(self, kind: str, stamp: float, now: float, timeout: float) -> str:
        self._heard[kind] = now
        last = self._stamps.get(kind)
        if last is not None and stamp < last:
            self._back_since.setdefault(kind, now)
            if not self._all_went_back(now):
                return f"header stamp {last - stamp:.3f} s behind the last {kind} message's"
            self.warn(
                "resync",
                f"header stamps of every input went back for {self.config.stamp_resync:g} s: "
                "following the new time line",
                now,
            )
            self._stamps.clear()
            self._back_since.clear()
        elif last is not None and stamp == last:
            return f"header stamp repeats the last {kind} message's"
        else:
            self._back_since.pop(kind, None)
        mode = self.config.stamp_check
        if mode == "order":
            self._stamps[kind] = stamp
            return ""
        clock = self._clock_now() if mode == "clock" else None
        ref = clock if clock is not None else max([stamp, *self._stamps.values()])
        age = ref - stamp
        if age > timeout:
            by = "the clock" if clock is not None else "the newest stamp"
            return f"header stamp {age:.2f} s old by {by} (> {timeout:g} s)"
        self._stamps[kind] = stamp
        return ""

    def _clock_now(self) -> float | None:
        if self.stamp_clock is None:
            return None
        try:
            t = float(self.stamp_clock())
        except Exception:  # a clock that cannot be read is no clock: check against stamps
            return None
        # Sim time reads 0 until /clock arrives.
        return t if math.isfinite(t) and t > 0 else None

    def _all_went_back(self, now: float) -> bool:
        """Whether every stamped input heard lately has had stamps behind its last for
        ``stamp_resync`` s (one input replaying old data is not a new time line)."""
        wait = self.config.stamp_resync
        active = [k for k in self._stamps if now - self._heard.get(k, -math.inf) <= wait]
        return bool(active) and all(now - self._back_since.get(k, math.inf) >= wait for k in active)

    def on_scan(self, scan: LaserScanData, now: float, stamp: float | None = None) -> str:
        """A laser scan arrived at ``now``; returns why it was refused (empty: taken)."""
        if not self._fresh("scan", now, stamp, self.config.scan_timeout):
            return self.faults.get("scan", "")
        if self._guard("scan", lambda: self.adapter.update_scan(scan), now):
            self.scan_time = now
        return self.faults.get("scan", "")

    def on_odometry(self, odom: Odometry, now: float, stamp: float | None = None) -> str:
        """Odometry arrived at ``now``; returns why it was refused (empty: taken)."""
        a = self.adapter
        if not self._fresh("odometry", now, stamp, self.config.odom_timeout):
            return self.faults.get("odometry", "")
        if self._guard(
            "odometry",
            lambda: a.update_odometry(odom.x, odom.y, odom.yaw, odom.v, odom.w, odom.vy),
            now,
        ):
            self.odom_time = now
        return self.faults.get("odometry", "")

    def on_persons(self, persons: Persons, now: float, stamp: float | None = None) -> str:
        """Tracked persons arrived at ``now``; returns why they were refused (empty: taken)."""
        a = self.adapter
        frame = self.config.persons_frame
        if not self._fresh("persons", now, stamp, self.config.persons_timeout):
            return self.faults.get("persons", "")
        self._guard(
            "persons",
            lambda: a.update_persons(
                persons.positions, persons.velocities, persons.ids, frame, stamp=now
            ),
            now,
        )
        # A rejected message also counts: its fault clears when the persons go stale.
        self.persons_time = now
        return self.faults.get("persons", "")

    def on_mission(self, plan: Mission | dict[str, Any] | str, now: float = 0.0) -> str:
        """A new mission (a ``lim2n parse`` plan); returns the error, empty when accepted.
        A rejected plan also drops the mission it would have replaced: the robot stops."""
        ok = self._guard("mission", lambda: self.adapter.set_mission(plan), now)
        if not ok:
            self.adapter.mission = None
            self.adapter.task = None
        return self.faults.get("mission", "")

    def on_map(self, map: StaticMap | Any, now: float = 0.0, source: str = "/map") -> None:
        """The robot's map arrived: a :class:`StaticMap`, or a ``nav_msgs/OccupancyGrid``
        from the topic ``source``. The path subgoal is computed on it from now on; the same
        grid again changes nothing, and a bad one stops the robot until a good one comes."""

        def update() -> None:
            new = map if isinstance(map, StaticMap) else map_from_msg(map, source)
            if not _same_map(self.adapter.map, new):
                self.adapter.set_map(new)

        self._guard("map", update, now)

    def set_map_to_odom(self, x: float, y: float, yaw: float) -> None:
        """The pose of odom in map, from localisation."""
        self._guard("map_to_odom", lambda: self.adapter.set_map_to_odom(x, y, yaw))

    # -- output ------------------------------------------------------------------------
    def tick(self, now: float) -> Command:
        """The command to send at time ``now``."""
        if not math.isfinite(now):
            cmd = stop(f"the clock gave {now}, not a time")
        else:
            try:
                cmd = self._decide(now)
            except Exception as exc:  # whatever broke, the robot stops and the loop goes on
                trace = traceback.format_exc()
                self._errors("error:tick", f"unexpected error deciding the command:\n{trace}", now)
                cmd = stop(f"internal error: {exc!r}")
            self.last_time = now
        self.last = cmd
        return cmd

    def shutdown(self) -> Command:
        """Stop for good: this and every later tick is a zero command."""
        self.is_shut_down = True
        self.last = stop("shut down")
        return self.last

    def _stale(self, kind: str, since: float, timeout: float, now: float) -> str:
        """Why input ``kind`` received at ``since`` is stale at ``now`` (empty: fresh)."""
        if not math.isfinite(since):
            return f"no {kind} yet"
        age = now - since
        dropped = self.dropped.get(kind)
        tail = f"; last message dropped: {dropped}" if dropped else ""
        if age < 0:
            return f"{kind} stale (received {-age:.2f} s after now: the clock went back){tail}"
        if age > timeout:
            return f"{kind} stale ({age:.2f} s > {timeout} s){tail}"
        return ""

    def _decide(self, now: float) -> Command:
        cfg = self.config
        a = self.adapter
        if self.is_shut_down:
            return stop("shut down")
        if math.isfinite(self.persons_time) and not (
            0.0 <= now - self.persons_time <= cfg.persons_timeout
        ):
            a.clear_persons(now)
            self.faults.pop("persons", None)
            self.persons_time = -math.inf
        for kind in ("mission", "map", "scan", "odometry", "persons", "map_to_odom"):
            if kind in self.faults:
                return stop(self.faults[kind])
        if a.mission is None:
            return stop("no mission")
        for kind, since, timeout in (
            ("scan", self.scan_time, cfg.scan_timeout),
            ("odometry", self.odom_time, cfg.odom_timeout),
        ):
            why = self._stale(kind, since, timeout, now)
            if why:
                return stop(why)
        res = a.resampler
        if res.valid_fraction < cfg.min_valid_fraction:
            return stop(
                f"scan has returns on only {res.valid_fraction:.0%} of its beams; "
                "is the scanner blocked or stalled?"
            )
        untrusted = self._untrusted()
        if untrusted:
            self.warn("untrusted", untrusted, now)
            return stop(untrusted)
        vip = a.mission.vip
        lost = now - a.crowd.vip_seen_at
        if vip is not None and a.task is not None and not 0.0 <= lost <= cfg.vip_timeout:
            if lost < 0:
                return stop(f"VIP {vip} last seen after now: the clock went back")
            return stop(f"VIP {vip} lost for {lost:.1f} s")
        if a.completed():
            return stop("mission complete")
        try:
            obs = a.observe()
        except BridgeError as exc:
            return stop(str(exc))
        target = (float(a.target[0]), float(a.target[1]))
        self.last_observation = obs
        try:
            action = np.asarray(self.policy(obs), dtype=np.float64).reshape(-1)
        except Exception as exc:  # a policy failure must stop the robot, whatever it is
            return stop(f"policy failed: {exc!r}")
        if action.shape != a.action_space.shape or not np.all(np.isfinite(action)):
            return stop(f"policy gave a bad action {action.tolist()}")
        twist = a.robot.twist(action)
        shield = self.shield
        if shield.reverse > 0 and not self.safety.sector(math.pi, res.raw_angles).any():
            shield = replace(shield, reverse=0.0)  # this scanner does not see behind
        monitor = ""
        if shield.enabled and len(a.crowd):
            asked = twist
            twist, did = shield_state(shield, a, twist, 1.0 / cfg.rate_hz)
            if did:
                monitor = (
                    f"people monitor {did}: {twist[0]:.2f} m/s at {twist[2]:+.2f} rad/s "
                    f"(the policy asked {asked[0]:.2f} m/s at {asked[2]:+.2f} rad/s)"
                )
        vx, vy, w = self._limit(*twist, now)
        why, near = self.safety.check(vx, vy, res.raw_ranges, res.raw_angles, res.raw_invalid)
        if why:
            self.warn("safety", f"{why} (nearest {near:.2f} m): linear speed zeroed", now)
            vx = vy = 0.0
        asked_action = tuple(float(v) for v in action)
        return Command(vx, vy, w, "", asked_action, target, why, monitor)

    def _untrusted(self) -> str:
        """Why the last scan is not trusted (empty: it is)."""
        cfg = self.config
        res = self.adapter.resampler
        if res.invalid_fraction > cfg.max_invalid_fraction:
            return (
                f"scan not trusted: {res.invalid_fraction:.0%} of its beams are invalid (NaN or "
                f"beyond range_max; max_invalid_fraction {cfg.max_invalid_fraction:g})"
            )
        gap = res.widest_invalid(0.0, cfg.front_half_width)
        if gap >= cfg.max_invalid_gap:
            return (
                f"scan not trusted: {math.degrees(gap):.0f} deg of invalid beams ahead "
                f"(max_invalid_gap {cfg.max_invalid_gap:g} rad)"
            )
        return ""

    def _limit(self, vx: float, vy: float, w: float, now: float) -> tuple[float, float, float]:
        """Apply the caps, then ramp from the last command at the training accelerations."""
        cfg = self.config
        if cfg.max_linear > 0:
            vx = min(max(vx, -cfg.max_linear), cfg.max_linear)
        if cfg.max_lateral > 0:
            vy = min(max(vy, -cfg.max_lateral), cfg.max_lateral)
        if cfg.max_angular > 0:
            w = min(max(w, -cfg.max_angular), cfg.max_angular)
        if not cfg.accel_limits:
            return vx, vy, w
        rc = self.adapter.config.robot
        # A late tick must not allow a bigger jump than one period at the nominal rate.
        dt = min(max(now - self.last_time, 0.0), 1.0 / cfg.rate_hz)
        prev = self.last
        dvx, dvy = vx - prev.vx, vy - prev.vy
        change = math.hypot(dvx, dvy)
        if change > rc.a_max * dt:
            scale = rc.a_max * dt / change
            vx, vy = prev.vx + dvx * scale, prev.vy + dvy * scale
        dw = rc.alpha_max * dt
        w = min(prev.w + dw, max(prev.w - dw, w))
        return vx, vy, w


def people_monitor(own: ShieldConfig | None, model: ShieldConfig) -> ShieldConfig:
    """The monitor a controller runs (see :attr:`ControllerConfig.shield`): ``own`` where it
    is on; else the model's run config's where that is on; else, with ``own`` unset, the
    default monitor, on; else (``own`` switched off) the model's, off."""
    if own is not None and own.enabled:
        return own
    if model.enabled or own is not None:
        return model
    return ShieldConfig(enabled=True)


def _or0(now: float) -> float:
    """``now`` for the warning throttle, 0 when unknown."""
    return now if math.isfinite(now) else 0.0


def load_sb3_policy(model: str | Path, torch_threads: int = 1) -> Policy:
    """A deterministic policy from an SB3 SAC ``model.zip`` (CPU, ``torch_threads``)."""
    path = Path(model)
    if not path.is_file():
        raise BridgeError(f"model {path}: no such file (a model.zip from lim2n training)")
    from lim2n.policies.registry import sb3_policy

    try:
        return sb3_policy(path, torch_threads)
    except ImportError:
        raise
    except Exception as exc:  # a damaged zip or another library's model: SB3 raises many types
        raise BridgeError(
            f"model {path}: cannot load it as an SB3 SAC model.zip: {' '.join(str(exc).split())}"
        ) from None


def controller_for(
    model: str | Path,
    config: ControllerConfig | None = None,
    torch_threads: int = 1,
    *,
    map_later: bool = False,
    logger: Any = None,
    stamp_clock: Callable[[], float] | None = None,
    **adapter_kwargs: Any,
) -> BridgeController:
    """A controller driving with a trained model, observing as in its training run.

    ``map`` (in ``adapter_kwargs``) is the robot's map; a model that observes the path
    subgoal without one is refused (:meth:`NavEnvAdapter.require_map`) unless ``map_later``
    (it comes as a message, :meth:`BridgeController.on_map`). ``logger`` and
    ``stamp_clock`` are :class:`BridgeController`'s."""
    adapter = NavEnvAdapter.from_run(model, **adapter_kwargs)
    if not map_later:
        adapter.require_map()
    policy = load_sb3_policy(model, torch_threads)
    return BridgeController(adapter, policy, config, logger=logger, stamp_clock=stamp_clock)


def _same_map(old: StaticMap | None, new: StaticMap) -> bool:
    """Whether ``new`` is the occupancy grid the adapter already has (a re-sent ``/map``)."""
    if old is None or old.grid is None or new.grid is None or old.regions or old.objects:
        return old is new
    a, b = old.grid, new.grid
    return (
        a.resolution == b.resolution
        and a.origin == b.origin
        and a.cells.shape == b.cells.shape
        and bool(np.array_equal(a.cells, b.cells))
    )
