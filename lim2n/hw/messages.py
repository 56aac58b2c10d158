"""ROS message fields to plain data, for rclpy messages and rosbags' decoded ones alike.

Both carry the same field names, so these converters read attributes and import no ROS:
``sensor_msgs/LaserScan``, ``nav_msgs/Odometry``, ``nav_msgs/OccupancyGrid`` (the robot's
map on ``/map``), ``geometry_msgs/PoseArray`` and SPENCER's
``spencer_tracking_msgs/TrackedPersons``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lim2n.envs.occupancy import GridError, OccupancyGrid
from lim2n.envs.static_map import StaticMap
from lim2n.envs.types import FloatArray
from lim2n.hw.observation import BridgeError, LaserScanData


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


def yaw_of(q: Any) -> float:
    """The yaw in rad of a ``geometry_msgs/Quaternion`` (x, y, z, w)."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def stamp_seconds(header: Any) -> float:
    """A ``std_msgs/Header`` stamp in s (ROS 2 ``sec``/``nanosec``, ROS 1 ``secs``/``nsecs``)."""
    st = header.stamp
    if hasattr(st, "nanosec"):
        return float(st.sec) + 1e-9 * float(st.nanosec)
    return float(st.secs) + 1e-9 * float(st.nsecs)


def scan_from_msg(msg: Any) -> LaserScanData:
    """A ``sensor_msgs/LaserScan`` as :class:`LaserScanData`."""
    try:
        return LaserScanData(
            np.asarray(msg.ranges, dtype=np.float64),
            float(msg.angle_min),
            float(msg.angle_increment),
            float(msg.range_min),
            float(msg.range_max),
        )
    except AttributeError as exc:
        raise BridgeError(f"not a sensor_msgs/LaserScan: {exc}") from exc


def odometry_from_msg(msg: Any) -> Odometry:
    """A ``nav_msgs/Odometry`` as :class:`Odometry` (twist in the child frame, as REP 105
    has it)."""
    try:
        p = msg.pose.pose
        t = msg.twist.twist
        return Odometry(
            float(p.position.x),
            float(p.position.y),
            yaw_of(p.orientation),
            float(t.linear.x),
            float(t.linear.y),
            float(t.angular.z),
        )
    except AttributeError as exc:
        raise BridgeError(f"not a nav_msgs/Odometry: {exc}") from exc


def map_from_msg(msg: Any, source: str = "/map") -> StaticMap:
    """A ``nav_msgs/OccupancyGrid`` (what ``map_server`` and SLAM publish on ``/map``) as the
    robot's :class:`StaticMap`, in the map frame; ``source`` names it in errors."""
    try:
        info = msg.info
        origin = info.origin
        yaw = yaw_of(origin.orientation)
        grid = OccupancyGrid.from_ros(
            msg.data,
            int(info.width),
            int(info.height),
            float(info.resolution),
            (float(origin.position.x), float(origin.position.y)),
            source,
        )
    except AttributeError as exc:
        raise BridgeError(f"{source}: not a nav_msgs/OccupancyGrid: {exc}") from exc
    except GridError as exc:
        raise BridgeError(str(exc)) from exc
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
        pos = [(t.pose.pose.position.x, t.pose.pose.position.y) for t in tracks]
        vel = [(t.twist.twist.linear.x, t.twist.twist.linear.y) for t in tracks]
        ids = [int(t.track_id) for t in tracks]
    except AttributeError as exc:
        raise BridgeError(f"not a spencer_tracking_msgs/TrackedPersons: {exc}") from exc
    return Persons(
        np.asarray(pos, dtype=np.float64).reshape(-1, 2),
        np.asarray(vel, dtype=np.float64).reshape(-1, 2),
        np.asarray(ids, dtype=np.int64),
    )


def persons_from_pose_array(msg: Any) -> Persons:
    """A ``geometry_msgs/PoseArray`` of person positions (no ids, no velocities)."""
    try:
        pos = [(p.position.x, p.position.y) for p in msg.poses]
    except AttributeError as exc:
        raise BridgeError(f"not a geometry_msgs/PoseArray: {exc}") from exc
    return Persons(np.asarray(pos, dtype=np.float64).reshape(-1, 2))


PERSON_CONVERTERS = {
    "spencer": persons_from_tracked,
    "pose_array": persons_from_pose_array,
}
"""Person message kind (the ``persons_type`` parameter) -> converter."""
