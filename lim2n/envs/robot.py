"""Robot kinematics: a unicycle driven by (v, w), or a holonomic (Mecanum) base by (vx, vy, w)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from gymnasium import spaces

from lim2n.config import ConfigError, num, validate
from lim2n.envs.types import FloatArray


@dataclass(frozen=True)
class RobotConfig:
    """The robot base: a differential-drive unicycle or a holonomic (Mecanum) base.

    Forward only by default (``v_min = 0``), as in the paper: its robot has no rear laser, so
    the policy never learns to back into what it cannot see. A holonomic base may also slide
    sideways (``vy_max``): the side beams of a 360° scanner see where it goes. Set ``v_min``
    below 0 to allow reversing on a robot whose scanner sees clearly behind.
    """

    kind: Literal["unicycle", "holonomic"] = "unicycle"
    """``unicycle``: action (v, w); ``holonomic``: action (vx, vy, w) in the robot frame."""
    radius: float = num(0.2, gt=0, le=2.0, unit="m")
    """Footprint radius in m."""
    v_max: float = num(0.6, gt=0, le=10.0, unit="m/s")
    """Top forward speed in m/s."""
    v_min: float = num(0.0, ge=-10.0, le=0.0, unit="m/s")
    """Slowest forward speed in m/s; below 0 allows reversing (at most v_max backwards)."""
    vy_max: float = num(0.4, gt=0, le=10.0, unit="m/s")
    """Top sideways speed in m/s (holonomic only)."""
    w_max: float = num(1.5, gt=0, le=20.0, unit="rad/s")
    """Top turn rate in rad/s."""
    a_max: float = num(1.5, gt=0, le=100.0, unit="m/s^2")
    """Linear acceleration limit in m/s^2 (on the planar velocity vector when holonomic)."""
    alpha_max: float = num(4.0, gt=0, le=100.0, unit="rad/s^2")
    """Angular acceleration limit in rad/s^2."""

    def __post_init__(self) -> None:
        if self.kind not in ROBOT_KINDS:
            raise ConfigError(f"robot.kind must be one of {sorted(ROBOT_KINDS)}, got {self.kind!r}")
        validate(self, "robot", recursive=False)
        if not -self.v_max <= self.v_min <= 0:
            raise ConfigError(
                f"robot.v_min must be in [-v_max, 0] m/s, [{-self.v_max:g}, 0] with robot.v_max "
                f"{self.v_max:g}; got {self.v_min}"
            )


class UnicycleRobot:
    """State ``(x, y, theta, v, w)``; actions in [-1, 1]^2 map to v in [v_min, v_max], w in
    [-w_max, w_max], then acceleration limits apply over one step of ``dt`` seconds."""

    def __init__(self, config: RobotConfig | None = None) -> None:
        self.config = config or RobotConfig()
        self.x = self.y = self.theta = 0.0
        self.v = self.w = 0.0
        self.vy = 0.0
        """Sideways speed in m/s (always 0 for a unicycle)."""

    @property
    def radius(self) -> float:
        """Footprint radius in m."""
        return self.config.radius

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x, y, theta)`` in m, m, rad."""
        return (self.x, self.y, self.theta)

    @property
    def position(self) -> FloatArray:
        """``[x, y]`` in m."""
        return np.array([self.x, self.y])

    @property
    def world_velocity(self) -> FloatArray:
        """Velocity ``[vx, vy]`` in the map frame, m/s."""
        return np.array([self.v * math.cos(self.theta), self.v * math.sin(self.theta)])

    def action_space(self) -> spaces.Box:
        """Normalised action ``[linear, angular]`` in [-1, 1] each."""
        return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def command(self, action: FloatArray) -> tuple[float, float]:
        """The velocity command ``(v, w)`` in m/s, rad/s that a normalised action asks for."""
        vx, _, w = self.twist(action)
        return vx, w

    def twist(self, action: FloatArray) -> tuple[float, float, float]:
        """The body-frame velocity command ``(vx, vy, w)`` in m/s, m/s, rad/s of an action."""
        a0 = min(1.0, max(-1.0, float(action[0])))
        a1 = min(1.0, max(-1.0, float(action[1])))
        cfg = self.config
        return cfg.v_min + 0.5 * (a0 + 1.0) * (cfg.v_max - cfg.v_min), 0.0, a1 * cfg.w_max

    def action_of(self, twist: tuple[float, float, float]) -> FloatArray:
        """The normalised action that asks for the body-frame ``twist`` (vx, vy, w); the
        inverse of :meth:`twist` inside the limits (``vy`` is ignored: a unicycle has none)."""
        cfg = self.config
        a0 = 2.0 * (twist[0] - cfg.v_min) / (cfg.v_max - cfg.v_min) - 1.0
        out: FloatArray = np.clip(np.array([a0, twist[2] / cfg.w_max]), -1.0, 1.0)
        return out

    def reset(self, pose: tuple[float, float, float]) -> None:
        """Place the robot at rest at ``pose``."""
        self.x, self.y, self.theta = (float(p) for p in pose)
        self.v = self.w = self.vy = 0.0

    def step(self, action: FloatArray, dt: float) -> None:
        """Apply a normalised action for ``dt`` seconds."""
        if not (math.isfinite(float(action[0])) and math.isfinite(float(action[1]))):
            raise ValueError(f"action must be finite, got {list(action)}")
        self._integrate(self.twist(action), dt)

    def drive(self, twist: tuple[float, float, float], dt: float) -> None:
        """Drive the body-frame ``twist`` (vx, vy, w) for ``dt`` seconds, within the base's
        top speeds (backwards up to ``v_max``, whatever ``v_min`` lets the policy ask: the
        people monitor may back the robot away) and its acceleration limits."""
        if not all(math.isfinite(float(t)) for t in twist):
            raise ValueError(f"twist must be finite, got {list(twist)}")
        cfg = self.config
        self._integrate(
            (
                min(cfg.v_max, max(-cfg.v_max, float(twist[0]))),
                min(cfg.vy_max, max(-cfg.vy_max, float(twist[1]))),
                min(cfg.w_max, max(-cfg.w_max, float(twist[2]))),
            ),
            dt,
        )

    def _integrate(self, twist: tuple[float, float, float], dt: float) -> None:
        """One step of ``dt`` seconds towards the command ``twist``, acceleration-limited."""
        cfg = self.config
        v_cmd, w_cmd = twist[0], twist[2]
        dv = cfg.a_max * dt
        dw = cfg.alpha_max * dt
        self.v = min(self.v + dv, max(self.v - dv, v_cmd))
        self.w = min(self.w + dw, max(self.w - dw, w_cmd))
        # Midpoint heading integrates an arc to second order at dt = 0.1 s.
        mid = self.theta + 0.5 * self.w * dt
        self.x += self.v * dt * math.cos(mid)
        self.y += self.v * dt * math.sin(mid)
        self.theta = math.remainder(self.theta + self.w * dt, math.tau)


class HolonomicRobot(UnicycleRobot):
    """A Mecanum base: state adds the sideways speed ``vy``; actions in [-1, 1]^3 map to
    ``vx`` in [v_min, v_max], ``vy`` in [-vy_max, vy_max] and ``w`` in [-w_max, w_max].

    The acceleration limit ``a_max`` bounds the change of the planar velocity vector, so a
    diagonal start is no quicker than a straight one.
    """

    @property
    def world_velocity(self) -> FloatArray:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([self.v * c - self.vy * s, self.v * s + self.vy * c])

    def action_space(self) -> spaces.Box:
        """Normalised action ``[forward, sideways, angular]`` in [-1, 1] each."""
        return spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

    def twist(self, action: FloatArray) -> tuple[float, float, float]:
        a0, a1, a2 = (min(1.0, max(-1.0, float(action[i]))) for i in range(3))
        cfg = self.config
        return (
            cfg.v_min + 0.5 * (a0 + 1.0) * (cfg.v_max - cfg.v_min),
            a1 * cfg.vy_max,
            a2 * cfg.w_max,
        )

    def action_of(self, twist: tuple[float, float, float]) -> FloatArray:
        cfg = self.config
        a0 = 2.0 * (twist[0] - cfg.v_min) / (cfg.v_max - cfg.v_min) - 1.0
        out: FloatArray = np.clip(
            np.array([a0, twist[1] / cfg.vy_max, twist[2] / cfg.w_max]), -1.0, 1.0
        )
        return out

    def step(self, action: FloatArray, dt: float) -> None:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape[0] != 3 or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be 3 finite numbers (vx, vy, w), got {list(a)}")
        self._integrate(self.twist(a), dt)

    def _integrate(self, twist: tuple[float, float, float], dt: float) -> None:
        cfg = self.config
        vx_cmd, vy_cmd, w_cmd = twist
        dvx, dvy = vx_cmd - self.v, vy_cmd - self.vy
        change = math.hypot(dvx, dvy)
        limit = cfg.a_max * dt
        if change > limit:
            dvx, dvy = dvx * limit / change, dvy * limit / change
        self.v += dvx
        self.vy += dvy
        dw = cfg.alpha_max * dt
        self.w = min(self.w + dw, max(self.w - dw, w_cmd))
        mid = self.theta + 0.5 * self.w * dt
        c, s = math.cos(mid), math.sin(mid)
        self.x += (self.v * c - self.vy * s) * dt
        self.y += (self.v * s + self.vy * c) * dt
        self.theta = math.remainder(self.theta + self.w * dt, math.tau)


ROBOT_KINDS: dict[str, type[UnicycleRobot]] = {
    "unicycle": UnicycleRobot,
    "holonomic": HolonomicRobot,
}


def make_robot(config: RobotConfig | None = None) -> UnicycleRobot:
    """The robot of ``config.kind``."""
    cfg = config or RobotConfig()
    return ROBOT_KINDS[cfg.kind](cfg)
