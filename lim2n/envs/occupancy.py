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

The YAML file is read through :func:`lim2n.config.load_yaml`; the image is refused, naming the
file, when it is over :data:`MAX_IMAGE_BYTES`, has more than :data:`MAX_GRID_CELLS` pixels or
is not an image Pillow can decode, and the grid when it is more than :data:`MAX_MAP_SIDE` m a
side or its origin lies more than :data:`MAX_COORDINATE` m out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from lim2n.config import ConfigError, brief, check_keys, load_yaml
from lim2n.envs.types import FloatArray

NAV2_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
"""The fields of a Nav2 ``map_server`` YAML file."""
MODES = ("trinary", "scale", "raw")
OCCUPIED, FREE, UNKNOWN = 100, 0, -1

MAX_MAP_SIDE = 200.0
"""The longest side in m a map may have (a grid's extent, a map file's ``size`` or bounds)."""
MAX_COORDINATE = 100_000.0
"""How far in m from the map frame's origin any coordinate of a map, a pose or a constraint
may lie: a map that far out is a mistake, and float precision suffers beyond it."""
MAX_GRID_CELLS = 4000 * 4000
"""The most cells (image pixels) an occupancy grid may have: a 200 m square at 5 cm."""
MAX_IMAGE_BYTES = 64 * 1024 * 1024
"""The largest map image file read."""
MIN_RESOLUTION = 0.001
"""The finest grid resolution in m per cell."""


def path_words(path: str | Path) -> str:
    """A file's name for a message, quoted: whole, unless it is too long to be a real one."""
    text = str(path)
    return repr(text if len(text) <= 500 else f"{text[:250]}...{text[-100:]}")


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
        if self.cells.size > MAX_GRID_CELLS:
            raise GridError(
                f"{self.source}: {self.cols} x {self.rows} cells is more than the "
                f"{MAX_GRID_CELLS:,} cells a grid may have"
            )
        if not (math.isfinite(self.resolution) and self.resolution >= MIN_RESOLUTION):
            raise GridError(
                f"{self.source}: resolution must be >= {MIN_RESOLUTION:g} m, got {self.resolution}"
            )
        if not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in self.origin):
            raise GridError(
                f"{self.source}: origin must be finite and within {MAX_COORDINATE:g} m of 0, "
                f"got {self.origin}"
            )
        if self.width > MAX_MAP_SIDE or self.height > MAX_MAP_SIDE:
            raise GridError(
                f"{self.source}: the grid is {self.width:g} x {self.height:g} m "
                f"({self.cols} x {self.rows} cells of {self.resolution:g} m); a map may be at "
                f"most {MAX_MAP_SIDE:g} m a side"
            )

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
        if width * height > MAX_GRID_CELLS:
            raise GridError(
                f"{source}: {width} x {height} cells is more than the {MAX_GRID_CELLS:,} "
                "cells a grid may have"
            )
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
        return cls.from_nav2(read_yaml(p), p.parent, str(p))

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
            raise GridError(f"{source}: origin: expected [x, y, yaw], got {brief(origin)}")
        ox, oy, *rest = (_number(v, f"{source}: origin") for v in origin)
        if rest and abs(rest[0]) > 1e-9:
            # Nav2's costmaps ignore a map's yaw; taking it silently would misplace everything.
            raise GridError(
                f"{source}: origin yaw {rest[0]:g} rad: rotated maps are not supported; "
                "save the map with yaw 0"
            )
        mode = data.get("mode", "trinary")
        if not isinstance(mode, str) or mode not in MODES:
            raise GridError(
                f"{source}: mode: expected one of {', '.join(MODES)}, got {brief(mode)}"
            )
        negate = data.get("negate", 0)
        if not isinstance(negate, int | float) or negate not in (0, 1):
            raise GridError(f"{source}: negate: expected 0 or 1, got {brief(negate)}")
        occ_th = _number(data.get("occupied_thresh", 0.65), f"{source}: occupied_thresh")
        free_th = _number(data.get("free_thresh", 0.25), f"{source}: free_thresh")
        if not 0.0 <= free_th < occ_th <= 1.0:
            raise GridError(
                f"{source}: need 0 <= free_thresh < occupied_thresh <= 1, got {free_th} "
                f"and {occ_th}"
            )
        image = data["image"]
        if not isinstance(image, str) or not image or "\0" in image:
            raise GridError(f"{source}: image: expected a file name, got {brief(image)}")
        if resolution < MIN_RESOLUTION:
            raise GridError(
                f"{source}: resolution must be >= {MIN_RESOLUTION:g} m per cell, got {resolution:g}"
            )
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

    if not is_file(path):
        raise GridError(f"{source}: image {path_words(path)}: no such file")
    size = path.stat().st_size
    if size > MAX_IMAGE_BYTES:
        raise GridError(
            f"{source}: image {path_words(path)}: {size:,} bytes is larger than the "
            f"{MAX_IMAGE_BYTES:,} bytes a map image may have"
        )
    try:
        with Image.open(path) as img:
            cols, rows = img.size
            if cols * rows > MAX_GRID_CELLS:
                # Refused from the header, before the pixels are decoded into memory.
                raise GridError(
                    f"{source}: image {path_words(path)} has {cols} x {rows} pixels, more than the "
                    f"{MAX_GRID_CELLS:,} cells a grid may have"
                )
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
    except GridError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, EOFError) as exc:
        raise GridError(f"{source}: image {path_words(path)} cannot be read: {exc}") from exc
    except Exception as exc:
        # Pillow's decoders may raise almost anything on a corrupt file (struct.error,
        # IndexError, DecompressionBombError, ...): still a file that cannot be read.
        raise GridError(
            f"{source}: image {path_words(path)} cannot be read: {type(exc).__name__}: {exc}"
        ) from exc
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
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise GridError(f"{where}: expected a finite number, got {brief(v)}")
    try:
        x = float(v)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise GridError(f"{where}: expected a finite number, got {brief(v)}")
    return x


def read_yaml(path: Path, error: type[ConfigError] = GridError) -> Any:
    """A map's YAML file through :func:`lim2n.config.load_yaml`, every refusal an ``error``
    naming the file."""
    try:
        return load_yaml(path)
    except ConfigError as exc:
        raise error(str(exc)) from exc
    except yaml.YAMLError as exc:
        # The reader refuses control characters before load_yaml's own guard runs.
        raise error(f"{path}: not valid YAML: {exc}") from None


def is_file(path: Path) -> bool:
    """Whether ``path`` is a regular file; False, not an error, for a name the system refuses
    (too long, a NUL byte)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def is_nav2_map(data: Any) -> bool:
    """Whether parsed YAML is a Nav2 map file (it has an ``image``), not a lim2n map."""
    return isinstance(data, dict) and "image" in data


__all__ = [
    "FREE",
    "MAX_COORDINATE",
    "MAX_GRID_CELLS",
    "MAX_IMAGE_BYTES",
    "MAX_MAP_SIDE",
    "MIN_RESOLUTION",
    "MODES",
    "NAV2_KEYS",
    "OCCUPIED",
    "UNKNOWN",
    "GridError",
    "OccupancyGrid",
    "is_file",
    "is_nav2_map",
    "nav2_cells",
    "path_words",
    "read_yaml",
]
