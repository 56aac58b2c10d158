"""Simulated 2D laser scanner: exact ray casting against segments and circles, compiled.

Beam convention (the one ROS ``sensor_msgs/LaserScan`` uses with ``angle_min = -pi``):
beam ``i`` points at ``theta + angle_min + i * angle_increment`` in the map frame,
counter-clockwise, so for a 360° scanner with 360 beams beam 180 looks straight ahead
and beam 0 straight behind. A beam that hits nothing returns ``range_max``; a hit closer
than ``range_min`` is reported as ``range_min`` (a real RPLIDAR reports it as invalid; to a
policy, "too close to measure" means "very close").

On an occupancy map the grid's blocked cells are not cast as thousands of outline segments:
:class:`GridMarch` walks each beam through the cells (Amanatides-Woo, with jumps across
open space) to the first edge between a blocked and an open cell, the same distance the
segment caster finds against the outline, and :meth:`Lidar.scan` keeps the nearer of the
march and the cast of everything else (random clutter, people).

Example:
    >>> import numpy as np
    >>> from lim2n.envs.lidar import Lidar, LidarConfig
    >>> room = np.array([[0, 0, 4, 0], [4, 0, 4, 4], [4, 4, 0, 4], [0, 4, 0, 0]], float)
    >>> lidar = Lidar(LidarConfig(num_beams=4))
    >>> lidar.scan((1.0, 2.0, 0.0), room).round(3).tolist()  # behind, right, ahead, left
    [1.0, 2.0, 3.0, 2.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numba import njit

from lim2n.config import ConfigError, num, validate
from lim2n.envs.types import Array, FloatArray

if TYPE_CHECKING:
    from lim2n.envs.occupancy import OccupancyGrid

MAX_BEAMS = 8192
"""The most beams a scan may have: more than any 2D scanner gives (a SICK at 0.1° has 3600),
and a bound on the memory and time of every cast and observation."""
MAX_RANGE = 100.0
"""The longest range in m a scanner may have (long-range 2D scanners reach about 80 m)."""

EMPTY_SEGMENTS: FloatArray = np.zeros((0, 4), dtype=np.float64)
EMPTY_CIRCLES: FloatArray = np.zeros((0, 3), dtype=np.float64)


@dataclass(frozen=True)
class LidarConfig:
    """A 2D laser scanner. Defaults are those of an RPLIDAR A1 (the paper's robot), noise-free.

    ``preset`` names a set of values (``PRESETS``) that a config dict or YAML starts from;
    keys given beside it override them, e.g. ``lidar: {preset: rplidar_a1, dropout: 0.0}``.
    In Python use :meth:`from_preset`.
    """

    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {
        # Slamtec RPLIDAR A1 datasheet: 0.15-12 m, 360° scan; accuracy about 1% of the range
        # (plus a few mm of jitter up close); dark or glancing surfaces drop some returns.
        "rplidar_a1": {
            "num_beams": 360,
            "fov": 2 * math.pi,
            "range_min": 0.15,
            "range_max": 12.0,
            "noise_std": 0.003,
            "noise_rel": 0.01,
            "dropout": 0.02,
        },
    }

    preset: str = ""
    """Name of the preset this config started from (empty: none); see ``PRESETS``."""
    num_beams: int = num(360, ge=1, le=MAX_BEAMS, unit="beams")
    """Beams per scan."""
    fov: float = num(2 * math.pi, ge=0.01, le=2 * math.pi + 1e-9, unit="rad")
    """Field of view in rad, centred on the robot's heading; 2*pi is a full turn."""
    range_min: float = num(0.15, ge=0, le=MAX_RANGE, unit="m")
    """Shortest measurable range in m."""
    range_max: float = num(12.0, ge=0.1, le=MAX_RANGE, unit="m")
    """Longest range in m; beams that hit nothing return it."""
    noise_std: float = num(0.0, ge=0, le=1.0, unit="m")
    """Standard deviation of additive Gaussian range noise on hits, in m."""
    noise_rel: float = num(0.0, ge=0, le=1.0)
    """More noise std as a fraction of the range (0.01: 1 cm at 1 m); adds to noise_std."""
    dropout: float = num(0.0, ge=0, lt=1.0)
    """Probability that a beam returns no echo (reported as range_max)."""

    def __post_init__(self) -> None:
        validate(self, "lidar", recursive=False)
        if not self.range_min < self.range_max:
            raise ConfigError(
                f"lidar.range_min and lidar.range_max: need 0 <= range_min < range_max, got "
                f"{self.range_min} and {self.range_max} m"
            )
        if self.preset and self.preset not in self.PRESETS:
            raise ConfigError(
                f"lidar.preset: unknown lidar preset {self.preset!r}; choose one of "
                f"{sorted(self.PRESETS)}"
            )

    @classmethod
    def from_preset(cls, name: str, **overrides: Any) -> LidarConfig:
        """The config of preset ``name``, with ``overrides`` (field name -> value) applied."""
        if name not in cls.PRESETS:
            raise ConfigError(
                f"lidar.preset: unknown lidar preset {name!r}; choose one of {sorted(cls.PRESETS)}"
            )
        return cls(**{**cls.PRESETS[name], **overrides, "preset": name})

    @property
    def angle_increment(self) -> float:
        """Angle between neighbouring beams in rad."""
        full = self.fov >= 2 * math.pi - 1e-9
        # A full turn has no duplicate beam at +pi; a partial fan includes both edges.
        return self.fov / (self.num_beams if full or self.num_beams == 1 else self.num_beams - 1)

    @property
    def angle_min(self) -> float:
        """Angle of beam 0 relative to the heading, in rad."""
        return -self.fov / 2 if self.num_beams > 1 else 0.0

    def beam_angles(self) -> FloatArray:
        """Beam angles relative to the heading, in rad, shape (num_beams,)."""
        return self.angle_min + self.angle_increment * np.arange(self.num_beams, dtype=np.float64)


@njit(cache=True, nogil=True)
def _wrap_2pi(a: float) -> float:
    tau = 2.0 * math.pi
    return a - tau * math.floor(a / tau)


@njit(cache=True, nogil=True)
def _cast_fan(
    ox: float,
    oy: float,
    theta: float,
    angle_min: float,
    inc: float,
    full: bool,
    rel_cos: FloatArray,
    rel_sin: FloatArray,
    segments: FloatArray,
    circles: FloatArray,
    range_max: float,
    out: FloatArray,
) -> None:
    # Each obstacle is tested only against the beams inside the angle it subtends from the
    # scanner, so the cost grows with obstacles plus hits, not with obstacles times beams.
    n = out.shape[0]
    ct = math.cos(theta)
    st = math.sin(theta)
    base = theta + angle_min
    # A partial fan's beams may sit just below 2*pi after wrapping; test that copy too.
    n_wrap = 1 if full else 2
    for i in range(n):
        out[i] = range_max
    for j in range(segments.shape[0]):
        ax = segments[j, 0] - ox
        ay = segments[j, 1] - oy
        bx = segments[j, 2] - ox
        by = segments[j, 3] - oy
        ex = bx - ax
        ey = by - ay
        cross = ax * by - ay * bx
        if cross == 0.0:
            continue  # the scanner is on the segment's line: it is seen edge-on
        pa = math.atan2(ay, ax)
        span = math.atan2(by, bx) - pa
        if span > math.pi:
            span -= 2.0 * math.pi
        elif span < -math.pi:
            span += 2.0 * math.pi
        if span < 0.0:
            pa += span
            span = -span
        rel = _wrap_2pi(pa - base)
        for w in range(n_wrap):
            # One beam of margin either side; the exact test below decides.
            k0 = int(math.ceil((rel - w * 2.0 * math.pi) / inc)) - 1
            k1 = int(math.floor((rel - w * 2.0 * math.pi + span) / inc)) + 1
            if not full:
                # A partial fan has beams 0..n-1 only; a narrow fan's span would otherwise
                # be walked beam by beam far past its ends.
                k0, k1 = max(k0, 0), min(k1, n - 1)
            for k in range(k0, k1 + 1):
                i = k % n if full else k
                if i < 0 or i >= n:
                    continue
                dx = ct * rel_cos[i] - st * rel_sin[i]
                dy = st * rel_cos[i] + ct * rel_sin[i]
                denom = dx * ey - dy * ex
                if denom == 0.0:
                    continue
                t = cross / denom
                if t < 0.0 or t >= out[i]:
                    continue
                u = (ax * dy - ay * dx) / denom
                if 0.0 <= u <= 1.0:
                    out[i] = t
    for k in range(circles.shape[0]):
        cx = circles[k, 0] - ox
        cy = circles[k, 1] - oy
        r = circles[k, 2]
        d2 = cx * cx + cy * cy
        c = d2 - r * r
        if c <= 0.0:
            for i in range(n):
                out[i] = 0.0  # the scanner is inside this circle
            return
        half = math.asin(r / math.sqrt(d2))
        rel = _wrap_2pi(math.atan2(cy, cx) - half - base)
        for w in range(n_wrap):
            k0 = int(math.ceil((rel - w * 2.0 * math.pi) / inc)) - 1
            k1 = int(math.floor((rel - w * 2.0 * math.pi + 2.0 * half) / inc)) + 1
            if not full:
                k0, k1 = max(k0, 0), min(k1, n - 1)
            for kk in range(k0, k1 + 1):
                i = kk % n if full else kk
                if i < 0 or i >= n:
                    continue
                dx = ct * rel_cos[i] - st * rel_sin[i]
                dy = st * rel_cos[i] + ct * rel_sin[i]
                proj = cx * dx + cy * dy
                disc = proj * proj - c
                if proj <= 0.0 or disc < 0.0:
                    continue
                t = proj - math.sqrt(disc)
                if t < out[i]:
                    out[i] = t


@njit(cache=True, nogil=True)
def _on_line(v: float, o: float, res: float) -> tuple[int, bool]:
    """The cell index ``k`` with ``o + k * res <= v < o + (k + 1) * res`` (unclamped), and
    whether ``v`` is exactly on line ``k``; lines are computed as the outline's runs are."""
    k = int(math.floor((v - o) / res))
    if v < o + k * res:
        k -= 1
    elif v >= o + (k + 1) * res:
        k += 1
    return k, v == o + k * res


_TOUCH = 1e-9
"""Relative tolerance within which a beam counts as running along a grid line or through
a cell corner (see :func:`_march_fan`)."""


@njit(cache=True, nogil=True)
def _quadrant_squares(blocked: np.ndarray) -> np.ndarray:
    """For each quadrant of beam directions ``q = (dx > 0) + 2 (dy > 0)`` and each cell, the
    side in cells (capped at 65535) of the largest square of cells of that cell's state
    with the cell at its corner, opening the quadrant's way (row 0 of ``blocked`` at the
    bottom). A square that would run off the grid stops at its edge."""
    rows, cols = blocked.shape
    out = np.ones((4, rows, cols), dtype=np.uint16)
    for q in range(4):
        sx = 1 if q & 1 else -1
        sy = 1 if q & 2 else -1
        for jj in range(rows):
            j = rows - 1 - jj if sy > 0 else jj
            nj = j + sy
            if nj < 0 or nj >= rows:
                continue
            for cc in range(cols):
                c = cols - 1 - cc if sx > 0 else cc
                nc = c + sx
                if nc < 0 or nc >= cols:
                    continue
                v = blocked[j, c]
                if blocked[nj, c] == v and blocked[j, nc] == v and blocked[nj, nc] == v:
                    side = 1 + min(out[q, nj, c], out[q, j, nc], out[q, nj, nc])
                    out[q, j, c] = min(side, 65535)
    return out


@njit(cache=True, nogil=True)
def _cast_beam(
    ox: float, oy: float, dx: float, dy: float, segments: FloatArray, t_max: float
) -> float:
    """One beam against every segment, with :func:`_cast_fan`'s arithmetic."""
    best = t_max
    for j in range(segments.shape[0]):
        ax = segments[j, 0] - ox
        ay = segments[j, 1] - oy
        bx = segments[j, 2] - ox
        by = segments[j, 3] - oy
        ex = bx - ax
        ey = by - ay
        cross = ax * by - ay * bx
        if cross == 0.0:
            continue
        denom = dx * ey - dy * ex
        if denom == 0.0:
            continue
        t = cross / denom
        if t < 0.0 or t >= best:
            continue
        u = (ax * dy - ay * dx) / denom
        if 0.0 <= u <= 1.0:
            best = t
    return best


@njit(cache=True, nogil=True)
def _march_fan(
    px: float,
    py: float,
    theta: float,
    rel_cos: FloatArray,
    rel_sin: FloatArray,
    blocked: np.ndarray,
    squares: np.ndarray,
    outline: FloatArray,
    ox: float,
    oy: float,
    res: float,
    out: FloatArray,
) -> None:
    """Lower each beam's range in ``out`` to the first edge between a blocked and an open
    cell along it (what the segment caster finds against the grid's outline).

    ``blocked`` (rows, cols) has row 0 at the bottom; ``squares`` (see
    :func:`_quadrant_squares`) lets open space (or a wall's inside) be crossed in jumps. Crossings
    are computed from the lines' own coordinates each time (no running sums), so distances
    agree with the segment caster's to rounding. A beam that runs along a grid line from a
    scanner on it, or passes within rounding of a cell corner where the outline turns, only
    touches the outline: whether it hits is rounding's to decide, so that beam is cast
    against the runs themselves with the caster's arithmetic. So is every beam of a scanner
    outside the grid. (One function, no inner calls taking arrays: numba would count their
    references once per beam.)
    """
    rows, cols = blocked.shape
    inv_res = 1.0 / res
    ct = math.cos(theta)
    st = math.sin(theta)
    # The scanner's cell, and whether it sits exactly on a grid line.
    c0, on_v = _on_line(px, ox, res)
    j0, on_h = _on_line(py, oy, res)
    outside = c0 < 0 or c0 >= cols or j0 < 0 or j0 >= rows
    for i in range(out.shape[0]):
        # The same beam directions as _cast_fan's.
        dx = ct * rel_cos[i] - st * rel_sin[i]
        dy = st * rel_cos[i] + ct * rel_sin[i]
        t_max = out[i]
        c, j = c0, j0
        # On a line, the beam starts in the cell it enters (runs through the scanner are
        # seen edge-on by the segment caster too).
        if on_v and dx < 0.0:
            c -= 1
        if on_h and dy < 0.0:
            j -= 1
        if (
            outside
            or c < 0
            or j < 0
            or (on_v and abs(dx) * t_max <= _TOUCH)
            or (on_h and abs(dy) * t_max <= _TOUCH)
        ):
            out[i] = _cast_beam(px, py, dx, dy, outline, t_max)
            continue
        s = blocked[j, c]
        q = (1 if dx > 0.0 else 0) + (2 if dy > 0.0 else 0)
        # A beam crosses a square's side of cells in no less than side * res / m.
        per_cell = res / max(abs(dx), abs(dy))
        ix = 1.0 / dx if dx != 0.0 else math.inf
        iy = 1.0 / dy if dy != 0.0 else math.inf
        sx = 1 if dx > 0.0 else -1
        sy = 1 if dy > 0.0 else -1
        kx = c + 1 if dx > 0.0 else c
        ky = j + 1 if dy > 0.0 else j
        tx = (ox + kx * res - px) * ix if dx != 0.0 else math.inf
        ty = (oy + ky * res - py) * iy if dy != 0.0 else math.inf
        t = 0.0
        hit = math.inf
        while True:
            r = squares[q, j, c] - 1
            if r >= 1:
                # The beam's point is in the corner cell of a square of cells of one state
                # that opens the way the beam goes: it stays inside for r more cells in x and
                # in y at least (a hair less, for rounding), crossing no outline.
                t += (r - 1e-6) * per_cell
                if t >= t_max:
                    break
                c = int(math.floor((px + t * dx - ox) * inv_res))
                j = int(math.floor((py + t * dy - oy) * inv_res))
                kx = c + 1 if dx > 0.0 else c
                ky = j + 1 if dy > 0.0 else j
                tx = (ox + kx * res - px) * ix if dx != 0.0 else math.inf
                ty = (oy + ky * res - py) * iy if dy != 0.0 else math.inf
                # Rounding may place the point a cell back (a beam a hair off a grid line):
                # move on to the cell whose next lines lie ahead, so that t never goes back.
                while tx < t:
                    c += sx
                    kx += sx
                    tx = (ox + kx * res - px) * ix
                while ty < t:
                    j += sy
                    ky += sy
                    ty = (oy + ky * res - py) * iy
                if c < 0 or c >= cols or j < 0 or j >= rows:
                    break  # left the grid: a convex box is not entered again
                continue
            if abs(tx - ty) <= _TOUCH * max(tx, ty) and max(tx, ty) < math.inf:
                # Through a cell corner.
                if min(tx, ty) >= t_max:
                    break
                nc, nj = c + sx, j + sy
                in_b = 0 <= nc < cols
                in_c = 0 <= nj < rows
                if (
                    (in_b and blocked[j, nc] != s)
                    or (in_c and blocked[nj, c] != s)
                    or (in_b and in_c and blocked[nj, nc] != s)
                ):
                    hit = _cast_beam(px, py, dx, dy, outline, t_max)
                    break
                if not (in_b and in_c):
                    break
                c, j = nc, nj
                kx += sx
                ky += sy
                tx = (ox + kx * res - px) * ix
                ty = (oy + ky * res - py) * iy
            elif tx < ty:
                if tx >= t_max:
                    break
                c += sx
                if c < 0 or c >= cols:
                    break
                if blocked[j, c] != s:
                    hit = tx
                    break
                t = tx
                kx += sx
                tx = (ox + kx * res - px) * ix
            else:
                if ty >= t_max:
                    break
                j += sy
                if j < 0 or j >= rows:
                    break
                if blocked[j, c] != s:
                    hit = ty
                    break
                t = ty
                ky += sy
                ty = (oy + ky * res - py) * iy
        if hit < out[i]:
            out[i] = hit


@dataclass(frozen=True, eq=False)
class GridMarch:
    """An occupancy grid's blocked cells (occupied or unknown) as the lidar marches them.

    Each beam walks the cells from the scanner (Amanatides-Woo) to the first edge between a
    blocked and an open cell and returns the exact distance to it: the number the segment
    caster gives against :meth:`~lim2n.envs.occupancy.OccupancyGrid.segments`, at a cost
    that follows the cells crossed near walls, not the length of the outline (open space is
    crossed in jumps). Build it once per map with :meth:`of`.
    """

    blocked: np.ndarray
    """uint8 (rows, cols), 1 where blocked, row 0 at the BOTTOM (y up)."""
    squares: np.ndarray
    """uint16 (4, rows, cols): see :func:`_quadrant_squares`."""
    outline: FloatArray
    """The grid's outline runs (m, 4), for the few beams that only touch it (see
    :func:`_march_fan`)."""
    resolution: float
    origin: tuple[float, float]

    @classmethod
    def of(cls, grid: OccupancyGrid) -> GridMarch:
        """The march of ``grid`` (its ``blocked`` mask, flipped so that row 0 is at the bottom)."""
        blocked = np.ascontiguousarray(grid.blocked[::-1], dtype=np.uint8)
        squares = _quadrant_squares(blocked)
        return cls(blocked, squares, grid.segments(), float(grid.resolution), grid.origin)

    def cast(
        self,
        origin: tuple[float, float, float],
        num_beams: int = 360,
        angle_min: float = -math.pi,
        angle_increment: float = 2 * math.pi / 360,
        range_max: float = 12.0,
    ) -> FloatArray:
        """Noise-free ranges of a fan (as :func:`cast_rays`) against the grid alone."""
        rel = angle_min + angle_increment * np.arange(num_beams, dtype=np.float64)
        out = np.full(num_beams, float(range_max))
        self.march(origin, np.cos(rel), np.sin(rel), out)
        return out

    def march(
        self,
        pose: tuple[float, float, float],
        rel_cos: FloatArray,
        rel_sin: FloatArray,
        out: FloatArray,
    ) -> None:
        """Lower ``out`` (num_beams,) to the grid's ranges where they are closer."""
        _march_fan(
            float(pose[0]),
            float(pose[1]),
            float(pose[2]),
            rel_cos,
            rel_sin,
            self.blocked,
            self.squares,
            self.outline,
            float(self.origin[0]),
            float(self.origin[1]),
            self.resolution,
            out,
        )


def _fan_is_full(num_beams: int, angle_increment: float) -> bool:
    return bool(num_beams * angle_increment >= 2 * math.pi - 1e-9)


def cast_rays(
    origin: tuple[float, float, float],
    segments: FloatArray = EMPTY_SEGMENTS,
    circles: FloatArray = EMPTY_CIRCLES,
    num_beams: int = 360,
    angle_min: float = -math.pi,
    angle_increment: float = 2 * math.pi / 360,
    range_max: float = 12.0,
    out: FloatArray | None = None,
) -> FloatArray:
    """Exact distances along a fan of rays from ``origin`` to the nearest segment or circle.

    Beam ``i`` points at ``theta + angle_min + i * angle_increment``.

    Args:
        origin: ``(x, y, theta)`` of the scanner in the map frame (m, m, rad).
        segments: float64 array (m, 4) of ``x0, y0, x1, y1`` in m.
        circles: float64 array (k, 3) of ``cx, cy, radius`` in m.
        num_beams, angle_min, angle_increment: the fan (rad).
        range_max: value returned by beams that hit nothing, in m.
        out: optional float64 array (num_beams,) to write into.

    Returns:
        float64 array (num_beams,) of ranges in m, with no noise and no ``range_min``
        clipping; all zeros when the origin lies inside a circle.
    """
    if out is None:
        out = np.empty(num_beams, dtype=np.float64)
    rel = angle_min + angle_increment * np.arange(num_beams, dtype=np.float64)
    _cast_fan(
        float(origin[0]),
        float(origin[1]),
        float(origin[2]),
        float(angle_min),
        float(angle_increment),
        _fan_is_full(num_beams, angle_increment),
        np.cos(rel),
        np.sin(rel),
        np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4),
        np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3),
        float(range_max),
        out,
    )
    return out


def cast_rays_reference(
    origin: tuple[float, float, float],
    segments: FloatArray = EMPTY_SEGMENTS,
    circles: FloatArray = EMPTY_CIRCLES,
    num_beams: int = 360,
    angle_min: float = -math.pi,
    angle_increment: float = 2 * math.pi / 360,
    range_max: float = 12.0,
) -> FloatArray:
    """The same as :func:`cast_rays`, as plain vectorised numpy (beams x obstacles at once).

    Slower; kept as an independent reference for tests and as the benchmark's peer.
    """
    ox, oy, theta = (float(v) for v in origin)
    a = theta + angle_min + angle_increment * np.arange(num_beams, dtype=np.float64)
    d = np.stack([np.cos(a), np.sin(a)], axis=1)[:, None, :]  # (n, 1, 2)
    best = np.full(a.shape[0], float(range_max))
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if seg.shape[0]:
        p0 = seg[None, :, 0:2]
        e = seg[None, :, 2:4] - p0
        w = p0 - np.array([ox, oy])
        denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / denom
            u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
        ok = (denom != 0) & (t >= 0) & (u >= 0) & (u <= 1)
        best = np.minimum(best, np.where(ok, t, np.inf).min(axis=1))
    circ = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    if circ.shape[0]:
        f = np.array([ox, oy])[None, None, :] - circ[None, :, 0:2]
        c = (f**2).sum(-1) - circ[None, :, 2] ** 2
        b = (f * d).sum(-1)
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
        ok = (b < 0) & (disc >= 0)
        t = np.where(c <= 0, 0.0, np.where(ok, t, np.inf))
        best = np.minimum(best, t.min(axis=1))
        if np.any(c <= 0):
            best[:] = 0.0
    return best


class Lidar:
    """A 2D laser scanner that casts its beams against a world of segments and circles.

    The hot loop is compiled with numba; noise and dropout are drawn from the generator
    passed to :meth:`scan`, so a seeded environment gives the same scans bit for bit.
    """

    def __init__(self, config: LidarConfig | None = None) -> None:
        self.config = config or LidarConfig()
        self.angles: FloatArray = self.config.beam_angles()
        self._cos = np.cos(self.angles)
        self._sin = np.sin(self.angles)
        self._full = _fan_is_full(self.config.num_beams, self.config.angle_increment)

    @property
    def num_beams(self) -> int:
        """Beams per scan."""
        return self.config.num_beams

    def scan(
        self,
        pose: tuple[float, float, float] | Array,
        segments: FloatArray = EMPTY_SEGMENTS,
        circles: FloatArray = EMPTY_CIRCLES,
        rng: np.random.Generator | None = None,
        grid: GridMarch | None = None,
    ) -> FloatArray:
        """One scan from ``pose = (x, y, theta)``: ranges in m in ``[range_min, range_max]``.

        ``grid`` (an occupancy map's blocked cells) is marched beside the cast against
        ``segments`` and ``circles``; each beam keeps the nearest hit. Noise and dropout apply
        only when ``rng`` is given (the env passes its own).
        """
        cfg = self.config
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            raise ValueError(f"lidar pose must be finite, got {(x, y, theta)}")
        ranges = np.empty(cfg.num_beams, dtype=np.float64)
        if segments.dtype != np.float64 or not segments.flags.c_contiguous:
            segments = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
        if circles.dtype != np.float64 or not circles.flags.c_contiguous:
            circles = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
        _cast_fan(
            x,
            y,
            theta,
            cfg.angle_min,
            cfg.angle_increment,
            self._full,
            self._cos,
            self._sin,
            segments,
            circles,
            cfg.range_max,
            ranges,
        )
        if grid is not None:
            grid.march((x, y, theta), self._cos, self._sin, ranges)
        if rng is not None:
            if cfg.noise_std > 0 or cfg.noise_rel > 0:
                hit = ranges < cfg.range_max
                std = cfg.noise_std + cfg.noise_rel * ranges
                ranges += np.where(hit, rng.normal(0.0, 1.0, ranges.shape[0]) * std, 0.0)
            if cfg.dropout > 0:
                ranges[rng.random(ranges.shape[0]) < cfg.dropout] = cfg.range_max
        np.clip(ranges, cfg.range_min, cfg.range_max, out=ranges)
        return ranges
