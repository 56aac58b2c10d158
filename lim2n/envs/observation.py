"""Pluggable observation types: each has ``space()`` and ``observe()``; a registry picks them.

A new type is a small class with a frozen dataclass ``Params`` (validated strictly from the
config) registered under a name::

    @register_observation("my_type")
    class MyObservation(ObservationType):
        @dataclass(frozen=True)
        class Params:
            scale: float = 1.0

        def space(self) -> spaces.Box: ...
        def observe(self) -> np.ndarray: ...

Types read the env through :class:`~lim2n.envs.state.ObservedState` only, so the real robot's
adapter (:mod:`lim2n.hw.observation`) builds the same observation from sensor data.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from gymnasium import spaces

from lim2n.config import ConfigError, from_dict, num, validate
from lim2n.envs.lidar import MAX_BEAMS
from lim2n.envs.pedestrians import MAX_PEDESTRIANS
from lim2n.envs.types import Array

if TYPE_CHECKING:
    from lim2n.envs.state import ObservedState

OBSERVATION_TYPES: dict[str, type[ObservationType]] = {}

MAX_DISTANCE = 1000.0
"""The longest distance in m an observation type may scale by or look over."""
MAX_LOCAL_MAP_SIZE = 1024
"""The most cells a side of the local map may have (a million per observation)."""


def register_observation(name: str) -> Callable[[type[ObservationType]], type[ObservationType]]:
    """Class decorator: make an observation type available under ``name`` in configs."""

    def deco(cls: type[ObservationType]) -> type[ObservationType]:
        if name in OBSERVATION_TYPES:
            raise ValueError(f"observation type {name!r} is registered twice")
        cls.name = name
        OBSERVATION_TYPES[name] = cls
        return cls

    return deco


class ObservationType:
    """One part of the observation; built with the env it observes and its own params."""

    name: ClassVar[str] = ""

    @dataclass(frozen=True)
    class Params:
        """No parameters."""

    def __init__(self, env: ObservedState, params: Any) -> None:
        self.env = env
        self.params = params

    def space(self) -> spaces.Box:
        """The gymnasium space of :meth:`observe`'s output."""
        raise NotImplementedError

    def observe(self) -> Array:
        """This part of the observation, for the env's current state."""
        raise NotImplementedError


def parse_params(name: str, params: dict[str, Any]) -> Any:
    """Validate the config params of observation type ``name``."""
    if name not in OBSERVATION_TYPES:
        raise ConfigError(
            f"observation.types.{name}: unknown observation type {name!r}; registered: "
            f"{', '.join(sorted(OBSERVATION_TYPES))}"
        )
    cls = OBSERVATION_TYPES[name]
    if params is None:
        params = {}
    return from_dict(cls.Params, params, where=f"observation.types.{name}")


@register_observation("scan")
class ScanObservation(ObservationType):
    """The (merged) laser scan, ranges divided by ``range_max`` so values lie in [0, 1].

    With ``sectors``, beams are min-pooled into that many equal sectors (the nearest return
    per sector, which keeps thin obstacles that averaging would blur away).
    """

    @dataclass(frozen=True)
    class Params:
        sectors: int = num(0, ge=0, le=MAX_BEAMS, unit="sectors")
        """Min-pool the beams into this many sectors; 0 keeps every beam."""

        def __post_init__(self) -> None:
            validate(self, "observation.types.scan", recursive=False)

    def __init__(self, env: ObservedState, params: Params) -> None:
        super().__init__(env, params)
        n = env.lidar.num_beams
        if params.sectors and n % params.sectors:
            raise ConfigError(
                f"observation.types.scan.sectors={params.sectors} must divide the lidar's "
                f"{n} beams; pick a divisor such as {n // max(1, n // params.sectors)}"
            )
        self.size = params.sectors or n
        self.inv_range = 1.0 / env.lidar.config.range_max

    def space(self) -> spaces.Box:
        return spaces.Box(0.0, 1.0, shape=(self.size,), dtype=np.float32)

    def observe(self) -> Array:
        ranges = self.env.scan
        if self.size != ranges.shape[0]:
            ranges = ranges.reshape(self.size, -1).min(axis=1)
        return (ranges * self.inv_range).astype(np.float32)


@register_observation("goal")
class GoalObservation(ObservationType):
    """The task goal g^t in the robot frame: ``[distance / max_distance, sin, cos]`` of its
    bearing. Distance is clipped to ``max_distance`` m so the value lies in [0, 1]."""

    @dataclass(frozen=True)
    class Params:
        max_distance: float = num(12.0, ge=0.01, le=MAX_DISTANCE, unit="m")
        """Distance in m that maps to 1.0."""

        def __post_init__(self) -> None:
            validate(self, "observation.types.goal", recursive=False)

    def space(self) -> spaces.Box:
        return spaces.Box(
            np.array([0.0, -1.0, -1.0], np.float32), np.array([1.0, 1.0, 1.0], np.float32)
        )

    def observe(self) -> Array:
        x, y, theta = self.env.robot.pose
        gx, gy = self.env.target
        dist = math.hypot(gx - x, gy - y)
        bearing = math.atan2(gy - y, gx - x) - theta
        d = min(dist / self.params.max_distance, 1.0)
        return np.array([d, math.sin(bearing), math.cos(bearing)], dtype=np.float32)


@register_observation("path")
class PathObservation(ObservationType):
    """The next subgoal on the way to g^t around walls and told constraints: the point
    ``lookahead`` m down the geodesic distance field of :mod:`lim2n.envs.guidance`, as
    ``[sin, cos]`` of its bearing in the robot frame, then the path length to g^t divided by
    ``max_distance`` (clipped to 1). The field is drawn on the map the robot is given, so this
    is what a global planner would hand a local controller."""

    @dataclass(frozen=True)
    class Params:
        lookahead: float = num(0.6, gt=0, le=100.0, unit="m")
        """How far down the path the subgoal lies, m."""
        max_distance: float = num(20.0, ge=0.01, le=MAX_DISTANCE, unit="m")
        """Path length in m that maps to 1.0."""
        line_of_sight: bool = False
        """Keep the subgoal where the robot can drive straight to it with its radius clear
        (short of a wall end it is coming round), else the plain point down the path."""

        def __post_init__(self) -> None:
            validate(self, "observation.types.path", recursive=False)

    def space(self) -> spaces.Box:
        return spaces.Box(
            np.array([-1.0, -1.0, 0.0], np.float32), np.array([1.0, 1.0, 1.0], np.float32)
        )

    def observe(self) -> Array:
        guidance = self.env.guidance
        if guidance is None:
            raise RuntimeError("the path observation needs the env's guidance; reset the env")
        x, y, theta = self.env.robot.pose
        guidance.set_target(self.env.target)
        here = np.array([x, y])
        sx, sy = guidance.lookahead(here, self.params.lookahead, self.params.line_of_sight)
        if math.hypot(sx - x, sy - y) < 1e-6:  # on the target's cell: aim at g^t itself
            sx, sy = self.env.target
        bearing = math.atan2(sy - y, sx - x) - theta
        length = guidance.distance(here)
        if not math.isfinite(length):
            length = self.params.max_distance
        d = min(length / self.params.max_distance, 1.0)
        return np.array([math.sin(bearing), math.cos(bearing), d], dtype=np.float32)


@register_observation("velocity")
class VelocityObservation(ObservationType):
    """The robot's own velocity: ``[v / v_max, w / w_max]``, or ``[vx / v_max, vy / vy_max,
    w / w_max]`` for a holonomic robot. The first entry's low bound is ``v_min / v_max``
    (0 for a forward-only robot)."""

    def __init__(self, env: ObservedState, params: Any) -> None:
        super().__init__(env, params)
        cfg = env.robot.config
        self.holonomic = cfg.kind == "holonomic"
        self.v_low = cfg.v_min / cfg.v_max

    def space(self) -> spaces.Box:
        if self.holonomic:
            low = np.array([self.v_low, -1.0, -1.0], np.float32)
        else:
            low = np.array([self.v_low, -1.0], np.float32)
        return spaces.Box(low, np.ones_like(low), dtype=np.float32)

    def observe(self) -> Array:
        r = self.env.robot
        cfg = r.config
        v = min(max(r.v / cfg.v_max, self.v_low), 1.0)
        w = min(max(r.w / cfg.w_max, -1.0), 1.0)
        if self.holonomic:
            vy = min(max(r.vy / cfg.vy_max, -1.0), 1.0)
            return np.array([v, vy, w], dtype=np.float32)
        return np.array([v, w], dtype=np.float32)


def build_observation(
    env: ObservedState, types: dict[str, dict[str, Any]], flatten: bool
) -> CompositeObservation:
    """The observation of ``env`` made of the named ``types`` (name -> params), in order.

    ``env`` is a :class:`~lim2n.envs.nav_env.NavEnv` or any other
    :class:`~lim2n.envs.state.ObservedState`, such as the real-robot adapter in
    :mod:`lim2n.hw.observation`.
    """
    parts = {
        name: OBSERVATION_TYPES[name](env, parse_params(name, params))
        for name, params in types.items()
    }
    return CompositeObservation(parts, flatten)


class CompositeObservation:
    """Several observation types as a ``Dict`` space, or concatenated into one ``Box``."""

    def __init__(self, parts: dict[str, ObservationType], flatten: bool) -> None:
        if not parts:
            raise ConfigError("observation.types is empty; name at least one type, e.g. scan")
        self.parts = parts
        self.flatten = flatten

    def space(self) -> spaces.Space[Any]:
        if self.flatten:
            boxes = [p.space() for p in self.parts.values()]
            low = np.concatenate([b.low.ravel() for b in boxes])
            high = np.concatenate([b.high.ravel() for b in boxes])
            return spaces.Box(low, high, dtype=np.float32)
        return spaces.Dict({k: p.space() for k, p in self.parts.items()})

    def observe(self) -> Any:
        if self.flatten:
            return np.concatenate([p.observe().ravel() for p in self.parts.values()])
        return {k: p.observe() for k, p in self.parts.items()}


@register_observation("pedestrians")
class PedestrianObservation(ObservationType):
    """The ``k`` nearest tracked pedestrians in the robot frame, as a tracker (SPENCER)
    would report them: rows ``[x, y, vx, vy, present]`` sorted by distance, positions divided
    by ``max_range`` and velocities by ``max_speed``; rows past the last detection are zero
    with ``present = 0``. Detections get Gaussian noise and are missed with ``miss_prob``.
    """

    @dataclass(frozen=True)
    class Params:
        k: int = num(4, ge=1, le=MAX_PEDESTRIANS, unit="rows")
        """Rows (nearest pedestrians) in the observation."""
        max_range: float = num(6.0, ge=0.01, le=MAX_DISTANCE, unit="m")
        """Tracking range in m; pedestrians farther away are not reported."""
        max_speed: float = num(2.0, ge=0.01, le=100.0, unit="m/s")
        """Speed in m/s that maps to 1.0."""
        position_noise: float = num(0.0, ge=0, le=10.0, unit="m")
        """Std of Gaussian position noise in m."""
        velocity_noise: float = num(0.0, ge=0, le=10.0, unit="m/s")
        """Std of Gaussian velocity noise in m/s."""
        miss_prob: float = num(0.0, ge=0, lt=1.0)
        """Probability that a pedestrian in range is not detected this step."""

        def __post_init__(self) -> None:
            validate(self, "observation.types.pedestrians", recursive=False)

    def space(self) -> spaces.Box:
        # Noise may push a value past the bounds; it is clipped back into them.
        low = np.tile(np.array([-1, -1, -1, -1, 0], np.float32), (self.params.k, 1))
        return spaces.Box(low, np.ones_like(low), dtype=np.float32)

    def observe(self) -> Array:
        p = self.params
        out = np.zeros((p.k, 5), dtype=np.float32)
        crowd = self.env.crowd
        if not len(crowd):
            return out
        x, y, theta = self.env.robot.pose
        c, s = math.cos(theta), math.sin(theta)
        rel = crowd.positions - (x, y)
        # Rotate map-frame vectors into the robot frame (x ahead, y to the left).
        local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], 1)
        v = crowd.velocities
        vloc = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], 1)
        rng = self.env.np_random
        if p.position_noise > 0:
            local = local + rng.normal(0.0, p.position_noise, local.shape)
        if p.velocity_noise > 0:
            vloc = vloc + rng.normal(0.0, p.velocity_noise, vloc.shape)
        dist = np.hypot(local[:, 0], local[:, 1])
        seen = dist <= p.max_range
        if p.miss_prob > 0:
            seen &= rng.random(dist.shape[0]) >= p.miss_prob
        order = [i for i in np.argsort(dist, kind="stable") if seen[i]][: p.k]
        n = len(order)
        if n:
            out[:n, 0:2] = local[order] / p.max_range
            out[:n, 2:4] = vloc[order] / p.max_speed
            out[:n, 4] = 1.0
            np.clip(out[:n, :4], -1.0, 1.0, out=out[:n, :4])
        return out


@register_observation("local_map")
class LocalMapObservation(ObservationType):
    """The merged laser map centred on the robot: ``extent`` m in each direction rasterised
    to ``size`` x ``size`` cells, 255 where a merged-scan return lands, else 0.

    Shape ``(1, size, size)`` uint8 (channel first, an SB3 image space). Row 0 is ``extent``
    m ahead of the robot, column 0 is ``extent`` m to its left, so the robot sits in the
    middle facing up. Built from the scan alone, it is the same on a real robot.
    """

    @dataclass(frozen=True)
    class Params:
        size: int = num(64, ge=8, le=MAX_LOCAL_MAP_SIZE, unit="cells")
        """Cells per side."""
        extent: float = num(1.5, ge=0.01, le=MAX_DISTANCE, unit="m")
        """Metres from the robot to each edge (the paper's 1.5 m)."""

        def __post_init__(self) -> None:
            validate(self, "observation.types.local_map", recursive=False)

    def __init__(self, env: ObservedState, params: Params) -> None:
        super().__init__(env, params)
        self.cos = np.cos(env.lidar.angles)
        self.sin = np.sin(env.lidar.angles)
        self.scale = params.size / (2 * params.extent)

    def space(self) -> spaces.Box:
        n = self.params.size
        return spaces.Box(0, 255, shape=(1, n, n), dtype=np.uint8)

    def observe(self) -> Array:
        p = self.params
        out = np.zeros((1, p.size, p.size), dtype=np.uint8)
        r = self.env.scan
        hit = r < self.env.lidar.config.range_max
        # Hit points in the robot frame: x ahead, y to the left.
        rows = np.floor((p.extent - r * self.cos) * self.scale).astype(np.int64)
        cols = np.floor((p.extent - r * self.sin) * self.scale).astype(np.int64)
        ok = hit & (rows >= 0) & (rows < p.size) & (cols >= 0) & (cols < p.size)
        out[0, rows[ok], cols[ok]] = 255
        return out
