"""The robot bridge under bad input: random scans, odometry, persons and ROS messages never
give a non-finite or out-of-limits command, never drive into what the scan says is too close
or cannot be seen, and never end the node; plus one regression test for each failure that
fuzzing found (issue 17)."""

from __future__ import annotations

import json
import math
import re
from types import SimpleNamespace as NS
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lim2n.errors import InputError
from lim2n.hw.controller import BridgeController, Command, ControllerConfig
from lim2n.hw.messages import Odometry, Persons, persons_from_pose_array
from lim2n.hw.observation import LaserScanData, NavEnvAdapter
from lim2n.hw.ros_node import NodeCore, NodeParams

GOAL = {"task": "goto", "goal": {"xy": [3.0, 0.0]}}
FULL = np.array([1.0, 0.0])  # the worst policy near an obstacle: full speed ahead
TURN_AND_GO = np.array([1.0, 0.5])


class Log:
    """A logger that keeps what it is told, by level."""

    def __init__(self) -> None:
        self.lines: dict[str, list[str]] = {"info": [], "warning": [], "error": []}

    def info(self, msg: str) -> None:
        self.lines["info"].append(msg)

    def warning(self, msg: str) -> None:
        self.lines["warning"].append(msg)

    def error(self, msg: str) -> None:
        self.lines["error"].append(msg)


def scan(value: float = 4.0, n: int = 360) -> LaserScanData:
    return LaserScanData(np.full(n, value), -math.pi, 2 * math.pi / n, 0.15, 12.0)


def ready(
    action: Any = FULL, robot: dict[str, Any] | None = None, laser_yaw: float = 0.0, **cfg: Any
) -> BridgeController:
    """A controller with a mission, a clear scan and odometry at t = 0."""
    adapter = NavEnvAdapter({"robot": robot or {}}, laser_yaw=laser_yaw)
    ctl = BridgeController(adapter, lambda obs: action, ControllerConfig(**cfg), logger=Log())
    assert ctl.on_mission(GOAL) == ""
    ctl.on_scan(scan(), 0.0)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 0.0)
    return ctl


def assert_sound(cmd: Command, ctl: BridgeController) -> None:
    """Finite, within the robot's limits, zero when stopped."""
    rc = ctl.adapter.config.robot
    values = (cmd.vx, cmd.vy, cmd.w)
    assert all(math.isfinite(v) for v in values), cmd
    assert rc.v_min - 1e-9 <= cmd.vx <= rc.v_max + 1e-9, cmd
    assert abs(cmd.vy) <= (rc.vy_max if rc.kind == "holonomic" else 0.0) + 1e-9, cmd
    assert abs(cmd.w) <= rc.w_max + 1e-9, cmd
    if cmd.stopped:
        assert values == (0.0, 0.0, 0.0), cmd
    obs = ctl.last_observation
    if obs is not None:
        assert all(np.all(np.isfinite(v)) for v in obs.values())
    lidar = ctl.adapter.config.lidar
    real = ctl.adapter.real_scan
    assert np.all(np.isfinite(real)) and real.min() >= lidar.range_min
    assert real.max() <= lidar.range_max


def drive(
    ctl: BridgeController, ticks: int = 4, t0: float = 0.05, data: LaserScanData | None = None
) -> list[Command]:
    """Tick ``ticks`` times, keeping odometry (and the scan ``data``, if given) fresh; the
    commands."""
    out = []
    for k in range(ticks):
        t = t0 + 0.1 * k
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), t)
        if data is not None:
            ctl.on_scan(data, t)
        out.append(ctl.tick(t + 0.01))
        assert_sound(out[-1], ctl)
    return out


# -- strategies ---------------------------------------------------------------------------------
NASTY = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e-300, 1e300, -1e300]
nasty_floats = st.one_of(
    st.sampled_from(NASTY), st.floats(allow_nan=True, allow_infinity=True, width=64)
)
range_values = st.one_of(
    st.sampled_from([*NASTY, 0.05, 0.149, 0.15, 3.0, 12.0, 12.0001, 40.0]), nasty_floats
)
angles = st.one_of(
    st.sampled_from([math.nan, math.inf, 0.0, -math.pi, 2 * math.pi / 360, -0.0175, 1.0, 7.0]),
    nasty_floats,
)


# -- random scans -------------------------------------------------------------------------------
@given(
    arrays(np.float64, st.integers(0, 400), elements=range_values, fill=range_values),
    angles,
    angles,
    st.one_of(st.sampled_from([0.0, 0.15, -1.0, 5.0]), nasty_floats),
    st.one_of(st.sampled_from([12.0, math.inf, 0.1, 30.0]), nasty_floats),
    st.one_of(st.none(), angles),
)
def test_random_scans_give_sound_commands_or_a_refusal_naming_the_scan(
    ranges: np.ndarray,
    angle_min: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    angle_max: float | None,
) -> None:
    try:
        data = LaserScanData(ranges, angle_min, angle_increment, range_min, range_max, angle_max)
    except InputError as exc:
        assert str(exc).startswith("scan ")
        return
    ctl = ready()
    assert ctl.on_scan(data, 0.05) == ""
    for cmd in drive(ctl, 3, 0.06):
        assert math.isfinite(cmd.vx)


def layouts() -> st.SearchStrategy[tuple[int, float, float]]:
    """(beams, angle_min, angle_increment) of scans that look ahead: a full turn, or a fan of
    at least 70 deg either side, clockwise or not."""
    full = st.builds(
        lambda n, start, cw: (n, start, (-1 if cw else 1) * 2 * math.pi / n),
        st.integers(8, 1440),
        st.floats(-math.pi, math.pi),
        st.booleans(),
    )
    fan = st.builds(
        lambda n, half: (n, -half, 2 * half / (n - 1)),
        st.integers(8, 1440),
        st.floats(1.2, 2.4),
    )
    return st.one_of(full, fan)


TOO_CLOSE_OR_INVALID = [math.nan, -math.inf, 0.0, -0.5, 0.1, 13.0, math.nan]


@given(
    layouts(),
    st.lists(st.sampled_from(TOO_CLOSE_OR_INVALID), min_size=1, max_size=5),
    st.floats(0.6, 11.9),
    st.sampled_from([0.0, math.pi]),
)
def test_nan_or_too_close_across_the_front_never_drives_forward(
    layout: tuple[int, float, float], bad: list[float], clear: float, laser_yaw: float
) -> None:
    n, angle_min, inc = layout
    angle_min -= laser_yaw  # a fan looks ahead of the robot however it is mounted
    ctl = ready(laser_yaw=laser_yaw)
    beam = angle_min + laser_yaw + inc * np.arange(n)
    ahead = np.abs(np.remainder(beam + math.pi, 2 * math.pi) - math.pi)
    front = ahead <= ctl.config.stop_half_width + 1e-6
    assert front.any()
    ranges = np.full(n, clear)
    ranges[front] = np.resize(bad, int(front.sum()))
    ctl.on_scan(LaserScanData(ranges, angle_min, inc, 0.15, 12.0), 0.05)
    for cmd in drive(ctl, 4, 0.06):
        assert cmd.vx == 0.0, cmd


@given(st.tuples(*[nasty_floats] * 6))
def test_random_odometry_is_taken_or_stops_the_robot(values: tuple[float, ...]) -> None:
    ctl = ready()
    error = ctl.on_odometry(Odometry(*values), 0.05)
    cmd = ctl.tick(0.06)
    assert_sound(cmd, ctl)
    if not all(math.isfinite(v) for v in values):
        assert error.startswith("bad odometry: odometry ") and "not finite" in error
        assert cmd.stopped and "odometry" in cmd.reason


@given(
    arrays(
        np.float64, st.tuples(st.integers(0, 6), st.sampled_from([1, 2, 3])), elements=nasty_floats
    ),
    st.one_of(st.none(), arrays(np.float64, st.integers(0, 12), elements=nasty_floats)),
    st.one_of(
        st.none(),
        st.lists(st.integers(-3, 3), max_size=6),
        st.lists(nasty_floats, max_size=6),
    ),
    st.sampled_from(["robot", "odom"]),
)
def test_random_persons_are_taken_or_stop_the_robot(
    positions: np.ndarray, velocities: np.ndarray | None, ids: list[Any] | None, frame: str
) -> None:
    ctl = ready(persons_frame=frame)
    idx = None if ids is None else np.asarray(ids)
    error = ctl.on_persons(Persons(positions, velocities, idx), 0.05)
    cmd = ctl.tick(0.06)
    assert_sound(cmd, ctl)
    if not np.all(np.isfinite(positions)):
        assert error and cmd.stopped and "person" in cmd.reason
    if not error:
        assert np.all(np.isfinite(ctl.adapter.crowd.positions))
        assert np.all(np.isfinite(ctl.adapter.crowd.velocities))


# -- the node's callbacks -------------------------------------------------------------------------
class Node:
    """A NodeCore wired to recorders instead of ROS publishers, on a settable clock."""

    def __init__(self, ctl: BridgeController | None = None) -> None:
        self.ctl = ctl or ready()
        self.log: Log = self.ctl.logger
        self.t = 0.0
        self.twists: list[tuple[float, float, float]] = []
        self.statuses: list[str] = []
        self.core = NodeCore(
            self.ctl,
            lambda vx, vy, w: self.twists.append((vx, vy, w)),
            self.statuses.append,
            self.log,
            clock=lambda: self.t,
            to_persons=persons_from_pose_array,
        )


def stamp(t: float) -> NS:
    return NS(stamp=NS(sec=int(t), nanosec=int(round((t % 1) * 1e9))))


def scan_msg(ranges: Any = None, t: float = 0.0, **fields: Any) -> NS:
    base = {
        "header": stamp(t),
        "ranges": np.full(360, 4.0) if ranges is None else ranges,
        "angle_min": -math.pi,
        "angle_max": math.pi - math.radians(1),
        "angle_increment": math.radians(1),
        "range_min": 0.15,
        "range_max": 12.0,
        "intensities": [],
    }
    base.update(fields)
    return NS(**{k: v for k, v in base.items() if v is not MISSING})


def odom_msg(x: Any = 0.0, t: float = 0.0, q: Any = None) -> NS:
    q = q or NS(x=0.0, y=0.0, z=0.0, w=1.0)
    pose = NS(pose=NS(position=NS(x=x, y=0.0, z=0.0), orientation=q))
    twist = NS(twist=NS(linear=NS(x=0.0, y=0.0, z=0.0), angular=NS(x=0.0, y=0.0, z=0.0)))
    return NS(header=stamp(t), pose=pose, twist=twist)


MISSING = object()
message_values = st.one_of(
    nasty_floats,
    st.sampled_from([MISSING, None, "x", [], [1.0], {"a": 1}]),
    st.lists(nasty_floats, max_size=8),
)


@given(
    st.dictionaries(
        st.sampled_from(
            ["ranges", "angle_min", "angle_max", "angle_increment", "range_min", "range_max"]
        ),
        message_values,
        max_size=4,
    ),
    st.one_of(st.none(), st.lists(st.floats(0, 1), max_size=400)),
)
def test_bad_scan_messages_never_end_the_node(fields: dict[str, Any], intensities: Any) -> None:
    node = Node()
    node.t = 0.05
    if intensities is not None:
        fields["intensities"] = intensities
    node.core.on_scan(scan_msg(t=0.0, **fields))
    node.t = 0.06
    node.core.on_timer()
    for twist in node.twists:
        assert all(math.isfinite(v) for v in twist)
    if "scan" in node.ctl.faults:
        assert node.twists[-1] == (0.0, 0.0, 0.0)
        assert any("scan" in line for line in node.log.lines["warning"])


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.floats(allow_nan=False), st.text(max_size=8)),
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
plans = st.fixed_dictionaries(
    {},
    optional={
        "task": st.sampled_from(["goto", "follow", "guide", "dance", 3]),
        "goal": st.one_of(json_values, st.just({"xy": [1.0, 2.0]})),
        "vip": json_values,
        "via": json_values,
        "constraints": json_values,
        "clarify": json_values,
    },
)


@given(
    st.one_of(
        st.text(max_size=60),
        json_values.map(json.dumps),
        plans.map(json.dumps),
        st.sampled_from(["[" * 5000, '{"task": "goto", "goal": {"xy": [NaN, 1]}}', None, 7]),
    )
)
def test_bad_missions_never_end_the_node(data: Any) -> None:
    node = Node()
    node.core.on_mission(NS(data=data))
    node.core.on_timer()
    assert all(all(math.isfinite(v) for v in t) for t in node.twists)
    if "mission" in node.ctl.faults:
        assert node.twists[-1] == (0.0, 0.0, 0.0)
        assert node.ctl.tick(0.1).stopped


@given(
    st.lists(
        st.fixed_dictionaries(
            {"position": st.fixed_dictionaries({"x": message_values, "y": message_values})}
        ),
        max_size=4,
    ),
    message_values,
    message_values,
)
def test_bad_persons_and_odometry_messages_never_end_the_node(
    poses: list[dict[str, Any]], x: Any, qz: Any
) -> None:
    node = Node()
    node.t = 0.05
    arr = NS(
        header=stamp(0.05),
        poses=[NS(position=NS(**{k: v for k, v in p["position"].items() if v is not MISSING}))
               for p in poses],
    )  # fmt: skip
    node.core.on_persons(arr)
    node.core.on_odom(odom_msg(x=x, t=0.05, q=NS(x=0.0, y=0.0, z=qz, w=0.0)))
    node.t = 0.06
    node.core.on_timer()
    for twist in node.twists:
        assert all(math.isfinite(v) for v in twist)


# -- regressions: one per failure in issue 17 ---------------------------------------------------
@pytest.mark.parametrize(
    "value", [-math.inf, 0.0, 0.1, math.nan], ids=["-inf", "0", "lt-min", "nan"]
)
def test_a_front_of_minus_inf_zero_too_close_or_nan_is_not_free_space(value: float) -> None:
    r = np.full(360, 4.0)
    r[150:211] = value  # 60 deg straight ahead (beam 180 looks ahead)
    ctl = ready()
    ctl.on_scan(LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0), 0.05)
    front = ctl.adapter.real_scan[150:211]
    assert front.max() <= 4.0  # it used to read 12 m, free
    cmds = drive(ctl)
    assert all(c.vx == 0.0 for c in cmds)
    if math.isnan(value):  # invalid: not trusted
        assert "not trusted" in cmds[-1].reason and "deg of invalid beams ahead" in cmds[-1].reason
    else:  # too close: the safety stop, the policy still turns
        assert not cmds[-1].stopped and "obstacle within 0.50 m ahead" in cmds[-1].safety


def test_mostly_invalid_scan_is_not_trusted_but_scattered_nan_is_filled() -> None:
    ctl = ready()
    r = np.full(360, 4.0)
    r[np.random.default_rng(0).choice(360, 200, replace=False)] = np.nan
    r[170:191] = 4.0  # nothing invalid ahead: only the share counts
    ctl.on_scan(LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0), 0.05)
    cmd = ctl.tick(0.06)
    assert cmd.stopped and re.search(r"not trusted: 5\d% of its beams are invalid", cmd.reason)
    assert any("not trusted" in w for w in ctl.logger.lines["warning"])
    r = np.full(360, 4.0)
    r[::3] = np.nan  # a third, never two side by side: filled from the neighbours, trusted
    ctl.on_scan(LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0), 0.1)
    assert not ctl.tick(0.11).stopped and ctl.adapter.real_scan.max() == 4.0


def test_empty_ranges_or_nan_increment_do_not_end_the_node() -> None:
    node = Node()
    node.core.on_timer()
    assert node.twists[-1][0] > 0  # driving
    node.t = 0.1
    node.core.on_scan(scan_msg(ranges=[], t=0.1))
    assert node.twists[-1] == (0.0, 0.0, 0.0)  # zeroed at once, not on the next tick
    assert "scan has no ranges" in node.log.lines["warning"][-1]
    node.t = 0.15
    node.core.on_scan(scan_msg(t=0.15, angle_increment=math.nan))
    assert "angle_increment must be finite" in node.ctl.faults["scan"]
    node.core.on_timer()
    assert node.twists[-1] == (0.0, 0.0, 0.0) and node.statuses[-1].startswith("bad scan")
    node.t = 0.2
    node.core.on_scan(scan_msg(t=0.2))  # a good one: driving again
    node.core.on_odom(odom_msg(t=0.2))
    node.core.on_timer()
    assert node.statuses[-1] == "driving" and node.twists[-1][0] > 0


def test_messages_that_fail_to_convert_or_raise_unexpectedly_do_not_end_the_node() -> None:
    class Exploding:
        @property
        def ranges(self) -> Any:
            raise RuntimeError("driver bug")

    node = Node()
    node.core.on_scan(Exploding())
    assert node.twists[-1] == (0.0, 0.0, 0.0)
    assert (
        "Traceback" in node.log.lines["error"][-1] and "driver bug" in node.log.lines["error"][-1]
    )
    node.core.on_odom(NS(pose=None))
    assert "not a nav_msgs/Odometry" in node.ctl.faults["odometry"]
    node.core.on_odom(odom_msg(q=NS(x=0.0, y=0.0, z=0.0, w=0.0)))
    assert "quaternion is all zeros" in node.ctl.faults["odometry"]
    node.core.on_persons(NS(header=stamp(0.0), poses=[NS(position=NS(x=math.nan, y=0.0))]))
    assert "not finite" in node.ctl.faults["persons"]
    node.core.on_mission(NS(data='{"task": "goto", "goal": {"xy": [1, 2]}, "oops": 1}'))
    assert "oops" in node.ctl.faults["mission"]
    node.core.on_map(NS(info=None))
    assert "not a nav_msgs/OccupancyGrid" in node.ctl.faults["map"]

    def broken_tick(now: float) -> Command:
        raise RuntimeError("tick bug")

    node.ctl.tick = broken_tick  # type: ignore[method-assign]
    node.core.on_timer()
    assert node.twists[-1] == (0.0, 0.0, 0.0) and "tick bug" in node.statuses[-1]


def test_a_clock_that_jumps_back_never_makes_old_data_fresh() -> None:
    ctl = ready()
    ctl.on_scan(scan(), 100.0)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 100.0)
    assert not ctl.tick(100.05).stopped
    # The clock is set back 90 s: the scan received "at 100" must not look 89.95 s young.
    cmd = ctl.tick(10.0)
    assert cmd.stopped and "clock went back" in cmd.reason
    ctl.on_scan(scan(), 10.05)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 10.05)
    assert not ctl.tick(10.1).stopped  # data received after the jump is fresh


def test_header_stamps_going_back_or_lagging_are_stale() -> None:
    ctl = ready()
    assert ctl.on_scan(scan(), 1.0, stamp=500.0) == ""
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 1.0, stamp=500.0)
    assert not ctl.tick(1.05).stopped
    ctl.on_scan(scan(), 1.1, stamp=499.0)  # arrives now, recorded a second ago
    assert "behind the last scan" in ctl.dropped["scan"]
    ctl.on_scan(scan(), 1.2, stamp=500.0)
    assert "repeats" in ctl.dropped["scan"]
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 1.3, stamp=501.0)
    ctl.on_scan(scan(), 1.3, stamp=500.2)  # newer than the last scan, 0.8 s behind odometry
    assert "0.80 s old by the newest stamp" in ctl.dropped["scan"]
    cmd = ctl.tick(1.55)
    assert cmd.stopped and "scan stale" in cmd.reason and "0.80 s old" in cmd.reason
    ctl.on_scan(scan(), 1.6, stamp=501.1)
    assert not ctl.tick(1.65).stopped
    assert any("stale scan" in w for w in ctl.logger.lines["warning"])


def test_header_stamps_against_the_ros_clock_and_a_restarted_time_line() -> None:
    ros_now = [1000.0]
    ctl = ready(stamp_resync=1.0, stamp_check="clock")
    ctl.stamp_clock = lambda: ros_now[0]
    ctl.on_scan(scan(), 1.0, stamp=998.0)
    assert "2.00 s old by the clock" in ctl.dropped["scan"]
    ctl.on_scan(scan(), 1.0, stamp=999.9)
    ctl.on_odometry(Odometry(0.0, 0.0, 0.0), 1.0, stamp=999.9)
    assert not ctl.tick(1.05).stopped
    # A simulator restarts: stamps and the ROS clock start again from 0.5 s.
    for k in range(25):
        t, ros_now[0] = 1.1 + 0.1 * k, 0.5 + 0.1 * k
        ctl.on_scan(scan(), t, stamp=ros_now[0])
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), t, stamp=ros_now[0])
        cmd = ctl.tick(t + 0.01)
        if 4 <= k < 10:  # the data taken at t = 1 went stale; the new stamps are not taken
            assert cmd.stopped and "scan stale" in cmd.reason, (k, cmd)
    assert not cmd.stopped  # followed the new time line
    assert any("went back" in w for w in ctl.logger.lines["warning"])


def test_stamps_from_machines_with_different_clocks() -> None:
    # The scanner's machine runs 3 s ahead: by the newest stamp, odometry always looks old.
    for check, drives in (("newest", False), ("order", True)):
        ctl = ready(stamp_check=check)
        for k in range(8):
            t = 0.1 * k
            ctl.on_scan(scan(), t, stamp=103.0 + t)
            ctl.on_odometry(Odometry(0.0, 0.0, 0.0), t, stamp=100.0 + t)
            cmd = ctl.tick(t + 0.01)
        assert cmd.stopped != drives, (check, cmd)
    with pytest.raises(InputError, match=r"ros parameter\.stamp_check: 'sometimes' is not one of"):
        NodeParams.from_mapping({"stamp_check": "sometimes"})


def test_one_input_replaying_old_stamps_is_not_a_new_time_line() -> None:
    ctl = ready(stamp_resync=0.5)
    for k in range(30):
        t = 0.1 * k
        ctl.on_odometry(Odometry(0.0, 0.0, 0.0), t, stamp=100.0 + t)
        ctl.on_scan(scan(), t, stamp=100.0 + t if k < 5 else 90.0 + t)  # scan driver rewound
        cmd = ctl.tick(t + 0.01)
    assert cmd.stopped and "scan stale" in cmd.reason


def test_safety_stop_zeroes_the_linear_command_whatever_the_policy_says() -> None:
    ctl = ready(TURN_AND_GO)
    r = np.full(360, 5.0)
    r[175:186] = 0.45  # 0.45 m ahead: inside radius 0.2 + stop_distance 0.3
    cmds = drive(ctl, 10, 0.05, LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0))
    assert all(c.vx == 0.0 and not c.stopped for c in cmds)
    assert cmds[-1].w > 0  # turning in place is still allowed
    assert cmds[-1].safety == "safety stop: obstacle within 0.50 m ahead"
    warned = [w for w in ctl.logger.lines["warning"] if "safety stop" in w]
    assert len(warned) == 1 and "nearest 0.45 m" in warned[0]  # rate-limited
    # Behind the robot it does not matter when going forward.
    r = np.full(360, 5.0)
    r[:5] = 0.3
    assert drive(ctl, 2, 1.1, LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0))[-1].vx > 0


def test_safety_stop_backwards_sideways_and_its_parameters() -> None:
    rev = ready(np.array([-1.0, 0.0]), robot={"v_min": -0.6}, stop_distance=0.5)
    r = np.full(360, 5.0)
    r[:3] = r[-3:] = 0.6  # 0.6 m behind: inside 0.2 + 0.5
    rev.on_scan(LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0), 0.05)
    assert drive(rev)[-1].safety.endswith("behind")
    holo = ready(np.array([-1.0, 1.0, 0.0]), robot={"kind": "holonomic"})
    r = np.full(360, 5.0)
    r[265:276] = 0.3  # on the left, where a slide to +y goes
    holo.on_scan(LaserScanData(r, -math.pi, math.radians(1), 0.15, 12.0), 0.05)
    cmd = drive(holo)[-1]
    assert (cmd.vx, cmd.vy) == (0.0, 0.0) and "at +90 deg" in cmd.safety
    # The stop distance is a checked ROS parameter.
    p = NodeParams.from_mapping({"stop_distance": 0.6, "stop_half_width": 0.3})
    assert (p.controller_config().stop_distance, p.controller_config().stop_half_width) == (
        0.6,
        0.3,
    )
    with pytest.raises(InputError, match=r"ros parameter\.stop_distance: -1(\.0)? is out of range"):
        NodeParams.from_mapping({"stop_distance": -1.0})
    with pytest.raises(InputError, match="max_invalid_fraction"):
        ControllerConfig(max_invalid_fraction=1.5)


def test_the_safety_stop_reads_the_raw_scan_not_the_told_constraints() -> None:
    ctl = ready()
    told = {"kind": "potential_obstacle", "name": "rug", "margin": 0.0,
            "polygon": [[0.3, -0.3], [0.6, -0.3], [0.6, 0.3], [0.3, 0.3]]}  # fmt: skip
    assert ctl.on_mission({**GOAL, "constraints": [told]}) == ""
    cmds = drive(ctl)
    assert ctl.adapter.scan.min() < 0.5  # the policy sees the rug ahead, merged in
    assert cmds[-1].vx > 0 and cmds[-1].safety == ""  # avoiding it is the policy's call
