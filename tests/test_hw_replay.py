"""``lim2n replay`` end to end on ROS 1 and ROS 2 bags that the test writes with rosbags, driven
by a tiny SAC model in a run folder."""

import csv
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from lim2n.cli import main as cli_main
from lim2n.config import to_dict
from lim2n.envs import EnvConfig, Lidar, LidarConfig, NavEnv
from lim2n.errors import InputError

rosbags = pytest.importorskip("rosbags")
pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from lim2n.hw.replay import COLUMNS, replay  # noqa: E402

ROOM = np.array(
    [[0, 0, 6, 0], [6, 0, 6, 4], [6, 4, 0, 4], [0, 4, 0, 0], [3.0, 3.0, 3.4, 3.0]], float
)
SOURCE = LidarConfig(num_beams=720)  # the recorded scanner: twice the policy's beams
ODOM_GAP = (2.0, 2.6)  # s: odometry stops here, so replay must report it stale


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A SAC model and the run folder's config.yaml, as lim2n training writes them."""
    import torch
    from stable_baselines3 import SAC

    from lim2n.policies.sac import TrainConfig

    torch.set_num_threads(1)
    run = tmp_path_factory.mktemp("run")
    cfg = EnvConfig.load({"max_steps": 50, "pedestrians": {"count": 0}})
    (run / "config.yaml").write_text(yaml.safe_dump(to_dict(TrainConfig(env=cfg))))
    env = NavEnv(cfg)
    sac = SAC(
        "MultiInputPolicy",
        env,
        learning_starts=100,
        batch_size=32,
        buffer_size=500,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    sac.learn(150)
    sac.save(run / "model.zip")
    return run / "model.zip"


def recording() -> list[tuple[float, str, dict[str, Any]]]:
    """(time s, topic, fields): the robot drives along y = 2 at 0.3 m/s for 3 s; scans at
    10 Hz (some beams NaN or inf), odometry at 20 Hz with a gap, one person ahead."""
    lidar = Lidar(SOURCE)
    out: list[tuple[float, str, dict[str, Any]]] = []
    rng = np.random.default_rng(0)
    for k in range(60):
        t = 0.05 * k
        x = 1.0 + 0.3 * t
        if not ODOM_GAP[0] <= t < ODOM_GAP[1]:
            out.append((t, "/odom", {"x": x, "y": 2.0, "yaw": 0.0, "v": 0.3}))
        if k % 2 == 0:
            ranges = lidar.scan((x, 2.0, 0.0), ROOM).astype(np.float32)
            ranges[rng.choice(720, 20, replace=False)] = np.nan
            ranges[rng.choice(720, 20, replace=False)] = np.inf
            out.append((t + 0.01, "/scan", {"ranges": ranges}))
            out.append((t + 0.02, "/persons", {"xy": [(4.0 - 0.1 * t, 2.5)]}))
    return out


def header(ts: Any, t: float, frame: str, ros1: bool) -> Any:
    stamp = ts.types["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int((t % 1) * 1e9))
    h = ts.types["std_msgs/msg/Header"]
    return h(seq=0, stamp=stamp, frame_id=frame) if ros1 else h(stamp=stamp, frame_id=frame)


def build(ts: Any, topic: str, t: float, f: dict[str, Any], ros1: bool) -> tuple[str, Any]:
    T = ts.types
    if topic == "/scan":
        msg = T["sensor_msgs/msg/LaserScan"](
            header=header(ts, t, "laser", ros1),
            angle_min=SOURCE.angle_min,
            angle_max=SOURCE.angle_min + SOURCE.angle_increment * 719,
            angle_increment=SOURCE.angle_increment,
            time_increment=0.0,
            scan_time=0.1,
            range_min=0.15,
            range_max=12.0,
            ranges=f["ranges"],
            intensities=np.zeros(0, np.float32),
        )
        return "sensor_msgs/msg/LaserScan", msg
    point = T["geometry_msgs/msg/Point"]
    q = T["geometry_msgs/msg/Quaternion"]
    pose = T["geometry_msgs/msg/Pose"]
    vec = T["geometry_msgs/msg/Vector3"]
    if topic == "/odom":
        yaw = f["yaw"]
        msg = T["nav_msgs/msg/Odometry"](
            header=header(ts, t, "odom", ros1),
            child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=pose(
                    position=point(x=f["x"], y=f["y"], z=0.0),
                    orientation=q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
                ),
                covariance=np.zeros(36),
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](
                    linear=vec(x=f["v"], y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0)
                ),
                covariance=np.zeros(36),
            ),
        )
        return "nav_msgs/msg/Odometry", msg
    poses = [
        pose(position=point(x=x, y=y, z=0.0), orientation=q(x=0.0, y=0.0, z=0.0, w=1.0))
        for x, y in f["xy"]
    ]
    return "geometry_msgs/msg/PoseArray", T["geometry_msgs/msg/PoseArray"](
        header=header(ts, t, "odom", ros1), poses=poses
    )


def write_bag(path: Path, ros1: bool, with_persons: bool, damage: Any = None) -> Path:
    """The recording as a bag; ``damage(k, topic, data)`` may replace record ``k``'s bytes."""
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    rows = [r for r in recording() if with_persons or r[1] != "/persons"]
    start = 1_700_000_000.0
    writer: Any = Writer1(path) if ros1 else Writer2(path, version=9)
    with writer:
        conns: dict[str, Any] = {}
        for k, (t, topic, fields) in enumerate(rows):
            msgtype, msg = build(ts, topic, start + t, fields, ros1)
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            data = ts.serialize_ros1(msg, msgtype) if ros1 else ts.serialize_cdr(msg, msgtype)
            if damage is not None:
                data = damage(k, topic, data)
            writer.write(conns[topic], int((start + t) * 1e9), data)
    return path


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
def test_replay_writes_commands_and_plot(model: Path, tmp_path: Path, ros1: bool) -> None:
    bag = write_bag(tmp_path / ("rec.bag" if ros1 else "rec"), ros1, with_persons=not ros1)
    plan = {
        "task": "goto",
        "goal": {"name": "door", "xy": [5.0, 2.0]},
        "via": [],
        "constraints": [
            {"kind": "potential_obstacle", "name": "carpet", "margin": 0.0,
             "polygon": [[2.5, 1.0], [3.0, 1.0], [3.0, 1.5], [2.5, 1.5]]},
        ],
    }  # fmt: skip
    result = replay(bag, model, tmp_path / "out", mission=plan)
    assert result.topics["scan"] == "/scan" and result.topics["odom"] == "/odom"
    assert ("persons" in result.topics) == (not ros1)
    rows = list(csv.DictReader(result.csv_path.open()))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 30  # one tick per scan
    stale = [float(r["t"]) for r in rows if r["reason"].startswith("odometry stale")]
    assert stale and all(ODOM_GAP[0] + 0.5 < t < ODOM_GAP[1] + 0.05 for t in stale)
    driving = [r for r in rows if not r["reason"]]
    assert len(driving) >= 20 and result.driving == len(driving)
    cfg = EnvConfig.load({})
    for r in driving:
        vx, w = float(r["vx"]), float(r["w"])
        assert 0.0 <= vx <= cfg.robot.v_max + 1e-9 and abs(w) <= cfg.robot.w_max + 1e-9
        assert float(r["target_x"]) == 5.0 and float(r["goal_distance"]) > 0
    # The odometry pose came through, and the carpet was merged into the scan.
    assert float(rows[-1]["x"]) == pytest.approx(1.0 + 0.3 * 2.95, abs=0.02)
    assert result.scans is not None and np.isfinite(result.scans).all()
    assert result.scans.min() < 1.5  # the carpet's edge, 0.5 m beside the path
    if not ros1:
        assert max(int(r["persons"]) for r in rows) == 1
    assert result.plot_path is not None and result.plot_path.stat().st_size > 10_000


def test_replay_command_line(
    model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_bag(tmp_path / "rec.bag", ros1=True, with_persons=False)
    out = tmp_path / "cli"
    args = ["replay", str(bag), "--model", str(model), "--goal", "5", "2", "--out", str(out)]
    assert cli_main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ticks"] == 30 and summary["driving"] > 0
    assert any(k.startswith("odometry stale") for k in summary["stopped"])
    assert (out / "commands.csv").is_file() and (out / "replay.png").is_file()
    # Bad input: a non-zero exit and a one-line message.
    assert cli_main(["replay", str(bag), "--model", str(model)]) == 2
    assert "exactly one of --mission" in capsys.readouterr().err
    assert (
        cli_main(["replay", str(tmp_path / "nope.bag"), "--model", str(model), "--goal", "1", "1"])
        == 2
    )
    assert "no such file" in capsys.readouterr().err
    assert cli_main([*args[:4], "--goal", "5", "2", "--scan-topic", "/lidar"]) == 2
    assert "not in the bag" in capsys.readouterr().err


# -- bad bags and mission files: one line naming the file, no traceback ---------------------------
def cli_error(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert cli_main(["replay", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_truncated_or_corrupt_bags_are_one_line_errors(
    model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good1 = write_bag(tmp_path / "rec.bag", ros1=True, with_persons=False)
    good2 = write_bag(tmp_path / "rec2", ros1=False, with_persons=True)
    run = ["--model", str(model), "--goal", "5", "2", "--out", str(tmp_path / "out")]
    cut = tmp_path / "cut.bag"
    cut.write_bytes(good1.read_bytes()[: good1.stat().st_size // 2])
    noise = tmp_path / "noise.bag"
    noise.write_bytes(np.random.default_rng(0).bytes(5000))
    notes = tmp_path / "notes.txt"
    notes.write_text("not a bag")
    cut2 = tmp_path / "cut2"
    cut2.mkdir()
    (cut2 / "metadata.yaml").write_bytes((good2 / "metadata.yaml").read_bytes())
    db = next(good2.glob("*.db3"))
    (cut2 / db.name).write_bytes(db.read_bytes()[: db.stat().st_size // 3])
    broken_meta = tmp_path / "meta"
    broken_meta.mkdir()
    (broken_meta / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    for bag in (cut, noise, notes, cut2, broken_meta, tmp_path / "empty_dir"):
        if bag.name == "empty_dir":
            bag.mkdir()
        err = cli_error(capsys, str(bag), *run)
        assert f"bag {bag}: cannot read it as a ROS 1 or ROS 2 bag" in err


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
def test_a_bag_with_corrupt_records_replays_with_the_bad_messages_dropped(
    model: Path, tmp_path: Path, ros1: bool
) -> None:
    cut: list[int] = []

    def damage(k: int, topic: str, data: Any) -> Any:
        if topic == "/scan" and k % 10 == 4:
            cut.append(k)
            return data[: len(data) // 3]  # a scan cut short
        if topic == "/odom" and k == 30:
            return np.random.default_rng(k).bytes(len(data))  # odometry of random bytes
        return data

    bag = write_bag(tmp_path / ("rec.bag" if ros1 else "rec"), ros1, False, damage)
    goal = {"task": "goto", "goal": {"xy": [5.0, 2.0]}}
    result = replay(bag, model, tmp_path / "out", mission=goal, plot=False)
    assert len(cut) >= 3 and result.dropped >= len(cut)
    assert len(result.rows) == 30  # still one tick per scan record
    bad = [r for r in result.rows if r["reason"].startswith("bad scan: a record")]
    assert len(bad) == len(cut) and result.driving >= 10
    for r in result.rows:
        assert all(math.isfinite(float(r[k])) for k in ("vx", "vy", "w"))
        assert (float(r["vx"]), float(r["w"])) == (0.0, 0.0) or not r["reason"]


@settings(max_examples=8)
@given(st.floats(0.0, 0.999), st.lists(st.integers(0, 2**31), max_size=30))
def test_randomly_damaged_bags_replay_or_fail_naming_the_bag(
    model: Path, tmp_path_factory: pytest.TempPathFactory, keep: float, flips: list[int]
) -> None:
    tmp = tmp_path_factory.mktemp("damaged")
    bag = write_bag(tmp / "rec.bag", ros1=True, with_persons=False)
    raw = bytearray(bag.read_bytes())
    for f in flips:
        raw[f % len(raw)] ^= 0x5A
    bag.write_bytes(bytes(raw[: max(1, int(len(raw) * (1 - keep * (keep > 0.5))))]))
    try:
        replay(
            bag,
            model,
            tmp / "out",
            mission={"task": "goto", "goal": {"xy": [5.0, 2.0]}},
            plot=False,
        )
    except InputError as exc:
        assert str(bag) in str(exc) and "\n" not in str(exc), exc


def test_mission_files_are_read_guarded(
    model: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_bag(tmp_path / "rec.bag", ros1=True, with_persons=False)
    run = [str(bag), "--model", str(model), "--out", str(tmp_path / "out"), "--no-plot"]
    binary = tmp_path / "plan.json"
    binary.write_bytes(b"\xff\xfe{}")
    assert "not UTF-8" in cli_error(capsys, *run, "--mission", str(binary))
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 5000 + "]" * 5000)
    assert "nested" in cli_error(capsys, *run, "--mission", str(deep))
    assert "no such file" in cli_error(capsys, *run, "--mission", str(tmp_path / "nope.json"))
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    assert f"--mission {listed} must hold one JSON object" in cli_error(
        capsys, *run, "--mission", str(listed)
    )
    assert re.search(
        r"--scan-timeout: -1(\.0)? is out of range",
        cli_error(capsys, *run, "--goal", "5", "2", "--scan-timeout", "-1"),
    )
    assert "mission.task" in cli_error(capsys, *run, "--mission", '{"task": "dance"}')
