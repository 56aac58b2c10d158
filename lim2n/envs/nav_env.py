"""``lim2n/Nav-v0``: point-to-point 2D lidar navigation among random obstacles."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from lim2n.config import ConfigError
from lim2n.envs.config import EnvConfig
from lim2n.envs.geometry import point_segments_distance
from lim2n.envs.lidar import Lidar
from lim2n.envs.observation import OBSERVATION_TYPES, CompositeObservation, parse_params
from lim2n.envs.pedestrians import Crowd, PedestrianSpec
from lim2n.envs.robot import UnicycleRobot
from lim2n.envs.types import Array, FloatArray
from lim2n.envs.world import World


class NavEnv(gym.Env[Any, np.ndarray]):
    """A robot with a 2D lidar drives to a goal in a room with fixed and random obstacles.

    ## Description
    The world is a static map (walls and furniture as polygons, from YAML) plus, each
    episode, two random square obstacles and four random line segments, as in the LIM2N
    paper's training set-up. Start and goal are sampled in free space, reachable from each
    other, at least ``world.start_goal_min_distance`` apart. The robot is a unicycle with
    speed and acceleration limits; it senses with a 360° laser (RPLIDAR A1 defaults).

    Subclasses add tasks and dynamic agents through small hooks, not by copying ``step``:
    ``_reset_task``, ``_update_world``, ``_update_task``, ``target``, ``_obstacle_circles``,
    ``_reward_terms``, ``_is_success`` and ``_extra_info``.

    ## Observation
    A ``Dict`` (or one flat ``Box`` with ``observation.flatten``) of the configured types;
    the defaults are:

    | key        | shape      | meaning                                     | range        |
    |------------|------------|---------------------------------------------|--------------|
    | `scan`     | (360,)     | laser ranges / range_max, beam 180 ahead     | [0, 1]       |
    | `goal`     | (3,)       | distance to g^t / 12 m, sin and cos bearing | [0,1],[-1,1] |
    | `velocity` | (2,)       | v / v_max, w / w_max                        | [0,1],[-1,1] |

    ## Action
    ``Box(-1, 1, (2,))``: ``a[0]`` maps linearly to forward speed ``v`` in [0, v_max] m/s
    (never backwards: the real robot has no rear laser) and ``a[1]`` to turn rate ``w`` in
    [-w_max, w_max] rad/s; acceleration limits apply.

    ## Rewards
    ``success`` on reaching the goal, ``collision`` on touching an obstacle, ``progress``
    per metre gained toward g^t, ``step`` every step, ``timeout`` at truncation; the terms of
    each step are in ``info["reward_terms"]``.

    ## Episode end
    ``terminated`` when the goal is reached (within ``goal_tolerance``) or on collision;
    ``truncated`` after ``max_steps`` steps.

    ## Info (the same keys every step, and at reset)
    ``is_success``, ``collision``, ``cost`` (1.0 on collision), ``distance_to_goal`` (m),
    ``clearance`` (m from the robot's rim to the nearest obstacle), ``reward_terms``,
    ``steps``.

    ## Arguments
    ``gym.make("lim2n/Nav-v0", config=..., render_mode="rgb_array")`` where ``config`` is an
    :class:`EnvConfig`, a dict of its fields, or a YAML path. ``reset(options=...)`` takes
    ``start: [x, y, theta]`` and ``goal: [x, y]`` to pin an episode, and
    ``randomize_obstacles: bool``.

    ## Version history
    * v0: initial release.

    Example:
        >>> import gymnasium as gym, lim2n
        >>> env = gym.make("lim2n/Nav-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs["scan"].shape, info["is_success"]
        ((360,), False)
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> sorted(info["reward_terms"])
        ['collision', 'progress', 'step', 'success', 'timeout']
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.config = EnvConfig.load(config)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        cfg = self.config
        self.world = World(cfg.world)
        self.lidar = Lidar(cfg.lidar)
        self.robot = UnicycleRobot(cfg.robot)
        self.crowd = Crowd(cfg.pedestrians)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.dt)}
        self.goal: FloatArray = np.zeros(2)
        self.scan: FloatArray = np.full(self.lidar.num_beams, cfg.lidar.range_max)
        self.steps = 0
        self.trail: list[tuple[float, float]] = []
        self._prev_distance = 0.0
        parts = {
            name: OBSERVATION_TYPES[name](self, parse_params(name, params))
            for name, params in cfg.observation.types.items()
        }
        self.observation_type = CompositeObservation(parts, cfg.observation.flatten)
        self.observation_space = self.observation_type.space()
        self.action_space = self.robot.action_space()
        self._renderer: Any = None

    # -- hooks for subclasses --------------------------------------------------------
    @property
    def target(self) -> FloatArray:
        """The task goal g^t the policy steers to now (point-to-point: the end goal)."""
        return self.goal

    def _reset_task(self, options: dict[str, Any]) -> None:
        """Pick start and goal (or take them from ``options``) and place the robot."""
        rng = self.np_random
        clearance = self.robot.radius + self.config.world.spawn_clearance
        if "start" in options:
            start = _pose_option(options["start"], "start")
            self._check_free(start[:2], "start")
        else:
            xy = self.world.sample_free(rng, clearance)
            start = np.array([xy[0], xy[1], rng.uniform(-math.pi, math.pi)])
        if "goal" in options:
            goal = _xy_option(options["goal"], "goal")
            self._check_free(goal, "goal")
        else:
            goal = self.world.sample_free(
                rng,
                clearance,
                near_to=start[:2],
                min_distance=self.config.world.start_goal_min_distance,
            )
        self.robot.reset((float(start[0]), float(start[1]), float(start[2])))
        self.goal = goal

    def _reset_crowd(self, options: dict[str, Any]) -> None:
        """Place the pedestrians: those in ``options["pedestrians"]``, then random ones."""
        raw = options.get("pedestrians") or []
        if not isinstance(raw, list | tuple):
            raise ValueError("reset option pedestrians must be a list of {id, position, ...}")
        specs = [
            p if isinstance(p, PedestrianSpec) else PedestrianSpec.from_dict(p, f"pedestrians[{i}]")
            for i, p in enumerate(raw)
        ]
        names = {p.id: p.name for p in self.world.map.people}
        self.crowd.reset(
            self.np_random, self.world, self.robot.position, specs, names, keep_clear=[self.goal]
        )

    def _update_world(self) -> None:
        """Advance whatever moves besides the robot (pedestrians) by one step."""
        r = self.robot
        self.crowd.step(
            self.np_random, self.world, self.config.dt, r.position, r.world_velocity, r.radius
        )

    def _update_task(self) -> None:
        """Update the task state after the robot moved (e.g. via points passed)."""

    def _obstacle_circles(self) -> FloatArray:
        """Round obstacles the lidar sees and the robot may hit, (k, 3): cx, cy, r."""
        return self.crowd.circles() if len(self.crowd) else _NO_CIRCLES

    def _sense(self) -> FloatArray:
        """The scan the policy sees."""
        return self.lidar.scan(
            self.robot.pose, self.world.layout.segments, self._obstacle_circles(), self.np_random
        )

    def _clearances(self) -> tuple[float, float]:
        """Free distance in m from the robot's rim to the nearest obstacle, and to the nearest
        pedestrian's body (inf without pedestrians)."""
        x, y = self.robot.x, self.robot.y
        obstacle = point_segments_distance(x, y, self.world.layout.segments) - self.robot.radius
        ped = math.inf
        if len(self.crowd):
            gaps = np.hypot(*(self.crowd.positions - (x, y)).T) - self.crowd.radii
            ped = float(gaps.min()) - self.robot.radius
        return float(obstacle), ped

    def _is_success(self) -> bool:
        """Whether the task is done."""
        return math.hypot(self.goal[0] - self.robot.x, self.goal[1] - self.robot.y) <= (
            self.config.goal_tolerance
        )

    def _reward_terms(
        self, success: bool, collision: bool, truncated: bool, progress: float
    ) -> dict[str, float]:
        r = self.config.reward
        return {
            "success": r.success if success else 0.0,
            "collision": r.collision if collision else 0.0,
            "progress": r.progress * progress,
            "step": r.step,
            "timeout": r.timeout if truncated else 0.0,
        }

    def _extra_info(self) -> dict[str, Any]:
        """More ``info`` keys (the same keys every step)."""
        return {}

    # -- gymnasium API ---------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - self._option_keys()
        if unknown:
            raise ValueError(
                f"unknown reset option {sorted(unknown)[0]!r}; "
                f"expected any of {sorted(self._option_keys())}"
            )
        randomize = options.get("randomize_obstacles", self.config.randomize_obstacles)
        self.world.reset(self.np_random, randomize=bool(randomize))
        self._reset_task(options)
        self._reset_crowd(options)
        self.steps = 0
        self.trail = [(self.robot.x, self.robot.y)]
        self.scan = self._sense()
        self._prev_distance = self._target_distance()
        zeros = dict.fromkeys(self._reward_names(), 0.0)
        info = self._info(False, (False, False), self._clearances(), zeros)
        return self.observation_type.observe(), info

    def step(self, action: Array) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        self.robot.step(action, self.config.dt)
        self._update_world()
        self._update_task()
        self.steps += 1
        self.trail.append((self.robot.x, self.robot.y))
        self.scan = self._sense()
        clearances = self._clearances()
        hits = (clearances[0] < 0.0, clearances[1] < 0.0)
        collision = hits[0] or hits[1]
        success = not collision and self._is_success()
        truncated = not (collision or success) and self.steps >= self.config.max_steps
        distance = self._target_distance()
        progress = self._prev_distance - distance
        self._prev_distance = distance
        terms = self._reward_terms(success, collision, truncated, progress)
        reward = float(sum(terms.values()))
        info = self._info(success, hits, clearances, terms)
        return self.observation_type.observe(), reward, success or collision, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from lim2n.envs.render import Renderer

        if self._renderer is None or self._renderer.world is not self.world:
            self._renderer = Renderer(self.world, self.config.render)
        frame: np.ndarray = self._renderer.draw(self)
        return frame

    # -- helpers ---------------------------------------------------------------------
    def _option_keys(self) -> set[str]:
        return {"start", "goal", "randomize_obstacles", "pedestrians"}

    def _reward_names(self) -> list[str]:
        return list(self._reward_terms(False, False, False, 0.0))

    def _target_distance(self) -> float:
        t = self.target
        return math.hypot(t[0] - self.robot.x, t[1] - self.robot.y)

    def _info(
        self,
        success: bool,
        hits: tuple[bool, bool],
        clearances: tuple[float, float],
        terms: dict[str, float],
    ) -> dict[str, Any]:
        r = self.robot
        info = {
            "is_success": success,
            "collision": hits[0] or hits[1],
            "collision_obstacle": hits[0],
            "collision_pedestrian": hits[1],
            "cost": 1.0 if hits[0] or hits[1] else 0.0,
            "distance_to_goal": math.hypot(self.goal[0] - r.x, self.goal[1] - r.y),
            "clearance": clearances[0],
            "pedestrian_distance": clearances[1],
            "personal_space_intrusion": clearances[1] < self.config.pedestrians.personal_space,
            "reward_terms": terms,
            "steps": self.steps,
        }
        info.update(self._extra_info())
        return info

    def _check_free(self, xy: FloatArray, what: str) -> None:
        if not self.world.is_free(xy, self.robot.radius):
            raise ValueError(
                f"reset option {what}={[round(float(v), 3) for v in xy]} is not free space "
                f"for a robot of radius {self.robot.radius} m on map {self.world.map.name!r} "
                f"({self.world.map.width:g} x {self.world.map.height:g} m); pick a point "
                f"at least that far from every obstacle"
            )

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a cache of images; rebuilt on the next render()
        return state


_NO_CIRCLES: FloatArray = np.zeros((0, 3), dtype=np.float64)


def _finite_list(value: Any, n: int, what: str) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"reset option {what} must be {n} numbers, got {value!r}") from exc
    if arr.shape[0] != n or not np.all(np.isfinite(arr)):
        raise ValueError(f"reset option {what} must be {n} finite numbers, got {value!r}")
    return arr


def _pose_option(value: Any, what: str) -> FloatArray:
    return _finite_list(value, 3, f"{what} ([x, y, theta] in m, m, rad)")


def _xy_option(value: Any, what: str) -> FloatArray:
    return _finite_list(value, 2, f"{what} ([x, y] in m)")


__all__ = ["ConfigError", "NavEnv"]
