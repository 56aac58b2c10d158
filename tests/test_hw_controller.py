"""lim2n.hw.controller and the ROS 2 node's pure parts: stop rules, limits, message
conversion, and a clear message where rclpy is missing."""

import math
from types import SimpleNamespace as NS
from typing import Any

import numpy as np
import pytest

from lim2n.hw.controller import BridgeController, ControllerConfig
from lim2n.hw.messages import (
    Odometry,
    Persons,
    odometry_from_msg,
    persons_from_pose_array,
    persons_from_tracked,
    scan_from_msg,
    stamp_seconds,
    yaw_of,
)
from lim2n.hw.observation import LaserScanData, NavEnvAdapter

GOAL = {"task": "goto", "goal": {"xy": [3.0, 0.0]}}
FULL = np.array([1.0, 0.0])  # full speed ahead, no turn


def scan(value: float = 4.0) -> LaserScanData:
    return LaserScanData(np.full(360, value), -math.pi, math.radians(1), 0.15, 12.0)


class Recorder:
    """A policy that records what it saw and answers a fixed action."""

    def __init__(self, action: Any = FULL) -> None:
        self.action = action
        self.seen: list[Any] = []

    def __call__(self, obs: Any) -> Any:
        self.seen.append(obs)
        return self.action


def ready(policy: Any = None, **cfg: Any) -> BridgeController:
    ctl = BridgeController(NavEnvAdapter(), policy or Recorder(), ControllerConfig(**cfg))
    assert ctl.on_mission(GOAL) == ""
    ctl.on_scan(scan(), 0.0)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.0)
    return ctl


def test_drives_when_everything_is_fresh_with_training_accelerations() -> None:
    ctl = ready()
    cmd = ctl.tick(0.1)
    assert not cmd.stopped and cmd.action == (1.0, 0.0) and cmd.target == (3.0, 0.0)
    a_max = ctl.adapter.config.robot.a_max
    assert cmd.vx == pytest.approx(a_max * 0.1) and cmd.vy == 0.0 and cmd.w == 0.0
    for k in range(2, 10):
        ctl.on_scan(scan(), 0.1 * k)
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.1 * k)
        cmd = ctl.tick(0.1 * k)
    assert cmd.vx == pytest.approx(ctl.adapter.config.robot.v_max)


def test_the_people_monitor_slows_the_robot_before_a_person_ahead() -> None:
    from lim2n.envs.shield import ShieldConfig

    def drive(**cfg: Any) -> list[Any]:
        ctl = ready(accel_limits=False, **cfg)
        cmds = []
        for k in range(1, 4):
            now = 0.1 * k
            ctl.on_scan(scan(), now)
            ctl.on_odometry(Odometry(0.0, 0.0, 0.0, v=0.6), now)
            ctl.on_persons(Persons(np.array([[0.9, 0.0]]), np.zeros((1, 2)), np.array([7])), now)
            cmds.append(ctl.tick(now))
        return cmds

    plain = drive(shield=ShieldConfig(enabled=False))  # off: the model's run config decides
    assert all(c.vx == pytest.approx(0.6) and c.monitor == "" for c in plain)
    watched = drive()  # on by default
    assert watched == drive(shield=ShieldConfig(enabled=True))
    assert all(not c.stopped and c.monitor.startswith("people monitor ") for c in watched)
    assert "the policy asked 0.60 m/s" in watched[0].monitor
    assert all(c.vx < 0.6 or c.w != 0.0 for c in watched)


def test_a_shield_that_is_no_shield_config_is_refused() -> None:
    from lim2n.hw.observation import BridgeError

    with pytest.raises(BridgeError, match="expected a ShieldConfig"):
        ControllerConfig(shield={"enabled": True})  # type: ignore[arg-type]
    from lim2n.config import from_dict

    assert from_dict(ControllerConfig, {"shield": {"enabled": True}}).shield.enabled


def test_caps_and_no_ramp() -> None:
    ctl = ready(
        Recorder(np.array([1.0, -1.0])), max_linear=0.2, max_angular=0.5, accel_limits=False
    )
    cmd = ctl.tick(0.1)
    assert (cmd.vx, cmd.w) == pytest.approx((0.2, -0.5))


@pytest.mark.parametrize(
    ("what", "reason"),
    [("scan", "scan stale"), ("odom", "odometry stale")],
)
def test_stale_inputs_stop_the_robot(what: str, reason: str) -> None:
    ctl = ready(scan_timeout=0.5, odom_timeout=0.5)
    assert not ctl.tick(0.1).stopped
    # Only the other input keeps coming.
    if what == "scan":
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.55)
    else:
        ctl.on_scan(scan(), 0.55)
    cmd = ctl.tick(0.6)
    assert cmd.stopped and reason in cmd.reason and (cmd.vx, cmd.vy, cmd.w) == (0, 0, 0)
    # Fresh again: drives, ramping up from the stop.
    ctl.on_scan(scan(), 0.65)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.65)
    cmd = ctl.tick(0.7)
    assert not cmd.stopped and cmd.vx == pytest.approx(ctl.adapter.config.robot.a_max * 0.1)


def test_nothing_before_inputs_and_mission() -> None:
    ctl = BridgeController(NavEnvAdapter(), Recorder())
    assert ctl.tick(0.0).reason == "no mission"
    ctl.on_mission(GOAL)
    assert ctl.tick(0.0).reason == "no scan yet"
    ctl.on_scan(scan(), 0.0)
    assert ctl.tick(0.0).reason == "no odometry yet"


def test_nan_anywhere_stops_and_the_policy_never_sees_it() -> None:
    policy = Recorder()
    ctl = ready(policy)
    ctl.on_odometry(Odometry(0.0, math.nan, 0.0), 0.05)
    cmd = ctl.tick(0.1)
    assert cmd.stopped and "odometry" in cmd.reason and "not finite" in cmd.reason
    assert policy.seen == []
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.15)  # a good message clears the fault
    assert not ctl.tick(0.2).stopped
    ctl.on_persons(Persons(np.array([[1.0, math.inf]])), 0.25)
    assert "person" in ctl.tick(0.3).reason
    # NaN beams are no-returns, not a fault.
    r = np.full(360, 4.0)
    r[::2] = np.nan
    ctl.on_scan(LaserScanData(r, -math.pi, math.radians(1)), 0.3)
    ctl.on_persons(Persons(np.zeros((0, 2))), 0.3)
    assert not ctl.tick(0.35).stopped
    for obs in policy.seen:
        assert all(np.all(np.isfinite(v)) for v in obs.values())


def test_a_nan_action_or_a_crashing_policy_stops() -> None:
    assert "bad action" in ready(Recorder(np.array([math.nan, 0.0]))).tick(0.1).reason
    assert "bad action" in ready(Recorder(np.zeros(3))).tick(0.1).reason

    def boom(obs: Any) -> Any:
        raise RuntimeError("cuda gone")

    assert "policy failed" in ready(boom).tick(0.1).reason


def test_blocked_scanner_stops() -> None:
    ctl = ready()
    ctl.on_scan(LaserScanData(np.full(360, np.inf), -math.pi, math.radians(1)), 0.05)
    assert "returns on only 0%" in ctl.tick(0.1).reason


def test_shutdown_is_final() -> None:
    ctl = ready()
    assert not ctl.tick(0.1).stopped
    cmd = ctl.shutdown()
    assert (cmd.vx, cmd.vy, cmd.w, cmd.reason) == (0.0, 0.0, 0.0, "shut down")
    ctl.on_scan(scan(), 0.2)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.2)
    assert ctl.tick(0.2).reason == "shut down"


def test_bad_mission_stops_and_mission_complete_stops() -> None:
    ctl = ready()
    assert "valid JSON" in ctl.on_mission("{oops")
    assert "valid JSON" in ctl.tick(0.1).reason
    assert ctl.on_mission(GOAL) == ""
    ctl.on_odometry(Odometry(2.9, 0.0, 0.0), 0.1)
    ctl.tick(0.1)  # the task notices arrival on this step
    assert ctl.tick(0.15).reason == "mission complete"


def test_persons_go_stale_and_a_lost_vip_stops() -> None:
    ctl = ready(persons_timeout=0.5, vip_timeout=1.0)
    ctl.on_mission({"task": "follow", "vip": 4, "goal": None})
    assert "VIP 4 not tracked" in ctl.tick(0.05).reason
    ctl.on_persons(Persons(np.array([[2.0, 0.0]]), None, np.array([4])), 0.1)
    assert not ctl.tick(0.1).stopped
    for k in range(2, 14):
        ctl.on_scan(scan(), 0.1 * k)
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.1 * k)
        cmd = ctl.tick(0.1 * k)
        if k < 11:
            assert not cmd.stopped
    assert len(ctl.adapter.crowd) == 1  # the lost VIP stays where last seen
    assert "VIP 4 lost" in cmd.reason


def test_holonomic_commands_carry_vy() -> None:
    adapter = NavEnvAdapter({"robot": {"kind": "holonomic"}})
    ctl = BridgeController(adapter, Recorder(np.array([-1.0, 1.0, 0.0])), ControllerConfig())
    ctl.on_mission(GOAL)
    ctl.on_scan(scan(), 0.0)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0, 0.0, 0.2, 0.0), 0.0)
    cmd = ctl.tick(0.1)
    assert cmd.vx == 0.0 and cmd.vy == pytest.approx(adapter.config.robot.a_max * 0.1)
    assert ctl.policy.seen[0]["velocity"][1] == pytest.approx(0.2 / adapter.config.robot.vy_max)


def test_config_errors() -> None:
    with pytest.raises(ValueError, match="scan_timeout"):
        ControllerConfig(scan_timeout=0.0)
    with pytest.raises(ValueError, match="max_linear"):
        ControllerConfig(max_linear=-1.0)


# -- message conversion (the same fields in rclpy and rosbags messages) ------------------------
def xyz(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> NS:
    return NS(x=x, y=y, z=z)


def quat(yaw: float) -> NS:
    return NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def test_message_conversion() -> None:
    odom = NS(
        pose=NS(pose=NS(position=xyz(1.0, 2.0), orientation=quat(0.7))),
        twist=NS(twist=NS(linear=xyz(0.3, 0.1), angular=xyz(z=-0.2))),
    )
    assert odometry_from_msg(odom) == pytest.approx(Odometry(1.0, 2.0, 0.7, 0.3, 0.1, -0.2))
    assert yaw_of(quat(-3.0)) == pytest.approx(-3.0)
    msg = NS(ranges=[1.0, float("inf")], angle_min=-1.0, angle_increment=0.5, range_min=0.1,
             range_max=10.0)  # fmt: skip
    s = scan_from_msg(msg)
    assert s.ranges.tolist() == [1.0, math.inf] and s.angle_increment == 0.5
    track = NS(track_id=9, pose=NS(pose=NS(position=xyz(1.0, -1.0))),
               twist=NS(twist=NS(linear=xyz(0.5, 0.0))))  # fmt: skip
    p = persons_from_tracked(NS(tracks=[track]))
    assert p.ids is not None and p.ids.tolist() == [9] and p.velocities is not None
    assert p.positions.tolist() == [[1.0, -1.0]] and p.velocities.tolist() == [[0.5, 0.0]]
    arr = persons_from_pose_array(NS(poses=[NS(position=xyz(2.0, 3.0))]))
    assert arr.positions.tolist() == [[2.0, 3.0]] and arr.ids is None
    assert stamp_seconds(NS(stamp=NS(sec=3, nanosec=500_000_000))) == 3.5
    assert stamp_seconds(NS(stamp=NS(secs=3, nsecs=250_000_000))) == 3.25
    with pytest.raises(ValueError, match="LaserScan"):
        scan_from_msg(NS(ranges=[1.0]))


# -- the ROS 2 node without ROS -----------------------------------------------------------------
def test_node_params_and_missing_rclpy_message() -> None:
    from lim2n.hw import ros_node

    p = ros_node.NodeParams.from_mapping({"rate_hz": 20, "persons_type": "pose_array"})
    cfg = p.controller_config()
    assert cfg.rate_hz == 20.0 and cfg.persons_frame == "odom"
    assert cfg.shield is None  # the people monitor: the model's where on, else the default
    off = ros_node.NodeParams.from_mapping({"people_monitor": False}).controller_config()
    assert off.shield is not None and not off.shield.enabled
    back = ros_node.NodeParams.from_mapping({"people_monitor_reverse": 0.6}).controller_config()
    assert back.shield is not None and back.shield.enabled and back.shield.reverse == 0.6
    assert back.shield.stand_last
    first = {"people_monitor_stand_last": False}
    halting = ros_node.NodeParams.from_mapping(first).controller_config().shield
    assert halting is not None and halting.enabled and not halting.stand_last
    with pytest.raises(ValueError, match="people_monitor_reverse"):
        ros_node.NodeParams.from_mapping({"people_monitor_reverse": -0.1})
    with pytest.raises(ValueError, match=r"unknown key ros parameter\.rate in NodeParams"):
        ros_node.NodeParams.from_mapping({"rate": 20.0})
    with pytest.raises(ValueError, match="goal: expected a list"):
        ros_node.NodeParams.from_mapping({"goal": "kitchen"})
    with pytest.raises(ValueError, match="persons_type"):
        ros_node.NodeParams(persons_type="people")
    with pytest.raises(ValueError, match="model is required"):
        ros_node.NodeParams().build_controller()
    try:
        import rclpy  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r"ROS 2 install.*source .*lim2n\[hw\]"):
            ros_node.import_ros()
        assert ros_node.main([]) == 2  # a one-line message on stderr, no traceback


def test_which_people_monitor_the_robot_runs() -> None:
    from lim2n.envs.shield import ShieldConfig
    from lim2n.hw.controller import people_monitor

    own = ShieldConfig(enabled=True, margin=0.5)
    trained = ShieldConfig(enabled=True, margin=0.2)
    off = ShieldConfig()
    assert people_monitor(None, off) == ShieldConfig(enabled=True)  # the default: on
    assert people_monitor(None, trained) == trained  # a model's own settings are kept
    assert people_monitor(own, trained) == own
    assert people_monitor(ShieldConfig(enabled=False), off) == off  # switched off
    assert people_monitor(ShieldConfig(enabled=False), trained) == trained
    assert ready().shield.enabled
    assert not ready(shield=ShieldConfig(enabled=False)).shield.enabled


def test_backing_up_on_the_robot_is_checked() -> None:
    from lim2n.envs.shield import ShieldConfig
    from lim2n.hw.observation import BridgeError

    with pytest.raises(BridgeError, match="faster than the robot's v_max"):
        ready(shield=ShieldConfig(enabled=True, reverse=2.0))
    front = NavEnvAdapter({"lidar": {"fov": 4.7, "num_beams": 270}})
    with pytest.raises(BridgeError, match="see behind"):
        BridgeController(
            front, Recorder(), ControllerConfig(shield=ShieldConfig(enabled=True, reverse=0.3))
        )


def test_the_safety_stop_does_not_back_up_blind() -> None:
    from lim2n.hw.safety import SafetyStop

    stop = SafetyStop(0.2, 0.1, 0.5)
    ahead = np.radians(np.arange(-90, 91, 1.0))  # a front-only scanner
    ranges = np.full(len(ahead), 4.0)
    assert stop.check(0.3, 0.0, ranges, ahead)[0] == ""
    assert "does not see behind" in stop.check(-0.3, 0.0, ranges, ahead)[0]
    everywhere = np.radians(np.arange(-180, 180, 1.0))
    assert stop.check(-0.3, 0.0, np.full(360, 4.0), everywhere)[0] == ""
