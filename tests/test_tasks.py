"""Task Mode Processing: point-to-point via points, guiding and following, driven by a
scripted controller that steers to g^t (``env.target``) on the apartment map."""

import math
from typing import Any

import numpy as np
import pytest

from lim2n.envs import NavEnv
from lim2n.envs.constraints import ConstraintError, via_from

STILL = np.array([-1.0, 0.0])  # zero forward speed, zero turn
FORWARD = np.array([1.0, 0.0])


def make_env(**cfg: Any) -> NavEnv:
    return NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}, **cfg})


def steer(env: NavEnv) -> np.ndarray:
    """Turn toward g^t; drive at full speed once roughly facing it, slowly while turning."""
    x, y, theta = env.robot.pose
    tx, ty = env.target
    bearing = math.remainder(math.atan2(ty - y, tx - x) - theta, math.tau)
    return np.array([1.0 if abs(bearing) < 0.5 else -0.5, float(np.clip(2 * bearing, -1, 1))])


def run(env: NavEnv, steps: int) -> list[dict[str, Any]]:
    """Drive with :func:`steer` until the episode ends; each info gets g^t and the end flag."""
    infos = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(steer(env))
        info["target"] = tuple(env.target.tolist())
        info["done"] = terminated or truncated
        infos.append(info)
        if info["done"]:
            break
    return infos


def changes(values: list[Any]) -> list[Any]:
    """``values`` with consecutive repeats dropped."""
    return [v for i, v in enumerate(values) if i == 0 or values[i - 1] != v]


# -- 6. point-to-point with via points ------------------------------------------------------
# Start (3, 2.5) facing +x; the goal (5, 2.5) lies on the way to via 1 (7, 2.5), then via 2
# (7, 1.5): the episode must not end when the robot first drives over the goal.
VIA_MISSION = {
    "task": "goto",
    "goal": {"name": "tv", "xy": [5.0, 2.5]},
    "via": [{"name": "a", "xy": [7.0, 2.5]}, {"name": "b", "xy": [7.0, 1.5]}],
}


def test_goto_targets_via_points_in_order_then_goal() -> None:
    env = make_env()
    _, info = env.reset(seed=0, options={"start": [3.0, 2.5, 0.0], "mission": VIA_MISSION})
    assert tuple(env.target) == (7.0, 2.5) and info["waypoints_passed"] == 0
    infos = run(env, 400)
    assert changes([i["target"] for i in infos]) == [(7.0, 2.5), (7.0, 1.5), (5.0, 2.5)]
    assert changes([i["waypoints_passed"] for i in infos]) == [0, 1, 2]
    last = infos[-1]
    assert last["task_completed"] and last["is_success"] and last["task"] == "goto"
    assert last["checkpoints_passed"] == 2 and not last["missed_waypoint"]


def test_goto_does_not_complete_at_goal_before_via_points() -> None:
    env = make_env()
    env.reset(seed=0, options={"start": [3.0, 2.5, 0.0], "mission": VIA_MISSION})
    infos = run(env, 400)
    at_goal = [math.dist(p, (5.0, 2.5)) <= env.config.goal_tolerance for p in env.trail[1:]]
    early = [k for k, here in enumerate(at_goal) if here]
    assert early[0] < 40  # drove over the goal on the way to via 1 ...
    assert infos[early[0]]["waypoints_passed"] == 0 and not infos[early[0]]["done"]
    assert not any(i["task_completed"] for i in infos[:-1])  # ... and completed only at the end
    assert infos[-1]["waypoints_passed"] == 2


def test_passing_a_via_point_pays_the_waypoint_reward() -> None:
    env = make_env()
    env.reset(seed=0, options={"start": [3.0, 2.5, 0.0], "mission": VIA_MISSION})
    infos = run(env, 400)
    paid = [i for i, inf in enumerate(infos) if inf["reward_terms"]["waypoint"]]
    counts = [0] + [i["waypoints_passed"] for i in infos]
    passed = [k for k in range(len(infos)) if counts[k + 1] > counts[k]]
    assert paid == passed and len(paid) == 2
    for i in paid:
        assert infos[i]["reward_terms"]["waypoint"] == env.config.reward.waypoint
        assert infos[i]["reward_terms"]["progress"] == 0.0  # g^t moved: no jump in progress


def test_mission_via_points_use_configured_via_radius() -> None:
    env = make_env(task={"via_radius": 0.2})
    mission = {"task": "goto", "goal": {"xy": [7.5, 2.5]}, "via": [{"xy": [6.0, 2.9]}]}
    env.reset(seed=0, options={"start": [4.5, 2.5, 0.0], "mission": mission})
    assert env.mission.via[0].radius == 0.2
    assert env.checkpoints[0].radius == 0.2
    passed = False
    for _ in range(30):  # straight along y = 2.5: never within 0.2 m of (6.0, 2.9)
        _, _, _, _, info = env.step(FORWARD)
        passed |= info["waypoints_passed"] > 0
    assert not passed


def _passed_at(env: NavEnv, via: tuple[float, float], steps: int) -> float:
    """Drive straight ahead; the robot's distance to ``via`` when g^t moved on from it."""
    for _ in range(steps):
        _, _, _, _, info = env.step(FORWARD)
        if info["waypoints_passed"]:
            return math.dist(env.robot.position, via)
    raise AssertionError("the via point was never passed")


def test_via_point_is_reached_close_or_at_the_closest_approach() -> None:
    env = make_env()
    assert env.config.task.via_reach < env.config.task.via_radius
    ahead = {"task": "goto", "goal": {"xy": [8.0, 2.5]}, "via": [{"xy": [6.0, 2.5]}]}
    env.reset(seed=0, options={"start": [4.0, 2.5, 0.0], "mission": ahead})
    # Straight at it: g^t holds until via_reach, not at the edge of the passing radius.
    assert _passed_at(env, (6.0, 2.5), 60) <= env.config.task.via_reach
    beside = {"task": "goto", "goal": {"xy": [8.0, 2.5]}, "via": [{"xy": [6.0, 2.9]}]}
    env.reset(seed=0, options={"start": [4.0, 2.5, 0.0], "mission": beside})
    # 0.4 m to the side: never within via_reach, so it moves on where it came closest.
    assert _passed_at(env, (6.0, 2.9), 60) == pytest.approx(0.4, abs=0.03)
    assert abs(env.robot.x - 6.0) < 0.1


def test_via_reach_must_be_positive() -> None:
    with pytest.raises(ValueError, match="via_reach must be > 0"):
        make_env(task={"via_reach": 0.0})


def test_via_point_with_unknown_field_is_an_error() -> None:
    with pytest.raises(ConstraintError, match="unknown field 'colour'"):
        via_from([{"name": "a", "xy": [1.0, 2.0], "colour": "red"}])


def test_via_point_with_negative_radius_is_an_error() -> None:
    with pytest.raises(ConstraintError, match="radius"):
        via_from([{"name": "a", "xy": [1.0, 2.0], "radius": -1.0}])


# -- 7. guiding -----------------------------------------------------------------------------
# An open stretch along y = 2.2 (the armchair reaches y 1.72, the box starts at y 3.5).
GUIDE = {"task": "guide", "vip": 5, "goal": {"xy": [7.5, 2.2]}}


def guide_env(vip_xy: list[float], mission: dict[str, Any] = GUIDE) -> tuple[NavEnv, int]:
    env = make_env()
    vip = {"id": 5, "position": vip_xy, "speed": 0.6}
    options = {"start": [3.5, 2.2, 0.0], "mission": mission, "pedestrians": [vip]}
    env.reset(seed=0, options=options)
    return env, env.crowd.index_of(5)


def test_guide_leads_toward_goal_while_vip_is_near() -> None:
    env, _ = guide_env([2.6, 2.2])  # 0.9 m behind the robot
    _, _, _, _, info = env.step(STILL)
    assert info["guide_leading"] and info["task"] == "guide"
    np.testing.assert_array_equal(env.target, [7.5, 2.2])


def test_guide_fetches_the_vip_first_when_it_starts_far() -> None:
    env, slot = guide_env([1.5, 2.2])  # 2.0 m away: beyond guide_near
    assert not env.task.info()["guide_leading"]
    np.testing.assert_array_equal(env.target, env.crowd.positions[slot])


def test_guide_turns_back_for_vip_left_behind_then_leads_again() -> None:
    env, slot = guide_env([2.6, 2.2])
    cfg = env.config.task
    env.crowd.positions[slot] = [0.6, 2.2]  # 2.9 m behind: past guide_far
    _, _, _, _, info = env.step(STILL)
    assert info["vip_distance"] > cfg.guide_far and not info["guide_leading"]
    np.testing.assert_array_equal(env.target, env.crowd.positions[slot])
    infos = run(env, 200)
    flip = next(k for k, i in enumerate(infos) if i["guide_leading"])
    assert infos[flip]["vip_distance"] <= cfg.guide_near
    assert all(i["vip_distance"] > cfg.guide_near for i in infos[:flip])
    # Until then g^t is the VIP wherever it stands or walks.
    assert all(i["target"] != (7.5, 2.2) for i in infos[:flip])
    assert infos[flip]["target"] == (7.5, 2.2)  # forward again
    assert not any(i["collision"] for i in infos[: flip + 1])


def test_guide_keeps_leading_between_near_and_far() -> None:
    env, slot = guide_env([2.6, 2.2])
    cfg = env.config.task
    env.crowd.positions[slot] = [1.2, 2.2]  # 2.3 m: between guide_near and guide_far
    for _ in range(5):
        _, _, _, _, info = env.step(STILL)
        assert cfg.guide_near < info["vip_distance"] < cfg.guide_far
        assert info["guide_leading"]


def test_guided_vip_stands_beyond_follow_range() -> None:
    env, slot = guide_env([2.6, 2.2])
    env.crowd.positions[slot] = [0.9, 2.2]  # 2.6 m: past guide_far, the robot has lost it
    before = env.crowd.positions[slot].copy()
    for _ in range(20):
        env.step(STILL)
        assert not env.task.leading  # the robot turns back for it
        assert env.crowd.speeds[slot] == 0.0
    assert math.dist(env.crowd.positions[slot], before) < 0.02


def test_guided_vip_keeps_after_a_leading_robot_up_to_guide_far() -> None:
    """Between vip_follow_range (2.0 m) and guide_far (2.5 m) the robot still leads; the VIP
    must come along, or a robot waiting at the goal and a VIP waiting for it deadlock."""
    env, slot = guide_env([2.6, 2.2])
    assert env.task.leading
    env.crowd.positions[slot] = [1.2, 2.2]  # 2.3 m: beyond vip_follow_range, within guide_far
    env.step(STILL)
    assert env.task.leading and env.crowd.speeds[slot] > 0.0
    for _ in range(20):
        env.step(STILL)
    assert env.task.vip_distance() < 2.0


def test_guided_vip_walks_after_robot_when_close() -> None:
    env, slot = guide_env([2.6, 2.2])
    before = env.crowd.positions[slot].copy()
    near = env.config.task.follow_band[0]
    walked = 0
    for _ in range(20):
        env.step(FORWARD)
        d = env.task.vip_distance()
        assert d <= env.config.task.vip_follow_range
        if env.crowd.speeds[slot] > 0:
            walked += 1
            # It walks to a spot `near` m behind the robot, not into the robot.
            goal = env.crowd.goals[slot]
            assert math.dist(goal, env.robot.position) == pytest.approx(near)
            assert env.crowd.speeds[slot] == pytest.approx(0.6)
    assert walked > 10
    assert env.crowd.positions[slot][0] - before[0] > 0.25  # it came along in +x


def test_guide_episode_completes_with_vip_near_goal() -> None:
    mission = {**GUIDE, "via": [{"name": "hall", "xy": [5.5, 2.0]}]}
    env, slot = guide_env([2.6, 2.2], mission)
    infos = run(env, 400)
    last = infos[-1]
    assert last["task_completed"] and last["is_success"]
    assert last["waypoints_passed"] == 1 and not last["missed_waypoint"]
    assert last["distance_to_goal"] <= env.config.goal_tolerance
    vip_to_goal = math.dist(env.crowd.positions[slot], (7.5, 2.2))
    assert vip_to_goal <= env.config.task.guide_arrival
    assert not any(i["collision"] for i in infos)


# -- 8. following ---------------------------------------------------------------------------
# The VIP walks 1 m ahead of the robot along y 2.5 and then to (8.5, 2.0), and stops there.
FOLLOW_VIP = {
    "id": 3,
    "position": [4.0, 2.5],
    "route": [[6.0, 2.5], [8.5, 2.0]],
    "loop": False,
    "speed": 0.5,
}


def follow_env() -> NavEnv:
    env = make_env()
    options = {"start": [3.0, 2.5, 0.0], "mission": {"task": "follow", "vip": 3}}
    env.reset(seed=0, options={**options, "pedestrians": [FOLLOW_VIP]})
    return env


def test_follow_target_sits_behind_vip_at_follow_distance() -> None:
    env = follow_env()
    d = env.config.task.follow_distance
    np.testing.assert_allclose(env.target, [4.0 - d, 2.5])
    np.testing.assert_array_equal(env.goal, [8.5, 2.0])  # where the VIP is going


def test_follow_lead_puts_the_target_behind_where_the_vip_will_be() -> None:
    env = make_env(task={"follow_lead": 1.0})
    options = {"start": [3.0, 2.5, 0.0], "mission": {"task": "follow", "vip": 3}}
    env.reset(seed=0, options={**options, "pedestrians": [FOLLOW_VIP]})
    for _ in range(5):  # the VIP gets going
        env.step(STILL)
    slot = env.crowd.index_of(3)
    ahead = env.crowd.positions[slot] + 1.0 * env.crowd.velocities[slot]
    assert np.hypot(*env.crowd.velocities[slot]) > 0.1
    away = env.robot.position - ahead
    expected = ahead + away / np.hypot(*away) * env.config.task.follow_distance
    np.testing.assert_allclose(env.target, expected)
    still = make_env(task={"follow_lead": 0.0})
    still.reset(seed=0, options={**options, "pedestrians": [FOLLOW_VIP]})
    for _ in range(5):
        still.step(STILL)
    assert math.dist(still.target, env.target) > 0.2  # the lead moved it on


def test_follow_catchup_pulls_the_target_toward_a_vip_the_robot_lags() -> None:
    options = {"start": [2.0, 2.5, 0.0], "mission": {"task": "follow", "vip": 3}}
    targets = {}
    for gain in (0.0, 1.0, 10.0):
        env = make_env(task={"follow_lead": 0.0, "follow_catchup": gain})
        env.reset(seed=0, options={**options, "pedestrians": [FOLLOW_VIP]})
        targets[gain] = env.target
    # 2 m behind the VIP at [4, 2.5]: 0.9 m past follow_distance (1.1 m).
    np.testing.assert_allclose(targets[0.0], [4.0 - 1.1, 2.5])
    np.testing.assert_allclose(targets[1.0], [4.0 - (1.1 - 0.9), 2.5])
    np.testing.assert_allclose(targets[10.0], [4.0, 2.5])  # at most onto the VIP
    # With the lead, g^t comes no nearer the led point than the lead: onto the VIP at most.
    led = make_env(task={"follow_lead": 1.0, "follow_catchup": 10.0})
    led.reset(seed=0, options={**options, "pedestrians": [FOLLOW_VIP]})
    for _ in range(5):  # the VIP gets going
        led.step(STILL)
    slot = led.crowd.index_of(3)
    assert np.hypot(*led.crowd.velocities[slot]) > 0.1
    assert math.dist(led.target, led.crowd.positions[slot]) < 0.05
    # Within follow_distance the gain changes nothing.
    near = make_env(task={"follow_lead": 0.0, "follow_catchup": 3.0})
    near.reset(seed=0, options={**options, "start": [3.2, 2.5, 0.0], "pedestrians": [FOLLOW_VIP]})
    np.testing.assert_allclose(near.target, [4.0 - 1.1, 2.5])


def test_follow_holds_band_and_completes_when_vip_arrives() -> None:
    env = follow_env()
    lo, hi = env.config.task.follow_band
    infos = run(env, 400)
    last = infos[-1]
    assert last["task_completed"] and last["is_success"] and last["task"] == "follow"
    assert last["follow_band_fraction"] >= 0.6
    in_band = [lo <= i["vip_distance"] <= hi for i in infos]
    assert last["follow_band_fraction"] == pytest.approx(np.mean(in_band))
    assert [i["in_follow_band"] for i in infos] == in_band
    assert not any(i["collision"] for i in infos)
    assert min(i["vip_distance"] for i in infos) > env.robot.radius + 0.25
    vip = env.crowd.positions[env.crowd.index_of(3)]
    assert math.dist(vip, (8.5, 2.0)) <= env.config.task.vip_arrival
    assert not any(i["task_completed"] for i in infos[:-1])


def test_follow_is_not_a_success_when_robot_stays_behind() -> None:
    env = follow_env()
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(STILL)
        if terminated or truncated:
            break
    assert info["task_completed"] and not info["is_success"]
    assert info["follow_band_fraction"] < env.config.task.follow_success_fraction


@pytest.mark.parametrize("task", ["follow", "guide"])
def test_mission_with_absent_vip_names_the_id(task: str) -> None:
    env = make_env()
    mission = {"task": task, "vip": 9, "goal": {"xy": [7.5, 2.5]}}
    peds = [{"id": 3, "position": [5.0, 2.5]}]
    with pytest.raises(ValueError, match=r"mission names VIP 9.*ids: \[3\]"):
        env.reset(
            seed=0, options={"start": [3.0, 2.5, 0.0], "mission": mission, "pedestrians": peds}
        )


@pytest.mark.parametrize(
    ("policy", "see_robot"),
    [
        ("sfm", True),
        pytest.param(
            "sfm",
            False,
        ),
        pytest.param(
            "orca",
            False,
        ),
    ],
)
def test_guided_vip_does_not_walk_into_a_waiting_robot(policy: str, see_robot: bool) -> None:
    env = make_env(pedestrians={"count": 0, "see_robot": see_robot})
    vip = {"id": 5, "position": [2.6, 2.2], "speed": 0.6, "policy": policy}
    options = {"start": [3.5, 2.2, 0.0], "mission": GUIDE, "pedestrians": [vip]}
    env.reset(seed=0, options=options)
    for _ in range(50):
        _, _, terminated, _, info = env.step(STILL)
        assert not info["collision"]
        assert not terminated


def test_follow_goal_without_route_is_fixed_for_the_episode() -> None:
    env = make_env(pedestrians={"count": 0, "goal_timeout": 0.5})  # new goal after 0.5 s
    vip = {"id": 3, "position": [4.0, 2.5], "speed": 0.5}  # no route: a random goal
    options = {"start": [3.0, 2.5, 0.0], "mission": {"task": "follow", "vip": 3}}
    env.reset(seed=0, options={**options, "pedestrians": [vip]})
    goal = env.goal.copy()
    slot = env.crowd.index_of(3)
    for _ in range(10):
        env.step(STILL)
    assert not np.array_equal(env.crowd.goals[slot], goal)  # the VIP has a new goal
    np.testing.assert_array_equal(env.goal, goal)
