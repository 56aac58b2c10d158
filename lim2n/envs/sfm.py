"""Social Force Model pedestrian motion: array in, array out, with a numba-compiled hot loop."""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields
from typing import Literal, NamedTuple, overload

import numpy as np
import numpy.typing as npt
from numba import njit

from lim2n.config import ConfigError, num, validate
from lim2n.envs.pedestrian_model import PedestrianBatch

FloatArray = npt.NDArray[np.float64]
"""A float64 numpy array."""

__all__ = [
    "ForceComponents",
    "SocialForceModel",
    "SocialForceParams",
    "check_agent_arrays",
    "check_dt",
    "check_others",
    "check_segments",
]


@dataclass(frozen=True)
class SocialForceParams:
    """Parameters of the Social Force Model; every force is per unit mass, i.e. in m/s².

    Model (Helbing & Molnár 1995, "Social force model for pedestrian dynamics", Phys. Rev. E 51;
    circular specification with exponential repulsion as in Helbing, Farkas & Vicsek 2000,
    "Simulating dynamical features of escape panic", Nature 407)::

        dv_i/dt = (v0_i e_i - v_i) / tau
                  + sum_j A exp((r_i + r_j - d_ij) / B) n_ij w(phi_ij)
                  + sum_walls A_w exp((r_i - d_iW) / B_w) n_iW
        w(phi) = lambda + (1 - lambda) (1 + cos phi) / 2

    ``e_i`` is the unit vector to the goal, ``n_ij`` the unit vector from j to i and ``phi_ij``
    the angle between ``e_i`` and the direction to j (so j straight ahead gives w = 1 and j
    straight behind gives w = lambda). ``d_iW`` is the distance to the nearest point of a wall
    segment. Velocities are capped at ``max_speed_factor * v0_i``.

    Attributes:
        tau: relaxation time in s. 0.5 s as in Helbing & Molnár 1995 and Helbing et al. 2000
            (also PySocialForce's default).
        ped_strength: A, pedestrian repulsion at contact in m/s². Helbing et al. 2000 use
            A = 2000 N for m = 80 kg (25 m/s²) with B = 0.08 m, a panic setting that only acts
            near contact. With the longer range below we take 8 m/s², chosen (not fitted):
            about three times the goal force v0/tau ≈ 2.7 m/s² of a pedestrian at 1.34 m/s,
            which keeps bodies apart in head-on passes and in dense random crowds.
        ped_range: B, decay length of pedestrian repulsion in m. 0.3 m, the sigma of the
            pedestrian potential in Helbing & Molnár 1995 (PySocialForce: sigma = 0.3 m).
        anisotropy: lambda in [0, 1], the weight of a pedestrian straight behind. 0.35, chosen:
            lateral weight 0.675; Helbing & Molnár 1995 give weight c = 0.5 to everything
            outside a 200° field of view, as does PySocialForce's fov_factor.
        obstacle_strength: A_w, wall repulsion at contact in m/s². 10 m/s², numerically
            Helbing & Molnár's U0 = 10 m²/s² (PySocialForce u0 = 10), chosen to keep walls
            stiffer than pedestrians.
        obstacle_range: B_w, decay length of wall repulsion in m. 0.05 m, chosen, shorter
            than the 0.2 m of Helbing & Molnár 1995 (0.08 m in Helbing et al. 2000). Walkers
            here are routed along paths clear of walls (``pedestrians.route_goals``), so the
            wall force only has to keep bodies off walls. At 0.2 m the two jambs of a 1 m door
            beat the goal force of a walker at 0.6 m/s and it stalls in front of the door;
            ``python benchmarks/bench_walkers.py`` measures the share of time walkers stand
            stuck in generated homes for each setting.
        max_speed_factor: cap on speed as a multiple of the preferred speed. 1.3 as in
            Helbing & Molnár 1995 (v_max = 1.3 v0) and PySocialForce.
        side_bias: strength of a sideways push to the right of e_i, as a fraction of the
            repulsion from a pedestrian ahead, scaled by cos phi so that it fades to zero
            at the sides and is absent behind. Pure central forces lock pedestrians on exact
            head-on paths (see Kreiss 2021, "Deep Social Force"); the bias breaks that
            symmetry the way a keep-right convention does. 0.3, chosen: much larger values
            cancel the sideways part of the avoidance of someone ahead-right. 0 gives the
            classic model.
        arrival_radius: within this distance in m of the goal the desired speed falls linearly
            to zero, so agents settle on the goal instead of orbiting it. 0.5 m, chosen
            (PySocialForce stops agents within 0.5 m). 0 disables the slow-down.
        ped_cutoff: pedestrians whose surface gap exceeds this many m are ignored. 2.0 m
            (A exp(-2 / 0.3) ≈ 0.01 m/s²), a speed-up that changes nothing visible.
        obstacle_cutoff: wall points farther than this many m from the body are ignored. 1.5 m
            (A_w exp(-1.5 / 0.2) ≈ 0.006 m/s²).
        max_substep: longest internal integration step in s; ``step`` splits a larger ``dt``
            into equal sub-steps of at most this. 0.05 s, well inside the stability limit
            2 / sqrt(k) of the repulsion stiffness k = A/B e^(overlap/B) for overlaps up to
            half a radius.
    """

    tau: float = num(0.5, ge=0.01, le=10.0, unit="s")
    ped_strength: float = num(8.0, ge=0, le=1000.0, unit="m/s^2")
    # The decay lengths bound A exp(overlap / B) for the deepest overlap two bodies can have
    # (3.5 m), so that forces and their squares stay finite.
    ped_range: float = num(0.3, ge=0.02, le=10.0, unit="m")
    anisotropy: float = num(0.35, ge=0, le=1.0)
    obstacle_strength: float = num(10.0, ge=0, le=1000.0, unit="m/s^2")
    obstacle_range: float = num(0.05, ge=0.02, le=10.0, unit="m")
    max_speed_factor: float = num(1.3, gt=0, le=10.0)
    side_bias: float = num(0.3, ge=0, le=10.0)
    arrival_radius: float = num(0.5, ge=0, le=10.0, unit="m")
    ped_cutoff: float = num(2.0, ge=0, le=20.0, unit="m")
    obstacle_cutoff: float = num(1.5, ge=0, le=20.0, unit="m")
    # At least 1 ms: a step of dt seconds takes dt / max_substep sub-steps.
    max_substep: float = num(0.05, ge=0.001, le=1.0, unit="s")

    def __post_init__(self) -> None:
        where = "pedestrians.sfm"
        for f in fields(self):
            value = getattr(self, f.name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or (isinstance(value, float) and not math.isfinite(value))
            ):
                raise ConfigError(f"{where}.{f.name} must be a finite number, got {value!r}")
        positive = ("tau", "ped_range", "obstacle_range", "max_substep", "max_speed_factor")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ConfigError(f"{where}.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.anisotropy <= 1.0:
            raise ConfigError(f"{where}.anisotropy must lie in [0, 1], got {self.anisotropy!r}")
        validate(self, where, recursive=False)


class ForceComponents(NamedTuple):
    """The parts of the social force on each agent, each (N, 2) in m/s²."""

    goal: FloatArray
    social: FloatArray
    obstacle: FloatArray
    total: FloatArray


# ---------------------------------------------------------------------------------------------
# Input validation, shared with the ORCA core so both reject bad input with the same words.
# ---------------------------------------------------------------------------------------------


def _as_float_array(name: str, value: object) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric array-like, got {type(value).__name__}") from exc
    return arr


def _require_finite(name: str, arr: FloatArray) -> None:
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{name} contains NaN or inf (first at index {tuple(int(i) for i in bad)}); "
            "pass finite values"
        )


def _as_xy(name: str, value: object, n: int | None) -> FloatArray:
    arr = _as_float_array(name, value)
    if arr.ndim != 2 or arr.shape[1] != 2 or (n is not None and arr.shape[0] != n):
        want = f"({n}, 2)" if n is not None else "(N, 2)"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    _require_finite(name, arr)
    return np.ascontiguousarray(arr)


def _as_per_agent(name: str, value: object, n: int, *, strictly_positive: bool) -> FloatArray:
    arr = _as_float_array(name, value)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    _require_finite(name, arr)
    if strictly_positive and n and arr.min() <= 0.0:
        raise ValueError(f"{name} must be > 0 for every agent, got min {arr.min()!r}")
    if not strictly_positive and n and arr.min() < 0.0:
        raise ValueError(f"{name} must be >= 0 for every agent, got min {arr.min()!r}")
    return np.ascontiguousarray(arr)


def check_agent_arrays(
    positions: object,
    velocities: object,
    goals: object,
    preferred_speeds: object,
    radii: object,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate the moved agents' arrays and return float64 copies-or-views.

    positions, velocities, goals: (N, 2) in m, m/s, m. preferred_speeds (m/s, >= 0) and
    radii (m, > 0): (N,) or a scalar for all. Raises ValueError naming the bad argument.
    """
    pos = _as_xy("positions", positions, None)
    n = pos.shape[0]
    vel = _as_xy("velocities", velocities, n)
    goal = _as_xy("goals", goals, n)
    vpref = _as_per_agent("preferred_speeds", preferred_speeds, n, strictly_positive=False)
    rad = _as_per_agent("radii", radii, n, strictly_positive=True)
    return pos, vel, goal, vpref, rad


def check_others(
    others_pos: object | None,
    others_vel: object | None,
    others_radius: object | None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Validate the non-moved agents; returns (K, 2), (K, 2), (K,) arrays, K = 0 if none.

    others_vel defaults to zeros; others_radius (m, > 0) may be a scalar and is required when
    others_pos is given.
    """
    if others_pos is None:
        if others_vel is not None or others_radius is not None:
            raise ValueError("others_vel / others_radius were given without others_pos")
        empty = np.zeros((0, 2))
        return empty, empty.copy(), np.zeros(0)
    opos = _as_xy("others_pos", others_pos, None)
    k = opos.shape[0]
    ovel = np.zeros((k, 2)) if others_vel is None else _as_xy("others_vel", others_vel, k)
    if others_radius is None:
        raise ValueError("others_radius is required when others_pos is given (scalar or (K,))")
    orad = _as_per_agent("others_radius", others_radius, k, strictly_positive=True)
    return opos, ovel, orad


def check_segments(segments: object) -> FloatArray:
    """Validate wall segments: (M, 4) rows x0, y0, x1, y1 in m; an empty array means no walls."""
    arr = _as_float_array("segments", segments)
    if arr.size == 0:
        return np.zeros((0, 4))
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ValueError(f"segments must have shape (M, 4) as x0, y0, x1, y1; got {arr.shape}")
    _require_finite("segments", arr)
    return np.ascontiguousarray(arr)


def check_dt(dt: object) -> float:
    """Validate a time step in s (finite, > 0)."""
    try:
        value = float(dt)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"dt must be a number of seconds, got {dt!r}") from exc
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"dt must be finite and > 0 s, got {value!r}")
    return value


# ---------------------------------------------------------------------------------------------
# Compiled kernels. Parameters travel as one float64 vector so numba compiles one signature.
# ---------------------------------------------------------------------------------------------

_TAU, _A, _B, _LAMBDA, _AW, _BW, _VMAX, _BIAS, _ARRIVE, _CUT, _CUTW, _SUB = range(12)
_SECTORS = 16
"""Directions round a body that wall points are pooled in (the nearest of each pushes)."""


@njit(cache=True, nogil=True)
def _forces_kernel(
    pos: FloatArray,
    vel: FloatArray,
    goals: FloatArray,
    vpref: FloatArray,
    radii: FloatArray,
    seg: FloatArray,
    opos: FloatArray,
    orad: FloatArray,
    prm: FloatArray,
    v_des: FloatArray,
    f_soc: FloatArray,
    f_obs: FloatArray,
) -> None:
    n = pos.shape[0]
    k = opos.shape[0]
    m = seg.shape[0]
    a_ped = prm[_A]
    b_ped = prm[_B]
    lam = prm[_LAMBDA]
    a_obs = prm[_AW]
    b_obs = prm[_BW]
    bias = prm[_BIAS]
    arrive = prm[_ARRIVE]
    cut = prm[_CUT]
    cut_w = prm[_CUTW]
    best = np.zeros(_SECTORS)
    best_x = np.zeros(_SECTORS)
    best_y = np.zeros(_SECTORS)
    for i in range(n):
        px = pos[i, 0]
        py = pos[i, 1]
        ri = radii[i]
        gx = goals[i, 0] - px
        gy = goals[i, 1] - py
        gd = math.sqrt(gx * gx + gy * gy)
        ex = 0.0
        ey = 0.0
        if gd > 1e-12:
            ex = gx / gd
            ey = gy / gd
        speed = vpref[i]
        if arrive > 0.0 and gd < arrive:
            speed *= gd / arrive
        v_des[i, 0] = speed * ex
        v_des[i, 1] = speed * ey

        fx = 0.0
        fy = 0.0
        for j in range(n + k):
            if j == i:
                continue
            if j < n:
                qx = pos[j, 0]
                qy = pos[j, 1]
                rj = radii[j]
            else:
                qx = opos[j - n, 0]
                qy = opos[j - n, 1]
                rj = orad[j - n]
            dx = px - qx
            dy = py - qy
            d = math.sqrt(dx * dx + dy * dy)
            gap = d - ri - rj
            if gap > cut:
                continue
            if d > 1e-12:
                nx = dx / d
                ny = dy / d
            else:
                # Coincident centres have no direction; split them by index so they separate.
                nx = 1.0 if i < j else -1.0
                ny = 0.0
            cos_phi = -(nx * ex + ny * ey)
            w = lam + (1.0 - lam) * 0.5 * (1.0 + cos_phi)
            mag = a_ped * math.exp(-gap / b_ped) * w
            fx += mag * nx
            fy += mag * ny
            if bias > 0.0 and cos_phi > 0.0:
                side = bias * mag * cos_phi
                fx += side * ey
                fy -= side * ex
        f_soc[i, 0] = fx
        f_soc[i, 1] = fy

        # Walls act by direction: of all wall points within the cutoff, the nearest in each
        # of _SECTORS sectors round the body pushes, once. A plain sum over segments counts
        # a corner once per segment meeting there and a grid map's wall once per cell edge,
        # so that the two jambs of a 1 m door out-push the goal.
        for q in range(_SECTORS):
            best[q] = 0.0
        reach = ri + cut_w
        for s in range(m):
            x0 = seg[s, 0]
            y0 = seg[s, 1]
            sx = seg[s, 2] - x0
            sy = seg[s, 3] - y0
            # Cheap bounding-box rejection first: most segments of a map are far away.
            if px + reach < min(x0, x0 + sx) or px - reach > max(x0, x0 + sx):
                continue
            if py + reach < min(y0, y0 + sy) or py - reach > max(y0, y0 + sy):
                continue
            ll = sx * sx + sy * sy
            t = 0.0
            if ll > 0.0:
                t = ((px - x0) * sx + (py - y0) * sy) / ll
                t = min(1.0, max(0.0, t))
            dx = px - (x0 + t * sx)
            dy = py - (y0 + t * sy)
            d = math.sqrt(dx * dx + dy * dy)
            if d - ri > cut_w:
                continue
            if d > 1e-12:
                nx = dx / d
                ny = dy / d
            elif ll > 0.0:
                # Centre exactly on the wall: push along the segment's left normal.
                inv = 1.0 / math.sqrt(ll)
                nx = -sy * inv
                ny = sx * inv
            else:
                nx = 1.0
                ny = 0.0
            mag = a_obs * math.exp((ri - d) / b_obs)
            q = int((math.atan2(ny, nx) + math.pi) * (_SECTORS / (2.0 * math.pi))) % _SECTORS
            if mag > best[q]:
                best[q] = mag
                best_x[q] = nx
                best_y[q] = ny
        wx = 0.0
        wy = 0.0
        for q in range(_SECTORS):
            if best[q] > 0.0:
                wx += best[q] * best_x[q]
                wy += best[q] * best_y[q]
        f_obs[i, 0] = wx
        f_obs[i, 1] = wy


@njit(cache=True, nogil=True)
def _step_kernel(
    pos: FloatArray,
    vel: FloatArray,
    goals: FloatArray,
    vpref: FloatArray,
    radii: FloatArray,
    seg: FloatArray,
    opos: FloatArray,
    ovel: FloatArray,
    orad: FloatArray,
    prm: FloatArray,
    dt: float,
    n_sub: int,
) -> tuple[FloatArray, FloatArray]:
    n = pos.shape[0]
    h = dt / n_sub
    tau = prm[_TAU]
    vmax_factor = prm[_VMAX]
    p = pos.copy()
    v = vel.copy()
    op = opos.copy()
    v_des = np.empty_like(p)
    f_soc = np.empty_like(p)
    f_obs = np.empty_like(p)
    damp = 1.0 / (1.0 + h / tau)
    for _ in range(n_sub):
        _forces_kernel(p, v, goals, vpref, radii, seg, op, orad, prm, v_des, f_soc, f_obs)
        for i in range(n):
            # Relaxation towards v_des taken implicitly: stable for any h relative to tau.
            vx = (v[i, 0] + h * (v_des[i, 0] / tau + f_soc[i, 0] + f_obs[i, 0])) * damp
            vy = (v[i, 1] + h * (v_des[i, 1] / tau + f_soc[i, 1] + f_obs[i, 1])) * damp
            sp = math.sqrt(vx * vx + vy * vy)
            cap = vmax_factor * vpref[i]
            if sp > cap:
                scale = cap / sp if sp > 0.0 else 0.0
                vx *= scale
                vy *= scale
            v[i, 0] = vx
            v[i, 1] = vy
            p[i, 0] += h * vx
            p[i, 1] += h * vy
        # The caller owns the other agents; within one step they coast at their velocity.
        for j in range(op.shape[0]):
            op[j, 0] += h * ovel[j, 0]
            op[j, 1] += h * ovel[j, 1]
    return p, v


class SocialForceModel:
    """Moves N pedestrians one step with the Social Force Model (see :class:`SocialForceParams`).

    Stateless between calls: every array comes in each step, new ones go out, inputs are never
    mutated, so one instance may serve many episodes and is trivially picklable.

    Integration: semi-implicit (symplectic) Euler. Each sub-step computes the forces at the
    current state, updates the velocity with the relaxation term treated implicitly,
    ``v' = (v + h (v_des / tau + F_social + F_walls)) / (1 + h / tau)``, caps the speed at
    ``max_speed_factor * v_pref`` and then moves with the new velocity, ``x' = x + h v'``.
    ``dt`` is split into ``ceil(dt / max_substep)`` equal sub-steps ``h``. Agents in
    ``others_*`` coast at ``others_vel`` during the sub-steps and are not returned.

    A pedestrian with preferred speed 0 is held still (its speed cap is 0).
    """

    def __init__(self, params: SocialForceParams | None = None) -> None:
        self.params = params if params is not None else SocialForceParams()
        self._prm = np.array(astuple(self.params), dtype=np.float64)

    def _prepare(
        self,
        positions: object,
        velocities: object,
        goals: object,
        preferred_speeds: object,
        radii: object,
        segments: object,
        others_pos: object | None,
        others_vel: object | None,
        others_radius: object | None,
    ) -> tuple[FloatArray, ...]:
        pos, vel, goal, vpref, rad = check_agent_arrays(
            positions, velocities, goals, preferred_speeds, radii
        )
        seg = check_segments(segments)
        opos, ovel, orad = check_others(others_pos, others_vel, others_radius)
        return pos, vel, goal, vpref, rad, seg, opos, ovel, orad

    def step(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        goals: npt.ArrayLike,
        preferred_speeds: npt.ArrayLike,
        radii: npt.ArrayLike,
        segments: npt.ArrayLike,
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
            velocities: (N, 2) in m/s.
            goals: (N, 2) in m.
            preferred_speeds: (N,) or scalar, m/s, >= 0.
            radii: (N,) or scalar, m, > 0.
            segments: (M, 4) wall segments x0, y0, x1, y1 in m; may be empty.
            dt: step in s, > 0; split into sub-steps of at most ``params.max_substep``.
            others_pos: (K, 2) agents that repel but are not moved (the robot, ORCA peds).
            others_vel: (K, 2) their velocities in m/s (default zeros).
            others_radius: (K,) or scalar, m; required with ``others_pos``.
            validate: check shapes and finiteness (False: the caller guarantees float64
                arrays of the right shapes, all given, as the env's hot loop does).
        """
        if not validate:

            def f64(a: npt.ArrayLike | None) -> FloatArray:
                return np.ascontiguousarray(a, dtype=np.float64)

            n_sub = max(1, math.ceil(float(dt) / self.params.max_substep - 1e-9))
            result: tuple[FloatArray, FloatArray] = _step_kernel(
                f64(positions),
                f64(velocities),
                f64(goals),
                f64(preferred_speeds),
                f64(radii),
                f64(segments),
                f64(others_pos),
                f64(others_vel),
                f64(others_radius),
                self._prm,
                float(dt),
                n_sub,
            )
            return result
        pos, vel, goal, vpref, rad, seg, opos, ovel, orad = self._prepare(
            positions,
            velocities,
            goals,
            preferred_speeds,
            radii,
            segments,
            others_pos,
            others_vel,
            others_radius,
        )
        h = check_dt(dt)
        if pos.shape[0] == 0:
            return np.zeros((0, 2)), np.zeros((0, 2))
        n_sub = max(1, math.ceil(h / self.params.max_substep - 1e-9))
        new_pos, new_vel = _step_kernel(
            pos, vel, goal, vpref, rad, seg, opos, ovel, orad, self._prm, h, n_sub
        )
        return new_pos, new_vel

    def move(self, batch: PedestrianBatch, dt: float) -> tuple[FloatArray, FloatArray]:
        """:class:`~lim2n.envs.pedestrian_model.PedestrianModel`: :meth:`step` on the batch's
        arrays and walls, unvalidated (the crowd built them)."""
        return self.step(
            batch.positions,
            batch.velocities,
            batch.goals,
            batch.preferred_speeds,
            batch.radii,
            batch.walls,
            dt,
            batch.others_pos,
            batch.others_vel,
            batch.others_radius,
            validate=False,
        )

    @overload
    def forces(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        goals: npt.ArrayLike,
        preferred_speeds: npt.ArrayLike,
        radii: npt.ArrayLike,
        segments: npt.ArrayLike,
        others_pos: npt.ArrayLike | None = ...,
        others_vel: npt.ArrayLike | None = ...,
        others_radius: npt.ArrayLike | None = ...,
        *,
        components: Literal[False] = ...,
    ) -> FloatArray: ...

    @overload
    def forces(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        goals: npt.ArrayLike,
        preferred_speeds: npt.ArrayLike,
        radii: npt.ArrayLike,
        segments: npt.ArrayLike,
        others_pos: npt.ArrayLike | None = ...,
        others_vel: npt.ArrayLike | None = ...,
        others_radius: npt.ArrayLike | None = ...,
        *,
        components: Literal[True],
    ) -> ForceComponents: ...

    def forces(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        goals: npt.ArrayLike,
        preferred_speeds: npt.ArrayLike,
        radii: npt.ArrayLike,
        segments: npt.ArrayLike,
        others_pos: npt.ArrayLike | None = None,
        others_vel: npt.ArrayLike | None = None,
        others_radius: npt.ArrayLike | None = None,
        *,
        components: bool = False,
    ) -> FloatArray | ForceComponents:
        """Total force per unit mass (N, 2) in m/s² at this state, or its parts.

        Same inputs as :meth:`step` without ``dt`` (forces do not depend on it). The goal part
        is the explicit ``(v_des - v) / tau``. With ``components=True`` returns a
        :class:`ForceComponents` of goal, social (pedestrians and others), obstacle and total.
        """
        pos, vel, goal, vpref, rad, seg, opos, _ovel, orad = self._prepare(
            positions,
            velocities,
            goals,
            preferred_speeds,
            radii,
            segments,
            others_pos,
            others_vel,
            others_radius,
        )
        n = pos.shape[0]
        v_des = np.zeros((n, 2))
        f_soc = np.zeros((n, 2))
        f_obs = np.zeros((n, 2))
        if n:
            _forces_kernel(
                pos, vel, goal, vpref, rad, seg, opos, orad, self._prm, v_des, f_soc, f_obs
            )
        f_goal = (v_des - vel) / self.params.tau
        total = f_goal + f_soc + f_obs
        if components:
            return ForceComponents(goal=f_goal, social=f_soc, obstacle=f_obs, total=total)
        return total
