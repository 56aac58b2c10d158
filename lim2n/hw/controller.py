"""The real-robot control loop as plain Python: inputs in, a velocity command out, and every
reason to stop the robot decided here (stale scan or odometry, NaN, no mission, shutdown).

The ROS 2 node (:mod:`lim2n.hw.ros_node`) and bag replay (:mod:`lim2n.hw.replay`) only feed
:class:`BridgeController` with messages and a clock and send on what :meth:`~BridgeController.
tick` returns, so tests exercise all of the decisions without ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.envs.constraints import ConstraintError, Mission
from lim2n.envs.static_map import StaticMap
from lim2n.hw.messages import Odometry, Persons, map_from_msg
from lim2n.hw.observation import BridgeError, Frame, LaserScanData, NavEnvAdapter

Policy = Callable[[Any], Any]
"""Observation -> normalised action (SB3's ``predict``, deterministic)."""


@dataclass(frozen=True)
class ControllerConfig:
    """When to stop and how fast to go. Times in s, speeds in m/s and rad/s."""

    rate_hz: float = 10.0
    """Control rate; the acceleration limits use the time between ticks."""
    scan_timeout: float = 0.5
    """Stop when the last scan is older than this."""
    odom_timeout: float = 0.5
    """Stop when the last odometry is older than this."""
    persons_timeout: float = 1.0
    """Forget tracked persons older than this (the tracker stopped publishing)."""
    vip_timeout: float = 3.0
    """Stop a follow or guide mission when its VIP has not been tracked for this long."""
    max_linear: float = 0.0
    """Cap on the forward (and backward) speed, below the training limit; 0: none."""
    max_lateral: float = 0.0
    """Cap on the sideways speed of a holonomic base; 0: none."""
    max_angular: float = 0.0
    """Cap on the turn rate; 0: none."""
    accel_limits: bool = True
    """Ramp commands with the training robot's a_max and alpha_max (the dynamics the policy
    learned); a stop is always immediate."""
    min_valid_fraction: float = 0.05
    """Stop when fewer beams than this share have a return (a blocked or stalled scanner
    reads as open space everywhere)."""
    persons_frame: Frame = "robot"
    """Frame of the tracked persons: ``robot`` or ``odom``."""

    def __post_init__(self) -> None:
        for name in ("rate_hz", "scan_timeout", "odom_timeout", "persons_timeout", "vip_timeout"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value}")
        for name in ("max_linear", "max_lateral", "max_angular"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0 (0: no cap), got {value}")
        if not 0 <= self.min_valid_fraction < 1:
            raise ValueError(f"min_valid_fraction must be in [0, 1), got {self.min_valid_fraction}")
        if self.persons_frame not in ("robot", "odom"):
            raise ValueError(f"persons_frame must be 'robot' or 'odom', got {self.persons_frame!r}")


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

    @property
    def stopped(self) -> bool:
        """Whether this command holds the robot still for a reason."""
        return bool(self.reason)


def stop(reason: str) -> Command:
    """A zero command, for ``reason``."""
    return Command(0.0, 0.0, 0.0, reason)


class BridgeController:
    """Feeds real inputs to a :class:`NavEnvAdapter`, runs the policy, returns commands.

    Call ``on_*`` as messages arrive, with the receive time ``now`` (s, one monotonic clock),
    and :meth:`tick` at ``rate_hz``. Any problem gives a zero command with the reason, never
    an exception or a NaN.
    """

    def __init__(
        self,
        adapter: NavEnvAdapter,
        policy: Policy,
        config: ControllerConfig | None = None,
    ) -> None:
        self.adapter = adapter
        self.policy = policy
        self.config = config or ControllerConfig()
        self.scan_time = -math.inf
        self.odom_time = -math.inf
        self.persons_time = -math.inf
        self.faults: dict[str, str] = {}
        """Input kind -> why its last message was rejected (cleared by a good one)."""
        self.last = stop("not started")
        self.last_time = -math.inf
        self.is_shut_down = False
        self.last_observation: Any = None
        """What the policy saw on the last tick it drove (None before)."""

    # -- inputs ------------------------------------------------------------------------
    def _guard(self, kind: str, update: Callable[[], None]) -> bool:
        try:
            update()
        except (BridgeError, ConstraintError, ValueError) as exc:
            self.faults[kind] = f"bad {kind}: {exc}"
            return False
        self.faults.pop(kind, None)
        return True

    def on_scan(self, scan: LaserScanData, now: float) -> None:
        """A laser scan arrived at ``now``."""
        if self._guard("scan", lambda: self.adapter.update_scan(scan)):
            self.scan_time = now

    def on_odometry(self, odom: Odometry, now: float) -> None:
        """Odometry arrived at ``now``."""
        a = self.adapter
        if self._guard(
            "odometry", lambda: a.update_odometry(odom.x, odom.y, odom.yaw, odom.v, odom.w, odom.vy)
        ):
            self.odom_time = now

    def on_persons(self, persons: Persons, now: float) -> None:
        """Tracked persons arrived at ``now``."""
        a = self.adapter
        frame = self.config.persons_frame
        self._guard(
            "persons",
            lambda: a.update_persons(
                persons.positions, persons.velocities, persons.ids, frame, stamp=now
            ),
        )
        # A rejected message also counts: its fault clears when the persons go stale.
        self.persons_time = now

    def on_mission(self, plan: Mission | dict[str, Any] | str, now: float = 0.0) -> str:
        """A new mission (a ``lim2n parse`` plan); returns the error, empty when accepted.
        A rejected plan also drops the mission it would have replaced: the robot stops."""
        ok = self._guard("mission", lambda: self.adapter.set_mission(plan))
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

        self._guard("map", update)

    def set_map_to_odom(self, x: float, y: float, yaw: float) -> None:
        """The pose of odom in map, from localisation."""
        self._guard("map_to_odom", lambda: self.adapter.set_map_to_odom(x, y, yaw))

    # -- output ------------------------------------------------------------------------
    def tick(self, now: float) -> Command:
        """The command to send at time ``now``."""
        cmd = self._decide(now)
        self.last = cmd
        self.last_time = now
        return cmd

    def shutdown(self) -> Command:
        """Stop for good: this and every later tick is a zero command."""
        self.is_shut_down = True
        self.last = stop("shut down")
        return self.last

    def _decide(self, now: float) -> Command:
        cfg = self.config
        a = self.adapter
        if self.is_shut_down:
            return stop("shut down")
        if math.isfinite(self.persons_time) and now - self.persons_time > cfg.persons_timeout:
            a.clear_persons(now)
            self.faults.pop("persons", None)
            self.persons_time = -math.inf
        for kind in ("mission", "map", "scan", "odometry", "persons", "map_to_odom"):
            if kind in self.faults:
                return stop(self.faults[kind])
        if a.mission is None:
            return stop("no mission")
        if not math.isfinite(self.scan_time):
            return stop("no scan yet")
        if now - self.scan_time > cfg.scan_timeout:
            return stop(f"scan stale ({now - self.scan_time:.2f} s > {cfg.scan_timeout} s)")
        if not math.isfinite(self.odom_time):
            return stop("no odometry yet")
        if now - self.odom_time > cfg.odom_timeout:
            return stop(f"odometry stale ({now - self.odom_time:.2f} s > {cfg.odom_timeout} s)")
        if a.resampler.valid_fraction < cfg.min_valid_fraction:
            return stop(
                f"scan has returns on only {a.resampler.valid_fraction:.0%} of its beams; "
                "is the scanner blocked or stalled?"
            )
        vip = a.mission.vip
        lost = now - a.crowd.vip_seen_at
        if vip is not None and a.task is not None and lost > cfg.vip_timeout:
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
        vx, vy, w = self._limit(*a.robot.twist(action), now)
        return Command(vx, vy, w, "", tuple(float(v) for v in action), target)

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


def load_sb3_policy(model: str | Path, torch_threads: int = 1) -> Policy:
    """A deterministic policy from an SB3 SAC ``model.zip`` (CPU, ``torch_threads``)."""
    path = Path(model)
    if not path.is_file():
        raise BridgeError(f"model {path}: no such file (a model.zip from lim2n training)")
    from lim2n.policies.registry import sb3_policy

    return sb3_policy(path, torch_threads)


def controller_for(
    model: str | Path,
    config: ControllerConfig | None = None,
    torch_threads: int = 1,
    *,
    map_later: bool = False,
    **adapter_kwargs: Any,
) -> BridgeController:
    """A controller driving with a trained model, observing as in its training run.

    ``map`` (in ``adapter_kwargs``) is the robot's map; a model that observes the path
    subgoal without one is refused (:meth:`NavEnvAdapter.require_map`) unless ``map_later``
    (it comes as a message, :meth:`BridgeController.on_map`)."""
    adapter = NavEnvAdapter.from_run(model, **adapter_kwargs)
    if not map_later:
        adapter.require_map()
    return BridgeController(adapter, load_sb3_policy(model, torch_threads), config)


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
