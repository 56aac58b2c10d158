"""``lim2n replay``: a trained policy run on a recorded ROS 1 or ROS 2 bag; CSV and a plot.

The policy sees the recorded scans, odometry and (if recorded) tracked persons through the
same :class:`~lim2n.hw.controller.BridgeController` the ROS 2 node uses, ticking once per
scan, so the stop rules (stale inputs, NaN, a blocked scanner) apply as on the robot. It is
open loop: the recording's robot was driven by someone else, so the commands say what the
policy would have done at each moment, not where it would have gone.

``--map MAP`` is the map the robot was on when it recorded (its Nav2 map YAML, a lim2n map
or a built-in name; ``config``: the one the model's run config names): the ``path`` subgoal
is computed on it, so a model that observes it needs one.

A bag that cannot be read (truncated, corrupt, not a bag at all), a mission file that is not
a plan and a topic that is not in the bag are each a :class:`ReplayError`: one line that
names the file or the option, no traceback. A message in a readable bag that cannot be
decoded or converted is dropped as the node drops it: the robot stops until a good one.

Needs ``pip install 'lim2n[hw]'`` (rosbags, matplotlib).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError, parse_json, read_text
from lim2n.envs.shield import ShieldConfig
from lim2n.envs.static_map import StaticMap
from lim2n.errors import InputError
from lim2n.hw.controller import BridgeController, ControllerConfig, controller_for
from lim2n.hw.messages import (
    PERSON_CONVERTERS,
    header_stamp,
    odometry_from_msg,
    scan_from_msg,
)
from lim2n.hw.observation import Frame

SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOM_TYPE = "nav_msgs/msg/Odometry"
PERSON_TYPES = {
    "spencer_tracking_msgs/msg/TrackedPersons": "spencer",
    "geometry_msgs/msg/PoseArray": "pose_array",
}
COLUMNS = (
    "t",
    "x",
    "y",
    "yaw",
    "v_odom",
    "w_odom",
    "target_x",
    "target_y",
    "goal_distance",
    "min_range",
    "persons",
    "subgoal_bearing",
    "vx",
    "vy",
    "w",
    "reason",
    "safety",
    "monitor",
)
"""CSV columns: time since the bag's start (s), robot pose in map (m, rad), measured speeds,
g^t (map), distance to it, nearest merged-scan range (m), persons tracked, the bearing of
the path subgoal the policy saw (rad, left positive; NaN when it observes none or did not
drive), the command (m/s, m/s, rad/s), why the robot was stopped (empty while driving),
why the safety stop zeroed the linear speed of a driving command (empty: it did not) and
what the people monitor changed (empty: nothing; ``--no-people-monitor`` switches it off)."""


class ReplayError(InputError):
    """A bag, mission or option ``lim2n replay`` cannot use; the message names it."""


def _one_line(exc: BaseException) -> str:
    """``exc``'s message on one line (rosbags quotes YAML errors over several)."""
    return " ".join(str(exc).split()) or type(exc).__name__


@dataclass
class ReplayResult:
    """What a replay wrote and saw."""

    csv_path: Path
    plot_path: Path | None
    rows: list[dict[str, Any]] = field(default_factory=list)
    topics: dict[str, str] = field(default_factory=dict)
    dropped: int = 0
    """Messages of the bag that could not be decoded (a corrupt record), dropped."""
    """Role (scan, odom, persons) -> topic used."""
    scans: np.ndarray | None = None
    """The merged scans the policy saw, (ticks, beams) in m (NaN before the first scan)."""
    map_name: str | None = None
    """The robot's map the path subgoal was computed on (None: the model needs none)."""

    @property
    def driving(self) -> int:
        """Ticks on which the policy drove (not stopped)."""
        return sum(1 for r in self.rows if not r["reason"])


def _import_rosbags() -> Any:
    try:
        from rosbags import highlevel, typesys
    except ImportError as exc:
        raise ImportError(
            "lim2n replay reads bags with rosbags: pip install 'lim2n[hw]' (or pip install rosbags)"
        ) from exc
    return highlevel, typesys


def mission_arg(mission: str | None, goal: Sequence[float] | None) -> dict[str, Any]:
    """The plan from ``--mission`` (a JSON file or JSON text, the ``lim2n parse`` shape) or
    ``--goal x y`` (a goto mission), in the map frame."""
    if (mission is None) == (goal is None):
        raise ReplayError("give exactly one of --mission PLAN.json and --goal X Y")
    if goal is not None:
        xy = [float(v) for v in goal]
        if len(xy) != 2 or not all(math.isfinite(v) for v in xy):
            raise ReplayError(f"--goal needs two finite numbers X Y (m, map frame), got {goal}")
        return {"task": "goto", "goal": {"xy": xy}}
    assert mission is not None
    if mission.lstrip().startswith("{"):
        where, text = "--mission", mission
    else:
        if not Path(mission).exists():
            raise ReplayError(f"--mission {mission}: no such file (or give the JSON itself)")
        try:
            text = read_text(mission, "mission file")
        except ConfigError as exc:
            raise ReplayError(f"--mission {exc}") from None
        where = f"--mission {mission}"
    try:
        plan = parse_json(text, where)
    except ConfigError as exc:
        raise ReplayError(str(exc)) from None
    if not isinstance(plan, dict):
        raise ReplayError(f"{where} must hold one JSON object (a lim2n parse plan)")
    return plan


def _pick(topics: dict[str, str], wanted: str | None, types: Sequence[str], role: str) -> str:
    """The topic for ``role``: the one given, or the only one of a matching type."""
    if wanted is not None:
        if wanted not in topics:
            raise ReplayError(f"{role} topic {wanted!r} is not in the bag; topics: {topics}")
        if topics[wanted] not in types:
            raise ReplayError(f"{role} topic {wanted!r} has type {topics[wanted]}, not {types}")
        return wanted
    found = [t for t, ty in topics.items() if ty in types]
    if len(found) > 1:
        raise ReplayError(
            f"the bag has several {role} topics {found}; pick one with --{role}-topic"
        )
    return found[0] if found else ""


def replay(
    bag: str | Path,
    model: str | Path,
    out: str | Path,
    *,
    mission: dict[str, Any] | str,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    persons_topic: str | None = None,
    persons_frame: Frame = "odom",
    map_to_odom: tuple[float, float, float] = (0.0, 0.0, 0.0),
    laser_yaw: float = 0.0,
    config: ControllerConfig | None = None,
    plot: bool = True,
    map: StaticMap | str | Path | None = None,
) -> ReplayResult:
    """Replay ``bag`` through ``model``; write ``out/commands.csv`` and ``out/replay.png``.
    ``map`` is the robot's map (see the module docstring); a model that observes the path
    subgoal is refused without one (:class:`~lim2n.hw.observation.BridgeError`); a bag that
    cannot be read is a :class:`ReplayError` naming it."""
    highlevel, typesys = _import_rosbags()
    bag = Path(bag)
    if not bag.exists():
        raise ReplayError(f"bag {bag}: no such file or folder")
    out = Path(out)
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    # The bag first: a damaged one is refused before the model is loaded.
    try:
        reader = highlevel.AnyReader([bag], default_typestore=store)
        reader.open()
    except Exception as exc:  # rosbags raises many types (its own, OSError, UnicodeError)
        raise ReplayError(
            f"bag {bag}: cannot read it as a ROS 1 or ROS 2 bag: {_one_line(exc)}"
        ) from None
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        roles = {
            "scan": _pick(topics, scan_topic, [SCAN_TYPE], "scan"),
            "odom": _pick(topics, odom_topic, [ODOM_TYPE], "odom"),
            "persons": _pick(topics, persons_topic, list(PERSON_TYPES), "persons"),
        }
        for role in ("scan", "odom"):
            if not roles[role]:
                raise ReplayError(f"bag {bag} has no {role} topic; its topics: {topics}")
        cfg = dataclasses.replace(config or ControllerConfig(), persons_frame=persons_frame)
        ctl = controller_for(model, cfg, laser_yaw=laser_yaw, map_to_odom=map_to_odom, map=map)
        error = ctl.on_mission(mission)
        if error:
            raise ReplayError(error)
        out.mkdir(parents=True, exist_ok=True)
        result = _run(reader, ctl, roles, topics, out, bag)
    finally:
        with contextlib.suppress(Exception):  # closing a damaged bag may fail too
            reader.close()
    result.topics = {k: v for k, v in roles.items() if v}
    result.map_name = ctl.adapter.map.name if ctl.adapter.map is not None else None
    if plot:
        result.plot_path = write_plot(result, out / "replay.png", ctl)
    return result


def _messages(reader: Any, connections: list[Any], bag: Path) -> Iterator[tuple[Any, int, Any]]:
    """The bag's ``(connection, receive time ns, message)`` in time order; a record that
    cannot be decoded gives ``None`` for the message, and a bag whose records cannot be read
    on is a :class:`ReplayError` naming it and how far it got."""
    count = 0
    it = iter(reader.messages(connections=connections))
    while True:
        try:
            conn, stamp, raw = next(it)
        except StopIteration:
            return
        except Exception as exc:  # a truncated or corrupt bag, whatever rosbags raises
            raise ReplayError(
                f"bag {bag}: corrupt or truncated after {count} messages: {_one_line(exc)}"
            ) from None
        count += 1
        try:
            msg = reader.deserialize(raw, conn.msgtype)
        except Exception:  # one corrupt record: dropped, as the node drops a bad message
            msg = None
        yield conn, int(stamp), msg


def _run(
    reader: Any,
    ctl: BridgeController,
    roles: dict[str, str],
    topics: dict[str, str],
    out: Path,
    bag: Path,
) -> ReplayResult:
    by_topic = {v: k for k, v in roles.items() if v}
    to_persons = (
        PERSON_CONVERTERS[PERSON_TYPES[topics[roles["persons"]]]] if roles["persons"] else None
    )
    connections = [c for c in reader.connections if c.topic in by_topic]
    result = ReplayResult(out / "commands.csv", None)
    scans: list[np.ndarray] = []
    t0: float | None = None
    last_odom = (math.nan, math.nan)
    a = ctl.adapter
    kinds = {"odom": "odometry", "persons": "persons", "scan": "scan"}
    for conn, stamp, msg in _messages(reader, connections, bag):
        now = stamp * 1e-9
        t0 = now if t0 is None else t0
        role = by_topic[conn.topic]
        if msg is None:
            result.dropped += 1
            why = f"bad {kinds[role]}: a record of the bag cannot be decoded"
            ctl.reject(kinds[role], why, now)
        else:
            try:
                if role == "odom":
                    odom = odometry_from_msg(msg)
                    last_odom = (odom.v, odom.w)
                    ctl.on_odometry(odom, now, header_stamp(msg))
                elif role == "persons" and to_persons is not None:
                    ctl.on_persons(to_persons(msg), now, header_stamp(msg))
                elif role == "scan":
                    ctl.on_scan(scan_from_msg(msg), now, header_stamp(msg))
            except InputError as exc:  # a message the converters refuse: as on the robot
                ctl.reject(kinds[role], f"bad {kinds[role]}: {exc}", now)
        if role == "scan":
            ctl.last_observation = None
            cmd = ctl.tick(now)
            target = cmd.target or (math.nan, math.nan)
            r = a.robot
            result.rows.append(
                {
                    "t": now - t0,
                    "x": r.x,
                    "y": r.y,
                    "yaw": r.theta,
                    "v_odom": last_odom[0],
                    "w_odom": last_odom[1],
                    "target_x": target[0],
                    "target_y": target[1],
                    "goal_distance": math.hypot(target[0] - r.x, target[1] - r.y),
                    "min_range": float(a.scan.min()),
                    "persons": len(a.crowd),
                    "subgoal_bearing": _subgoal_bearing(ctl.last_observation),
                    "vx": cmd.vx,
                    "vy": cmd.vy,
                    "w": cmd.w,
                    "reason": cmd.reason,
                    "safety": cmd.safety,
                    "monitor": cmd.monitor,
                }
            )
            scans.append(a.scan.copy() if a.has_scan else np.full(a.lidar.num_beams, np.nan))
    if not result.rows:
        raise ReplayError(f"bag {bag}: no messages on the scan topic {roles['scan']}")
    with result.csv_path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        for row in result.rows:
            writer.writerow(
                {k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()}
            )
    result.scans = np.array(scans)
    return result


def _subgoal_bearing(obs: Any) -> float:
    """The path subgoal's bearing (rad) in an observation, NaN where it has none."""
    if not isinstance(obs, dict) or "path" not in obs:
        return math.nan
    sin, cos = float(obs["path"][0]), float(obs["path"][1])
    return math.atan2(sin, cos)


def write_plot(result: ReplayResult, path: Path, ctl: BridgeController) -> Path:
    """The merged scan, the goal and the commands over time, and the path, as a PNG."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError("the replay plot needs matplotlib: pip install 'lim2n[hw]'") from exc
    rows = result.rows
    t = np.array([r["t"] for r in rows])
    col = {
        k: np.array([r[k] for r in rows], dtype=float)
        for k in COLUMNS
        if k not in ("reason", "safety", "monitor")
    }
    stopped = np.array([bool(r["reason"]) for r in rows])
    scans = result.scans if result.scans is not None else np.zeros((len(rows), 1))
    lidar = ctl.adapter.lidar
    fig = plt.figure(figsize=(12, 8), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, width_ratios=[2.2, 1])
    ax_scan = fig.add_subplot(grid[0, 0])
    ax_goal = fig.add_subplot(grid[1, 0], sharex=ax_scan)
    ax_cmd = fig.add_subplot(grid[2, 0], sharex=ax_scan)
    ax_xy = fig.add_subplot(grid[:, 1])
    deg = np.degrees(lidar.angles)
    extent = (float(t[0]), float(t[-1]) if len(t) > 1 else float(t[0]) + 1.0, deg[0], deg[-1])
    im = ax_scan.imshow(
        scans.T,
        aspect="auto",
        origin="lower",
        extent=extent,
        cmap="viridis_r",
        vmin=0.0,
        vmax=lidar.config.range_max,
    )
    fig.colorbar(im, ax=ax_scan, label="merged range (m)")
    ax_scan.set_ylabel("beam angle (deg, 0 ahead)")
    ax_scan.set_title("merged scan seen by the policy")
    ax_goal.plot(t, col["goal_distance"], label="distance to g^t (m)")
    bearing = np.degrees(
        np.remainder(
            np.arctan2(col["target_y"] - col["y"], col["target_x"] - col["x"]) - col["yaw"] + np.pi,
            2 * np.pi,
        )
        - np.pi
    )
    ax_b = ax_goal.twinx()
    ax_b.plot(t, bearing, color="tab:orange", label="bearing (deg)")
    if np.isfinite(col["subgoal_bearing"]).any():
        sub = np.degrees(col["subgoal_bearing"])
        ax_b.plot(t, sub, ".", color="tab:purple", ms=3, label="path subgoal bearing (deg)")
        ax_b.legend(loc="upper right", fontsize="small")
    ax_b.set_ylabel("bearing of g^t (deg)")
    ax_goal.set_ylabel("distance (m)")
    ax_goal.legend(loc="upper left")
    ax_cmd.plot(t, col["vx"], label="vx cmd (m/s)")
    if np.any(col["vy"] != 0):
        ax_cmd.plot(t, col["vy"], label="vy cmd (m/s)")
    ax_cmd.plot(t, col["w"], label="w cmd (rad/s)")
    ax_cmd.plot(t, col["v_odom"], "--", color="grey", label="v odom (m/s)")
    if np.any(stopped):
        ax_cmd.fill_between(
            t,
            0,
            1,
            where=stopped,
            color="red",
            alpha=0.15,
            step="mid",
            transform=ax_cmd.get_xaxis_transform(),
            label="stopped",
        )
    ax_cmd.set_xlabel("time since bag start (s)")
    ax_cmd.legend(loc="upper right", fontsize="small")
    robot_map = ctl.adapter.map
    if robot_map is not None:
        from matplotlib.collections import LineCollection

        walls = robot_map.segments().reshape(-1, 2, 2)
        ax_xy.add_collection(LineCollection(list(walls), colors="0.55", linewidths=0.8))
        ax_xy.set_title(f"map {robot_map.name}", fontsize="small")
    ax_xy.plot(col["x"], col["y"], label="robot (recorded)")
    ax_xy.plot(col["target_x"], col["target_y"], "x", color="tab:green", label="g^t")
    for seg in ctl.adapter.told_segments:
        ax_xy.plot(seg[[0, 2]], seg[[1, 3]], color="tab:red", lw=1)
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x (m, map)")
    ax_xy.set_ylabel("y (m, map)")
    ax_xy.legend(loc="best", fontsize="small")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(args: Any) -> int:
    """The ``lim2n replay`` command (argparse namespace from :mod:`lim2n.cli`)."""
    plan = mission_arg(args.mission, args.goal)
    if args.rate_hz is not None and not args.rate_hz > 0:
        raise ReplayError("--rate-hz must be > 0")
    try:
        config = ControllerConfig(
            scan_timeout=args.scan_timeout,
            odom_timeout=args.odom_timeout,
            shield=None if getattr(args, "people_monitor", True) else ShieldConfig(enabled=False),
            **({"rate_hz": args.rate_hz} if args.rate_hz else {}),
        )
    except ConfigError as exc:  # names the field: scan_timeout is --scan-timeout
        key, _, rest = str(exc).partition(":")
        raise ReplayError(f"--{key.replace('_', '-')}:{rest}") from None
    result = replay(
        args.bag,
        args.model,
        args.out,
        mission=plan,
        scan_topic=args.scan_topic,
        odom_topic=args.odom_topic,
        persons_topic=args.persons_topic,
        persons_frame=args.persons_frame,
        map_to_odom=tuple(args.map_to_odom),
        laser_yaw=args.laser_yaw,
        config=config,
        plot=not args.no_plot,
        map=args.map,
    )
    reasons: dict[str, int] = {}
    for r in result.rows:
        if r["reason"]:
            reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    summary = {
        "ticks": len(result.rows),
        "driving": result.driving,
        "stopped": reasons,
        "topics": result.topics,
        "map": result.map_name,
        "safety_stops": sum(1 for r in result.rows if r["safety"]),
        "dropped": result.dropped,
        "csv": str(result.csv_path),
        "plot": str(result.plot_path) if result.plot_path else None,
    }
    print(json.dumps(summary))
    return 0
