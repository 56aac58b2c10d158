"""The robot's own obstacle stop, independent of the policy, and rate-limited warnings.

:class:`SafetyStop` reads the raw scan (the source beams after the REP 117 reading of
:mod:`lim2n.hw.observation`, never the policy's observation or the merged map with the told
constraints) and zeroes the linear part of a command that would drive towards an obstacle
nearer than the robot's radius plus ``stop_distance``, whatever the policy says; turning in
place stays allowed, so the policy can turn away. It looks in a sector of ``half_width``
round the direction of travel: ahead for ``vx > 0``, behind for ``vx < 0``, and the slide
direction of a holonomic base. A too-close beam counts as 0 m, and a sector whose beams are
all invalid (NaN, beyond range_max) stops the robot too: it cannot see where it goes. A
direction the scanner does not cover at all cannot be checked: backing up there (behind a
front-only scanner) stops the robot, a sideways slide is left to the policy. (A policy with
the default ``v_min = 0`` never reverses; the people monitor's ``shield.reverse`` may.)
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from lim2n.envs.types import FloatArray


class SafetyStop:
    """Zeroes the linear command towards an obstacle nearer than ``radius + stop_distance``
    (m) within ``half_width`` (rad) of the direction of travel."""

    def __init__(self, radius: float, stop_distance: float, half_width: float) -> None:
        self.radius = float(radius)
        self.stop_distance = float(stop_distance)
        self.half_width = float(half_width)

    @property
    def limit(self) -> float:
        """The range in m below which the robot does not drive towards an obstacle."""
        return self.radius + self.stop_distance

    def sector(self, heading: float, angles: FloatArray) -> np.ndarray:
        """Which beams look within ``half_width`` of the robot-frame bearing ``heading``."""
        rel = np.abs(np.remainder(angles - heading + math.pi, 2 * math.pi) - math.pi)
        return np.asarray(rel <= self.half_width)

    def check(
        self,
        vx: float,
        vy: float,
        ranges: FloatArray,
        angles: FloatArray,
        invalid: np.ndarray | None = None,
    ) -> tuple[str, float]:
        """Why the linear command ``(vx, vy)`` (m/s, robot frame) must be zeroed, empty when
        it may go, and the nearest range (m) in the direction of travel (NaN: no beam looks
        that way). ``ranges`` (m) and ``invalid`` are per beam at ``angles`` (rad)."""
        if math.hypot(vx, vy) <= 1e-9:
            return "", math.nan
        heading = math.atan2(vy, vx)
        inside = self.sector(heading, angles)
        if not inside.any():  # the scanner does not look that way
            if abs(heading) > 0.5 * math.pi:
                return "safety stop: the scanner does not see behind", math.nan
            return "", math.nan
        near = float(ranges[inside].min())
        where = _direction(heading)
        if invalid is not None and bool(np.all(invalid[inside])):
            return f"safety stop: no valid beam {where}", near
        if near < self.limit:
            return f"safety stop: obstacle within {self.limit:.2f} m {where}", near
        return "", near


def _direction(heading: float) -> str:
    if abs(heading) < 1e-6:
        return "ahead"
    if abs(abs(heading) - math.pi) < 1e-6:
        return "behind"
    return f"at {math.degrees(heading):+.0f} deg"


class Throttle:
    """Rate-limited warnings: the first under a key is sent at once, then at most one per
    ``interval`` s, saying how many were held back; a clock that goes back sends at once."""

    def __init__(self, sink: Callable[[str], None], interval: float = 2.0) -> None:
        self.sink = sink
        self.interval = float(interval)
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def __call__(self, key: str, message: str, now: float) -> bool:
        """Send ``message`` unless one under ``key`` went less than ``interval`` s before
        ``now``; whether it was sent."""
        last = self._last.get(key)
        if last is not None and 0.0 <= now - last < self.interval:
            self._held[key] = self._held.get(key, 0) + 1
            return False
        held = self._held.pop(key, 0)
        self._last[key] = now
        self.sink(message + (f" ({held} more like it held back)" if held else ""))
        return True


__all__ = ["SafetyStop", "Throttle"]
