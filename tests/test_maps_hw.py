"""The hardware bridge computes the path subgoal on the robot's own map, never the apartment.

The map is given as a file (a Nav2 map) or as a ``nav_msgs/OccupancyGrid`` on ``/map``; none
is refused, not silently replaced; a replay down a corridor of the Nav2 flat points the
subgoal down the corridor.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace as NS
from typing import Any

import numpy as np
import pytest

from lim2n.envs import EnvConfig, Lidar
from lim2n.envs.static_map import StaticMap
from lim2n.hw.controller import BridgeController
from lim2n.hw.messages import Odometry, map_from_msg
from lim2n.hw.observation import BridgeError, LaserScanData, NavEnvAdapter, NotReady

DATA = Path(__file__).parent / "data" / "nav2"
FLAT = DATA / "flat.yaml"
PATH_TYPES = {"scan": {}, "goal": {}, "path": {"lookahead": 0.6}, "velocity": {}}
PATH_CONFIG = EnvConfig.load({"observation": {"types": PATH_TYPES}, "pedestrians": {"count": 0}})
# The corridor of the Nav2 flat runs along the bottom, free for y -0.4..0.7. The robot drives
# down its middle facing +x, the goal 2 m dead ahead, as in the recording of issue 16.
CORRIDOR_Y = 0.15
START_X, GOAL_X = 0.5, 2.5


def corridor_scan(smap: StaticMap, x: float, lidar: Lidar) -> LaserScanData:
    """What the robot's own lidar sees at (x, CORRIDOR_Y) facing +x on ``smap``."""
    ranges = lidar.scan((x, CORRIDOR_Y, 0.0), smap.segments())
    c = lidar.config
    return LaserScanData(ranges, c.angle_min, c.angle_increment, c.range_min, c.range_max)


def subgoal_bearings(map_: Any) -> list[float]:
    """The path subgoal's bearing (deg) along the corridor drive, the adapter given ``map_``;
    the robot's scans always come from the flat it is really in."""
    flat = StaticMap.load(FLAT)
    lidar = Lidar(PATH_CONFIG.lidar)
    adapter = NavEnvAdapter(PATH_CONFIG, map=map_)
    adapter.set_mission({"task": "goto", "goal": {"xy": [GOAL_X, CORRIDOR_Y]}})
    out = []
    for x in np.arange(START_X, START_X + 1.0, 0.1):
        adapter.update_scan(corridor_scan(flat, float(x), lidar))
        adapter.update_odometry(float(x), CORRIDOR_Y, 0.0, 0.3)
        sin, cos, _ = adapter.observe()["path"]
        out.append(math.degrees(math.atan2(float(sin), float(cos))))
    return out


def test_path_subgoal_points_down_the_corridor_on_the_robots_map() -> None:
    on_flat = subgoal_bearings(FLAT)
    assert max(abs(b) for b in on_flat) < 10.0, on_flat
    # The same drive with the built-in apartment (what the bridge used to assume): the
    # corridor's line runs along the apartment's bottom wall, so the subgoal swings away.
    on_apartment = subgoal_bearings("config")
    assert max(abs(b) for b in on_apartment) > 20.0, on_apartment


def test_no_map_is_refused_not_replaced_by_the_config_map() -> None:
    adapter = NavEnvAdapter(PATH_CONFIG)
    assert adapter.needs_map and adapter.map is None
    with pytest.raises(BridgeError, match=r"--map MAP.*map:=MAP.*map_topic"):
        adapter.require_map()
    adapter.set_mission({"task": "goto", "goal": {"xy": [1.0, 0.0]}})
    assert "no map was given" in adapter.ready()
    with pytest.raises(NotReady, match="robot's map"):
        adapter.observe()
    # Asked for on purpose, the run config's map is used.
    adapter.set_map("config")
    assert adapter.map is not None and adapter.map.name == "apartment"
    assert adapter.guidance is not None
    # A policy that does not observe the path needs no map at all.
    plain = NavEnvAdapter(EnvConfig())
    assert not plain.needs_map
    plain.require_map()


def test_a_bad_map_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "robot.yaml"
    bad.write_text("image: robot.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(BridgeError, match=r"robot map: .*robot.yaml: image .*no such file"):
        NavEnvAdapter(PATH_CONFIG, map=bad)


def occupancy_grid_msg(smap: StaticMap, yaw: float = 0.0) -> Any:
    """A ``nav_msgs/OccupancyGrid`` of ``smap``'s grid, as rclpy or rosbags give it."""
    grid = smap.grid
    assert grid is not None
    q = NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    origin = NS(position=NS(x=grid.origin[0], y=grid.origin[1], z=0.0), orientation=q)
    info = NS(width=grid.cols, height=grid.rows, resolution=grid.resolution, origin=origin)
    return NS(info=info, data=grid.cells[::-1].ravel().tolist())  # row 0 at the bottom


def test_map_topic_message_becomes_the_robots_map() -> None:
    flat = StaticMap.load(FLAT)
    smap = map_from_msg(occupancy_grid_msg(flat))
    assert smap.grid is not None and flat.grid is not None
    assert smap.bounds == flat.bounds and smap.name == "map"
    np.testing.assert_array_equal(smap.grid.cells, flat.grid.cells)
    with pytest.raises(BridgeError, match="rotated maps are not supported"):
        map_from_msg(occupancy_grid_msg(flat, yaw=0.3))
    with pytest.raises(BridgeError, match="not a nav_msgs/OccupancyGrid"):
        map_from_msg(NS(data=[]))


def test_controller_waits_for_the_map_then_drives_on_it() -> None:
    flat = StaticMap.load(FLAT)
    lidar = Lidar(PATH_CONFIG.lidar)
    ctl = BridgeController(NavEnvAdapter(PATH_CONFIG), lambda obs: np.array([0.0, 0.0]))
    assert ctl.on_mission({"task": "goto", "goal": {"xy": [GOAL_X, CORRIDOR_Y]}}) == ""
    ctl.on_scan(corridor_scan(flat, START_X, lidar), 0.0)
    ctl.on_odometry(Odometry(START_X, CORRIDOR_Y, 0.0), 0.0)
    cmd = ctl.tick(0.05)
    assert cmd.stopped and "no map was given" in cmd.reason
    msg = occupancy_grid_msg(flat)
    ctl.on_map(msg, 0.06)
    field = ctl.adapter.guidance
    assert field is not None and not ctl.tick(0.1).stopped
    ctl.on_map(occupancy_grid_msg(flat), 0.2)  # /map re-sent: nothing is rebuilt
    assert ctl.adapter.guidance is field
    ctl.on_map(NS(info=None), 0.3)
    assert ctl.tick(0.3).reason.startswith("bad map: ")


def test_node_params_take_a_map_or_a_map_topic(tmp_path: Path) -> None:
    from lim2n.hw import ros_node

    p = ros_node.NodeParams.from_mapping({"map": str(FLAT), "map_topic": "/map"})
    assert p.map == str(FLAT) and p.map_topic == "/map"
    assert ros_node.NodeParams().map == "" and ros_node.NodeParams().map_topic == ""


# -- lim2n replay --map ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def path_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny SAC model that observes the path subgoal, in a run folder."""
    pytest.importorskip("stable_baselines3")
    import torch
    import yaml
    from stable_baselines3 import SAC

    from lim2n.config import to_dict
    from lim2n.envs import NavEnv
    from lim2n.policies.sac import TrainConfig

    torch.set_num_threads(1)
    run = tmp_path_factory.mktemp("path_run")
    cfg = EnvConfig.load({**PATH_CONFIG.to_dict(), "max_steps": 50})
    (run / "config.yaml").write_text(yaml.safe_dump(to_dict(TrainConfig(env=cfg))))
    sac = SAC(
        "MultiInputPolicy",
        NavEnv(cfg),
        learning_starts=50,
        batch_size=16,
        buffer_size=200,
        policy_kwargs={"net_arch": [16]},
        seed=0,
        device="cpu",
    )
    sac.learn(60)
    sac.save(run / "model.zip")
    return run / "model.zip"


def write_corridor_bag(path: Path) -> Path:
    """A ROS 2 bag: the robot drives down the flat's corridor at 0.3 m/s for 2 s."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    flat = StaticMap.load(FLAT)
    lidar = Lidar(PATH_CONFIG.lidar)
    c = lidar.config
    start = 1_700_000_000.0

    def header(t: float, frame: str) -> Any:
        stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int((t % 1) * 1e9))
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    point, quat, vec = (T[f"geometry_msgs/msg/{n}"] for n in ("Point", "Quaternion", "Vector3"))
    with Writer(path, version=9) as writer:
        scan_conn = writer.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        odom_conn = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        for k in range(40):
            t = start + 0.05 * k
            x = START_X + 0.3 * 0.05 * k
            odom = T["nav_msgs/msg/Odometry"](
                header=header(t, "odom"),
                child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=point(x=x, y=CORRIDOR_Y, z=0.0),
                        orientation=quat(x=0.0, y=0.0, z=0.0, w=1.0),
                    ),
                    covariance=np.zeros(36),
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=vec(x=0.3, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0)
                    ),
                    covariance=np.zeros(36),
                ),
            )
            data = ts.serialize_cdr(odom, "nav_msgs/msg/Odometry")
            writer.write(odom_conn, int(t * 1e9), data)
            if k % 2 == 0:
                ranges = corridor_scan(flat, x, lidar).ranges.astype(np.float32)
                scan = T["sensor_msgs/msg/LaserScan"](
                    header=header(t + 0.01, "laser"),
                    angle_min=c.angle_min,
                    angle_max=c.angle_min + c.angle_increment * (c.num_beams - 1),
                    angle_increment=c.angle_increment,
                    time_increment=0.0,
                    scan_time=0.1,
                    range_min=c.range_min,
                    range_max=c.range_max,
                    ranges=ranges,
                    intensities=np.zeros(0, np.float32),
                )
                data = ts.serialize_cdr(scan, "sensor_msgs/msg/LaserScan")
                writer.write(scan_conn, int((t + 0.01) * 1e9), data)
    return path


def replay_bearings(
    bag: Path, model: Path, out: Path, map_arg: str, capsys: pytest.CaptureFixture[str]
) -> list[float]:
    import csv

    from lim2n.cli import main as cli_main

    args = ["replay", str(bag), "--model", str(model), "--out", str(out), "--no-plot"]
    goal = ["--goal", str(GOAL_X), str(CORRIDOR_Y)]
    assert cli_main([*args, *goal, "--map", map_arg]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["driving"] > 10
    rows = list(csv.DictReader((out / "commands.csv").open()))
    return [math.degrees(float(r["subgoal_bearing"])) for r in rows if not r["reason"]]


def test_replay_with_the_robots_map(
    path_model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    from lim2n.cli import main as cli_main

    bag = write_corridor_bag(tmp_path / "corridor")
    on_flat = replay_bearings(bag, path_model, tmp_path / "flat", str(FLAT), capsys)
    assert on_flat and max(abs(b) for b in on_flat) < 10.0, on_flat
    on_apartment = replay_bearings(bag, path_model, tmp_path / "apt", "config", capsys)
    assert max(abs(b) for b in on_apartment) > 20.0, on_apartment
    # Without a map the replay is refused, saying how to give one.
    args = ["replay", str(bag), "--model", str(path_model), "--goal", "2.5", "0.15"]
    assert cli_main([*args, "--out", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "--map MAP" in err and "--map config" in err
