"""Occupancy grids: a robot's Nav2 ``map_server`` map, read as nav2_map_server reads it.

A Nav2 map is a YAML file beside an image (what ``map_saver_cli`` writes after SLAM)::

    image: flat.pgm          # relative to this file
    resolution: 0.05         # m per cell
    origin: [-2.0, -1.5, 0]  # map-frame pose of the lower-left corner of the image
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.25
    mode: trinary            # or scale, raw

Each pixel's shade (the mean of its colour channels, and in ``trinary`` mode of its alpha
too, scaled to [0, 1]) gives ``occ = shade`` with ``negate`` or ``1 - shade`` without.
``trinary``: ``occ > occupied_thresh`` is occupied (100), ``occ < free_thresh`` free (0), the
rest unknown (-1). ``scale``: a pixel that is not opaque is unknown; between the thresholds
the value is scaled to 1..99. ``raw``: the pixel value 0..255 itself, unknown above 100.
Row 0 of the image is the top of the map (largest y).

To the robot, an occupied cell is a laser-visible obstacle and an unknown cell is not free
space (no start, goal or pedestrian there; the laser and the collision check treat it as an
obstacle). A scale value below 100 is free, as Nav2's static costmap layer takes it.
:meth:`OccupancyGrid.segments` outlines the blocked cells as straight runs of cell edges, so
the exact segment caster of :mod:`lim2n.envs.lidar` sees the grid as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError, check_keys, load_yaml
from lim2n.envs.types import FloatArray

NAV2_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
"""The fields of a Nav2 ``map_server`` YAML file."""
MODES = ("trinary", "scale", "raw")
OCCUPIED, FREE, UNKNOWN = 100, 0, -1


class GridError(ConfigError):
    """An occupancy map is malformed; the message names the file and the field."""


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Cells of a map in Nav2's values (0 free, 100 occupied, -1 unknown, 1..99 scaled), row 0
    at the top as in the image, ``resolution`` m square, the lower-left corner at ``origin``."""

    cells: np.ndarray
    """int8 array (rows, cols)."""
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    source: str = "<grid>"
    _segments: list[FloatArray] = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.cells.ndim != 2 or self.cells.size == 0:
            raise GridError(f"{self.source}: the grid must be a non-empty 2-D array")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise GridError(f"{self.source}: resolution must be > 0 m, got {self.resolution}")
        if not all(math.isfinite(v) for v in self.origin):
            raise GridError(f"{self.source}: origin must be finite, got {self.origin}")

    @property
    def rows(self) -> int:
        return int(self.cells.shape[0])

    @property
    def cols(self) -> int:
        return int(self.cells.shape[1])

    @property
    def width(self) -> float:
        """Extent along x in m."""
        return self.cols * self.resolution

    @property
    def height(self) -> float:
        """Extent along y in m."""
        return self.rows * self.resolution

    @property
    def occupied(self) -> np.ndarray:
        """Occupied cells (bool, rows x cols)."""
        return np.asarray(self.cells >= OCCUPIED)

    @property
    def unknown(self) -> np.ndarray:
        """Unknown cells (bool, rows x cols)."""
        return np.asarray(self.cells < 0)

    @property
    def blocked(self) -> np.ndarray:
        """What the robot treats as an obstacle: occupied or unknown (bool, rows x cols)."""
        return np.asarray((self.cells >= OCCUPIED) | (self.cells < 0))

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """The (row, col) holding map point (x, y), or None outside the grid."""
        col = math.floor((x - self.origin[0]) / self.resolution)
        row = self.rows - 1 - math.floor((y - self.origin[1]) / self.resolution)
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return row, col
        return None

    def segments(self) -> FloatArray:
        """The edges between blocked and open cells inside the grid, merged into maximal
        straight runs, as segments (m, 4) in map metres (the grid's outer border is left to
        the map's enclosing rectangle)."""
        if not self._segments:
            self._segments.append(_boundary_runs(self.blocked, self.resolution, self.origin))
        return self._segments[0]

    @classmethod
    def from_ros(
        cls,
        data: Any,
        width: int,
        height: int,
        resolution: float,
        origin: tuple[float, float],
        source: str = "/map",
    ) -> OccupancyGrid:
        """A grid from a ``nav_msgs/OccupancyGrid``'s ``data`` (row-major, row 0 at the
        bottom), ``info.width``/``info.height`` cells and ``info.origin``'s position."""
        arr = np.asarray(data, dtype=np.int16).reshape(-1)
        if arr.size != width * height:
            raise GridError(
                f"{source}: {arr.size} cells for a {width} x {height} grid; the message is cut"
            )
        cells = np.where((arr < -1) | (arr > OCCUPIED), UNKNOWN, arr).astype(np.int8)
        return cls(cells.reshape(height, width)[::-1].copy(), float(resolution), origin, source)

    @classmethod
    def load(cls, path: str | Path) -> OccupancyGrid:
        """Read a Nav2 ``map_server`` YAML file and its image."""
        p = Path(path)
        data = load_yaml(p)
        return cls.from_nav2(data, p.parent, str(p))

    @classmethod
    def from_nav2(cls, data: Any, folder: Path, source: str) -> OccupancyGrid:
        """A grid from the fields of a Nav2 map YAML (``folder`` holds a relative image)."""
        if not isinstance(data, dict):
            raise GridError(f"{source}: a Nav2 map file is a mapping with 'image' and more")
        check_keys(data, NAV2_KEYS, source, GridError, "field")
        for key in ("image", "resolution", "origin"):
            if key not in data:
                raise GridError(f"{source}: missing '{key}' (a Nav2 map_server YAML needs it)")
        resolution = _number(data["resolution"], f"{source}: resolution")
        origin = data["origin"]
        if not isinstance(origin, list | tuple) or len(origin) not in (2, 3):
            raise GridError(f"{source}: origin: expected [x, y, yaw], got {origin!r}")
        ox, oy, *rest = (_number(v, f"{source}: origin") for v in origin)
        if rest and abs(rest[0]) > 1e-9:
            # Nav2's costmaps ignore a map's yaw; taking it silently would misplace everything.
            raise GridError(
                f"{source}: origin yaw {rest[0]:g} rad: rotated maps are not supported; "
                "save the map with yaw 0"
            )
        mode = data.get("mode", "trinary")
        if mode not in MODES:
            raise GridError(f"{source}: mode: expected one of {', '.join(MODES)}, got {mode!r}")
        negate = data.get("negate", 0)
        if negate not in (0, 1, True, False):
            raise GridError(f"{source}: negate: expected 0 or 1, got {negate!r}")
        occ_th = _number(data.get("occupied_thresh", 0.65), f"{source}: occupied_thresh")
        free_th = _number(data.get("free_thresh", 0.25), f"{source}: free_thresh")
        if not 0.0 <= free_th < occ_th <= 1.0:
            raise GridError(
                f"{source}: need 0 <= free_thresh < occupied_thresh <= 1, got {free_th} "
                f"and {occ_th}"
            )
        image = data["image"]
        if not isinstance(image, str) or not image:
            raise GridError(f"{source}: image: expected a file name, got {image!r}")
        img_path = Path(image) if Path(image).is_absolute() else folder / image
        shade, alpha = _read_image(img_path, source)
        cells = nav2_cells(shade, alpha, mode, bool(negate), occ_th, free_th)
        return cls(cells, resolution, (ox, oy), source)


def nav2_cells(
    shade: FloatArray,
    alpha: FloatArray | None,
    mode: str,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> np.ndarray:
    """Nav2's cell values (int8, image order) from pixel shades in [0, 1] (the mean of the
    colour channels) and the alpha channel in [0, 1] (None: opaque)."""
    if mode == "trinary" and alpha is not None:
        # nav2_map_server averages the alpha in with the three colour channels here.
        shade = (3.0 * shade + alpha) / 4.0
    occ = shade if negate else 1.0 - shade
    cells = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        value = np.round(shade * 255.0)
        ok = (value >= FREE) & (value <= OCCUPIED)
        cells[ok] = value[ok].astype(np.int8)
        return cells
    cells[occ > occupied_thresh] = OCCUPIED
    cells[occ < free_thresh] = FREE
    if mode == "scale":
        between = (occ >= free_thresh) & (occ <= occupied_thresh)
        scaled = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        cells[between] = scaled[between].astype(np.int8)
        if alpha is not None:
            cells[alpha < 1.0] = UNKNOWN
    return cells


def _read_image(path: Path, source: str) -> tuple[FloatArray, FloatArray | None]:
    """Pixel shades (mean of the colour channels) and alpha, each in [0, 1]."""
    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise GridError(f"{source}: image {str(path)!r}: no such file")
    try:
        with Image.open(path) as img:
            img.load()
            mode = img.mode
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                arr = np.asarray(img, dtype=np.float64)
                top = 65535.0 if arr.max(initial=0) > 255 or mode.startswith("I;16") else 255.0
                return np.clip(arr / top, 0.0, 1.0), None
            if mode == "F":
                return np.clip(np.asarray(img, dtype=np.float64), 0.0, 1.0), None
            has_alpha = mode in ("LA", "RGBA", "PA") or "transparency" in img.info
            rgba = np.asarray(img.convert("RGBA"), dtype=np.float64) / 255.0
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise GridError(f"{source}: image {str(path)!r} cannot be read: {exc}") from exc
    shade = rgba[..., :3].mean(axis=-1)
    return shade, (rgba[..., 3] if has_alpha else None)


def _boundary_runs(blocked: np.ndarray, res: float, origin: tuple[float, float]) -> FloatArray:
    """Edges inside the grid between a blocked and an open cell, merged along rows and
    columns into maximal runs (m, 4)."""
    rows = blocked.shape[0]
    ox, oy = origin
    out: list[FloatArray] = []
    # Horizontal edges: between image rows r - 1 and r, at y = oy + (rows - r) * res.
    flips = blocked[1:, :] != blocked[:-1, :]
    for r, starts, ends in _runs(flips):
        y = np.full(len(starts), oy + (rows - (r + 1)) * res)
        out.append(np.stack([ox + starts * res, y, ox + ends * res, y], axis=1))
    # Vertical edges: between columns c - 1 and c, at x = ox + c * res; image rows run down.
    flips = (blocked[:, 1:] != blocked[:, :-1]).T
    for c, starts, ends in _runs(flips):
        x = np.full(len(starts), ox + (c + 1) * res)
        out.append(np.stack([x, oy + (rows - starts) * res, x, oy + (rows - ends) * res], axis=1))
    if not out:
        return np.zeros((0, 4))
    return np.ascontiguousarray(np.concatenate(out, axis=0))


def _runs(mask: np.ndarray) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """For each row of a bool array with a True run: (row, run starts, run ends), ends
    exclusive, as float arrays."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    change = np.diff(padded, axis=1)
    out = []
    for r in np.flatnonzero(mask.any(axis=1)):
        starts = np.flatnonzero(change[r] == 1).astype(np.float64)
        ends = np.flatnonzero(change[r] == -1).astype(np.float64)
        out.append((int(r), starts, ends))
    return out


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise GridError(f"{where}: expected a finite number, got {v!r}")
    return float(v)


def is_nav2_map(data: Any) -> bool:
    """Whether parsed YAML is a Nav2 map file (it has an ``image``), not a lim2n map."""
    return isinstance(data, dict) and "image" in data


__all__ = [
    "FREE",
    "MODES",
    "NAV2_KEYS",
    "OCCUPIED",
    "UNKNOWN",
    "GridError",
    "OccupancyGrid",
    "is_nav2_map",
    "nav2_cells",
]
