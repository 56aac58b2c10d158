"""ORCA pedestrian motion through RVO2 (the ``pyrvo`` binding): array in, array out."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from shapely.geometry import LinearRing

from lim2n.envs.pedestrian_model import PedestrianBatch
from lim2n.envs.sfm import FloatArray, check_agent_arrays, check_dt, check_others, check_segments

__all__ = ["OrcaCrowd", "segments_to_obstacles"]


def segments_to_obstacles(segments: npt.ArrayLike) -> list[FloatArray]:
    """Turn (M, 4) wall segments into 2-vertex ORCA obstacles (avoided from both sides)."""
    seg = check_segments(segments)
    walls = seg[np.any(seg[:, :2] != seg[:, 2:], axis=1)].reshape(-1, 2, 2)
    return list(walls.copy())


def _signed_area(vertices: FloatArray) -> float:
    x = vertices[:, 0]
    y = vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _clean_vertices(name: str, value: object) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric (K, 2) array of vertices") from exc
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (K, 2) with K >= 2 vertices, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf; pass finite vertex coordinates")
    # Repeated consecutive vertices (including a closing copy of the first) make zero-length
    # edges, whose direction RVO2 would compute as NaN.
    arr = arr[np.any(arr != np.roll(arr, 1, axis=0), axis=1)]
    if arr.shape[0] < 2:
        raise ValueError(f"{name} needs at least 2 distinct vertices, got {arr.shape[0]}")
    return np.ascontiguousarray(arr)


def _prepare_polygon(name: str, value: object, *, counter_clockwise: bool) -> FloatArray:
    arr = _clean_vertices(name, value)
    if arr.shape[0] == 2:
        return arr
    if np.linalg.matrix_rank(arr - arr[0]) < 2:
        raise ValueError(f"{name} has zero area (collinear vertices); pass it as a 2-vertex wall")
    if not LinearRing(arr).is_simple:
        raise ValueError(
            f"{name} self-intersects; RVO2 needs simple polygons, split it into simple ones"
        )
    area = _signed_area(arr)
    if (area > 0.0) != counter_clockwise:
        arr = arr[::-1].copy()
    return arr


def _prepare_obstacles(obstacles: list[np.ndarray]) -> list[FloatArray]:
    """:func:`_prepare_polygon` of each obstacle; the 2-vertex walls (thousands of them on an
    occupancy map's outline) are checked all at once."""
    walls = [
        i
        for i, ob in enumerate(obstacles)
        if isinstance(ob, np.ndarray) and ob.shape == (2, 2) and ob.dtype == np.float64
    ]
    out: list[FloatArray | None] = [None] * len(obstacles)
    if walls:
        arr = np.stack([obstacles[i] for i in walls])
        ok = np.isfinite(arr).all(axis=(1, 2)) & np.any(arr[:, 0] != arr[:, 1], axis=1)
        for k, i in enumerate(walls):
            if ok[k]:
                out[i] = np.ascontiguousarray(obstacles[i])
    return [
        ob
        if ob is not None
        else _prepare_polygon(f"obstacles[{i}]", obstacles[i], counter_clockwise=True)
        for i, ob in enumerate(out)
    ]


class OrcaCrowd:
    """Moves N pedestrians one step with ORCA (van den Berg et al. 2011) via RVO2's C++ core.

    Obstacles are fixed for the instance (make one per episode):

    * ``obstacles``: solid obstacles the agents stay outside of, each a (K, 2) vertex array.
      Polygons (K >= 3) are reoriented counter-clockwise, as RVO2 requires, whatever order
      they come in; a closing vertex equal to the first is dropped. A 2-vertex array is a
      thin wall avoided from both sides (``segments_to_obstacles`` makes those from the
      env's (M, 4) segments).
    * ``boundaries``: polygons the agents stay *inside* of (a room outline); RVO2 needs those
      clockwise, which is done here.

    Each ``step`` writes the caller's positions and velocities into the simulator, so the
    caller's arrays are the state and the simulator is only a solver reused across steps. It
    is rebuilt when the total agent count changes: RVO2 cannot remove agents, and pyrvo's
    ``clear_agents`` leaves stale pointers in RVO2's k-d tree, so it is never used here.

    Agents in ``others_*`` (the robot, SFM pedestrians) are RVO2 agents whose preferred and
    current velocity are set to their given velocity each step; they are avoided but not
    moved by this class. RVO2 assumes every agent takes half of the avoidance, which these do
    not, so near them ORCA pedestrians avoid only half as eagerly as the geometry demands.
    ``PedestrianConfig.orca_robot_margin`` makes up for it around the robot by handing this
    class a larger robot radius.

    RVO2 works in float32: positions come back rounded to about 1e-7 relative (5 µm at 40 m).

    ``pyrvo`` is imported on the first ``step``, so this module imports without it.

    Pickling stores the constructor arguments only; the simulator is rebuilt on the next
    ``step``, which gives the same result because all state comes in with the step's inputs.
    """

    def __init__(
        self,
        obstacles: list[np.ndarray],
        time_horizon: float = 2.0,
        time_horizon_obst: float = 1.0,
        neighbor_dist: float = 3.0,
        max_neighbors: int = 10,
        *,
        boundaries: list[np.ndarray] | None = None,
        arrival_radius: float = 0.5,
        max_speed_factor: float = 1.0,
        right_bias: float = 0.05,
    ) -> None:
        """Set up the solver.

        Args:
            obstacles: solid obstacles, each (K, 2) vertices in m, K >= 2 (see class doc).
            time_horizon: s over which ORCA guarantees no collision with other agents.
            time_horizon_obst: s over which ORCA guarantees no collision with obstacles.
            neighbor_dist: m, centre distance within which other agents are considered.
            max_neighbors: how many nearest agents each agent considers.
            boundaries: polygons the agents stay inside of, each (K, 2), K >= 3.
            arrival_radius: m; within it the preferred speed falls linearly to zero at the
                goal, so agents stop on it. 0 disables the slow-down.
            max_speed_factor: ORCA's speed limit as a multiple of the preferred speed; ORCA
                may pick any velocity within it, so 1.0 means never faster than preferred.
            right_bias: rad; preferred velocities are turned this far clockwise (to the
                agent's right). A deterministic symmetry breaker: without it perfectly
                symmetric crossings (agents on a circle swapping to antipodes) deadlock in
                the middle, which RVO2's own examples avoid with random perturbations.
                0.05 rad (about 3°) costs under 0.2 % of the speed towards the goal.
        """
        for name, value in (
            ("time_horizon", time_horizon),
            ("time_horizon_obst", time_horizon_obst),
            ("neighbor_dist", neighbor_dist),
            ("max_speed_factor", max_speed_factor),
        ):
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        if not math.isfinite(arrival_radius) or arrival_radius < 0.0:
            raise ValueError(f"arrival_radius must be finite and >= 0 m, got {arrival_radius!r}")
        if not math.isfinite(right_bias) or abs(right_bias) >= 0.5 * math.pi:
            raise ValueError(
                f"right_bias must be finite with |right_bias| < pi/2, got {right_bias!r}"
            )
        if int(max_neighbors) != max_neighbors or max_neighbors < 0:
            raise ValueError(f"max_neighbors must be a non-negative integer, got {max_neighbors!r}")
        if isinstance(obstacles, np.ndarray):
            raise ValueError(
                "obstacles must be a list of (K, 2) vertex arrays, not one array; "
                "wrap a single polygon in a list"
            )
        self._obstacles = _prepare_obstacles(obstacles)
        self._boundaries: list[FloatArray] = []
        for i, b in enumerate(boundaries or []):
            poly = _prepare_polygon(f"boundaries[{i}]", b, counter_clockwise=False)
            if poly.shape[0] < 3:
                raise ValueError(f"boundaries[{i}] must be a polygon with >= 3 vertices")
            self._boundaries.append(poly)
        self.time_horizon = float(time_horizon)
        self.time_horizon_obst = float(time_horizon_obst)
        self.neighbor_dist = float(neighbor_dist)
        self.max_neighbors = int(max_neighbors)
        self.arrival_radius = float(arrival_radius)
        self.max_speed_factor = float(max_speed_factor)
        self.right_bias = float(right_bias)
        cos_b = math.cos(self.right_bias)
        sin_b = math.sin(self.right_bias)
        # Row-vector form of a clockwise rotation by right_bias: v @ rot.
        self._rot = np.array([[cos_b, -sin_b], [sin_b, cos_b]])
        self._reset_solver()

    @property
    def obstacles(self) -> list[FloatArray]:
        """The obstacles as given to RVO2 (polygons counter-clockwise), copies."""
        return [o.copy() for o in self._obstacles]

    @property
    def boundaries(self) -> list[FloatArray]:
        """The enclosing boundaries as given to RVO2 (clockwise), copies."""
        return [b.copy() for b in self._boundaries]

    def _reset_solver(self) -> None:
        self._sim: Any = None
        self._n_total = -1
        self._dt = -1.0
        self._n_moved = -1
        self._radius = np.zeros(0)
        self._max_speed = np.zeros(0)

    def _build(self, n_moved: int, n_total: int, dt: float) -> None:
        try:
            import pyrvo
        except ImportError as exc:
            raise ImportError(
                "OrcaCrowd needs the pyrvo package (RVO2 bindings): pip install 'pyrvo>=0.4.3'"
            ) from exc
        sim = pyrvo.RVOSimulator(
            dt,
            self.neighbor_dist,
            self.max_neighbors,
            self.time_horizon,
            self.time_horizon_obst,
            0.3,
            1.0,
        )
        for poly in (*self._obstacles, *self._boundaries):
            sim.add_obstacle(poly.tolist())
        sim.process_obstacles()
        for i in range(n_total):
            sim.add_agent((0.0, 0.0))
            if i >= n_moved:
                # Their own ORCA result is discarded, so spare the neighbour search.
                sim.set_agent_max_neighbors(i, 0)
        self._sim = sim
        self._n_total = n_total
        self._n_moved = n_moved
        self._dt = dt
        self._radius = np.full(n_total, np.nan)
        self._max_speed = np.full(n_total, np.nan)

    def preferred_velocities(
        self, positions: npt.ArrayLike, goals: npt.ArrayLike, preferred_speeds: npt.ArrayLike
    ) -> FloatArray:
        """Preferred velocity (N, 2) in m/s: v_pref towards the goal, slowed within arrival.

        Turned clockwise by ``right_bias``. Inputs are not validated here (``step`` does).
        """
        pos = np.asarray(positions, dtype=np.float64)
        delta = np.asarray(goals, dtype=np.float64) - pos
        dist = np.sqrt(delta[:, 0] ** 2 + delta[:, 1] ** 2)
        speed = np.asarray(preferred_speeds, dtype=np.float64)
        if self.arrival_radius > 0.0:
            speed = speed * np.minimum(1.0, dist / self.arrival_radius)
        # At the goal itself (dist ~ 0) the preferred velocity is zero, not 0/0.
        scale = speed * (dist > 1e-12) / np.maximum(dist, 1e-12)
        vx = delta[:, 0] * scale
        vy = delta[:, 1] * scale
        (c, ms), (sn, _) = self._rot
        pref: FloatArray = np.stack([vx * c + vy * sn, vx * ms + vy * c], axis=1)
        return pref

    def step(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        goals: npt.ArrayLike,
        preferred_speeds: npt.ArrayLike,
        radii: npt.ArrayLike,
        dt: float,
        others_pos: npt.ArrayLike | None = None,
        others_vel: npt.ArrayLike | None = None,
        others_radius: npt.ArrayLike | None = None,
        *,
        validate: bool = True,
    ) -> tuple[FloatArray, FloatArray]:
        """Advance the pedestrians by ``dt`` s; returns new ``(positions, velocities)``, (N, 2).

        Args:
            positions: (N, 2) centres in m, map frame.
            velocities: (N, 2) current velocities in m/s (ORCA's reciprocity uses them).
            goals: (N, 2) in m.
            preferred_speeds: (N,) or scalar, m/s, >= 0.
            radii: (N,) or scalar, m, > 0.
            dt: step in s, > 0.
            others_pos: (K, 2) agents that are avoided but not moved.
            others_vel: (K, 2) their velocities in m/s (default zeros).
            others_radius: (K,) or scalar in m; required with ``others_pos``.
            validate: check shapes and finiteness (False: the caller guarantees float64
                arrays of the right shapes, all given).
        """
        if validate:
            pos, vel, goal, vpref, rad = check_agent_arrays(
                positions, velocities, goals, preferred_speeds, radii
            )
            opos, ovel, orad = check_others(others_pos, others_vel, others_radius)
            h = check_dt(dt)
        else:
            # The caller (the env's hot loop) guarantees float64 arrays of the right shapes.
            pos, vel, goal, vpref, rad, opos, ovel, orad = (
                np.asarray(a, dtype=np.float64)
                for a in (
                    positions,
                    velocities,
                    goals,
                    preferred_speeds,
                    radii,
                    others_pos,
                    others_vel,
                    others_radius,
                )
            )
            h = float(dt)
        n = pos.shape[0]
        if n == 0:
            return np.zeros((0, 2)), np.zeros((0, 2))
        n_total = n + opos.shape[0]
        if self._sim is None or n_total != self._n_total or n != self._n_moved:
            self._build(n, n_total, h)
        sim = self._sim
        if h != self._dt:
            sim.set_time_step(h)
            self._dt = h

        all_pos = np.concatenate((pos, opos)).tolist()
        all_vel = np.concatenate((vel, ovel))
        pref = np.concatenate((self.preferred_velocities(pos, goal, vpref), ovel)).tolist()
        radius = np.concatenate((rad, orad))
        # Others must be free to keep their own speed inside RVO2, hence |v| plus a margin.
        max_speed = np.concatenate(
            (vpref * self.max_speed_factor, np.hypot(ovel[:, 0], ovel[:, 1]) + 1e-3)
        )
        # Setters cross into C++ one agent at a time: only call them for what changed.
        if not np.array_equal(radius, self._radius):
            for i in np.flatnonzero(radius != self._radius).tolist():
                sim.set_agent_radius(i, float(radius[i]))
        if not np.array_equal(max_speed, self._max_speed):
            for i in np.flatnonzero(max_speed != self._max_speed).tolist():
                sim.set_agent_max_speed(i, float(max_speed[i]))
        self._radius = radius
        self._max_speed = max_speed
        vel_list = all_vel.tolist()
        for i in range(n_total):
            sim.set_agent_position(i, all_pos[i])
            sim.set_agent_velocity(i, vel_list[i])
            sim.set_agent_pref_velocity(i, pref[i])
        sim.do_step()

        new_pos = np.empty((n, 2))
        new_vel = np.empty((n, 2))
        for i in range(n):
            new_pos[i] = sim.get_agent_position(i).to_tuple()
            new_vel[i] = sim.get_agent_velocity(i).to_tuple()
        return new_pos, new_vel

    def move(self, batch: PedestrianBatch, dt: float) -> tuple[FloatArray, FloatArray]:
        """:class:`~lim2n.envs.pedestrian_model.PedestrianModel`: :meth:`step` on the batch's
        arrays, unvalidated (the crowd built them). Its walls are the obstacles this solver
        was built with, so ``batch.walls`` is not read."""
        return self.step(
            batch.positions,
            batch.velocities,
            batch.goals,
            batch.preferred_speeds,
            batch.radii,
            dt,
            batch.others_pos,
            batch.others_vel,
            batch.others_radius,
            validate=False,
        )

    def __getstate__(self) -> dict[str, Any]:
        return {
            "obstacles": [o.copy() for o in self._obstacles],
            "boundaries": [b.copy() for b in self._boundaries],
            "time_horizon": self.time_horizon,
            "time_horizon_obst": self.time_horizon_obst,
            "neighbor_dist": self.neighbor_dist,
            "max_neighbors": self.max_neighbors,
            "arrival_radius": self.arrival_radius,
            "max_speed_factor": self.max_speed_factor,
            "right_bias": self.right_bias,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        # The RVO2 simulator is a C++ object that cannot be pickled; rebuild it lazily.
        OrcaCrowd.__init__(
            self,
            state["obstacles"],
            state["time_horizon"],
            state["time_horizon_obst"],
            state["neighbor_dist"],
            state["max_neighbors"],
            boundaries=state["boundaries"],
            arrival_radius=state["arrival_radius"],
            max_speed_factor=state["max_speed_factor"],
            right_bias=state.get("right_bias", 0.05),
        )
