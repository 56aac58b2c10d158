"""ROS message fields to plain data, for rclpy messages and rosbags' decoded ones alike.

Both carry the same field names, so these converters read attributes and import no ROS:
``sensor_msgs/LaserScan``, ``nav_msgs/Odometry``, ``nav_msgs/OccupancyGrid`` (the robot's
map on ``/map``), ``geometry_msgs/PoseArray`` and SPENCER's
``spencer_tracking_msgs/TrackedPersons``. A message that is not what its converter reads
(a missing field, a value that is no number, lengths that disagree) is a
:class:`~lim2n.hw.observation.BridgeError` naming the message type and what was wrong;
NaN values pass through to the adapter, which refuses them by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lim2n.envs.occupancy import GridError, OccupancyGrid
from lim2n.envs.static_map import StaticMap
from lim2n.envs.types import FloatArray
from lim2n.hw.observation import BridgeError, LaserScanData, NonFiniteInput


@dataclass(frozen=True)
class Odometry:
    """An odometry reading: pose in the odom frame, velocity in the robot frame."""

    x: float
    y: float
    yaw: float
    v: float = 0.0
    """Forward speed in m/s."""
    vy: float = 0.0
    """Sideways speed in m/s (left positive)."""
    w: float = 0.0
    """Turn rate in rad/s."""


@dataclass(frozen=True)
class Persons:
    """Tracked persons: positions (k, 2) in m, velocities (k, 2) in m/s or None (a
    ``PoseArray`` has none), integer ids or None (the same)."""

    positions: FloatArray
    velocities: FloatArray | None = None
    ids: np.ndarray | None = None


BAD_FIELDS = (AttributeError, TypeError, ValueError, OverflowError)
"""What reading a message that lacks a field or holds a non-number in one raises."""


def yaw_of(q: Any, what: str = "orientation") -> float:
    """The yaw in rad of a ``geometry_msgs/Quaternion`` (x, y, z, w); a quaternion that is
    not finite or is all zeros is no rotation: a :class:`BridgeError` naming ``what``."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise NonFiniteInput(f"{what} quaternion ({x:g}, {y:g}, {z:g}, {w:g}) is not finite")
    if x * x + y * y + z * z + w * w < 1e-12:
        raise BridgeError(f"{what} quaternion is all zeros, not a rotation")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def stamp_seconds(header: Any) -> float:
    """A ``std_msgs/Header`` stamp in s (ROS 2 ``sec``/``nanosec``, ROS 1 ``secs``/``nsecs``)."""
    st = header.stamp
    if hasattr(st, "nanosec"):
        return float(st.sec) + 1e-9 * float(st.nanosec)
    return float(st.secs) + 1e-9 * float(st.nsecs)


def header_stamp(msg: Any) -> float | None:
    """The header stamp of ``msg`` in s; None when it has no header or the stamp is unset
    (0), which is then not checked."""
    header = getattr(msg, "header", None)
    if header is None:
        return None
    try:
        t = stamp_seconds(header)
    except BAD_FIELDS as exc:
        raise BridgeError(f"message header stamp cannot be read: {exc}") from None
    return None if t == 0.0 else t


def scan_from_msg(msg: Any) -> LaserScanData:
    """A ``sensor_msgs/LaserScan`` as :class:`LaserScanData` (``angle_max`` and non-empty
    ``intensities`` must agree with the ranges)."""
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            ranges = np.asarray(msg.ranges, dtype=np.float64).reshape(-1)
        angle_min, angle_increment = float(msg.angle_min), float(msg.angle_increment)
        range_min, range_max = float(msg.range_min), float(msg.range_max)
        angle_max = getattr(msg, "angle_max", None)
        angle_max = None if angle_max is None else float(angle_max)
        intensities = getattr(msg, "intensities", None)
        n_int = 0 if intensities is None else len(intensities)
    except BAD_FIELDS as exc:
        raise BridgeError(f"not a sensor_msgs/LaserScan: {exc}") from None
    if n_int and n_int != ranges.shape[0]:
        raise BridgeError(
            f"scan has {ranges.shape[0]} ranges but {n_int} intensities; a LaserScan has one "
            "intensity per range, or none"
        )
    return LaserScanData(ranges, angle_min, angle_increment, range_min, range_max, angle_max)


def odometry_from_msg(msg: Any) -> Odometry:
    """A ``nav_msgs/Odometry`` as :class:`Odometry` (twist in the child frame, as REP 105
    has it)."""
    try:
        p = msg.pose.pose
        t = msg.twist.twist
        return Odometry(
            float(p.position.x),
            float(p.position.y),
            yaw_of(p.orientation, "odometry orientation"),
            float(t.linear.x),
            float(t.linear.y),
            float(t.angular.z),
        )
    except BridgeError:
        raise
    except BAD_FIELDS as exc:
        raise BridgeError(f"not a nav_msgs/Odometry: {exc}") from None


def map_from_msg(msg: Any, source: str = "/map") -> StaticMap:
    """A ``nav_msgs/OccupancyGrid`` (what ``map_server`` and SLAM publish on ``/map``) as the
    robot's :class:`StaticMap`, in the map frame; ``source`` names it in errors."""
    try:
        info = msg.info
        origin = info.origin
        yaw = yaw_of(origin.orientation, f"{source}: map origin")
        grid = OccupancyGrid.from_ros(
            msg.data,
            int(info.width),
            int(info.height),
            float(info.resolution),
            (float(origin.position.x), float(origin.position.y)),
            source,
        )
    except BridgeError:
        raise
    except GridError as exc:
        raise BridgeError(str(exc)) from exc
    except BAD_FIELDS as exc:
        raise BridgeError(f"{source}: not a nav_msgs/OccupancyGrid: {exc}") from None
    if abs(math.remainder(yaw, math.tau)) > 1e-6:
        # Nav2's costmaps ignore a map's yaw; taking it silently would misplace everything.
        raise BridgeError(
            f"{source}: map origin yaw {yaw:g} rad: rotated maps are not supported; "
            "publish the map with yaw 0"
        )
    return StaticMap.from_grid(grid, name=source.strip("/").replace("/", "_") or "map")


def persons_from_tracked(msg: Any) -> Persons:
    """SPENCER ``TrackedPersons``: each track's id, position and velocity."""
    try:
        tracks = list(msg.tracks)
        pos = [(float(t.pose.pose.position.x), float(t.pose.pose.position.y)) for t in tracks]
        vel = [(float(t.twist.twist.linear.x), float(t.twist.twist.linear.y)) for t in tracks]
        ids = [int(t.track_id) for t in tracks]
        id_array = np.asarray(ids, dtype=np.int64)
    except BAD_FIELDS as exc:
        raise BridgeError(f"not a spencer_tracking_msgs/TrackedPersons: {exc}") from None
    return Persons(
        np.asarray(pos, dtype=np.float64).reshape(-1, 2),
        np.asarray(vel, dtype=np.float64).reshape(-1, 2),
        id_array,
    )


def persons_from_pose_array(msg: Any) -> Persons:
    """A ``geometry_msgs/PoseArray`` of person positions (no ids, no velocities)."""
    try:
        pos = [(float(p.position.x), float(p.position.y)) for p in msg.poses]
    except BAD_FIELDS as exc:
        raise BridgeError(f"not a geometry_msgs/PoseArray: {exc}") from None
    return Persons(np.asarray(pos, dtype=np.float64).reshape(-1, 2))


PERSON_CONVERTERS = {
    "spencer": persons_from_tracked,
    "pose_array": persons_from_pose_array,
}
"""Person message kind (the ``persons_type`` parameter) -> converter."""
