"""The crowd: pedestrians with ids, SFM or ORCA policies, goals renewed on arrival.

Pedestrians are discs (radius ``PedestrianConfig.radius``) to the lidar and to collisions.
A two-leg model would look more like a real scan, but it shows gaps a robot could "see
through" yet never pass, and a tracker such as SPENCER reports one person per track, which
is what the ``pedestrians`` observation gives; the disc is the body the robot must avoid.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lim2n.config import ConfigError, check_keys, num, validate
from lim2n.envs.guidance import Guidance, route_points
from lim2n.envs.orca import OrcaCrowd, segments_to_obstacles
from lim2n.envs.pedestrian_model import PedestrianBatch, PedestrianModel
from lim2n.envs.sfm import SocialForceModel, SocialForceParams
from lim2n.envs.types import FloatArray
from lim2n.envs.world import FreeSpaceError
from lim2n.errors import OptionError

if TYPE_CHECKING:
    from lim2n.envs.world import World

PedPolicy = Literal["sfm", "orca"]
MAX_PEDESTRIANS = 200
"""The most random pedestrians an episode may have: placing and stepping a crowd costs time
that grows with the square of its size."""
MAX_SPEED = 5.0
"""The fastest a pedestrian may walk, in m/s (a sprint is about 7; a walk 1.4)."""
MAX_PEDESTRIAN_ID = 2**31 - 1
"""The largest id a placed pedestrian may have (ids are kept as 64-bit integers, and the
random pedestrians' ids count on from the largest)."""
MAX_ROUTE = 1000
"""The most goals a placed pedestrian's route may have."""
_WALL_SLACK = 1.0
"""m walked before a grid map's nearby walls are gathered again (see Crowd._walls_near)."""
_LEG_REACH = 0.25
"""m from the end of a routed leg (not the last) at which a walker turns onto the next."""


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA (van den Berg et al. 2011) settings, passed to RVO2."""

    time_horizon: float = num(2.0, ge=0.01, le=60.0, unit="s")
    """s over which ORCA keeps agents collision-free with each other."""
    time_horizon_obst: float = num(1.0, ge=0.01, le=60.0, unit="s")
    """s over which ORCA keeps agents clear of obstacles."""
    neighbor_dist: float = num(3.0, gt=0, le=100.0, unit="m")
    """m within which other agents are considered."""
    max_neighbors: int = num(10, ge=0, le=MAX_PEDESTRIANS)
    """How many nearest agents each ORCA agent considers."""

    def __post_init__(self) -> None:
        validate(self, "pedestrians.orca", recursive=False)


@dataclass(frozen=True)
class PedestrianConfig:
    """The simulated crowd (the paper trains with four; its Pedestrian Scenario has three)."""

    count: int = num(4, ge=0, le=MAX_PEDESTRIANS)
    """Random pedestrians per episode (0 for none); reset options may place others."""
    count_max: int = num(-1, ge=-1, le=MAX_PEDESTRIANS)
    """-1: always ``count``. Else each episode draws its head count uniformly from
    ``count``..``count_max`` (training on sparse and dense crowds alike)."""
    orca_fraction: float = num(0.5, ge=0, le=1.0)
    """Share of random pedestrians driven by ORCA; the rest follow the Social Force Model."""
    radius: float = num(0.25, ge=0.05, le=1.5, unit="m")
    """Body disc radius in m (shoulder half-width)."""
    preferred_speed: float = num(0.8, ge=0, le=MAX_SPEED, unit="m/s")
    """Mean preferred walking speed in m/s (indoors, unhurried)."""
    speed_std: float = num(0.15, ge=0, le=MAX_SPEED, unit="m/s")
    """Spread of preferred speeds in m/s (Gaussian, clipped to ``speed_range``)."""
    speed_range: tuple[float, float] = num((0.4, 1.3), ge=0, le=MAX_SPEED, unit="m/s")
    """[min, max] preferred speed in m/s."""
    see_robot: bool = True
    """Pedestrians avoid the robot (false: CrowdNav's "invisible robot" setting)."""
    orca_robot_margin: float = num(0.3, ge=0, le=5.0, unit="m")
    """Extra radius in m that ORCA pedestrians see around the robot. RVO2 leaves half of
    every avoidance to the other agent, and the robot does not reciprocate, so with plain
    RVO2 (0) an ORCA walker brushes even a robot that stands still; people do not. The
    default keeps such a walker about 0.3 m off a standing robot."""
    goal_tolerance: float = num(0.4, gt=0, le=10.0, unit="m")
    """m from a goal at which a pedestrian takes its next goal."""
    route_goals: bool = True
    """A pedestrian without a route walks to its random goal along the shortest path on the
    map (through doors, round wall ends: :func:`~lim2n.envs.guidance.route_points`), leg by leg.
    False: straight at the goal, pressing against any wall between until ``goal_timeout``."""
    goal_timeout: float = num(30.0, ge=0.1, le=3600.0, unit="s")
    """s after which a pedestrian that has not reached its goal takes a new one."""
    spawn_distance: float = num(1.5, ge=0, le=100.0, unit="m")
    """Least distance in m between a random pedestrian's start and the robot's start."""
    personal_space: float = num(0.5, ge=0, le=10.0, unit="m")
    """Gap in m between robot and pedestrian bodies below which ``info`` flags an intrusion."""
    sfm: SocialForceParams = field(default_factory=SocialForceParams)
    orca: OrcaConfig = field(default_factory=OrcaConfig)

    def __post_init__(self) -> None:
        validate(self, "pedestrians", recursive=False)
        if self.count_max != -1 and self.count_max < self.count:
            raise ConfigError(
                f"pedestrians.count_max: {self.count_max} is below count {self.count}; give "
                "-1 (always count) or a maximum of at least count"
            )
        lo, hi = self.speed_range
        if not lo <= hi:
            raise ConfigError(
                f"pedestrians.speed_range: must be [min, max] m/s with 0 <= min <= max, "
                f"got {[lo, hi]}"
            )


@dataclass
class PedestrianSpec:
    """One pedestrian placed by a scenario (``reset(options={"pedestrians": [...]})``)."""

    id: int
    position: FloatArray
    route: list[FloatArray] = field(default_factory=list)
    """Goals in order, looped; empty: random goals in free space."""
    policy: PedPolicy = "sfm"
    speed: float | None = None
    name: str = ""
    loop: bool = True
    """Start the route over after its last goal (false: stop at the last goal)."""

    @classmethod
    def from_dict(cls, data: Any, where: str) -> PedestrianSpec:
        """Validate a plain dict; errors (:class:`~lim2n.errors.OptionError`) name ``where``
        and the field."""
        known = {"id", "name", "position", "goal", "route", "policy", "speed", "loop"}
        if not isinstance(data, dict):
            raise OptionError(f"{where}: expected a mapping with id and position, got {data!r}")
        check_keys(data, known, where, OptionError, "field")
        pid = data.get("id")
        if not isinstance(pid, int) or isinstance(pid, bool):
            raise OptionError(f"{where}.id: expected an integer, got {pid!r}")
        if not 0 <= pid <= MAX_PEDESTRIAN_ID:
            raise OptionError(
                f"{where}.id: {pid} is out of range; ids are 0 to {MAX_PEDESTRIAN_ID}"
            )
        if "position" not in data:
            raise OptionError(f"{where}: missing position: [x, y] (m)")
        if "goal" in data and "route" in data:
            raise OptionError(f"{where}: give goal or route, not both")
        raw = data.get("route")
        if "route" in data and raw is not None and not isinstance(raw, list | tuple):
            raise OptionError(f"{where}.route: expected a list of [x, y] goals, got {raw!r}")
        route = [data["goal"]] if "goal" in data else list(raw or [])
        if len(route) > MAX_ROUTE:
            raise OptionError(f"{where}.route: {len(route)} goals, at most {MAX_ROUTE}")
        policy = data.get("policy", "sfm")
        if policy not in ("sfm", "orca"):
            raise OptionError(f"{where}.policy: expected 'sfm' or 'orca', got {policy!r}")
        speed = data.get("speed")
        if speed is not None and (
            isinstance(speed, bool)
            or not isinstance(speed, int | float)
            or not 0 <= speed <= MAX_SPEED
        ):
            raise OptionError(
                f"{where}.speed: expected a speed in m/s in [0, {MAX_SPEED:g}], got {speed!r}"
            )
        name = data.get("name", "")
        if not isinstance(name, str):
            raise OptionError(f"{where}.name: expected a string, got {name!r}")
        loop = data.get("loop", True)
        if not isinstance(loop, bool):
            raise OptionError(f"{where}.loop: expected true or false, got {loop!r}")
        return cls(
            id=pid,
            position=_xy(data["position"], f"{where}.position"),
            route=[_xy(p, f"{where}.route[{i}]") for i, p in enumerate(route)],
            policy=policy,
            speed=None if speed is None else float(speed),
            name=name,
            loop=loop,
        )


def _xy(value: Any, where: str) -> FloatArray:
    """``[x, y]``: two finite real numbers (not bools, not strings), as an array."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not (
        isinstance(value, list | tuple)
        and len(value) == 2
        and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value)
    ):
        raise OptionError(f"{where}: expected two finite numbers [x, y] in m, got {value!r}")
    try:
        arr = np.array([float(value[0]), float(value[1])], dtype=np.float64)
    except OverflowError:
        arr = np.full(2, np.inf)
    if not np.all(np.isfinite(arr)):
        raise OptionError(f"{where}: expected two finite numbers [x, y] in m, got {value!r}")
    return arr


class Crowd:
    """The pedestrians of one env: state arrays, their motion models and goal keeping.

    State is plain arrays (``positions``, ``velocities``, ``goals``, ...) indexed by slot;
    ``ids`` gives each slot's integer id. SFM and ORCA pedestrians move simultaneously:
    each model sees the others (and the robot, with ``see_robot``) at their pre-step state.
    Both are driven through :class:`~lim2n.envs.pedestrian_model.PedestrianModel`. Outside
    code steers a pedestrian (a guided VIP) with :meth:`steer` and :meth:`hold`, never by
    writing the arrays.
    """

    def __init__(self, config: PedestrianConfig | None = None) -> None:
        self.config = config or PedestrianConfig()
        self.sfm: PedestrianModel = SocialForceModel(self.config.sfm)
        # Built per episode: RVO2 preprocesses the episode's walls.
        self.orca: PedestrianModel | None = None
        self._clear(0)

    def _clear(self, n: int) -> None:
        self.positions: FloatArray = np.zeros((n, 2))
        self.velocities: FloatArray = np.zeros((n, 2))
        self.goals: FloatArray = np.zeros((n, 2))
        self.speeds: FloatArray = np.zeros(n)
        self.radii: FloatArray = np.full(n, self.config.radius)
        self.ids: np.ndarray = np.zeros(n, dtype=np.int64)
        self.names: list[str] = [""] * n
        self.is_orca: np.ndarray = np.zeros(n, dtype=bool)
        self.routes: list[list[FloatArray]] = [[] for _ in range(n)]
        self.loops: np.ndarray = np.ones(n, dtype=bool)
        self.pinned: np.ndarray = np.zeros(n, dtype=bool)
        """Slots steered from outside (:meth:`steer`, :meth:`hold`): goals never renewed here."""
        self.walking_speeds: FloatArray = np.zeros(n)
        """A steered slot's own walking speed, kept while :meth:`hold` stands it still."""
        self.route_index: np.ndarray = np.zeros(n, dtype=np.int64)
        self.goal_age: FloatArray = np.zeros(n)
        self.standing: np.ndarray = np.zeros(n, dtype=bool)
        """Slots with no free goal left (a pocket): they wait out ``goal_timeout``."""
        self.legs: list[list[FloatArray]] = [[] for _ in range(n)]
        """A routeless slot's legs still to walk to its random goal (``route_goals``)."""
        self._field: Guidance | None = None
        self._field_layout: object = None
        self.n_sfm = n
        self._orca_others = np.zeros(0, dtype=np.int64)
        self._wall_cache: tuple[Any, FloatArray, float, FloatArray] | None = None

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    def circles(self) -> FloatArray:
        """The bodies as circles (n, 3): cx, cy, r — what the lidar sees."""
        return np.ascontiguousarray(np.concatenate([self.positions, self.radii[:, None]], axis=1))

    def index_of(self, pid: int) -> int:
        """The slot of the pedestrian with id ``pid``."""
        hits = np.flatnonzero(self.ids == pid)
        if hits.size == 0:
            raise KeyError(f"no pedestrian with id {pid}; ids here: {self.ids.tolist()}")
        return int(hits[0])

    def steer(self, slot: int, goal: FloatArray) -> None:
        """Walk pedestrian ``slot`` to ``goal`` (m) at its own walking speed. From now on to the
        end of the episode its goals come from :meth:`steer` and :meth:`hold` only."""
        self._take_over(slot)
        self.goals[slot] = goal
        self.speeds[slot] = self.walking_speeds[slot]

    def hold(self, slot: int) -> None:
        """Stand pedestrian ``slot`` still where it is, until :meth:`steer` walks it again."""
        self._take_over(slot)
        self.goals[slot] = self.positions[slot]
        self.speeds[slot] = 0.0

    def _take_over(self, slot: int) -> None:
        if not self.pinned[slot]:
            self.pinned[slot] = True
            self.walking_speeds[slot] = self.speeds[slot]

    def reset(
        self,
        rng: np.random.Generator,
        world: World,
        robot_xy: FloatArray,
        specs: list[PedestrianSpec] | None = None,
        names: dict[int, str] | None = None,
        keep_clear: list[FloatArray] | None = None,
    ) -> None:
        """Place this episode's pedestrians: ``specs`` as given, then ``count`` random ones.

        Random pedestrians start in free space at least ``spawn_distance`` from the robot
        (and from each point in ``keep_clear``, e.g. the goal) and clear of each other; their
        ids continue after the largest spec id, starting at 1.
        """
        cfg = self.config
        specs = specs or []
        ids = [s.id for s in specs]
        if len(set(ids)) != len(ids):
            raise OptionError(f"reset option pedestrians: ids must be unique, got {ids}")
        if len(specs) > MAX_PEDESTRIANS:
            raise OptionError(
                f"reset option pedestrians: {len(specs)} people, at most {MAX_PEDESTRIANS}"
            )
        count = cfg.count
        if cfg.count_max > cfg.count:
            count = int(rng.integers(cfg.count, cfg.count_max + 1))
        n = len(specs) + count
        self._clear(n)
        clearance = cfg.radius + 0.05
        x0, y0, x1, y1 = world.map.bounds
        for i, s in enumerate(specs):
            if not world.is_free(s.position, cfg.radius):
                raise OptionError(
                    f"reset option pedestrians[{i}] (id {s.id}): position "
                    f"{s.position.round(3).tolist()} is not free space for a pedestrian of "
                    f"radius {cfg.radius} m"
                )
            for k, goal in enumerate(s.route):
                if not (x0 <= goal[0] <= x1 and y0 <= goal[1] <= y1):
                    raise OptionError(
                        f"reset option pedestrians[{i}].route[{k}] (id {s.id}): "
                        f"{goal.round(3).tolist()} is off the map, which spans x {x0:g} to "
                        f"{x1:g} m and y {y0:g} to {y1:g} m"
                    )
            self.positions[i] = s.position
            self.ids[i] = s.id
            self.names[i] = s.name
            self.is_orca[i] = s.policy == "orca"
            self.speeds[i] = cfg.preferred_speed if s.speed is None else s.speed
            self.routes[i] = s.route
            self.loops[i] = s.loop
        next_id = max([0, *ids]) + 1
        avoid = [np.asarray(robot_xy, dtype=np.float64)[:2], *(keep_clear or [])]
        n_orca = round(cfg.orca_fraction * count)
        for k in range(count):
            i = len(specs) + k
            self.positions[i] = self._spawn_point(rng, world, clearance, avoid, i)
            self.ids[i] = next_id + k
            self.is_orca[i] = k < n_orca
            lo, hi = cfg.speed_range
            self.speeds[i] = float(np.clip(rng.normal(cfg.preferred_speed, cfg.speed_std), lo, hi))
        for i in range(n):
            self.names[i] = self.names[i] or (names or {}).get(int(self.ids[i]), "")
            self.goals[i] = self._next_goal(rng, world, i, first=True)
        self._order_slots()
        self.orca = None
        if self.is_orca.any():
            o = cfg.orca
            # On a grid map RVO2 gets all but the grid's outline: its obstacle tree takes
            # time quadratic in the obstacles (seconds for a SLAM map's thousands of runs);
            # step keeps ORCA pedestrians off the grid's walls instead.
            self.orca = OrcaCrowd(
                segments_to_obstacles(world.layout.lidar_segments),
                time_horizon=o.time_horizon,
                time_horizon_obst=o.time_horizon_obst,
                neighbor_dist=o.neighbor_dist,
                max_neighbors=o.max_neighbors,
            )

    def _walls_near(self, world: World, dt: float) -> FloatArray:
        """On a grid map, the walls the SFM pedestrians (the first slots) can feel this step:
        its outline has thousands of runs, and a pedestrian feels those within its wall
        cutoff only (the same forces, a fraction of the work). Gathered with a slack of
        ``_WALL_SLACK`` m and kept until one of them has walked that far."""
        prm = self.config.sfm
        here = self.positions[: self.n_sfm]
        top_speed = prm.max_speed_factor * float(self.speeds.max()) * dt
        reach = prm.obstacle_cutoff + float(self.radii.max()) + top_speed + 0.05
        cache = self._wall_cache
        if (
            cache is None
            or cache[0] is not world.layout
            or cache[1].shape != here.shape
            or reach > cache[2]
            or float(np.abs(here - cache[1]).max()) > cache[2] - reach
        ):
            radius = reach + _WALL_SLACK
            cache = (world.layout, here.copy(), radius, world.walls_near(here, radius))
            self._wall_cache = cache
        return cache[3]

    def _aims(self, ns: int) -> FloatArray:
        """The SFM slots' goals as the model sees them: a leg's end is a point to pass, not
        to stop at, so it is moved on along the leg by the arrival radius, and the walker
        does not slow down at every door it is routed through."""
        aims = self.goals[:ns]
        ahead = self.config.sfm.arrival_radius
        if ahead <= 0 or not any(self.legs[:ns]):
            return aims
        aims = aims.copy()
        for i in range(ns):
            if self.legs[i]:
                d = aims[i] - self.positions[i]
                norm = float(np.hypot(*d))
                if norm > 1e-9:
                    aims[i] += d * (ahead / norm)
        return aims

    def _order_slots(self) -> None:
        """Put SFM pedestrians in the first slots and ORCA ones after (see :meth:`step`)."""
        perm = np.argsort(self.is_orca, kind="stable")
        for name in ("positions", "velocities", "goals", "speeds", "radii", "ids", "is_orca"):
            setattr(self, name, getattr(self, name)[perm])
        self.route_index = self.route_index[perm]
        self.standing = self.standing[perm]
        self.legs = [self.legs[i] for i in perm]
        self.loops = self.loops[perm]
        self.pinned = self.pinned[perm]
        self.walking_speeds = self.walking_speeds[perm]
        self.goal_age = self.goal_age[perm]
        self.names = [self.names[i] for i in perm]
        self.routes = [self.routes[i] for i in perm]
        self.n_sfm = int((~self.is_orca).sum())
        n = len(self)
        # ORCA pedestrians' "others": the SFM slots, then the robot (dropped if unseen).
        self._orca_others = np.concatenate([np.arange(self.n_sfm), [n]]).astype(np.int64)

    def _spawn_point(
        self,
        rng: np.random.Generator,
        world: World,
        clearance: float,
        avoid: list[FloatArray],
        i: int,
    ) -> FloatArray:
        cfg = self.config
        point = world.sample_free(rng, clearance)
        for _ in range(100):
            far = all(math.dist(point, a) >= cfg.spawn_distance for a in avoid)
            apart = all(
                math.dist(point, self.positions[j]) >= 2 * cfg.radius + 0.2 for j in range(i)
            )
            if far and apart:
                break
            point = world.sample_free(rng, clearance)
        return point

    def _next_goal(
        self, rng: np.random.Generator, world: World, i: int, first: bool = False
    ) -> FloatArray:
        self.goal_age[i] = 0.0
        self.standing[i] = False
        route = self.routes[i]
        if route:
            last = self.route_index[i] == len(route) - 1
            if not first and not (last and not self.loops[i]):
                self.route_index[i] = (self.route_index[i] + 1) % len(route)
            return route[int(self.route_index[i])]
        if self.legs[i]:
            return self.legs[i].pop(0)
        # Random waypoints reachable from where the pedestrian stands.
        try:
            goal = world.sample_free(
                rng, self.config.radius + 0.05, near_to=self.positions[i], min_distance=2.0
            )
        except FreeSpaceError:
            # Pushed into a pocket with no goal 2 m off (a cramped map, a wide body): stand
            # here and try again after goal_timeout, rather than end the episode.
            self.standing[i] = True
            return np.array(self.positions[i], dtype=np.float64)
        if not self.config.route_goals:
            return goal
        if self._field is None or self._field_layout is not world.layout:
            # The episode's raster (map and clutter), for a disc a little wider than a body.
            self._field = Guidance.for_world(world, (), self.config.radius + 0.05)
            self._field_layout = world.layout
        legs = route_points(self._field, self.positions[i], goal)
        if not legs:
            return goal  # cut off on the coarse grid: straight at it, as without routing
        self.legs[i] = legs[1:]
        return legs[0]

    def step(
        self,
        rng: np.random.Generator,
        world: World,
        dt: float,
        robot_xy: FloatArray,
        robot_velocity: FloatArray,
        robot_radius: float,
    ) -> None:
        """Move every pedestrian by ``dt`` s and renew the goals of those that arrived."""
        n = len(self)
        if n == 0:
            return
        cfg = self.config
        ns = self.n_sfm
        # Bodies in slot order (SFM first, then ORCA), the robot last: each model's "others"
        # are then one slice, or two joined.
        bodies = np.empty((n + 1, 2))
        bodies[:n] = self.positions
        bodies[n] = robot_xy
        vels = np.empty((n + 1, 2))
        vels[:n] = self.velocities
        vels[n] = robot_velocity
        radii = np.empty(n + 1)
        radii[:n] = self.radii
        radii[n] = robot_radius
        end = n + 1 if cfg.see_robot else n
        walls = world.layout.segments
        if world.outline is not None and ns:
            walls = self._walls_near(world, dt)
        new_pos = np.empty((n, 2))
        new_vel = np.empty((n, 2))
        if ns:
            sfm = PedestrianBatch(
                positions=bodies[:ns],
                velocities=vels[:ns],
                goals=self._aims(ns),
                preferred_speeds=self.speeds[:ns],
                radii=radii[:ns],
                others_pos=bodies[ns:end],
                others_vel=vels[ns:end],
                others_radius=radii[ns:end],
                walls=walls,
            )
            new_pos[:ns], new_vel[:ns] = self.sfm.move(sfm, dt)
        if ns < n:
            assert self.orca is not None
            others = self._orca_others[: ns + end - n]
            others_radii = radii[others]
            if cfg.see_robot:
                others_radii[-1] += cfg.orca_robot_margin  # the robot is the last of them
            orca = PedestrianBatch(
                positions=bodies[ns:n],
                velocities=vels[ns:n],
                goals=self.goals[ns:],
                preferred_speeds=self.speeds[ns:],
                radii=radii[ns:n],
                others_pos=bodies[others],
                others_vel=vels[others],
                others_radius=others_radii,
                walls=walls,
            )
            new_pos[ns:], new_vel[ns:] = self.orca.move(orca, dt)
            if world.outline is not None:
                moved = world.slide(bodies[ns:n], new_pos[ns:], radii[ns:n])
                changed = np.any(moved != new_pos[ns:], axis=1)
                new_pos[ns:] = moved
                new_vel[ns:][changed] = (moved[changed] - bodies[ns:n][changed]) / dt
        self.positions = new_pos
        self.velocities = new_vel
        self.goal_age += dt
        dist = np.hypot(*(self.goals - self.positions).T)
        # A leg's end is passed close (the next leg starts clear of the corner it turns).
        reach = np.array([_LEG_REACH if legs else cfg.goal_tolerance for legs in self.legs])
        due = ((dist <= reach) & ~self.standing) | (self.goal_age >= cfg.goal_timeout)
        for i in np.flatnonzero(due & ~self.pinned):
            # A timed-out leg drops the rest of its route: the way is blocked (a person).
            if self.goal_age[i] >= cfg.goal_timeout:
                self.legs[int(i)] = []
            self.goals[i] = self._next_goal(rng, world, int(i))
