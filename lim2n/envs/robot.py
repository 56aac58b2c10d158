"""Robot kinematics: a unicycle with speed and acceleration limits, driven by (v, w)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from lim2n.envs.types import FloatArray


@dataclass(frozen=True)
class RobotConfig:
    """A differential-drive (unicycle) robot. Forward only: the real robot has no rear laser."""

    radius: float = 0.2
    """Footprint radius in m."""
    v_max: float = 0.6
    """Top forward speed in m/s."""
    w_max: float = 1.5
    """Top turn rate in rad/s."""
    a_max: float = 1.5
    """Linear acceleration limit in m/s^2."""
    alpha_max: float = 4.0
    """Angular acceleration limit in rad/s^2."""

    def __post_init__(self) -> None:
        for name in ("radius", "v_max", "w_max", "a_max", "alpha_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"robot.{name} must be > 0, got {getattr(self, name)}")


class UnicycleRobot:
    """State ``(x, y, theta, v, w)``; actions in [-1, 1]^2 map to v in [0, v_max], w in
    [-w_max, w_max], then acceleration limits apply over one step of ``dt`` seconds."""

    def __init__(self, config: RobotConfig | None = None) -> None:
        self.config = config or RobotConfig()
        self.x = self.y = self.theta = 0.0
        self.v = self.w = 0.0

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
        a0 = min(1.0, max(-1.0, float(action[0])))
        a1 = min(1.0, max(-1.0, float(action[1])))
        return 0.5 * (a0 + 1.0) * self.config.v_max, a1 * self.config.w_max

    def reset(self, pose: tuple[float, float, float]) -> None:
        """Place the robot at rest at ``pose``."""
        self.x, self.y, self.theta = (float(p) for p in pose)
        self.v = self.w = 0.0

    def step(self, action: FloatArray, dt: float) -> None:
        """Apply a normalised action for ``dt`` seconds."""
        if not (math.isfinite(float(action[0])) and math.isfinite(float(action[1]))):
            raise ValueError(f"action must be finite, got {list(action)}")
        cfg = self.config
        v_cmd, w_cmd = self.command(action)
        dv = cfg.a_max * dt
        dw = cfg.alpha_max * dt
        self.v = min(self.v + dv, max(self.v - dv, v_cmd))
        self.w = min(self.w + dw, max(self.w - dw, w_cmd))
        # Midpoint heading integrates an arc to second order at dt = 0.1 s.
        mid = self.theta + 0.5 * self.w * dt
        self.x += self.v * dt * math.cos(mid)
        self.y += self.v * dt * math.sin(mid)
        self.theta = math.remainder(self.theta + self.w * dt, math.tau)
