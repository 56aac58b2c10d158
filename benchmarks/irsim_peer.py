"""Wrap IR-SIM's 2D lidar (``ir-sim`` on PyPI) as a peer scanner for the ray-casting benchmark."""

from __future__ import annotations

import contextlib
import io
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

FloatArray = npt.NDArray[np.float64]
ScanFn = Callable[[tuple[float, float, float]], FloatArray]

_reported: set[str] = set()


def _report_once(reason: str) -> None:
    """Print ``reason`` to stderr the first time it comes up in this process."""
    if reason not in _reported:
        _reported.add(reason)
        print(f"irsim_peer: IR-SIM lidar unavailable: {reason}", file=sys.stderr)


def _as_rows(array: np.ndarray | None, width: int, name: str) -> FloatArray:
    """Return ``array`` as a finite float64 ``(K, width)`` array; None or empty gives K = 0."""
    if array is None:
        return np.zeros((0, width), dtype=np.float64)
    rows = np.asarray(array, dtype=np.float64)
    if rows.size == 0:
        return np.zeros((0, width), dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != width:
        raise ValueError(f"{name} must have shape (K, {width}), got {rows.shape}")
    if not np.isfinite(rows).all():
        raise ValueError(f"{name} must be finite")
    return rows


def _world_config(
    segments: FloatArray,
    circles: FloatArray,
    num_beams: int,
    range_min: float,
    range_max: float,
) -> dict[str, Any]:
    """Build the IR-SIM world description: one lidar-carrying robot, one obstacle per shape."""
    # IR-SIM spreads its beams symmetrically: angle_list = linspace(-span/2, span/2, number),
    # increment span/(number-1), and a single beam at 0. With span = 2*pi*(n-1)/n the increment
    # is 2*pi/n and beam 0 sits at -pi + pi/n; a mounting yaw of -pi/n turns beam i onto
    # -pi + 2*pi*i/n exactly (for n = 1 the single beam at 0 turns to -pi).
    span = 2.0 * math.pi * (num_beams - 1) / num_beams
    lidar = {
        "name": "lidar2d",
        "range_min": float(range_min),
        "range_max": float(range_max),
        "angle_range": span,
        "number": int(num_beams),
        "offset": [0.0, 0.0, -math.pi / num_beams],
        "noise": False,
    }
    # The carrier is never hit by its own lidar (IR-SIM skips the sensor's own object),
    # so its shape and position do not matter.
    robot = {
        "kinematics": {"name": "omni"},
        "shape": {"name": "circle", "radius": 0.01},
        "state": [0.0, 0.0, 0.0],
        "sensors": [lidar],
    }
    obstacles: list[dict[str, Any]] = [
        {
            "shape": {"name": "linestring", "vertices": [[x0, y0], [x1, y1]]},
            "state": [0.0, 0.0, 0.0],
        }
        for x0, y0, x1, y1 in segments.tolist()
    ]
    obstacles += [
        {"shape": {"name": "circle", "radius": r}, "state": [cx, cy, 0.0]}
        for cx, cy, r in circles.tolist()
    ]
    points = np.concatenate(
        [segments.reshape(-1, 2), circles[:, :2] - circles[:, 2:], circles[:, :2] + circles[:, 2:]]
    )
    width, height = (np.ptp(points, axis=0) + 1.0).tolist() if len(points) else (10.0, 10.0)
    return {
        "world": {"width": width, "height": height},
        "robot": [robot],
        "obstacle": obstacles or None,
    }


def make_irsim_scan(
    segments: np.ndarray,
    circles: np.ndarray,
    num_beams: int,
    range_min: float,
    range_max: float,
) -> ScanFn | None:
    """Build a scan function that runs IR-SIM's ``Lidar2D`` on a fixed scene of walls and discs.

    The scene is handed to IR-SIM as a headless environment (``irsim.make`` on a temporary
    YAML file): each segment ``(x0, y0, x1, y1)`` becomes a static ``linestring`` obstacle,
    each circle ``(cx, cy, r)`` a ``circle`` obstacle, and one robot carries a ``lidar2d``.
    IR-SIM builds circles as ``shapely.Point.buffer(r)``, a 64-gon inscribed in the disc
    (at most ``r * (1 - cos(pi / 64))``, 0.12 % of ``r``, inside the rim): ranges to a disc
    read a few mm long, more at grazing incidence, and a beam grazing the rim can miss it.
    IR-SIM intersects obstacle *boundaries* only, so from a pose inside a disc a beam reads
    the distance to where it leaves the disc; keep benchmark poses in free space.

    The returned function takes a pose ``(x, y, theta)`` and calls ``Lidar2D.step`` on it:
    a Shapely STRtree query for nearby obstacles, then IR-SIM's vectorised NumPy
    ray/segment intersection over the obstacles' boundary segments. The robot object is
    not moved, since the lidar never sees its own carrier.

    Beam angles: IR-SIM places beam ``i`` at ``angle_min + i * angle_range / (number - 1)``
    with ``angle_min = -angle_range / 2`` (both ends of the fan included, so a 2*pi fan
    would cast the beam at +-pi twice). This adapter sets ``angle_range = 2*pi*(n - 1)/n``
    and a mounting yaw of ``-pi/n``, so the result follows our convention: beam ``i`` at
    ``theta - pi + 2*pi*i/num_beams``, counter-clockwise (beam ``n/2`` looks ahead).
    A miss reads ``range_max``; a hit closer than ``range_min`` reads ``range_min``.

    Importing IR-SIM selects a matplotlib backend for the whole process (its first of TkAgg,
    Qt5Agg, Agg that loads); its messages about that are swallowed.

    Args:
        segments: Walls, shape (N, 4): x0, y0, x1, y1 in m (N may be 0).
        circles: Discs, shape (M, 3): cx, cy, r in m (M may be 0).
        num_beams: Beams per scan, >= 1, spread over a full turn.
        range_min: Shortest measurable range in m.
        range_max: Longest range in m.

    Returns:
        A function mapping a pose to a fresh float64 array of ``num_beams`` ranges, or None
        (the reason printed once to stderr) when IR-SIM cannot be imported.

    Raises:
        ValueError: If the arguments are malformed.
    """
    segs = _as_rows(segments, 4, "segments")
    discs = _as_rows(circles, 3, "circles")
    if num_beams < 1:
        raise ValueError(f"num_beams must be >= 1, got {num_beams}")
    if not 0.0 <= range_min < range_max:
        raise ValueError(f"need 0 <= range_min < range_max, got {range_min}, {range_max}")
    if len(discs) and (discs[:, 2] <= 0.0).any():
        raise ValueError("circle radii must be > 0")

    try:
        with contextlib.redirect_stdout(io.StringIO()):  # backend-selection chatter
            import irsim
    except Exception as exc:  # ImportError, or a broken dependency of ir-sim
        _report_once(f"cannot import irsim ({type(exc).__name__}: {exc})")
        return None

    config = _world_config(segs, discs, num_beams, range_min, range_max)
    with tempfile.TemporaryDirectory(prefix="irsim_peer_") as tmp:
        world_file = Path(tmp) / "irsim_peer.yaml"
        world_file.write_text(yaml.safe_dump(config), encoding="utf-8")
        env = irsim.make(str(world_file), headless=True, log_level="WARNING")
    lidar = env.robot_list[0].sensors[0]
    if getattr(lidar, "sensor_type", None) != "lidar2d":
        raise RuntimeError(f"expected IR-SIM's lidar2d on the robot, got {lidar!r}")

    def scan(pose: tuple[float, float, float]) -> FloatArray:
        """Ranges in m for ``pose``; beam i at theta - pi + 2*pi*i/num_beams."""
        x, y, theta = pose
        lidar.step(np.array([[float(x)], [float(y)], [float(theta)]]))
        # The lidar holds its environment (lidar.parent._env); range_data is reused: copy it.
        return np.array(lidar.range_data, dtype=np.float64, copy=True)

    return scan
