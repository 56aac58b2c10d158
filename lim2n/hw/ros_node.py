"""ROS 2 node driving a real robot with a trained lim2n policy: /scan, /odom, persons, mission
in; /cmd_vel out.

Run it from a shell where a ROS 2 install is sourced (rclpy is not on PyPI)::

    source /opt/ros/humble/setup.bash
    python -m lim2n.hw.ros_node --ros-args -p model:=runs/sac-0/model.zip \\
        -p map:=maps/flat.yaml \\
        -p persons_type:=spencer -p persons_topic:=/spencer/perception/tracked_persons

(``-p map_topic:=/map`` instead takes the map as a ``nav_msgs/OccupancyGrid`` from
``map_server`` or SLAM), then publish a ``lim2n parse`` plan as a ``std_msgs/String`` on
``mission_topic``. A model that observes the path subgoal needs the robot's map, in the
frame of the mission; the node refuses to start without ``map`` or ``map_topic``
(``map:=config`` uses the map of the model's run config, on purpose only). Every
decision (stale inputs, NaN, limits, the command) is made by
:class:`~lim2n.hw.controller.BridgeController`; this module only wires ROS to it. It
publishes a zero ``Twist`` whenever the controller stops, and on shutdown (Ctrl-C).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from lim2n.config import from_dict
from lim2n.hw.controller import BridgeController, Command, ControllerConfig, controller_for
from lim2n.hw.messages import PERSON_CONVERTERS, odometry_from_msg, scan_from_msg, yaw_of
from lim2n.hw.observation import Frame

ROS_MISSING = (
    "the lim2n ROS 2 node needs rclpy, which comes with a ROS 2 install, not from PyPI: "
    "source it first (e.g. `source /opt/ros/humble/setup.bash`), then install lim2n with "
    "its hardware extra in that environment: pip install 'lim2n[hw]'"
)


@dataclass(frozen=True)
class NodeParams:
    """The node's ROS parameters (``--ros-args -p name:=value``), with their defaults."""

    model: str = ""
    """Path to the trained ``model.zip`` inside its run folder (required)."""
    map: str = ""
    """The robot's map for the path subgoal: a Nav2 map YAML, a lim2n map YAML or a
    built-in name; ``config``: the map the model's run config names; empty: none (or
    ``map_topic``)."""
    map_topic: str = ""
    """``nav_msgs/OccupancyGrid`` topic (e.g. ``/map``) whose messages become the robot's
    map, replacing ``map`` when one arrives; empty: no subscription."""
    scan_topic: str = "/scan"
    odom_topic: str = "/odom"
    persons_topic: str = "/spencer/perception/tracked_persons"
    persons_type: str = "spencer"
    """``spencer`` (spencer_tracking_msgs/TrackedPersons), ``pose_array`` or ``none``."""
    persons_frame: str = "odom"
    """Frame of the persons' positions: ``odom`` (SPENCER's default) or ``robot``."""
    mission_topic: str = "/lim2n/mission"
    """std_msgs/String carrying a ``lim2n parse`` JSON plan (map frame)."""
    cmd_vel_topic: str = "/cmd_vel"
    status_topic: str = "/lim2n/status"
    """std_msgs/String: why the robot is stopped, or ``driving``; published on change."""
    # The controller's settings, flat as ROS parameters; defaults and meanings are
    # ControllerConfig's (lim2n/hw/controller.py), so the two cannot drift apart.
    rate_hz: float = ControllerConfig.rate_hz
    scan_timeout: float = ControllerConfig.scan_timeout
    odom_timeout: float = ControllerConfig.odom_timeout
    persons_timeout: float = ControllerConfig.persons_timeout
    vip_timeout: float = ControllerConfig.vip_timeout
    max_linear: float = ControllerConfig.max_linear
    max_lateral: float = ControllerConfig.max_lateral
    max_angular: float = ControllerConfig.max_angular
    accel_limits: bool = ControllerConfig.accel_limits
    min_valid_fraction: float = ControllerConfig.min_valid_fraction
    laser_yaw: float = 0.0
    """Yaw of the scanner on the robot in rad (pi when mounted backwards)."""
    map_to_odom: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Fixed pose ``[x, y, yaw]`` of odom in map, used unless ``use_tf``."""
    use_tf: bool = False
    """Look the map->odom transform up in tf each tick (from a localiser such as AMCL)."""
    map_frame: str = "map"
    odom_frame: str = "odom"
    goal: list[float] = field(default_factory=list)
    """Optional ``[x, y]`` (map frame): start with a goto mission to it."""
    torch_threads: int = 1

    def __post_init__(self) -> None:
        if self.persons_type not in (*PERSON_CONVERTERS, "none"):
            raise ValueError(
                f"persons_type must be one of {[*PERSON_CONVERTERS, 'none']}, "
                f"got {self.persons_type!r}"
            )
        if self.persons_frame not in ("odom", "robot"):
            raise ValueError(f"persons_frame must be 'odom' or 'robot', got {self.persons_frame!r}")
        if len(self.map_to_odom) != 3:
            raise ValueError(f"map_to_odom must be [x, y, yaw], got {self.map_to_odom}")
        if self.goal and len(self.goal) != 2:
            raise ValueError(f"goal must be [x, y] or empty, got {self.goal}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> NodeParams:
        """Params from name -> value, checked like a config file (unknown names and wrong
        types are errors that name them; an integer is fine for a float)."""
        return from_dict(cls, dict(values), "ros parameter")

    def controller_config(self) -> ControllerConfig:
        """The controller's settings from these params."""
        frame: Frame = "odom" if self.persons_frame == "odom" else "robot"
        shared = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(ControllerConfig)
            if f.name != "persons_frame"
        }
        return ControllerConfig(**shared, persons_frame=frame)

    def build_controller(self) -> BridgeController:
        """The controller for these params: the model, its training config, the frames."""
        if not self.model:
            raise ValueError("parameter model is required: -p model:=path/to/run/model.zip")
        ctl = controller_for(
            self.model,
            self.controller_config(),
            self.torch_threads,
            map_later=bool(self.map_topic),
            laser_yaw=self.laser_yaw,
            map_to_odom=tuple(self.map_to_odom),
            map=self.map or None,
        )
        if self.use_tf:
            ctl.faults["map_to_odom"] = "no map->odom transform from tf yet"
        if self.goal:
            ctl.on_mission({"task": "goto", "goal": {"xy": list(self.goal)}})
        return ctl


def import_ros() -> Any:
    """The ``rclpy`` module, or an ImportError that says how to get it."""
    try:
        import rclpy
    except ImportError as exc:
        raise ImportError(ROS_MISSING) from exc
    return rclpy


def make_node(params: NodeParams | None = None) -> Any:
    """The node (``rclpy`` must be initialised). ``params`` None: read the ROS parameters."""
    import_ros()
    from geometry_msgs.msg import PoseArray, Twist
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    class Lim2nNode(Node):  # type: ignore[misc]
        """Subscribes to the robot's sensors and the mission, publishes /cmd_vel."""

        def __init__(self) -> None:
            super().__init__("lim2n")
            p = params or self._read_params()
            self.params = p
            self.ctl = p.build_controller()
            self.cmd_pub = self.create_publisher(Twist, p.cmd_vel_topic, 10)
            self.status_pub = self.create_publisher(String, p.status_topic, 10)
            # Best-effort sensor QoS also matches reliable publishers.
            sensor = qos_profile_sensor_data
            self.create_subscription(LaserScan, p.scan_topic, self._on_scan, sensor)
            self.create_subscription(Odometry, p.odom_topic, self._on_odom, sensor)
            self.create_subscription(String, p.mission_topic, self._on_mission, 10)
            if p.map_topic:
                # map_server and SLAM publish /map once, latched: transient local, reliable.
                latched = QoSProfile(
                    depth=1,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL,
                    reliability=ReliabilityPolicy.RELIABLE,
                )
                self.create_subscription(OccupancyGrid, p.map_topic, self._on_map, latched)
            if p.persons_type != "none":
                if p.persons_type == "spencer":
                    try:
                        from spencer_tracking_msgs.msg import TrackedPersons
                    except ImportError as exc:
                        raise ImportError(
                            "persons_type spencer needs spencer_tracking_msgs (build SPENCER's "
                            "messages in your workspace and source it), or use "
                            "-p persons_type:=pose_array"
                        ) from exc
                    msg_type: Any = TrackedPersons
                else:
                    msg_type = PoseArray
                self._to_persons = PERSON_CONVERTERS[p.persons_type]
                self.create_subscription(msg_type, p.persons_topic, self._on_persons, sensor)
            self._tf: Any = None
            if p.use_tf:
                from tf2_ros import Buffer, TransformListener

                self._tf = Buffer()
                self._tf_listener = TransformListener(self._tf, self)
            self._status = ""
            self.create_timer(1.0 / p.rate_hz, self._on_timer)
            self.get_logger().info(f"lim2n driving with {p.model} at {p.rate_hz} Hz")

        def _read_params(self) -> NodeParams:
            from rcl_interfaces.msg import ParameterDescriptor
            from rclpy.parameter import Parameter

            values = {}
            defaults = NodeParams()
            for f in dataclasses.fields(NodeParams):
                default = getattr(defaults, f.name)
                if f.name == "goal":
                    # An empty list has no ROS type: a typed parameter with no value.
                    self.declare_parameter(f.name, Parameter.Type.DOUBLE_ARRAY)
                    try:
                        value = self.get_parameter(f.name).value
                    except Exception:  # uninitialised: no goal given
                        value = None
                    values[f.name] = list(value) if value is not None else []
                    continue
                # Numbers may be given as 20 or 20.0 on the command line.
                descriptor = ParameterDescriptor(dynamic_typing=isinstance(default, float))
                self.declare_parameter(f.name, default, descriptor)
                values[f.name] = self.get_parameter(f.name).value
            return NodeParams.from_mapping(values)

        def _now(self) -> float:
            return float(self.get_clock().now().nanoseconds) * 1e-9

        def _on_scan(self, msg: Any) -> None:
            self.ctl.on_scan(scan_from_msg(msg), self._now())

        def _on_odom(self, msg: Any) -> None:
            self.ctl.on_odometry(odometry_from_msg(msg), self._now())

        def _on_persons(self, msg: Any) -> None:
            self.ctl.on_persons(self._to_persons(msg), self._now())

        def _on_map(self, msg: Any) -> None:
            self.ctl.on_map(msg, self._now(), self.params.map_topic)
            error = self.ctl.faults.get("map")
            if error:
                self.get_logger().error(error)
            else:
                info = msg.info
                self.get_logger().info(
                    f"map from {self.params.map_topic}: {info.width} x {info.height} cells "
                    f"at {info.resolution:g} m"
                )

        def _on_mission(self, msg: Any) -> None:
            error = self.ctl.on_mission(msg.data, self._now())
            if error:
                self.get_logger().error(error)
            else:
                self.get_logger().info(f"new mission: {msg.data[:200]}")

        def _update_tf(self) -> None:
            from rclpy.time import Time

            p = self.params
            try:
                t = self._tf.lookup_transform(p.map_frame, p.odom_frame, Time())
            except Exception as exc:  # tf raises several types; all mean "not available"
                self.get_logger().warn(f"map->odom lookup failed: {exc}", throttle_duration_sec=5)
                return
            tr = t.transform
            self.ctl.set_map_to_odom(tr.translation.x, tr.translation.y, yaw_of(tr.rotation))

        def _on_timer(self) -> None:
            if self._tf is not None:
                self._update_tf()
            self.publish(self.ctl.tick(self._now()))

        def publish(self, cmd: Command) -> None:
            """Send ``cmd`` on /cmd_vel, and the status when it changed."""
            twist = Twist()
            twist.linear.x = float(cmd.vx)
            twist.linear.y = float(cmd.vy)
            twist.angular.z = float(cmd.w)
            self.cmd_pub.publish(twist)
            status = cmd.reason or "driving"
            if status != self._status:
                self._status = status
                self.status_pub.publish(String(data=status))
                self.get_logger().info(f"status: {status}")

        def stop_robot(self) -> None:
            """Zero command, for good (on shutdown)."""
            cmd = self.ctl.shutdown()
            for _ in range(3):  # a dropped message must not leave the robot moving
                self.publish(cmd)

    return Lim2nNode()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the node until Ctrl-C; the robot gets a zero command on the way out."""
    try:
        rclpy = import_ros()
    except ImportError as exc:
        print(f"lim2n ros_node: error: {exc}", file=sys.stderr)
        return 2
    args = list(sys.argv if argv is None else argv)
    try:
        from rclpy.signals import SignalHandlerOptions

        # Keep the context alive on Ctrl-C long enough to send the stop command.
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except (ImportError, TypeError):
        rclpy.init(args=args)
    try:
        from rclpy.executors import ExternalShutdownException
    except ImportError:  # older rclpy: an external shutdown just ends spin()
        ExternalShutdownException = KeyboardInterrupt
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError, ImportError) as exc:
        print(f"lim2n ros node: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.stop_robot()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
