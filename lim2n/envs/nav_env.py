"""``lim2n/Nav-v0``: the base navigation env (lidar robot, crowd, told constraints, task modes)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from shapely.geometry import Point, Polygon

from lim2n.config import ConfigError, brief
from lim2n.envs.config import EnvConfig
from lim2n.envs.constraints import (
    Constraint,
    Mission,
    PotentialObstacle,
    SafetyZone,
    ViaPoint,
    constraints_from,
    is_real,
    mission_from,
    polygon_from,
    real_numbers,
    vertices,
    via_from,
)
from lim2n.envs.generator import generate_home
from lim2n.envs.geometry import point_polygon_distance
from lim2n.envs.guidance import Guidance, route_points, shortest_length
from lim2n.envs.lidar import Lidar
from lim2n.envs.merged_scan import RegionSet, merge_scan
from lim2n.envs.observation import build_observation
from lim2n.envs.pedestrians import Crowd, PedestrianSpec
from lim2n.envs.robot import make_robot
from lim2n.envs.shield import shield_state
from lim2n.envs.static_map import MAX_ID, StaticMap, rectangle
from lim2n.envs.tasks import TASK_MODES, TaskMode
from lim2n.envs.types import Array, FloatArray
from lim2n.envs.world import FreeSpaceError, World
from lim2n.errors import OptionError

if TYPE_CHECKING:
    from lim2n.envs.state import NavState, RenderState


class ResetError(RuntimeError):
    """A random reset found no layout of this map where the start, the goal and the people
    fit, in :attr:`NavEnv.reset_attempts` draws; the message names the map, the seed, what
    did not fit and which setting to change. Not bad input: the options were sound (bad
    options raise :class:`~lim2n.errors.OptionError` before anything is drawn)."""


CONSTRAINT_SLACK = 1.0
"""How far in m a told constraint's or an extra obstacle's corners may lie outside the map's
rectangle (an outline drawn a little past a wall)."""


class _Unplaced(FreeSpaceError):
    """One draw of a reset could not place ``what`` (the start, the goal)."""

    def __init__(self, what: str, reason: str) -> None:
        super().__init__(f"{what}: {reason}")
        self.what = what
        self.reason = reason


@dataclass(frozen=True)
class StepOutcome:
    """What happened in one step: the input of the termination, reward, cost and info hooks.

    At reset it is all false with the start's clearances. Distances in m.
    """

    collision_obstacle: bool = False
    """The robot's body touched a laser-visible obstacle (wall, furniture, random clutter)."""
    collision_pedestrian: bool = False
    """The robot's body touched a person's."""
    completed: bool = False
    """The task completed (never on a collision step)."""
    touching_potential_obstacle: bool = False
    """The robot's body overlaps a ground-truth potential obstacle this step."""
    in_safety_zone: bool = False
    """The robot's body overlaps a ground-truth safety zone this step."""
    passed_via: bool = False
    """g^t moved on to a new point this step (a via point passed)."""
    progress: float = 0.0
    """Distance gained toward g^t this step (0 on the step g^t moved)."""
    clearance: float = math.inf
    """Gap from the robot's rim to the nearest laser-visible obstacle (< 0: touching)."""
    pedestrian_distance: float = math.inf
    """Gap between the robot's body and the nearest person's (inf without people)."""
    terminated: bool = False
    """The episode ended this step (set after :meth:`NavEnv._is_terminated`)."""
    truncated: bool = False
    """The episode was cut off this step (set after :meth:`NavEnv._is_truncated`)."""
    success: bool = False
    """Completed, the task's own success test passed, and no failure was scored."""

    @property
    def collision(self) -> bool:
        """A collision with an obstacle or a person."""
        return self.collision_obstacle or self.collision_pedestrian

    @property
    def in_hazard(self) -> bool:
        """On a potential obstacle or in a safety zone."""
        return self.touching_potential_obstacle or self.in_safety_zone


class NavEnv(gym.Env[Any, np.ndarray]):
    """A robot with a 2D lidar navigates a room among obstacles, people and unseen hazards.

    ## Description
    The world is a static map (walls and furniture as polygons, from YAML) plus, each
    episode, two random square obstacles and four random line segments, as in the LIM2N
    paper's training set-up, and four pedestrians (Social Force Model and ORCA). The robot
    is a unicycle with speed and acceleration limits; it senses with a 360° laser (RPLIDAR
    A1 defaults). Constraints the laser cannot see (potential obstacles, safety zones) are
    merged into the scan as virtual obstacles, and Task Mode Processing turns the mission
    (goto, follow or guide; via points; VIP) into the goal g^t, so one policy serves every
    task. Without reset options an episode is a random goto task, or with the shares
    ``task.follow_share`` and ``task.guide_share`` a following or guiding one with a random
    VIP; most episodes also get random potential obstacles, safety zones and via points
    (``constraints.probability``). With ``world.generated_share`` an episode may play in a
    freshly generated home instead of ``world.map``.

    Subclasses add tasks and dynamic agents through small hooks, not by copying ``step``:
    ``_reset_task``, ``_reset_crowd``, ``_reset_mode``, ``_update_world``, ``_update_task``,
    ``_obstacle_circles`` and ``_sense`` shape the episode; ``_is_terminated``,
    ``_is_truncated``, ``_reward_terms``, ``_cost_terms`` and ``_extra_info`` score a step,
    each from the step's :class:`StepOutcome`. Task modes, observation types and the renderer
    read the env as a :class:`~lim2n.envs.state.NavState` (and
    :class:`~lim2n.envs.state.RenderState`).

    ## Observation
    A ``Dict`` (or one flat ``Box`` with ``observation.flatten``) of the configured types
    (``scan``, ``goal``, ``path``, ``velocity``, ``pedestrians``, ``local_map``); the
    defaults are:

    | key        | shape      | meaning                                       | range        |
    |------------|------------|-----------------------------------------------|--------------|
    | `scan`     | (360,)     | merged ranges / range_max, beam 180 ahead     | [0, 1]       |
    | `goal`     | (3,)       | distance to g^t / 12 m, sin and cos bearing   | [0,1],[-1,1] |
    | `velocity` | (2,)       | v / v_max, w / w_max                          | [0,1],[-1,1] |

    ## Action
    ``Box(-1, 1, (2,))``: ``a[0]`` maps linearly to forward speed ``v`` in [0, v_max] m/s
    (never backwards: the real robot has no rear laser) and ``a[1]`` to turn rate ``w`` in
    [-w_max, w_max] rad/s; acceleration limits apply. With ``robot: {kind: holonomic}`` (a
    Mecanum base) it is ``Box(-1, 1, (3,))``: forward ``vx``, sideways ``vy`` in
    [-vy_max, vy_max] and ``w``, and the ``velocity`` observation has those three entries;
    ``robot.v_min < 0`` allows reversing.

    ## Rewards
    ``success`` on completing the task, ``collision`` on touching an obstacle or a person,
    ``progress`` per metre gained toward g^t (along the straight line, or with
    ``reward.progress_metric: geodesic`` along the path on the known map), ``step`` every
    step, ``timeout`` at truncation, ``hazard`` every step on a potential obstacle or in a
    safety zone, ``waypoint`` per via point passed, ``proximity`` per metre inside
    ``reward.proximity_margin`` of an obstacle and ``discomfort`` per metre inside a person's
    personal space (both off by default), ``monitor`` every step the people monitor changed
    the command (off by default); the terms of each step are in
    ``info["reward_terms"]``.

    ## Episode end
    ``terminated`` when the task completes or on a collision with a laser-visible obstacle
    or a person (touching a potential obstacle or entering a safety zone does not end it);
    ``truncated`` after ``max_steps`` steps.

    ## Info (the same keys every step, and at reset)
    Outcome: ``is_success`` (completed with no failure), ``task_completed``, ``collision``,
    ``collision_obstacle``, ``collision_pedestrian``. Failures scored against the ground
    truth, episode-cumulative: ``touched_potential_obstacle`` (alpha),
    ``entered_safety_zone`` (beta), ``missed_waypoint`` (gamma, set at the end).
    Safety and social: ``cost`` (1.0 on a step with a collision or inside a hazard) and,
    beside it, one cost per source as safety-gymnasium has them (1.0 on a step with it,
    else 0.0, present in every scenario): ``cost_collision`` (an obstacle or a person),
    ``cost_potential_obstacle`` (touching a ground-truth potential obstacle),
    ``cost_safety_zone`` (inside a ground-truth safety zone); ``clearance`` and
    ``pedestrian_distance`` (m, body to body), ``personal_space_intrusion``. Task: ``task``,
    ``waypoints_passed``, ``checkpoints_passed``, ``vip_distance``, ``in_follow_band``,
    ``follow_band_fraction``, ``guide_leading``, ``distance_to_goal``. Motion: ``pose``
    (``[x, y, theta]`` of the robot in m, m, rad, floats) and ``path_length`` (m driven
    since reset, the sum of ``math.dist`` between successive positions). And
    ``reward_terms``, ``steps``.

    ## Arguments
    ``gym.make("lim2n/Nav-v0", config=..., render_mode="rgb_array")`` where ``config`` is an
    :class:`EnvConfig`, a dict of its fields, or a YAML path. ``world.map`` is a built-in map,
    a map YAML or a robot's Nav2 ``map_server`` YAML (occupied and unknown cells are walls;
    starts, goals and people land in free known space), wherever its origin lies.
    ``reset(options=...)`` takes ``start: [x, y, theta]``; ``goal: [x, y]`` or ``mission`` (a
    :class:`Mission` or the ``lim2n parse`` JSON shape); ``constraints`` (what the robot is
    told: objects or DESIGN.md dicts); ``hazards`` and ``checkpoints`` (the ground truth scored,
    by default what it was told); ``pedestrians`` (scenario people: ``{id, position, route,
    policy, speed, loop}``); ``obstacles`` (extra laser-visible polygons);
    ``randomize_obstacles: bool``. What the options leave random is drawn again, random
    obstacles included, when it does not fit the map (up to ``reset_attempts`` layouts, all from
    the seeded generator, so a seed still gives one episode); then :class:`ResetError` says what
    to change. ``start`` may also be ``[x, y]`` (a random heading).

    Every option is checked before anything is drawn, and bad ones raise
    :class:`~lim2n.errors.OptionError` naming the option: unknown keys (the message lists the
    known ones); points that are not finite real numbers (a bool or a string is not one) or lie
    off the map; a start, goal, via point or checkpoint inside a static obstacle (the message
    says which, and where the nearest free space is); polygons with fewer than 3 distinct
    corners, no area, crossing edges or corners more than ``CONSTRAINT_SLACK`` m off the map;
    a ``randomize_obstacles`` that is not true or false; pedestrian and VIP ids outside
    0..``MAX_ID`` or used twice. A pinned start, goal or person that is not free space in the
    episode's layout fails at once, with the same error.

    ## Version history
    * v0: initial release.

    Example:
        >>> import gymnasium as gym, lim2n
        >>> env = gym.make("lim2n/Nav-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs["scan"].shape, info["is_success"]
        ((360,), False)
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> sorted(info["reward_terms"])  # doctest: +NORMALIZE_WHITESPACE
        ['collision', 'discomfort', 'hazard', 'monitor', 'progress', 'proximity', 'step',
         'success', 'timeout', 'waypoint']
        >>> sorted(k for k in info if k.startswith("cost"))
        ['cost', 'cost_collision', 'cost_potential_obstacle', 'cost_safety_zone']
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012
    reset_attempts = 20
    """Layouts (random obstacles, start, goal, constraints, people) a reset draws before it
    gives up with :class:`ResetError`; a seed whose first draw fits gets that one."""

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
        self._map_world = self.world
        """The world on ``world.map``; ``world`` is a generated home in some episodes."""
        self.lidar = Lidar(cfg.lidar)
        self.robot = make_robot(cfg.robot)
        self.crowd = Crowd(cfg.pedestrians)
        self._next_crowd: Crowd | None = None
        """The crowd of a :meth:`reconfigure`, taken at the next reset."""
        self.shield = ""
        """What the people monitor did to this step's command: "", "slowed", "turned" or
        "backed"."""
        self.contact = [0.0, 0.0]
        """At a step the robot touched a person: how fast the robot and the person each
        closed the gap between them along the line of centres (m/s; [0, 0] otherwise)."""
        self.executed_action: list[float] = []
        """The normalised action the base got this step (the policy's, or the monitor's; empty
        after a reset)."""
        self._task_people: list[PedestrianSpec] = []
        """People the task adds (a drawn VIP), placed by _reset_crowd before the random ones."""
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.dt)}
        self.goal: FloatArray = np.zeros(2)
        self.scan: FloatArray = np.full(self.lidar.num_beams, cfg.lidar.range_max)
        self.real_scan: FloatArray = self.scan.copy()
        self.mission = Mission("goto", goal=(0.0, 0.0))
        self.constraints: tuple[Constraint, ...] = ()
        self.hazards: tuple[Constraint, ...] = ()
        self.checkpoints: tuple[ViaPoint, ...] = ()
        self.task: TaskMode = TASK_MODES["goto"](self, self.mission, cfg.task)
        self.steps = 0
        self.trail: list[tuple[float, float]] = []
        self.path_length = 0.0
        """Metres driven since reset."""
        self._prev_distance = 0.0
        # The distance field to g^t, for the geodesic progress reward and the path
        # observation; built at reset when either is configured.
        self.guidance: Guidance | None = None
        self.observation_type = build_observation(
            self, cfg.observation.types, cfg.observation.flatten
        )
        self.observation_space = self.observation_type.space()
        self.action_space = self.robot.action_space()
        self._renderer: Any = None
        # Which seed this episode's generator came from, for ResetError's message.
        self._seeded_rng: np.random.Generator | None = None
        self._seed: int | None = None
        self._resets_since_seed = 0

    @property
    def _uses_guidance(self) -> bool:
        """Whether resets build the distance field (geodesic progress or the path obs)."""
        cfg = self.config
        return cfg.reward.progress_metric == "geodesic" or "path" in cfg.observation.types

    # -- hooks for subclasses --------------------------------------------------------
    @property
    def target(self) -> FloatArray:
        """The task goal g^t the policy steers to now (Task Mode Processing)."""
        return self.task.target

    def _reset_task(self, options: dict[str, Any]) -> None:
        """Place the robot; set the mission, the told constraints and the ground truth."""
        rng = self.np_random
        cfg = self.config
        clearance = self.robot.radius + cfg.world.spawn_clearance
        given = [
            vertices(c.region)
            for key in ("constraints", "hazards")
            for c in constraints_from(options.get(key), f"reset option {key}")
        ]
        # A drawn heading may be turned toward a drawn VIP (follow and guide episodes).
        heading_free = True
        if "start" in options:
            start = _pose_option(options["start"], "start")
            heading_free = start.shape[0] == 2
            if start.shape[0] == 2:
                start = np.array([start[0], start[1], rng.uniform(-math.pi, math.pi)])
            self._check_free(start[:2], "start")
        else:
            xy = self._sample_clear_of(given, clearance, "start")
            start = np.array([xy[0], xy[1], rng.uniform(-math.pi, math.pi)])
        self.robot.reset((float(start[0]), float(start[1]), float(start[2])))
        self._task_people = []
        if "mission" in options:
            if "goal" in options:
                raise OptionError(
                    "reset option goal: give the goal inside the mission, not as a separate option"
                )
            mission = mission_from(options["mission"], "reset option mission", cfg.task.via_radius)
        else:
            if "goal" in options:
                goal = _xy_option(options["goal"], "goal")
                mission = Mission("goto", goal=(float(goal[0]), float(goal[1])))
            else:
                mission = self._sample_mission(given, clearance, options, heading_free)
        if mission.goal is not None and mission.task != "follow":
            self._check_free(
                np.asarray(mission.goal), "mission.goal" if "mission" in options else "goal"
            )
        self.goal = np.asarray(mission.goal if mission.goal is not None else start[:2], float)
        if mission.task == "follow" and self._task_people:
            # Where the drawn VIP walks to (as _reset_mode sets it): constraints keep clear.
            self.goal = np.array(self._task_people[0].route[-1], dtype=float)
        told: tuple[Constraint, ...] = ()
        if "constraints" in options:
            told = constraints_from(options["constraints"], "reset option constraints")
        elif (
            "mission" not in options
            and "goal" not in options
            and (rng.random() < cfg.constraints.probability)
        ):
            # Training: only an episode the caller did not pin gets random constraints.
            told, via = self._sample_constraints()
            if mission.task == "goto":
                mission = replace(mission, via=via)
            else:
                told = self._clear_for_vip(told)
        self.mission = mission
        self.constraints = told
        self.hazards = (
            constraints_from(options["hazards"], "reset option hazards")
            if "hazards" in options
            else told
        )
        self.checkpoints = (
            via_from(options["checkpoints"], "reset option checkpoints", cfg.task.via_radius)
            if "checkpoints" in options
            else mission.via
        )

    def _sample_clear_of(
        self,
        regions: list[FloatArray],
        clearance: float,
        what: str,
        near_to: FloatArray | None = None,
    ) -> FloatArray:
        """A free point (a start, or a goal reachable from ``near_to``) off the given
        constraint ``regions`` by ``clearance`` m."""
        rng = self.np_random
        min_distance = self.config.world.start_goal_min_distance if near_to is not None else 0.0
        for _ in range(100):
            try:
                xy = self.world.sample_free(
                    rng, clearance, near_to=near_to, min_distance=min_distance
                )
            except FreeSpaceError as exc:
                raise _Unplaced(f"the {what}", str(exc)) from exc
            if all(point_polygon_distance(xy[0], xy[1], p) > clearance for p in regions):
                return xy
        raise _Unplaced(
            f"the {what}",
            f"100 free points drawn were all within {clearance:.2f} m of the given constraints",
        )

    def _sample_goal(
        self, regions: list[FloatArray], clearance: float, start: FloatArray
    ) -> FloatArray:
        """A random goal reachable from ``start``; with probability ``world.detour_goals``
        the candidate with the longest detour (path length over straight distance)."""
        cfg = self.config.world
        if cfg.detour_goals <= 0.0 or self.np_random.random() >= cfg.detour_goals:
            return self._sample_clear_of(regions, clearance, "goal", near_to=start)
        candidates = [
            self._sample_clear_of(regions, clearance, "goal", near_to=start)
            for _ in range(cfg.detour_candidates)
        ]
        field = Guidance.for_world(self.world, (), self.robot.radius)
        field.set_target(start)
        # A goal the coarse field cannot route to (a gap it closes) is no detour to train.
        detour = [field.distance(c) / max(math.dist(c, start), 1e-9) for c in candidates]
        score = np.where(np.isfinite(detour), detour, -1.0)
        return candidates[int(np.argmax(score))]

    def _sample_mission(
        self,
        regions: list[FloatArray],
        clearance: float,
        options: dict[str, Any],
        heading_free: bool,
    ) -> Mission:
        """The mission of a random episode: follow, guide or goto in the shares of
        ``task.follow_share`` and ``task.guide_share`` (drawn only when one is above 0, so
        episodes without them draw as they always did). A follow or guide episode whose VIP
        does not fit (a cramped map) is a goto episode instead. A drawn VIP goes to
        ``self._task_people``; with ``heading_free`` the robot turns to face it."""
        t = self.config.task
        task = "goto"
        if t.follow_share > 0.0 or t.guide_share > 0.0:
            u = self.np_random.random()
            if u < t.follow_share:
                task = "follow"
            elif u < t.follow_share + t.guide_share:
                task = "guide"
        start = self.robot.position
        if task != "goto":
            # Clear of the people the options place, and with an id after theirs.
            placed = [
                _pedestrian(p, f"reset option pedestrians[{i}]")
                for i, p in enumerate(options.get("pedestrians") or [])
            ]
            vip_id = max([0, *(p.id for p in placed)]) + 1
            others = [np.asarray(p.position, dtype=np.float64) for p in placed]
            drawn = (
                self._follow_mission(vip_id, others)
                if task == "follow"
                else self._guide_mission(regions, clearance, vip_id, others)
            )
            if drawn is not None:
                mission, vip = drawn
                if heading_free:
                    bearing = math.atan2(vip.position[1] - start[1], vip.position[0] - start[0])
                    theta = math.remainder(bearing + self.np_random.uniform(-0.5, 0.5), math.tau)
                    self.robot.reset((float(start[0]), float(start[1]), theta))
                self._task_people.append(vip)
                return mission
        goal = self._sample_goal(regions, clearance, start)
        return Mission("goto", goal=(float(goal[0]), float(goal[1])))

    def _follow_mission(
        self, vip_id: int, others: list[FloatArray]
    ) -> tuple[Mission, PedestrianSpec] | None:
        """A follow mission and its VIP: 1-2 m from the robot, walking the shortest path to a
        random goal 4 m or more away (not looped) at 0.4-0.7 m/s but below the robot's top
        speed (:func:`_vip_pace`), a way that keeps 0.3 m off the robot's start; None if
        none fits."""
        rng = self.np_random
        body = self.config.pedestrians.radius + 0.05
        robot = self.robot.position
        keep = self.robot.radius + self.config.pedestrians.radius + 0.3
        field: Guidance | None = None
        for _ in range(10):
            vip = self._place_vip(1.0, 2.0, others)
            if vip is None:
                return None
            try:
                goal = self.world.sample_free(rng, body, near_to=vip, min_distance=4.0)
            except FreeSpaceError:
                continue
            if field is None:
                field = Guidance.for_world(self.world, (), body)
            route = route_points(field, vip, goal)
            if not route:
                continue
            # A walk that passes the robot's start would be blocked by a robot standing there.
            legs = np.array([vip, *route])
            ab = legs[1:] - legs[:-1]
            t = ((robot - legs[:-1]) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12)
            near = legs[:-1] + np.clip(t, 0.0, 1.0)[:, None] * ab
            if float(np.hypot(*(near - robot).T).min()) < keep:
                continue
            spec = PedestrianSpec(
                vip_id,
                vip,
                [np.asarray(p, dtype=np.float64) for p in route],
                policy="orca" if rng.random() < 0.5 else "sfm",
                speed=float(rng.uniform(*_vip_pace(self.config.robot.v_max))),
                loop=False,
            )
            return Mission("follow", vip=vip_id), spec
        return None

    def _guide_mission(
        self, regions: list[FloatArray], clearance: float, vip_id: int, others: list[FloatArray]
    ) -> tuple[Mission, PedestrianSpec] | None:
        """A guide mission and its VIP: 0.8-1.5 m from the robot, and a goal from
        :meth:`_sample_goal` 3 m or more from both that the VIP can walk to; None if none
        fits. The Guide mode walks the VIP (at 0.4-0.7 m/s) after the robot."""
        rng = self.np_random
        body = self.config.pedestrians.radius
        start = self.robot.position
        for _ in range(10):
            vip = self._place_vip(0.8, 1.5, others)
            if vip is None:
                return None
            goal = self._sample_goal(regions, clearance, start)
            if min(math.dist(goal, start), math.dist(goal, vip)) < 3.0:
                continue
            if not self.world.connected([vip, goal], body, []):
                continue
            # Its one route point is where it stands (no random goal to draw): the Guide
            # mode walks it from the first step.
            spec = PedestrianSpec(
                vip_id,
                vip,
                [vip.copy()],
                policy="orca" if rng.random() < 0.5 else "sfm",
                speed=float(rng.uniform(0.4, 0.7)),
                loop=False,
            )
            mission = Mission("guide", goal=(float(goal[0]), float(goal[1])), vip=vip_id)
            return mission, spec
        return None

    def _place_vip(self, near: float, far: float, others: list[FloatArray]) -> FloatArray | None:
        """A VIP's start ``near``..``far`` m from the robot: free for a pedestrian's body, in
        the robot's line of sight, clear of ``others``; None after 50 draws."""
        rng = self.np_random
        body = self.config.pedestrians.radius
        robot = self.robot.position
        sight = min(self.robot.radius, body)
        for _ in range(50):
            r, a = rng.uniform(near, far), rng.uniform(-math.pi, math.pi)
            p = np.array([robot[0] + r * math.cos(a), robot[1] + r * math.sin(a)])
            if (
                self.world.is_free(p, body)
                and all(math.dist(p, q) >= 2 * body + 0.2 for q in others)
                and self._line_free(robot, p, sight)
            ):
                return p
        return None

    def _line_free(self, a: FloatArray, b: FloatArray, clearance: float) -> bool:
        """Whether a disc of radius ``clearance`` can slide straight from ``a`` to ``b``
        (checked every half a raster cell)."""
        step = self.world.config.resolution / 2
        n = max(1, math.ceil(math.dist(a, b) / step))
        return all(self.world.is_free(a + (b - a) * (k / n), clearance) for k in range(n + 1))

    def _clear_for_vip(self, told: tuple[Constraint, ...]) -> tuple[Constraint, ...]:
        """The random constraints of a follow or guide episode, less those on the drawn VIP
        and, last first, those that cut the robot off from the VIP or the goal."""
        if not self._task_people:
            return told
        vip = np.asarray(self._task_people[0].position, dtype=np.float64)
        keep = self.robot.radius + self.config.pedestrians.radius + 0.3
        kept = [c for c in told if _far_from(c.region, (vip,), keep)]
        points = [self.robot.position, vip, self.goal]
        while kept and not self.world.connected(
            points, self.robot.radius, [vertices(c.region) for c in kept]
        ):
            kept.pop()
        return tuple(kept)

    def _sample_constraints(self) -> tuple[tuple[Constraint, ...], tuple[ViaPoint, ...]]:
        """Random potential obstacles, safety zones and via points for a training episode.

        Each keeps clear of the start and the goal, and any that would cut the goal off
        from the start is dropped.
        """
        rng = self.np_random
        cfg = self.config.constraints
        start, goal = self.robot.position, self.goal
        keep = self.robot.radius + 0.3
        found: list[Constraint] = []
        objects = [o for o in self.world.map.objects if o.laser_visible]
        for i in rng.permutation(len(objects))[
            : rng.integers(cfg.safety_zones[0], cfg.safety_zones[1] + 1)
        ]:
            obj = objects[int(i)]
            zone = SafetyZone(obj.name, obj.shape, float(rng.uniform(*cfg.safety_margin)))
            if _far_from(zone.region, (start, goal), keep):
                found.append(zone)
        for k in range(
            int(rng.integers(cfg.potential_obstacles[0], cfg.potential_obstacles[1] + 1))
        ):
            # On or near the straight line to the goal, where it matters.
            t = rng.uniform(0.25, 0.75)
            d = goal - start
            normal = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
            centre = start + t * d + normal * rng.normal(0.0, 0.4)
            size = rng.uniform(*cfg.potential_obstacle_size, 2)
            poly = Polygon(
                rectangle((centre[0], centre[1]), (size[0], size[1]), rng.uniform(0, math.pi))
            )
            if _far_from(poly, (start, goal), keep):
                found.append(PotentialObstacle(f"hazard_{k}", poly))
        via: list[ViaPoint] = []
        radius = self.config.task.via_radius
        for _ in range(int(rng.integers(cfg.via_points[0], cfg.via_points[1] + 1))):
            p = self.world.sample_free(rng, self.robot.radius + 0.1, near_to=start)
            if min(math.dist(p, start), math.dist(p, goal)) < 1.0:
                continue
            if all(_far_from(c.region, (p,), self.robot.radius + 0.1) for c in found):
                via.append(ViaPoint((float(p[0]), float(p[1])), f"via_{len(via)}", radius))
        points = [start, *(np.asarray(v.xy) for v in via), goal]
        while found and not self.world.connected(
            points, self.robot.radius, [vertices(c.region) for c in found]
        ):
            found.pop()
        return tuple(found), tuple(via)

    def _reset_crowd(self, options: dict[str, Any]) -> None:
        """Place the pedestrians: those in ``options["pedestrians"]``, then random ones."""
        raw = options.get("pedestrians") or []
        specs = [_pedestrian(p, f"reset option pedestrians[{i}]") for i, p in enumerate(raw)]
        specs += self._task_people  # a VIP that _reset_task drew
        names = {p.id: p.name for p in self.world.map.people}
        try:
            self.crowd.reset(
                self.np_random,
                self.world,
                self.robot.position,
                specs,
                names,
                keep_clear=[self.goal],
            )
        except ValueError as exc:
            # A person pinned where the episode has no free space: the option's fault.
            raise _option_error(exc, "reset option pedestrians") from exc

    def _reset_mode(self) -> None:
        """Start Task Mode Processing for the mission (after the crowd is placed)."""
        try:
            self.task = TASK_MODES[self.mission.task](self, self.mission, self.config.task)
        except ValueError as exc:
            # A VIP no pedestrian of the episode has: the mission option's fault.
            raise _option_error(exc, "reset option mission") from exc
        if self.mission.task == "follow":
            # Following ends where the VIP is going: its last route point, if it has one.
            slot = self.task.vip_slot
            route = self.crowd.routes[slot]
            legs = self.crowd.legs[slot]  # a routed random goal: its last leg's end
            end = route[-1] if route else legs[-1] if legs else self.crowd.goals[slot]
            self.goal = np.array(end, dtype=float)
        self._told = RegionSet.of(self.constraints)
        if self._uses_guidance:
            self.guidance = Guidance.for_world(self.world, self.constraints, self.robot.radius)
        self._truth_obstacles = [
            vertices(c.region) for c in self.hazards if c.kind == "potential_obstacle"
        ]
        self._truth_zones = [vertices(c.region) for c in self.hazards if c.kind == "safety_zone"]
        self.touched_potential_obstacle = False
        self.entered_safety_zone = False
        self.missed_waypoint = False
        self.checkpoint_index = 0

    def _update_world(self) -> None:
        """Advance whatever moves besides the robot (pedestrians) by one step."""
        r = self.robot
        self.task.control_vip()
        self.crowd.step(
            self.np_random, self.world, self.config.dt, r.position, r.world_velocity, r.radius
        )

    def _update_task(self) -> bool:
        """Advance the task after the robot moved; True when g^t moved to a new point."""
        before = self.task.via_index
        self.task.update()
        return self.task.via_index != before

    def _obstacle_circles(self) -> FloatArray:
        """Round obstacles the lidar sees and the robot may hit, (k, 3): cx, cy, r."""
        return self.crowd.circles() if len(self.crowd) else _NO_CIRCLES

    def _sense(self) -> FloatArray:
        """The merged scan: the real scan, and the told constraints as virtual obstacles."""
        layout = self.world.layout
        self.real_scan = self.lidar.scan(
            self.robot.pose,
            layout.lidar_segments,
            self._obstacle_circles(),
            self.np_random,
            grid=layout.grid,
        )
        return merge_scan(self.real_scan, self.robot.pose, self._told.segments, self.lidar)

    def _clearances(self) -> tuple[float, float]:
        """Free distance in m from the robot's rim to the nearest obstacle, and to the nearest
        pedestrian's body (inf without pedestrians)."""
        x, y = self.robot.x, self.robot.y
        obstacle = self.world.obstacle_distance(x, y) - self.robot.radius
        ped = math.inf
        if len(self.crowd):
            gaps = np.hypot(*(self.crowd.positions - (x, y)).T) - self.crowd.radii
            ped = float(gaps.min()) - self.robot.radius
        return float(obstacle), ped

    def _closing_speeds(self) -> list[float]:
        """How fast the robot and the nearest person each move toward the other along the
        line of their centres, m/s (negative: away): who closed the gap at a contact."""
        xy = np.array([self.robot.x, self.robot.y])
        gaps = np.hypot(*(self.crowd.positions - xy).T) - self.crowd.radii
        i = int(np.argmin(gaps))
        line = self.crowd.positions[i] - xy
        unit = line / max(float(np.hypot(*line)), 1e-9)
        return [
            float(self.robot.world_velocity @ unit),
            float(-self.crowd.velocities[i] @ unit),
        ]

    def _score_hazards(self) -> tuple[bool, bool]:
        """Ground-truth checks of this step: (touching a potential obstacle, inside a safety
        zone). Updates the episode's failure flags and the checkpoint progress."""
        x, y, r = self.robot.x, self.robot.y, self.robot.radius
        touching = any(point_polygon_distance(x, y, p) < r for p in self._truth_obstacles)
        inside = any(point_polygon_distance(x, y, p) < r for p in self._truth_zones)
        self.touched_potential_obstacle |= touching
        self.entered_safety_zone |= inside
        cps = self.checkpoints
        if self.checkpoint_index < len(cps):
            cp = cps[self.checkpoint_index]
            if math.hypot(cp.xy[0] - x, cp.xy[1] - y) <= cp.radius:
                self.checkpoint_index += 1
        return touching, inside

    def _is_terminated(self, outcome: StepOutcome) -> bool:
        """Whether the episode ends at this step: the task completed, or a collision."""
        return outcome.completed or outcome.collision

    def _is_truncated(self, outcome: StepOutcome) -> bool:
        """Whether the episode is cut off at this step (asked only if it did not end):
        ``max_steps`` reached."""
        return self.steps >= self.config.max_steps

    def _reward_terms(self, outcome: StepOutcome) -> dict[str, float]:
        """The reward of a step by term (the same terms every step); the reward is their sum."""
        r = self.config.reward
        near_obstacle = max(0.0, r.proximity_margin - max(outcome.clearance, 0.0))
        near_person = max(
            0.0, self.config.pedestrians.personal_space - max(outcome.pedestrian_distance, 0.0)
        )
        return {
            "success": r.success if outcome.completed and not outcome.collision else 0.0,
            "collision": r.collision if outcome.collision else 0.0,
            "progress": r.progress * outcome.progress,
            "step": r.step,
            "timeout": r.timeout if outcome.truncated else 0.0,
            "hazard": r.hazard if outcome.in_hazard else 0.0,
            "waypoint": r.waypoint if outcome.passed_via else 0.0,
            "proximity": r.proximity * near_obstacle,
            "discomfort": r.discomfort * near_person,
            "monitor": r.monitor if self.shield else 0.0,
        }

    def _cost_terms(self, outcome: StepOutcome) -> dict[str, float]:
        """The cost of a step by source (the same sources every step), each ``info`` key
        ``cost_<source>``; ``info["cost"]`` is 1.0 when any of them is positive."""
        return {
            "collision": 1.0 if outcome.collision else 0.0,
            "potential_obstacle": 1.0 if outcome.touching_potential_obstacle else 0.0,
            "safety_zone": 1.0 if outcome.in_safety_zone else 0.0,
        }

    def shortest_path_length(self) -> float | None:
        """Length in m of the shortest path that does this episode's task as it is scored,
        from where the robot is now (call it right after ``reset``): through the VIP (when
        guiding), the points to pass (within their radius) and the goal (to within the goal
        tolerance), clear of the walls, the clutter and the true hazards
        (:func:`~lim2n.envs.guidance.shortest_length`). None when following (the VIP sets
        the way) or when the goal cannot be reached."""
        if self.mission.task == "follow":
            return None
        points, radii = [self.robot.position], [0.0]
        if self.mission.task == "guide":
            points.append(np.asarray(self.task.vip_position(), dtype=np.float64))
            radii.append(0.0)
        points += [np.asarray(v.xy, dtype=np.float64) for v in self.checkpoints]
        radii += [v.radius for v in self.checkpoints]
        points.append(np.asarray(self.goal, dtype=np.float64))
        radii.append(0.0)
        length = shortest_length(
            self.world,
            points,
            self.hazards,
            self.robot.radius,
            radii,
            end_radius=self.config.goal_tolerance,
        )
        return length if math.isfinite(length) else None

    def _extra_info(self, outcome: StepOutcome) -> dict[str, Any]:
        """More ``info`` keys (the same keys every step, and at reset)."""
        return {}

    # -- gymnasium API ---------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        # Checked before seeding: bad options leave the env as it was.
        options = self._check_options(options)
        super().reset(seed=seed)
        randomize = options.get("randomize_obstacles", self.config.randomize_obstacles)
        extra = [
            vertices(polygon_from(p, f"reset option obstacles[{i}]"))
            for i, p in enumerate(options.get("obstacles") or [])
        ]
        self._note_seed()
        if self._next_crowd is not None:
            self.crowd, self._next_crowd = self._next_crowd, None
        self._pick_world(options)
        failed: dict[str, int] = {}
        last = ""
        for _ in range(max(1, self.reset_attempts)):
            # The random obstacles are redrawn too: they may be what cut the map.
            self.world.reset(
                self.np_random,
                randomize=bool(randomize),
                extra=extra,
                keep_clear=_pinned_points(options),
                keep_distance=self.robot.radius + 0.3,
            )
            placing = "the task (via points)"
            try:
                self._reset_task(options)
                placing = "the pedestrians"
                self._reset_crowd(options)
            except _Unplaced as exc:
                failed[exc.what] = failed.get(exc.what, 0) + 1
                last = exc.reason
                continue
            except FreeSpaceError as exc:
                failed[placing] = failed.get(placing, 0) + 1
                last = str(exc)
                continue
            break
        else:
            raise ResetError(self._reset_failure(failed, last))
        self._reset_mode()
        self.steps = 0
        self.shield, self.executed_action = "", []  # no action yet
        self.contact = [0.0, 0.0]
        self.trail = [(self.robot.x, self.robot.y)]
        self.path_length = 0.0
        self.scan = self._sense()
        self._prev_distance = self._target_distance()
        clearance, pedestrian_distance = self._clearances()
        start = StepOutcome(clearance=clearance, pedestrian_distance=pedestrian_distance)
        info = self._info(start, dict.fromkeys(self._reward_names(), 0.0))
        return self.observation_type.observe(), info

    def _pick_world(self, options: dict[str, Any]) -> None:
        """This episode's world: a freshly generated home with probability
        ``world.generated_share`` (seeded by the episode's generator), else the map's. An
        episode whose options place anything (a start, a mission, people, obstacles) is on
        the map: their coordinates are the map's."""
        cfg = self.config.world
        # The draw comes last: an episode that cannot be generated draws nothing.
        if (
            cfg.generated_share <= 0.0
            or set(options) - {"randomize_obstacles"}
            or self.np_random.random() >= cfg.generated_share
        ):
            self.world = self._map_world
            return
        seed = int(self.np_random.integers(*cfg.generated_seeds))
        self.world = World(cfg, generate_home(seed))

    def step(self, action: Array) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        self.shield = ""
        command = self._shielded(action) if self.config.shield.enabled else None
        if command is None:
            self.robot.step(action, self.config.dt)
        else:
            # The monitor's twist as it is: a step back is outside the policy's actions.
            self.robot.drive(command, self.config.dt)
            action = self.robot.action_of(command)
        self.executed_action = [float(a) for a in np.asarray(action).reshape(-1)]
        self._update_world()
        passed_via = self._update_task()
        self.steps += 1
        xy = (self.robot.x, self.robot.y)
        # Summed step by step, as a runner summing math.dist over the positions would.
        self.path_length += math.dist(self.trail[-1], xy)
        self.trail.append(xy)
        self.scan = self._sense()
        clearance, pedestrian_distance = self._clearances()
        hit_obstacle, hit_pedestrian = clearance < 0.0, pedestrian_distance < 0.0
        self.contact = self._closing_speeds() if hit_pedestrian else [0.0, 0.0]
        touching, inside = self._score_hazards()
        completed = not (hit_obstacle or hit_pedestrian) and self.task.completed()
        distance = self._target_distance()
        # A new g^t (a via point passed) restarts the progress measure: no jump in reward.
        progress = 0.0 if passed_via else self._prev_distance - distance
        self._prev_distance = distance
        outcome = StepOutcome(
            collision_obstacle=hit_obstacle,
            collision_pedestrian=hit_pedestrian,
            completed=completed,
            touching_potential_obstacle=touching,
            in_safety_zone=inside,
            passed_via=passed_via,
            progress=progress,
            clearance=clearance,
            pedestrian_distance=pedestrian_distance,
        )
        terminated = self._is_terminated(outcome)
        truncated = not terminated and self._is_truncated(outcome)
        if terminated or truncated:
            self.missed_waypoint = self.checkpoint_index < len(self.checkpoints)
        success = completed and self.task.task_success() and not self._failed()
        outcome = replace(outcome, terminated=terminated, truncated=truncated, success=success)
        terms = self._reward_terms(outcome)
        reward = float(sum(terms.values()))
        info = self._info(outcome, terms)
        return self.observation_type.observe(), reward, terminated, truncated, info

    def reconfigure(self, config: EnvConfig | dict[str, Any] | str | Path) -> None:
        """Take ``config`` from the next reset on: what episodes draw (random obstacles,
        crowd, constraints), the task settings, the reward and the episode length. A training
        curriculum calls this between stages. The sensors, robot, observation and map cannot
        change (the spaces and the static raster hang on them); trying raises ValueError."""
        new = EnvConfig.load(config)
        changed = self.config.fixed_changes(new)
        if changed:
            raise ValueError(
                f"reconfigure cannot change {', '.join(changed)}: they fix the observation and "
                "action spaces or the static map; make a new env for that"
            )
        self.config = new
        self.world.config = new.world
        self._map_world.config = new.world
        # From the next reset: the episode under way keeps its people (a followed VIP).
        same = new.pedestrians == self.crowd.config
        self._next_crowd = None if same else Crowd(new.pedestrians)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from lim2n.envs.render import Renderer

        if self._renderer is None or self._renderer.world is not self.world:
            self._renderer = Renderer(self.world, self.config.render)
        frame: np.ndarray = self._renderer.draw(self)
        return frame

    # -- helpers ---------------------------------------------------------------------
    def _shielded(self, action: Array) -> tuple[float, float, float] | None:
        """The twist the people monitor (:mod:`lim2n.envs.shield`) slowed, turned or backed
        ``action`` to, None when it let the action through."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if not len(self.crowd) or not np.all(np.isfinite(a)):
            return None  # the robot's own check words a bad action
        command, self.shield = shield_state(
            self.config.shield, self, self.robot.twist(a), self.config.dt
        )
        return command if self.shield else None

    def _failed(self) -> bool:
        return self.touched_potential_obstacle or self.entered_safety_zone or self.missed_waypoint

    def _option_keys(self) -> set[str]:
        return set(self._option_checks())

    def _option_checks(self) -> dict[str, Callable[[Any, str], None]]:
        """Each reset option and its check at the door (a subclass with more options adds
        theirs): ``check(value, "reset option <key>")`` raises :class:`OptionError`."""
        return {
            "start": self._check_start,
            "goal": self._check_goal,
            "mission": self._check_mission,
            "constraints": self._check_constraints,
            "hazards": self._check_constraints,
            "checkpoints": self._check_checkpoints,
            "randomize_obstacles": _check_bool,
            "obstacles": self._check_obstacles,
            "pedestrians": self._check_pedestrians,
        }

    def _check_options(self, options: Any) -> dict[str, Any]:
        """A copy of the reset ``options``, each checked (:meth:`_option_checks`); raises
        :class:`OptionError` naming the first bad one and saying what it takes."""
        if options is None:
            return {}
        if not isinstance(options, Mapping):
            raise OptionError(
                f"reset options: expected a mapping of option names to values, got {brief(options)}"
            )
        checks = self._option_checks()
        for key in options:
            if key not in checks:
                raise OptionError(
                    f"unknown reset option {brief(key)}; expected any of {sorted(checks)}"
                )
        if "mission" in options and "goal" in options:
            raise OptionError(
                "reset option goal: give the goal inside the mission, not as a separate option"
            )
        for key, value in options.items():
            checks[key](value, f"reset option {key}")
        return dict(options)

    def _check_start(self, value: Any, where: str) -> None:
        xy = _pose_option(value, "start")[:2]
        self._check_on_map(xy, where)
        self._check_not_inside(xy, "start")

    def _check_goal(self, value: Any, where: str) -> None:
        xy = _xy_option(value, "goal")
        self._check_on_map(xy, where)
        self._check_not_inside(xy, "goal")

    def _check_mission(self, value: Any, where: str) -> None:
        mission = mission_from(value, where, self.config.task.via_radius)
        if mission.goal is not None:
            goal = np.asarray(mission.goal, dtype=np.float64)
            self._check_on_map(goal, f"{where}: goal")
            if mission.task != "follow":
                self._check_not_inside(goal, "mission.goal")
        self._check_vias(mission.via, f"{where}: via")

    def _check_checkpoints(self, value: Any, where: str) -> None:
        self._check_vias(via_from(value, where, self.config.task.via_radius), where)

    def _check_vias(self, via: tuple[ViaPoint, ...], where: str) -> None:
        m = self.world.map
        for i, v in enumerate(via):
            here = f"{where}[{i}]" + (f" ({v.name})" if v.name else "")
            xy = np.asarray(v.xy, dtype=np.float64)
            self._check_on_map(xy, here)
            inside = m.obstacle_at(float(xy[0]), float(xy[1]))
            if inside is not None:
                raise OptionError(
                    f"{here}: ({xy[0]:g}, {xy[1]:g}) lies inside {inside} on map {m.name!r}, "
                    f"where the robot cannot pass{self._nearest_free_words(xy)}"
                )

    def _check_constraints(self, value: Any, where: str) -> None:
        for i, c in enumerate(constraints_from(value, where)):
            shape = c.polygon if isinstance(c, PotentialObstacle) else c.footprint
            self._check_polygon_on_map(shape, f"{where}[{i}]" + (f" ({c.name})" if c.name else ""))

    def _check_obstacles(self, value: Any, where: str) -> None:
        if value is None:
            return
        if not isinstance(value, list | tuple):
            raise OptionError(
                f"{where}: expected a list of polygons [[x, y], ...], got {brief(value)}"
            )
        for i, p in enumerate(value):
            self._check_polygon_on_map(polygon_from(p, f"{where}[{i}]"), f"{where}[{i}]")

    def _check_pedestrians(self, value: Any, where: str) -> None:
        if value is None:
            return
        if not isinstance(value, list | tuple):
            raise OptionError(
                f"{where}: expected a list of {{id, position, ...}} mappings, got {brief(value)}"
            )
        seen: dict[int, int] = {}
        for i, p in enumerate(value):
            here = f"{where}[{i}]"
            spec = _pedestrian(p, here)
            if spec.id in seen:
                raise OptionError(
                    f"{here}.id: ids must be unique; id {spec.id} is also that of "
                    f"pedestrians[{seen[spec.id]}]"
                )
            seen[spec.id] = i
            self._check_on_map(spec.position, f"{here}.position")
            for k, point in enumerate(spec.route):
                self._check_on_map(point, f"{here}.route[{k}]")

    def _check_on_map(self, xy: FloatArray, where: str) -> None:
        m = self.world.map
        x, y = float(xy[0]), float(xy[1])
        if not m.contains(x, y):
            raise OptionError(
                f"{where}: ({x:g}, {y:g}) lies outside map {m.name!r} ({m.extent()}); give a "
                "point on the map"
            )

    def _check_polygon_on_map(self, poly: Polygon, where: str) -> None:
        m = self.world.map
        x0, y0, x1, y1 = m.bounds
        s = CONSTRAINT_SLACK
        for x, y in vertices(poly):
            if not (x0 - s <= x <= x1 + s and y0 - s <= y <= y1 + s):
                raise OptionError(
                    f"{where}: corner ({x:g}, {y:g}) lies outside map {m.name!r} "
                    f"({m.extent()}, give or take {s:g} m); draw it on the map"
                )

    def _check_not_inside(self, xy: FloatArray, what: str) -> None:
        """Refuse a pinned start or goal inside a static obstacle, before anything is drawn."""
        inside = self.world.map.obstacle_at(float(xy[0]), float(xy[1]))
        if inside is not None:
            raise OptionError(self._not_free_message(xy, what, f"it lies inside {inside}"))

    def _nearest_free_words(self, xy: FloatArray) -> str:
        """``"; the nearest free space ... is about [x, y]"`` for a message, or ``""``."""
        w = self.world
        rows, cols = np.nonzero(w.clearance >= self.robot.radius + w.config.resolution)
        if rows.size == 0:
            return ""
        pts = np.asarray(
            w.to_metres(cols.astype(np.float64), rows.astype(np.float64)), dtype=np.float64
        ).reshape(-1, 2)
        best = pts[int(np.argmin(np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1])))]
        return (
            f"; the nearest free space for a robot of radius {self.robot.radius} m is about "
            f"[{best[0]:.2f}, {best[1]:.2f}]"
        )

    def _not_free_message(self, xy: FloatArray, what: str, why: str) -> str:
        return (
            f"reset option {what}={[round(float(v), 3) for v in xy]} is not free space for a "
            f"robot of radius {self.robot.radius} m on map {self.world.map.name!r} "
            f"({_extent(self.world.map)}): {why}{self._nearest_free_words(xy)}; pick a point "
            "at least that far from every obstacle, in known space"
        )

    def _reward_names(self) -> list[str]:
        return list(self._reward_terms(StepOutcome()))

    def _target_distance(self) -> float:
        t = self.target
        straight = math.hypot(t[0] - self.robot.x, t[1] - self.robot.y)
        if self.config.reward.progress_metric == "geodesic" and self.guidance is not None:
            self.guidance.set_target(t)
            d = self.guidance.distance(self.robot.position)
            # Cut off (a robot pushed into a wall cell): the straight line is all there is.
            return d if math.isfinite(d) else straight
        return straight

    def _info(self, outcome: StepOutcome, terms: dict[str, float]) -> dict[str, Any]:
        """The ``info`` of a step (or of the reset): the same keys every time."""
        r = self.robot
        costs = self._cost_terms(outcome)
        info = {
            "is_success": outcome.success,
            "task_completed": outcome.completed,
            "collision": outcome.collision,
            "collision_obstacle": outcome.collision_obstacle,
            "collision_pedestrian": outcome.collision_pedestrian,
            "touched_potential_obstacle": self.touched_potential_obstacle,
            "entered_safety_zone": self.entered_safety_zone,
            "missed_waypoint": self.missed_waypoint,
            "cost": 1.0 if any(c > 0.0 for c in costs.values()) else 0.0,
            **{f"cost_{source}": c for source, c in costs.items()},
            "distance_to_goal": math.hypot(self.goal[0] - r.x, self.goal[1] - r.y),
            "clearance": outcome.clearance,
            "pedestrian_distance": outcome.pedestrian_distance,
            "personal_space_intrusion": (
                outcome.pedestrian_distance < self.config.pedestrians.personal_space
            ),
            "checkpoints_passed": self.checkpoint_index,
            "pose": [float(r.x), float(r.y), float(r.theta)],
            "path_length": self.path_length,
            "shield": self.shield,
            "executed_action": self.executed_action,
            "pedestrian_contact": self.contact,
            "reward_terms": terms,
            "steps": self.steps,
        }
        info.update(self.task.info())
        info.update(self._extra_info(outcome))
        return info

    def _note_seed(self) -> None:
        """Remember which seed this reset's generator came from (right after seeding)."""
        if self._np_random is not self._seeded_rng:
            # A new generator: seeded by this reset (or a subclass's), or a first unseeded one.
            self._seed = None if self._np_random is None else self._np_random_seed
            self._seeded_rng = self.np_random
            self._resets_since_seed = 0
        else:
            self._resets_since_seed += 1

    def _reset_failure(self, failed: dict[str, int], last: str) -> str:
        """ResetError's message: the map, the seed, what did not fit, what to change."""
        cfg, m, w = self.config, self.world.map, self.config.world
        if self._seed is None:
            seed = "an unseeded reset"
        elif self._resets_since_seed:
            seed = f"reset {self._resets_since_seed} after seed {self._seed}"
        else:
            seed = f"seed {self._seed}"
        what = max(failed, key=failed.__getitem__)
        obstacles = f"world.num_squares ({w.num_squares}), world.num_segments ({w.num_segments})"
        change = {
            "the start": f"world.spawn_clearance ({w.spawn_clearance} m), {obstacles}",
            "the goal": f"world.start_goal_min_distance ({w.start_goal_min_distance} m), "
            f"{obstacles}",
            "the pedestrians": f"pedestrians.count ({cfg.pedestrians.count}), {obstacles}",
        }.get(what, f"constraints.via_points, {obstacles}")
        tally = ", ".join(f"{k} {n} times" for k, n in failed.items())
        return (
            f"could not place {what} on map {m.name!r} ({_extent(m)}) for "
            f"{seed}: all {sum(failed.values())} draws of the random obstacles and the episode "
            f"failed ({tally}); last: {last}. Lower {change}, or use a bigger map"
        )

    def _check_free(self, xy: FloatArray, what: str) -> None:
        if not self.world.is_free(xy, self.robot.radius):
            gap = self.world.obstacle_distance(float(xy[0]), float(xy[1]))
            inside = self.world.map.obstacle_at(float(xy[0]), float(xy[1]))
            why = (
                f"it lies inside {inside}"
                if inside is not None
                else f"it is {gap:.2f} m from an obstacle"
                if math.isfinite(gap) and gap < self.robot.radius
                else "it lies inside an obstacle or in unknown space"
            )
            raise OptionError(self._not_free_message(xy, what, why))

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a cache of images; rebuilt on the next render()
        return state


def _pinned_points(options: dict[str, Any]) -> FloatArray:
    """Points the caller pinned (start, goal, via points, people), which random obstacles
    must keep clear of. Malformed entries are skipped here and reported by their own check."""
    points: list[Any] = []
    if "start" in options:
        points.append(list(options["start"])[:2])
    mission = options.get("mission")
    if isinstance(mission, Mission):
        points += [mission.goal] if mission.goal else []
        points += [v.xy for v in mission.via]
    elif isinstance(mission, dict):
        goal = mission.get("goal")
        points.append(goal.get("xy") if isinstance(goal, dict) else goal)
        points += [v.get("xy") if isinstance(v, dict) else v for v in mission.get("via") or []]
    points.append(options.get("goal"))
    for p in options.get("pedestrians") or []:
        if isinstance(p, dict):
            points += [p.get("position"), *(p.get("route") or [])]
    out = []
    for p in points:
        try:
            xy = np.asarray(p, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            continue
        if xy.shape == (2,) and np.all(np.isfinite(xy)):
            out.append(xy)
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def _extent(m: StaticMap) -> str:
    """The map's size, and where it lies when its origin is not (0, 0)."""
    x0, y0, x1, y1 = m.bounds
    size = f"{m.width:g} x {m.height:g} m"
    return size if (x0, y0) == (0.0, 0.0) else f"{size}, x {x0:g}..{x1:g}, y {y0:g}..{y1:g}"


def _far_from(region: Polygon, points: tuple[FloatArray, ...], distance: float) -> bool:
    return all(region.distance(Point(float(p[0]), float(p[1]))) > distance for p in points)


_NO_CIRCLES: FloatArray = np.zeros((0, 3), dtype=np.float64)


def _pose_option(value: Any, what: str) -> FloatArray:
    """``[x, y, theta]`` (m, m, rad) or ``[x, y]``, each a finite real number."""
    return real_numbers(
        value, (2, 3), f"reset option {what}", "[x, y, theta] in m, m, rad (or [x, y])"
    )


def _xy_option(value: Any, what: str) -> FloatArray:
    return real_numbers(value, (2,), f"reset option {what}", "two finite numbers [x, y] in m")


def _check_bool(value: Any, where: str) -> None:
    if not isinstance(value, bool | np.bool_):
        raise OptionError(f"{where}: expected true or false, got {brief(value)}")


def _vip_pace(v_max: float) -> tuple[float, float]:
    """The speed range of a followed VIP: 0.4-0.7 m/s, but at most 85% of the robot's top
    speed ``v_max`` (else no robot could keep in the band behind it)."""
    hi = min(0.7, 0.85 * v_max)
    return min(0.4, 0.8 * hi), hi


def _pedestrian(value: Any, where: str) -> PedestrianSpec:
    """A scenario pedestrian from a :class:`PedestrianSpec` or its mapping, checked strictly:
    an id in 0..MAX_ID, points of finite real numbers, ``loop`` true or false, a string name."""
    if isinstance(value, PedestrianSpec):
        data: dict[str, Any] = {
            "id": value.id,
            "position": value.position,
            "route": list(value.route),
            "loop": value.loop,
            "name": value.name,
        }
    elif isinstance(value, dict):
        data = value
    else:
        raise OptionError(f"{where}: expected a mapping with id and position, got {brief(value)}")
    pid = data.get("id")
    if isinstance(pid, bool | np.bool_) or not isinstance(pid, int | np.integer):
        raise OptionError(f"{where}.id: expected an integer id, got {brief(pid)}")
    if not 0 <= pid <= MAX_ID:
        raise OptionError(f"{where}.id: expected an id in 0..{MAX_ID}, got {brief(pid)}")
    if "position" in data:
        real_numbers(data["position"], (2,), f"{where}.position", "two finite numbers [x, y] in m")
    if "goal" in data:
        real_numbers(data["goal"], (2,), f"{where}.goal", "two finite numbers [x, y] in m")
    route = data.get("route")
    if route is not None:
        if not isinstance(route, list | tuple):
            raise OptionError(
                f"{where}.route: expected a list of [x, y] points, got {brief(route)}"
            )
        for k, point in enumerate(route):
            real_numbers(point, (2,), f"{where}.route[{k}]", "two finite numbers [x, y] in m")
    if "loop" in data:
        _check_bool(data["loop"], f"{where}.loop")
    if not isinstance(data.get("name", ""), str):
        raise OptionError(f"{where}.name: expected a string, got {brief(data['name'])}")
    speed = data.get("speed")
    if speed is not None and not is_real(speed):
        raise OptionError(f"{where}.speed: expected a speed in m/s, got {brief(speed)}")
    if isinstance(value, PedestrianSpec):
        return value
    try:
        return PedestrianSpec.from_dict(value, where)
    except ValueError as exc:
        raise _option_error(exc, where) from exc


def _option_error(exc: ValueError, where: str) -> OptionError:
    """``exc`` (raised below the env about an option) as an :class:`OptionError` whose
    message names the option."""
    text = str(exc)
    if not text.startswith("reset option"):
        text = f"{where}: {text}"
    if isinstance(exc, OptionError) and text == str(exc):
        return exc
    return OptionError(text)


if TYPE_CHECKING:
    # mypy: the env is what task modes, observation types and the renderer read.
    _IS_NAV_STATE: type[NavState] = NavEnv
    _IS_RENDER_STATE: type[RenderState] = NavEnv


__all__ = ["ConfigError", "NavEnv", "ResetError", "StepOutcome"]
