"""Task Mode Processing: turn the mission into the goal g^t the one policy steers to.

* point-to-point (``goto``): g^t is the next unpassed via point, then the end goal;
* following (``follow``): g^t sits behind the VIP at ``follow_distance`` so the robot holds
  a close, safe band (``follow_band``) and never runs into the VIP;
* guiding (``guide``): g^t is the VIP until the robot is near it, then the next via point
  or the end goal; when the robot–VIP distance grows past ``guide_far`` g^t switches back
  to the VIP, and forward again once near. The guided VIP walks after the robot while it is
  within ``vip_follow_range`` (or, while the robot leads, ``guide_far``) and stands still
  when it falls further behind.

A task mode reads the env through :class:`~lim2n.envs.state.TaskState` and steers the VIP
through the crowd's ``steer`` and ``hold``, so the same modes run in the simulator and on
the real robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from lim2n.config import ConfigError, num, validate
from lim2n.envs.constraints import Mission, ViaPoint
from lim2n.envs.types import FloatArray
from lim2n.errors import OptionError

if TYPE_CHECKING:
    from lim2n.envs.state import TaskState


@dataclass(frozen=True)
class TaskConfig:
    """Distances and thresholds of the three task modes (m unless noted)."""

    via_radius: float = num(0.5, gt=0, le=10.0, unit="m")
    """A via point counts as passed within this distance."""
    via_reach: float = num(0.25, ge=0.01, le=10.0, unit="m")
    """g^t moves on from a via point once the robot is this close to it, or inside
    ``via_radius`` and no longer closing in (its closest approach there). Aiming closer than
    the passing radius leaves room for a point the parser placed a little off the object.
    A point with a smaller radius is reached at its radius."""
    follow_band: tuple[float, float] = num((0.8, 1.5), gt=0, le=20.0, unit="m")
    """Robot–VIP centre distance that counts as following well."""
    follow_distance: float = num(1.1, gt=0, le=20.0, unit="m")
    """Where g^t sits behind the VIP, along the line from the VIP to the robot."""
    follow_lead: float = num(1.0, ge=0, le=10.0, unit="s")
    """g^t sits behind where the VIP will be in this many seconds at its current velocity
    (the lead at most ``follow_distance``, so a noisy tracked velocity cannot throw g^t
    past the VIP): a robot that slows as it nears its goal then keeps the distance behind a
    walking VIP instead of lagging out of the band. 0: behind where the VIP is, the g^t of
    before. In unseen generated homes 1 s took following from 6% to 26% success
    (docs/training.md, "What holds the runs back, measured")."""
    follow_catchup: float = num(0.0, ge=0, le=10.0)
    """While the robot is farther from the VIP than ``follow_distance``, g^t moves this many
    times the excess closer to the VIP (to where ``follow_lead`` aims, never past the VIP
    itself): a robot that slows as it nears g^t then drives on at speed until it is back at
    the distance, instead of settling at the band's far end. 0: g^t stays
    ``follow_distance`` behind. Measured on the
    evaluation homes it helps alone with the VIP and not among walkers who do not give way
    (docs/training.md, "Catching up with the VIP"), so it is off by default."""
    follow_success_fraction: float = num(0.6, gt=0, le=1.0)
    """Share of steps in the band a following episode needs to succeed."""
    vip_arrival: float = num(0.6, gt=0, le=10.0, unit="m")
    """The VIP has reached its destination within this distance."""
    guide_near: float = num(1.2, gt=0, le=20.0, unit="m")
    """Robot–VIP distance under which the robot leads toward the goal."""
    guide_far: float = num(2.5, gt=0, le=50.0, unit="m")
    """Robot–VIP distance over which the robot turns back for the VIP."""
    vip_follow_range: float = num(2.0, gt=0, le=50.0, unit="m")
    """The guided VIP walks after the robot while it is this close (while the robot leads,
    up to ``guide_far``), else it stops."""
    guide_arrival: float = num(1.5, gt=0, le=10.0, unit="m")
    """The guided VIP counts as arrived within this distance of the goal."""
    follow_share: float = num(0.0, ge=0, le=1.0)
    """Share of random episodes (reset without a ``mission`` or ``goal`` option) that are
    following tasks: a VIP starts 1-2 m from the robot and walks at 0.4-0.7 m/s along the
    shortest path to a random goal 4 m or more away, and the robot follows it. 0: none."""
    guide_share: float = num(0.0, ge=0, le=1.0)
    """Share of random episodes that are guiding tasks: a VIP stands 0.8-1.5 m from the
    robot, in its line of sight, and the robot leads it to a random goal 3 m or more away
    (a detour goal with ``world.detour_goals``). The rest of the random episodes are goto;
    ``follow_share + guide_share`` is at most 1. A map too cramped for the VIP gets a goto
    episode instead."""

    def __post_init__(self) -> None:
        if not self.via_reach > 0:
            raise ConfigError(f"task.via_reach must be > 0 m, got {self.via_reach}")
        validate(self, "task", recursive=False)
        lo, hi = self.follow_band
        if not lo < hi:
            raise ConfigError(
                f"task.follow_band: must be [near, far] with 0 < near < far m, got {[lo, hi]}"
            )
        if not lo <= self.follow_distance <= hi:
            raise ConfigError(
                f"task.follow_distance: {self.follow_distance} m must lie in task.follow_band "
                f"{[lo, hi]}"
            )
        if self.follow_share + self.guide_share > 1.0 + 1e-9:
            raise ConfigError(
                f"task.follow_share and task.guide_share: their sum is the share of random "
                f"episodes that follow or guide, at most 1; got {self.follow_share} + "
                f"{self.guide_share} = {self.follow_share + self.guide_share:g}"
            )
        if not self.guide_near < self.guide_far:
            raise ConfigError(
                f"task.guide_near and task.guide_far: need guide_near < guide_far, got "
                f"{self.guide_near} and {self.guide_far} m"
            )


class TaskMode:
    """One task's g^t and completion; subclasses override the small hooks."""

    name: ClassVar[str] = ""

    def __init__(self, env: TaskState, mission: Mission, config: TaskConfig) -> None:
        self.env = env
        self.mission = mission
        self.config = config
        self.via: tuple[ViaPoint, ...] = mission.via
        self.via_index = 0
        self._via_last = math.inf  # robot's distance to the current via point last step
        self.vip_slot = -1
        if mission.vip is not None:
            try:
                self.vip_slot = env.crowd.index_of(mission.vip)
            except KeyError as exc:
                raise OptionError(
                    f"mission names VIP {mission.vip}, but no pedestrian has that id "
                    f"(ids: {env.crowd.ids.tolist()}); place it with reset(options="
                    f"{{'pedestrians': [{{'id': {mission.vip}, 'position': [x, y]}}]}})"
                ) from exc

    # -- hooks ------------------------------------------------------------------------
    @property
    def target(self) -> FloatArray:
        """g^t in the map frame."""
        return self._route_target()

    def control_vip(self) -> None:
        """Steer the VIP before the crowd moves (guiding only)."""

    def update(self) -> None:
        """Advance the task after the robot and the crowd moved."""
        self._advance_via()

    def completed(self) -> bool:
        """Whether the task is done (the episode then ends)."""
        return self.via_index >= len(self.via) and self._robot_at(self.goal)

    def task_success(self) -> bool:
        """Task-specific success on completion, before failures are counted."""
        return True

    def info(self) -> dict[str, Any]:
        """Task ``info`` keys; every mode gives the same keys."""
        d = self.vip_distance()
        return {
            "task": self.name,
            "waypoints_passed": self.via_index,
            "vip_distance": d,
            "in_follow_band": bool(self.config.follow_band[0] <= d <= self.config.follow_band[1]),
            "follow_band_fraction": 0.0,
            "guide_leading": False,
        }

    # -- shared helpers ----------------------------------------------------------------
    @property
    def goal(self) -> FloatArray:
        """The end goal in the map frame."""
        return self.env.goal

    def _route_target(self) -> FloatArray:
        if self.via_index < len(self.via):
            return np.asarray(self.via[self.via_index].xy, dtype=np.float64)
        return self.goal

    def _advance_via(self) -> bool:
        if self.via_index < len(self.via):
            v = self.via[self.via_index]
            d = math.dist(self.env.robot.position, v.xy)
            # Within the passing radius, the closest approach also counts: a point beside a
            # wall or in clutter may lie further off than via_reach from anywhere reachable.
            closest = d <= v.radius and d > self._via_last - 0.005
            self._via_last = d
            if d <= min(self.config.via_reach, v.radius) or closest:
                self.via_index += 1
                self._via_last = math.inf
                return True
        return False

    def _robot_at(self, xy: FloatArray) -> bool:
        return math.dist(self.env.robot.position, xy) <= self.env.config.goal_tolerance

    def vip_position(self) -> FloatArray:
        """The VIP's position (NaN without a VIP)."""
        if self.vip_slot < 0:
            return np.full(2, np.nan)
        return np.asarray(self.env.crowd.positions[self.vip_slot], dtype=np.float64)

    def vip_distance(self) -> float:
        """Robot–VIP centre distance in m (inf without a VIP)."""
        if self.vip_slot < 0:
            return math.inf
        return math.dist(self.env.robot.position, self.vip_position())


class PointToPoint(TaskMode):
    """``goto``: the via points in order, then the end goal."""

    name = "goto"


class Following(TaskMode):
    """``follow``: stay in the distance band behind the VIP until it reaches its destination."""

    name = "follow"

    def __init__(self, env: TaskState, mission: Mission, config: TaskConfig) -> None:
        super().__init__(env, mission, config)
        self.steps = 0
        self.in_band = 0

    @property
    def target(self) -> FloatArray:
        vip = self.vip_position()
        lead = self.config.follow_lead
        led = 0.0  # how far ahead of the VIP g^t is aimed behind
        if lead > 0.0 and self.vip_slot >= 0:
            ahead = lead * np.asarray(self.env.crowd.velocities[self.vip_slot], np.float64)
            size = float(np.hypot(*ahead))
            cap = self.config.follow_distance
            led = min(size, cap)
            vip = vip + (ahead if size <= cap else ahead * (cap / size))
        away = self.env.robot.position - vip
        d = float(np.hypot(*away))
        if d < 1e-9:
            return vip
        behind = self.config.follow_distance
        lag = self.vip_distance() - behind
        if lag > 0.0 and self.config.follow_catchup > 0.0:
            # No nearer the led point than the lead: g^t stays behind the VIP itself.
            behind = max(led, behind - self.config.follow_catchup * lag)
        return np.asarray(vip + away / d * behind, dtype=np.float64)

    def update(self) -> None:
        self.steps += 1
        lo, hi = self.config.follow_band
        self.in_band += lo <= self.vip_distance() <= hi

    def completed(self) -> bool:
        return math.dist(self.vip_position(), self.goal) <= self.config.vip_arrival

    def band_fraction(self) -> float:
        """Share of steps so far spent in the follow band."""
        return self.in_band / self.steps if self.steps else 0.0

    def task_success(self) -> bool:
        return self.band_fraction() >= self.config.follow_success_fraction

    def info(self) -> dict[str, Any]:
        return {**super().info(), "follow_band_fraction": self.band_fraction()}


class Guiding(TaskMode):
    """``guide``: fetch the VIP, then lead it along the via points to the goal."""

    name = "guide"

    def __init__(self, env: TaskState, mission: Mission, config: TaskConfig) -> None:
        super().__init__(env, mission, config)
        self.leading = False
        # The VIP walks only where the robot takes it.
        env.crowd.hold(self.vip_slot)
        self._switch()

    def _switch(self) -> None:
        d = self.vip_distance()
        if self.leading and d > self.config.guide_far:
            self.leading = False
        elif not self.leading and d <= self.config.guide_near:
            self.leading = True

    @property
    def target(self) -> FloatArray:
        return self._route_target() if self.leading else self.vip_position()

    def control_vip(self) -> None:
        crowd = self.env.crowd
        i = self.vip_slot
        d = self.vip_distance()
        # While the robot leads, the VIP keeps after it until the robot counts it as lost
        # (guide_far): with vip_follow_range < guide_far alone, a robot waiting at the goal
        # with the VIP between the two would wait for ever.
        reach = self.config.vip_follow_range
        if self.leading:
            reach = max(reach, self.config.guide_far)
        if self.config.follow_band[0] < d <= reach:
            # Walk to a spot behind the robot, not into it, whether or not pedestrians see
            # the robot.
            robot = self.env.robot.position
            back = (crowd.positions[i] - robot) / d
            crowd.steer(i, robot + back * self.config.follow_band[0])
        else:
            crowd.hold(i)

    def update(self) -> None:
        self._switch()
        if self.leading:
            self._advance_via()
        else:
            self._via_last = math.inf  # closing in starts afresh when leading resumes

    def completed(self) -> bool:
        return (
            self.via_index >= len(self.via)
            and self._robot_at(self.goal)
            and math.dist(self.vip_position(), self.goal) <= self.config.guide_arrival
        )

    def info(self) -> dict[str, Any]:
        return {**super().info(), "guide_leading": self.leading}


TASK_MODES: dict[str, type[TaskMode]] = {
    cls.name: cls for cls in (PointToPoint, Following, Guiding)
}
