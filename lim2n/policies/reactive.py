"""A follow-the-gap reactive controller: steer to the free heading nearest the goal g^t.

It reads only what the policy sees (the scan and the goal in the robot frame), so it works
on any env whose observation has the ``scan`` and ``goal`` types. It is a sanity baseline
and the demo's driver, not a planner: it has no memory and can get stuck in dead ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lim2n.envs.types import FloatArray


@dataclass(frozen=True)
class GapFollower:
    """Maps a Dict observation to a normalised action ``[linear, angular]`` in [-1, 1]."""

    range_max: float = 12.0
    """The lidar's range_max in m (the scan observation is divided by it)."""
    goal_max_distance: float = 12.0
    """The goal observation's max_distance in m."""
    robot_radius: float = 0.2
    safety: float = 0.25
    """Extra clearance in m the chosen heading must have beyond the robot radius."""
    lookahead: float = 1.2
    """How far in m a heading must be free to count as open."""

    @classmethod
    def for_env(cls, env: Any) -> GapFollower:
        """A controller matched to ``env``'s lidar, robot and goal observation."""
        u = env.unwrapped
        goal = u.observation_type.parts["goal"].params
        return cls(
            range_max=u.lidar.config.range_max,
            goal_max_distance=goal.max_distance,
            robot_radius=u.robot.radius,
        )

    def __call__(self, obs: dict[str, FloatArray]) -> FloatArray:
        scan = np.asarray(obs["scan"], dtype=np.float64) * self.range_max
        d_goal = float(obs["goal"][0]) * self.goal_max_distance
        bearing = math.atan2(float(obs["goal"][1]), float(obs["goal"][2]))
        n = scan.shape[0]
        angles = -math.pi + (2 * math.pi / n) * np.arange(n) if n > 1 else np.zeros(1)
        # A heading is open when every beam within the robot's half-width of it, out to the
        # lookahead, is clear: the lateral offset of a hit at range r and angle a is r*sin(a).
        reach = min(self.lookahead, d_goal + self.robot_radius)
        width = self.robot_radius + self.safety
        rel = angles[:, None] - angles[None, :]
        rel = (rel + math.pi) % (2 * math.pi) - math.pi
        lateral = np.abs(scan[None, :] * np.sin(rel))
        ahead = scan[None, :] * np.cos(rel)
        blocked = (np.abs(rel) < math.pi / 2) & (lateral < width) & (ahead < reach)
        open_ = ~blocked.any(axis=1)
        dev = np.abs((angles - bearing + math.pi) % (2 * math.pi) - math.pi)
        if open_.any():
            heading = float(angles[np.argmin(np.where(open_, dev, np.inf))])
        else:
            heading = float(angles[np.argmax(scan)])  # boxed in: turn toward the most room
        front = float(scan[np.abs(angles) < 0.35].min()) if n > 1 else float(scan[0])
        turn = max(-1.0, min(1.0, 1.5 * heading))
        speed = max(0.0, math.cos(heading)) * min(1.0, (front - self.robot_radius) / 1.0)
        speed = min(speed, max(0.0, d_goal / 1.0))
        return np.array([2.0 * max(0.0, speed) - 1.0, turn], dtype=np.float32)
