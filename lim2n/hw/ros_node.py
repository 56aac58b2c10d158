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
decision (stale inputs, NaN, limits, the safety stop, the command) is made by
:class:`~lim2n.hw.controller.BridgeController`; :class:`NodeCore` wires messages and the
timer to it without ROS, and this module's node wires ROS to that. It publishes a zero
``Twist`` whenever the controller stops, and on shutdown (Ctrl-C).

Bad messages never end the node: each callback runs guarded. A message refused as input (an
:class:`~lim2n.errors.InputError`: empty ranges, a NaN pose, a mission JSON that is no plan,
...) is dropped with a warning that says what was wrong, and a zero command goes out at once;
any other exception is logged with its traceback and also zeroes the command. The robot stays
stopped until a good message of that kind comes. Receive times are on ``time.monotonic()``,
so a clock set back never makes old data look fresh; header stamps are checked too
(``stamp_check``: against the newest stamp of any input, the ROS clock, or only their
order).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from lim2n.config import ConfigError, from_dict, num, validate
from lim2n.envs.shield import ShieldConfig
from lim2n.errors import InputError
from lim2n.hw.controller import (
    STAMP_CHECKS,
    WARN_INTERVAL,
    BridgeController,
    Command,
    ControllerConfig,
    StampCheck,
    controller_for,
    stop,
)
from lim2n.hw.messages import (
    PERSON_CONVERTERS,
    Persons,
    header_stamp,
    odometry_from_msg,
    scan_from_msg,
    yaw_of,
)
from lim2n.hw.observation import Frame
from lim2n.hw.safety import Throttle

ROS_MISSING = (
    "the lim2n ROS 2 node needs rclpy, which comes with a ROS 2 install, not from PyPI: "
    "source it first (e.g. `source /opt/ros/humble/setup.bash`), then install lim2n with "
    "its hardware extra in that environment: pip install 'lim2n[hw]'"
)


def _like(name: str) -> Any:
    """A NodeParams field with the default, range and unit of ControllerConfig's ``name``, so
    the two cannot drift apart and a ROS parameter is range-checked like the config."""
    f = {f.name: f for f in dataclasses.fields(ControllerConfig)}[name]
    return dataclasses.field(default=f.default, metadata=f.metadata)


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
    # The controller's settings, flat as ROS parameters; defaults, ranges and meanings are
    # ControllerConfig's (lim2n/hw/controller.py).
    rate_hz: float = _like("rate_hz")
    scan_timeout: float = _like("scan_timeout")
    odom_timeout: float = _like("odom_timeout")
    persons_timeout: float = _like("persons_timeout")
    vip_timeout: float = _like("vip_timeout")
    max_linear: float = _like("max_linear")
    max_lateral: float = _like("max_lateral")
    max_angular: float = _like("max_angular")
    accel_limits: bool = ControllerConfig.accel_limits
    min_valid_fraction: float = _like("min_valid_fraction")
    max_invalid_fraction: float = _like("max_invalid_fraction")
    max_invalid_gap: float = _like("max_invalid_gap")
    front_half_width: float = _like("front_half_width")
    stop_distance: float = _like("stop_distance")
    stop_half_width: float = _like("stop_half_width")
    stamp_check: StampCheck = ControllerConfig.stamp_check
    """``newest``, ``clock`` (the node's ROS clock) or ``order``: see ControllerConfig."""
    stamp_resync: float = _like("stamp_resync")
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
    people_monitor: bool = True
    """Run the people monitor (lim2n.envs.shield) on the tracked persons: the model's run
    config's where it trained with one, else the default settings (the default); off, the
    model's run config decides (on only if it trained with one)."""
    people_monitor_reverse: float = num(0.0, ge=0.0, le=10.0, unit="m/s")
    """Above 0: the people monitor may back the robot away at up to this speed (m/s) where no
    forward step keeps clear of a person (``shield.reverse``; on Benchmark v2's Crowd, 0.6
    m/s took collisions with people from 18% to 11%). Needs a base that reverses and a
    scanner that sees behind; the safety stop refuses backing up blind."""
    people_monitor_stand_last: bool = True
    """The people monitor halts the robot only where no turn aside keeps clear of a person
    (``shield.stand_last``, the default); false: it halts first, as before issue 20's
    session 6, and a robot halted beside a person who waits for it stays halted."""

    def __post_init__(self) -> None:
        validate(self, "ros parameter")
        if self.persons_type not in (*PERSON_CONVERTERS, "none"):
            raise ConfigError(
                f"ros parameter persons_type must be one of {[*PERSON_CONVERTERS, 'none']}, "
                f"got {self.persons_type!r}"
            )
        if self.persons_frame not in ("odom", "robot"):
            raise ConfigError(
                f"ros parameter persons_frame must be 'odom' or 'robot', got {self.persons_frame!r}"
            )
        if len(self.map_to_odom) != 3:
            raise ConfigError(
                f"ros parameter map_to_odom must be [x, y, yaw], got {self.map_to_odom}"
            )
        if self.goal and len(self.goal) != 2:
            raise ConfigError(f"ros parameter goal must be [x, y] or empty, got {self.goal}")
        if self.stamp_check not in STAMP_CHECKS:
            raise ConfigError(
                f"ros parameter stamp_check must be one of {STAMP_CHECKS}, got {self.stamp_check!r}"
            )
        if self.torch_threads < 1:
            raise ConfigError(f"ros parameter torch_threads must be >= 1, got {self.torch_threads}")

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
            if f.name not in ("persons_frame", "shield")
        }
        shield: ShieldConfig | None = ShieldConfig(enabled=False)
        if self.people_monitor:
            back, last = self.people_monitor_reverse, self.people_monitor_stand_last
            # Either set away from its default: these settings, not the model's run config's.
            own = back > 0 or not last
            shield = ShieldConfig(enabled=True, reverse=back, stand_last=last) if own else None
        return ControllerConfig(**shared, persons_frame=frame, shield=shield)

    def build_controller(
        self, logger: Any = None, stamp_clock: Callable[[], float] | None = None
    ) -> BridgeController:
        """The controller for these params: the model, its training config, the frames;
        ``logger`` takes its warnings, ``stamp_clock`` (s) checks header stamps."""
        if not self.model:
            raise ConfigError("parameter model is required: -p model:=path/to/run/model.zip")
        ctl = controller_for(
            self.model,
            self.controller_config(),
            self.torch_threads,
            map_later=bool(self.map_topic),
            laser_yaw=self.laser_yaw,
            map_to_odom=tuple(self.map_to_odom),
            map=self.map or None,
            logger=logger,
            stamp_clock=stamp_clock,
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


class NodeCore:
    """What the node does with each message and timer tick, without ROS: converts the
    message, hands it to the controller with its receive time on ``clock`` (monotonic) and
    header stamp, and sends the command through ``publish_twist(vx, vy, w)`` and the status
    through ``publish_status(text)`` (on change).

    Every callback is guarded (see the module docstring): a bad message is dropped with a
    warning and a zero command goes out at once; an unexpected exception is logged with its
    traceback and zeroes the command too. Nothing a message holds ends the node.
    ``logger`` is anything with ``info``, ``warning`` and ``error`` (a ROS node's logger)."""

    def __init__(
        self,
        ctl: BridgeController,
        publish_twist: Callable[[float, float, float], None],
        publish_status: Callable[[str], None],
        logger: Any,
        *,
        clock: Callable[[], float] = time.monotonic,
        to_persons: Callable[[Any], Persons] | None = None,
        map_topic: str = "/map",
    ) -> None:
        self.ctl = ctl
        self.publish_twist = publish_twist
        self.publish_status = publish_status
        self.logger = logger
        self.clock = clock
        self.to_persons = to_persons
        self.map_topic = map_topic
        self.status = ""
        self._errors = Throttle(logger.error, WARN_INTERVAL)

    # -- guarded callbacks -------------------------------------------------------------
    def _now(self) -> float:
        return float(self.clock())

    def _run(self, kind: str, handle: Callable[[float], str]) -> None:
        """Run ``handle(now)`` for a ``kind`` message; it returns the controller's error. A
        refused message zeroes the command at once, whatever went wrong."""
        now = math.nan
        try:
            now = self._now()
            error = handle(now)
        except InputError as exc:
            error = f"bad {kind}: {exc}"
            self.ctl.reject(kind, error, now)
        except Exception as exc:  # a bug must stop the robot, never end the node
            self._log_error(f"unexpected error on a {kind} message", now)
            error = f"internal error on a {kind} message: {exc!r}"
            self.ctl.reject(kind, error, now)
        if error:
            self.send(stop(error))

    def _log_error(self, what: str, now: float) -> None:
        t = now if math.isfinite(now) else 0.0
        self._errors(what, f"{what}; the robot stops:\n{traceback.format_exc()}", t)

    def on_scan(self, msg: Any) -> None:
        """A ``sensor_msgs/LaserScan``."""
        self._run("scan", lambda now: self.ctl.on_scan(scan_from_msg(msg), now, header_stamp(msg)))

    def on_odom(self, msg: Any) -> None:
        """A ``nav_msgs/Odometry``."""
        self._run(
            "odometry",
            lambda now: self.ctl.on_odometry(odometry_from_msg(msg), now, header_stamp(msg)),
        )

    def on_persons(self, msg: Any) -> None:
        """Tracked persons, of the ``persons_type`` this core converts."""
        convert = self.to_persons
        if convert is None:
            return
        self._run("persons", lambda now: self.ctl.on_persons(convert(msg), now, header_stamp(msg)))

    def on_map(self, msg: Any) -> None:
        """A ``nav_msgs/OccupancyGrid`` on the map topic."""

        def handle(now: float) -> str:
            self.ctl.on_map(msg, now, self.map_topic)
            error = self.ctl.faults.get("map", "")
            if not error:
                info = msg.info
                self.logger.info(
                    f"map from {self.map_topic}: {info.width} x {info.height} cells "
                    f"at {info.resolution:g} m"
                )
            return error

        self._run("map", handle)

    def on_mission(self, msg: Any) -> None:
        """A ``std_msgs/String`` holding a ``lim2n parse`` plan."""

        def handle(now: float) -> str:
            data: Any = getattr(msg, "data", None)  # anything but a plan is refused
            error = self.ctl.on_mission(data, now)
            if not error:
                self.logger.info(f"new mission: {str(data)[:200]}")
            return error

        self._run("mission", handle)

    def on_timer(self, before: Callable[[], None] | None = None) -> None:
        """One control step: ``before()`` (the tf look-up), then the controller's command."""
        now = math.nan
        try:
            if before is not None:
                before()
            now = self._now()
            cmd = self.ctl.tick(now)
        except Exception as exc:  # the loop must go on, with the robot stopped
            self._log_error("unexpected error in the control step", now)
            cmd = stop(f"internal error in the control step: {exc!r}")
        self.send(cmd)

    # -- output ------------------------------------------------------------------------
    def send(self, cmd: Command) -> None:
        """Publish ``cmd``, and the status when it changed."""
        try:
            self.publish_twist(float(cmd.vx), float(cmd.vy), float(cmd.w))
            status = cmd.reason or ("driving; " + cmd.safety if cmd.safety else "driving")
            if status != self.status:
                self.status = status
                self.publish_status(status)
                self.logger.info(f"status: {status}")
        except Exception:  # a publisher that fails must not end the node either
            self._log_error("could not publish the command", math.nan)

    def stop_robot(self) -> None:
        """Zero command, for good (on shutdown)."""
        cmd = self.ctl.shutdown()
        for _ in range(3):  # a dropped message must not leave the robot moving
            self.send(cmd)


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
            log = self.get_logger()
            ctl = p.build_controller(logger=log, stamp_clock=self._ros_seconds)
            self.cmd_pub = self.create_publisher(Twist, p.cmd_vel_topic, 10)
            self.status_pub = self.create_publisher(String, p.status_topic, 10)
            to_persons = PERSON_CONVERTERS.get(p.persons_type)
            self.core = NodeCore(
                ctl,
                self._publish_twist,
                lambda text: self.status_pub.publish(String(data=text)),
                log,
                to_persons=to_persons,
                map_topic=p.map_topic,
            )
            self.ctl = ctl
            core = self.core
            # Best-effort sensor QoS also matches reliable publishers.
            sensor = qos_profile_sensor_data
            self.create_subscription(LaserScan, p.scan_topic, core.on_scan, sensor)
            self.create_subscription(Odometry, p.odom_topic, core.on_odom, sensor)
            self.create_subscription(String, p.mission_topic, core.on_mission, 10)
            if p.map_topic:
                # map_server and SLAM publish /map once, latched: transient local, reliable.
                latched = QoSProfile(
                    depth=1,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL,
                    reliability=ReliabilityPolicy.RELIABLE,
                )
                self.create_subscription(OccupancyGrid, p.map_topic, core.on_map, latched)
            if to_persons is not None:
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
                self.create_subscription(msg_type, p.persons_topic, core.on_persons, sensor)
            self._tf: Any = None
            if p.use_tf:
                from tf2_ros import Buffer, TransformListener

                self._tf = Buffer()
                self._tf_listener = TransformListener(self._tf, self)
            before = self._update_tf if self._tf is not None else None
            self.create_timer(1.0 / p.rate_hz, lambda: core.on_timer(before))
            log.info(f"lim2n driving with {p.model} at {p.rate_hz} Hz")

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

        def _ros_seconds(self) -> float:
            return float(self.get_clock().now().nanoseconds) * 1e-9

        def _publish_twist(self, vx: float, vy: float, w: float) -> None:
            twist = Twist()
            twist.linear.x = vx
            twist.linear.y = vy
            twist.angular.z = w
            self.cmd_pub.publish(twist)

        def _update_tf(self) -> None:
            from rclpy.time import Time

            p = self.params
            try:
                tr = self._tf.lookup_transform(p.map_frame, p.odom_frame, Time()).transform
                pose = (tr.translation.x, tr.translation.y, yaw_of(tr.rotation, "map->odom"))
            except Exception as exc:  # tf raises several types; all mean "not available"
                self.get_logger().warning(
                    f"map->odom lookup failed: {exc}", throttle_duration_sec=5
                )
                return
            self.ctl.set_map_to_odom(*pose)

        def publish(self, cmd: Command) -> None:
            """Send ``cmd`` on /cmd_vel, and the status when it changed."""
            self.core.send(cmd)

        def stop_robot(self) -> None:
            """Zero command, for good (on shutdown)."""
            self.core.stop_robot()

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
