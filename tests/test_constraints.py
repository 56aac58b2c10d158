"""Constraints: the merged scan, ground-truth failure flags, parsing, random training
constraints and the ``local_map`` observation (apartment map, 10 x 8 m)."""

import math
from typing import Any

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from lim2n.envs import NavEnv
from lim2n.envs.constraints import (
    ConstraintError,
    Mission,
    PotentialObstacle,
    SafetyZone,
    constraint_from_dict,
    constraints_from,
    mission_from,
    vertices,
)
from lim2n.envs.merged_scan import RegionSet, merge_scan

AHEAD = 180  # beam straight ahead (360 beams, beam 0 behind)
FORWARD = np.array([1.0, 0.0])  # full speed, no turn
STILL = np.array([-1.0, 0.0])
# A straight, open stretch of floor: y = 2.5 from x = 4.5 to 7.5 (the tv stand ends at
# y 0.53, the box starts at y 3.5, the glass cabinet at x 9.47).
START = [4.5, 2.5, 0.0]
GOAL = [7.5, 2.5]


def square(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def make_env(**cfg: Any) -> NavEnv:
    return NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}, **cfg})


def goto(goal: list[float] = GOAL, **options: Any) -> dict[str, Any]:
    return {"start": START, "mission": {"task": "goto", "goal": {"xy": goal}}, **options}


def puddle(polygon: list[list[float]]) -> dict[str, Any]:
    return {"kind": "potential_obstacle", "name": "puddle", "margin": 0.0, "polygon": polygon}


def vase(margin: float) -> dict[str, Any]:
    # Footprint 0.35 m beside the path's centre line: the robot (radius 0.2) misses the
    # footprint itself; the margin decides whether it enters the zone.
    return {"kind": "safety_zone", "name": "vase", "margin": margin, "polygon": ON_SIDE_ZONE}


ON_PATH = square(5.5, 2.3, 6.0, 2.7)
BESIDE_PATH = square(5.5, 3.0, 6.0, 3.4)
ON_SIDE_ZONE = square(5.5, 2.85, 6.0, 3.25)


def drive(env: NavEnv, options: dict[str, Any], steps: int = 200) -> list[dict[str, Any]]:
    """Reset with ``options`` and drive straight ahead until the episode ends."""
    env.reset(seed=0, options=options)
    infos = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(FORWARD)
        info["terminated"] = terminated
        info["xy"] = env.robot.position
        infos.append(info)
        if terminated or truncated:
            break
    return infos


# -- 1. the merged scan --------------------------------------------------------------------
def test_merged_scan_sees_told_polygon_the_real_scan_misses() -> None:
    env = make_env()
    env.reset(seed=0, options=goto(constraints=[puddle(square(6.0, 2.2, 6.6, 2.8))]))
    assert env.scan[AHEAD] == pytest.approx(1.5)  # the square's near edge, x = 6.0
    assert env.real_scan[AHEAD] == pytest.approx(9.47 - 4.5)  # the glass cabinet
    assert (env.scan <= env.real_scan).all()
    assert (env.scan < env.real_scan).sum() > 10  # the square covers a fan of beams


def test_without_constraints_merged_scan_is_the_real_scan() -> None:
    env = make_env()
    env.reset(seed=0, options=goto(constraints=[]))
    np.testing.assert_array_equal(env.scan, env.real_scan)
    env.step(FORWARD)
    np.testing.assert_array_equal(env.scan, env.real_scan)


def test_merge_scan_is_elementwise_minimum() -> None:
    env = make_env()
    told = constraints_from([puddle(square(6.0, 2.2, 6.6, 2.8)), vase(0.3)])
    env.reset(seed=0, options=goto(constraints=list(told)))
    segments = RegionSet.of(told).segments
    virtual = env.lidar.scan(env.robot.pose, segments)
    merged = merge_scan(env.real_scan, env.robot.pose, segments, env.lidar)
    np.testing.assert_array_equal(merged, np.minimum(env.real_scan, virtual))
    np.testing.assert_array_equal(merged, env.scan)
    empty = merge_scan(env.real_scan, env.robot.pose, np.zeros((0, 4)), env.lidar)
    np.testing.assert_array_equal(empty, env.real_scan)


def test_safety_zone_is_told_as_footprint_plus_margin() -> None:
    env = make_env()
    # Facing +y from below the zone: the footprint starts at y 2.85, the zone 0.3 m lower.
    options = goto(constraints=[vase(0.3)])
    options["start"] = [5.75, 1.5, math.pi / 2]
    env.reset(seed=0, options=options)
    assert env.scan[AHEAD] == pytest.approx(2.85 - 0.3 - 1.5, abs=1e-6)


# -- 2. failure flags: each fires in a hand-made situation, stays clear in its twin ----------
def test_driving_over_potential_obstacle_is_touching_but_not_the_end() -> None:
    env = make_env()
    infos = drive(env, goto(hazards=[puddle(ON_PATH)]))
    region = Polygon(ON_PATH)
    touching = [region.distance(Point(*i["xy"])) < env.robot.radius for i in infos]
    assert any(touching) and not touching[-1]
    assert [i["cost"] for i in infos] == [1.0 if t else 0.0 for t in touching]
    hazard = env.config.reward.hazard
    assert [i["reward_terms"]["hazard"] for i in infos] == [hazard if t else 0.0 for t in touching]
    first = touching.index(True)
    assert not any(i["touched_potential_obstacle"] for i in infos[:first])
    assert all(i["touched_potential_obstacle"] for i in infos[first:])  # episode-cumulative
    assert not any(i["terminated"] for i in infos[:-1])  # it drove on, over and past it
    last = infos[-1]
    assert last["task_completed"] and not last["is_success"] and not last["collision"]
    assert last["distance_to_goal"] <= env.config.goal_tolerance


def test_potential_obstacle_beside_path_is_not_touched() -> None:
    env = make_env()
    infos = drive(env, goto(hazards=[puddle(BESIDE_PATH)]))
    assert not any(i["touched_potential_obstacle"] for i in infos)
    assert all(i["cost"] == 0.0 for i in infos)
    assert infos[-1]["is_success"]


def test_safety_zone_margin_is_entered() -> None:
    env = make_env()
    infos = drive(env, goto(hazards=[vase(0.3)]))
    region = SafetyZone("vase", Polygon(ON_SIDE_ZONE), 0.3).region
    inside = [region.distance(Point(*i["xy"])) < env.robot.radius for i in infos]
    assert any(inside)
    assert [i["cost"] for i in infos] == [1.0 if t else 0.0 for t in inside]
    assert infos[-1]["entered_safety_zone"] and not infos[-1]["touched_potential_obstacle"]
    assert not any(i["terminated"] for i in infos[:-1])
    assert infos[-1]["task_completed"] and not infos[-1]["is_success"]


def test_safety_zone_with_small_margin_is_not_entered() -> None:
    env = make_env()
    infos = drive(env, goto(hazards=[vase(0.1)]))  # zone edge 0.25 m from the path
    assert not any(i["entered_safety_zone"] for i in infos)
    assert all(i["cost"] == 0.0 for i in infos)
    assert infos[-1]["is_success"]


def test_checkpoint_off_the_path_is_missed_when_the_episode_ends() -> None:
    env = make_env()
    infos = drive(env, goto(checkpoints=[{"name": "hall", "xy": [6.0, 3.5]}]))
    assert not any(i["missed_waypoint"] for i in infos[:-1])  # only known at the end
    last = infos[-1]
    assert last["terminated"] and last["task_completed"]
    assert last["missed_waypoint"] and not last["is_success"]
    assert last["checkpoints_passed"] == 0


def test_checkpoint_on_the_path_is_passed() -> None:
    env = make_env()
    infos = drive(env, goto(checkpoints=[{"name": "hall", "xy": [6.0, 2.5]}]))
    last = infos[-1]
    assert last["checkpoints_passed"] == 1
    assert not last["missed_waypoint"] and last["is_success"]


def test_truncation_with_checkpoints_left_is_a_missed_waypoint() -> None:
    env = make_env(max_steps=5)
    env.reset(seed=0, options=goto(checkpoints=[[6.0, 2.5]]))
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(STILL)
    assert truncated and not terminated
    assert info["missed_waypoint"] and not info["is_success"]


def test_hazard_not_told_still_counts() -> None:
    env = make_env()
    # The carpet (laser-invisible, x 1.6-3.6, y 3.5-4.9): ground truth, not told.
    carpet = env.world.map.object("carpet")
    hazard = puddle(vertices(carpet.shape).tolist())
    options = {"start": [1.0, 4.2, 0.0], "mission": {"goal": {"xy": [5.0, 4.2]}}}
    env.reset(seed=0, options={**options, "constraints": [], "hazards": [hazard]})
    assert env.constraints == () and len(env.hazards) == 1
    np.testing.assert_array_equal(env.scan, env.real_scan)  # the robot is told nothing
    assert env.scan[AHEAD] > 3.0  # and the laser does not see the carpet
    infos = drive(env, {**options, "constraints": [], "hazards": [hazard]})
    assert infos[-1]["touched_potential_obstacle"]
    assert infos[-1]["task_completed"] and not infos[-1]["is_success"]


def test_told_constraint_not_in_the_ground_truth_does_not_count() -> None:
    env = make_env()
    options = goto(constraints=[puddle(ON_PATH)], hazards=[])
    env.reset(seed=0, options=options)
    assert env.scan[AHEAD] == pytest.approx(1.0)  # told: the merged scan sees it
    infos = drive(env, options)
    assert not any(i["touched_potential_obstacle"] or i["cost"] for i in infos)
    assert infos[-1]["is_success"]


def test_hazards_and_checkpoints_default_to_what_is_told() -> None:
    env = make_env()
    told = [puddle(ON_PATH)]
    mission = {"task": "goto", "goal": {"xy": GOAL}, "via": [{"name": "v", "xy": [6.0, 2.5]}]}
    env.reset(seed=0, options={"start": START, "mission": mission, "constraints": told})
    assert env.hazards == env.constraints == constraints_from(told)
    assert env.checkpoints == env.mission.via


# -- 3. parsing the DESIGN.md JSON shapes ---------------------------------------------------
def test_parses_potential_obstacle_and_safety_zone() -> None:
    po = constraint_from_dict(puddle(square(1, 1, 2, 2)))
    assert isinstance(po, PotentialObstacle) and po.name == "puddle"
    assert po.region.area == pytest.approx(1.0)
    zone = constraint_from_dict(
        {"kind": "safety_zone", "name": "vase", "margin": 0.5, "polygon": square(1, 1, 2, 2)}
    )
    assert isinstance(zone, SafetyZone) and zone.margin == 0.5
    assert zone.footprint.area == pytest.approx(1.0)
    assert zone.region.contains(Point(0.6, 1.5)) and not zone.footprint.contains(Point(0.6, 1.5))
    for c in (po, zone):
        assert constraint_from_dict(c.to_dict()) == c  # round trip through JSON shape


def test_parses_mission_shape() -> None:
    data = {
        "task": "goto",
        "vip": None,
        "goal": {"name": "fridge", "xy": [9.0, 6.5]},
        "via": [{"name": "sofa", "xy": [2.0, 5.5]}, {"name": "table", "xy": [4.0, 5.0]}],
        "constraints": [],
        "clarify": None,
    }
    m = mission_from(data)
    assert m.task == "goto" and m.goal == (9.0, 6.5) and m.goal_name == "fridge"
    assert [v.xy for v in m.via] == [(2.0, 5.5), (4.0, 5.0)]
    assert [v.name for v in m.via] == ["sofa", "table"]
    assert mission_from(m.to_dict()) == m
    follow = mission_from({"task": "follow", "vip": 2, "goal": {"name": None, "xy": None}})
    assert follow == Mission("follow", vip=2)
    guide = mission_from({"task": "guide", "vip": 1, "goal": {"xy": [5, 1]}})
    assert guide.vip == 1 and guide.goal == (5.0, 1.0)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (puddle([[0, 0], [1, 0]]), r"puddle\)\.polygon: expected at least 3 \[x, y\] points"),
        (puddle([[0, 0], [1, float("nan")], [1, 1]]), "coordinates must be finite"),
        (puddle([[0, 0], [1, 1], [1, 0], [0, 1]]), "not a simple polygon.*crossing itself"),
        (puddle([[0, 0], [1, 1], [2, 2]]), "not a simple polygon with an area"),
        ({**puddle(square(0, 0, 1, 1)), "kind": "carpet"}, "kind must be .*got 'carpet'"),
        ({**puddle(square(0, 0, 1, 1)), "colour": "red"}, "unknown field 'colour'"),
        ({"kind": "potential_obstacle", "name": "p"}, r"missing polygon"),
        (vase(-0.1), "margin must be between 0 and 5 m"),
        (vase(7.0), "'vase': margin must be between 0 and 5"),
        ({**vase(0.3), "margin": "wide"}, r"margin: expected a number of metres, got 'wide'"),
        ({**vase(0.3), "margin": float("nan")}, r"margin: expected a number"),
        ("puddle", "expected a mapping with kind, name and polygon"),
    ],
)
def test_bad_constraint_is_a_clear_error(data: Any, match: str) -> None:
    with pytest.raises(ConstraintError, match=match):
        constraint_from_dict(data)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"task": "goto", "goal": {"name": "fridge", "xy": None}}, "goto mission needs a goal"),
        ({"task": "follow", "vip": None}, r"follow mission needs the VIP's id \('vip'\)"),
        ({"task": "guide", "goal": {"xy": [1, 1]}}, "guide mission needs a goal and the VIP"),
        ({"task": "fly", "goal": {"xy": [1, 1]}}, "task must be one of .*got 'fly'"),
        ({"task": "goto", "goal": {"xy": [1, 1]}, "speed": 2}, "unknown field 'speed'"),
        ({"task": "goto", "goal": {"xy": [1, float("inf")]}}, r"goal\.xy: expected two finite"),
        ({"task": "follow", "vip": "Robin"}, r"vip: expected an integer id, got 'Robin'"),
        ({"task": "goto", "goal": {"xy": [1, 1]}, "via": [{"xy": [1]}]}, r"via\[0\]\.xy"),
        (
            {"task": "goto", "goal": {"xy": None}, "clarify": "which table?"},
            r"asks for clarification \('which table\?'\)",
        ),
    ],
)
def test_bad_mission_is_a_clear_error(data: Any, match: str) -> None:
    with pytest.raises(ConstraintError, match=match):
        mission_from(data)


def test_constraint_error_is_a_value_error_and_reaches_reset() -> None:
    assert issubclass(ConstraintError, ValueError)
    env = make_env()
    with pytest.raises(ValueError, match=r"reset option constraints\[1\].*unknown field 'size'"):
        env.reset(options=goto(constraints=[puddle(ON_PATH), {**puddle(ON_PATH), "size": 1}]))
    with pytest.raises(ValueError, match=r"reset option mission: .*clarification"):
        env.reset(options={"start": START, "mission": {"goal": GOAL, "clarify": "where?"}})


# -- 4. random training constraints ---------------------------------------------------------
RANDOM = {
    "probability": 1.0,
    "potential_obstacles": [1, 2],
    "safety_zones": [1, 2],
    "via_points": [1, 2],
}


def random_env() -> NavEnv:
    return NavEnv({"constraints": RANDOM, "pedestrians": {"count": 0}})


@pytest.mark.parametrize("seed", range(6))
def test_random_constraints_keep_the_task_feasible(seed: int) -> None:
    env = random_env()
    env.reset(seed=seed)
    assert env.constraints and env.mission.via  # there is something to check
    assert env.hazards == env.constraints and env.checkpoints == env.mission.via
    start, goal = env.robot.position, env.goal
    regions = [c.region for c in env.constraints]
    via = [np.asarray(v.xy) for v in env.mission.via]
    for region in regions:
        for p in (start, goal, *via):
            assert region.distance(Point(*p)) > env.robot.radius
    for p in via:
        assert env.world.is_free(p, env.robot.radius)
    blocked = [vertices(r) for r in regions]
    assert env.world.connected([start, *via, goal], env.robot.radius, blocked)


def test_random_constraints_same_seed_same_constraints() -> None:
    a, b = random_env(), random_env()
    a.reset(seed=11)
    b.reset(seed=11)
    first = [c.to_dict() for c in a.constraints]
    assert first and first == [c.to_dict() for c in b.constraints]
    assert a.mission.via == b.mission.via
    a.reset(seed=12)
    assert [c.to_dict() for c in a.constraints] != first


def test_pinned_episode_gets_no_random_constraints() -> None:
    env = random_env()
    env.reset(seed=0, options={"goal": [8.5, 1.5]})
    assert env.constraints == () and env.hazards == () and env.mission.via == ()
    env.reset(seed=0, options={"mission": {"task": "goto", "goal": {"xy": [8.5, 1.5]}}})
    assert env.constraints == () and env.checkpoints == ()


# -- 5. the local_map observation -----------------------------------------------------------
CELLS = 64 / 3.0  # cells per metre: 64 cells over 2 x 1.5 m


def local_map(start: list[float], **options: Any) -> np.ndarray:
    env = make_env(observation={"types": {"local_map": {}}})
    obs, _ = env.reset(seed=0, options={"start": start, "goal": [8.5, 1.5], **options})
    grid: np.ndarray = obs["local_map"]
    assert grid.shape == (1, 64, 64) and grid.dtype == np.uint8
    assert set(np.unique(grid)) <= {0, 255}
    return np.asarray(grid[0])


def test_local_map_wall_ahead_lies_in_its_row() -> None:
    # The box's near face (x 6.9, y 3.5-4.1) is 0.9 m ahead, 0.3 m either side.
    rows, cols = np.nonzero(local_map([6.0, 3.8, 0.0]))
    assert set(rows) == {math.floor((1.5 - 0.9) * CELLS)}  # row 12
    assert cols.min() == math.floor((1.5 - 0.3) * CELLS)  # 25: 0.3 m left
    assert cols.max() == math.floor((1.5 + 0.3) * CELLS)  # 38: 0.3 m right


def test_local_map_left_is_column_zero_side() -> None:
    # The box is ahead (0.7-1.3 m) and to the left (0.5-1.1 m): upper left quadrant.
    rows, cols = np.nonzero(local_map([6.2, 3.0, 0.0]))
    assert rows.size and rows.max() < 32 and cols.max() < 32
    assert cols.max() == math.floor((1.5 - 0.5) * CELLS)  # the face 0.5 m to the left
    assert rows.max() == math.floor((1.5 - 0.7) * CELLS)  # the face 0.7 m ahead
    # Turned to face +y, the box is 0.5-1.1 m ahead and 0.7-1.3 m to the right.
    rows, cols = np.nonzero(local_map([6.2, 3.0, math.pi / 2]))
    assert rows.max() == math.floor((1.5 - 0.5) * CELLS)  # 21
    assert cols.min() == math.floor((1.5 + 0.7) * CELLS)  # 46


def test_local_map_shows_nothing_beyond_extent() -> None:
    assert not local_map([5.0, 4.0, 0.0]).any()  # the box is 1.9 m ahead
    rows, _ = np.nonzero(local_map([5.5, 4.0, 0.0]))  # now 1.4 m ahead
    assert set(rows) == {math.floor(0.1 * CELLS)}


def test_local_map_shows_told_potential_obstacle() -> None:
    assert not local_map([4.5, 2.5, 0.0]).any()  # open floor
    told = [puddle(square(5.5, 2.2, 6.0, 2.8))]  # 1.0 m ahead
    rows, cols = np.nonzero(local_map([4.5, 2.5, 0.0], constraints=told))
    assert set(rows) == {math.floor(0.5 * CELLS)}
    assert cols.min() == math.floor(1.2 * CELLS) and cols.max() == math.floor(1.8 * CELLS)


def test_sampled_start_and_goal_keep_clear_of_given_constraints() -> None:
    env = NavEnv({"pedestrians": {"count": 0}})
    told = [puddle(square(0.5, 0.5, 5.0, 5.0))]  # about a third of the free floor
    region = Polygon(told[0]["polygon"])
    for seed in range(10):
        env.reset(seed=seed, options={"constraints": told})
        for p in (env.robot.position, env.goal):
            assert region.distance(Point(*p)) > env.robot.radius
