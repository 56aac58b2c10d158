"""The people monitor (lim2n.envs.shield): what it lets through, and the env running it."""

from __future__ import annotations

import numpy as np
import pytest

from lim2n.config import ConfigError
from lim2n.envs.nav_env import NavEnv
from lim2n.envs.robot import RobotConfig, make_robot
from lim2n.envs.shield import ShieldConfig, candidates, predict, shield_command

ROBOT = RobotConfig()
ON = ShieldConfig(enabled=True)
NOBODY = np.zeros((0, 2))


def monitor(command, people_xy, people_v, velocity=(0.6, 0.0, 0.0), scan=NOBODY, cfg=ON):
    people_xy = np.asarray(people_xy, float).reshape(-1, 2)
    return shield_command(
        cfg,
        ROBOT,
        (0.0, 0.0, 0.0),
        velocity,
        command,
        people_xy,
        np.asarray(people_v, float).reshape(-1, 2),
        np.full(len(people_xy), 0.25),
        scan,
        0.1,
    )


def test_config_is_checked():
    with pytest.raises(ConfigError, match="start at 1"):
        ShieldConfig(scales=(0.5, 1.0))
    with pytest.raises(ConfigError, match="start at 1"):
        ShieldConfig(scales=(0.5, 0.0))  # without 1, anyone anywhere would slow the robot
    with pytest.raises(ConfigError, match="start at 1"):
        ShieldConfig(scales=(1.0, 1.0))
    with pytest.raises(ConfigError, match=r"in \[0, 1\]"):
        ShieldConfig(scales=(1.5, 0.0))
    with pytest.raises(ConfigError, match="expected a list of numbers"):
        ShieldConfig(scales=0.5)
    with pytest.raises(ConfigError, match="expected a list of numbers"):
        ShieldConfig(turns=("left",))
    with pytest.raises(ConfigError, match=r"fractions of robot\.w_max"):
        ShieldConfig(turns=(2.0,))
    with pytest.raises(ConfigError, match=r"shield\.horizon"):
        ShieldConfig(horizon=-1.0)


def test_nobody_about_or_out_of_the_way_changes_nothing():
    assert monitor((0.6, 0.0, 0.3), NOBODY, NOBODY) == ((0.6, 0.0, 0.3), "")
    # A person 3 m to the side, walking away: the command goes through as it is.
    assert monitor((0.6, 0.0, 0.0), [[0.0, 3.0]], [[0.0, 0.5]]) == ((0.6, 0.0, 0.0), "")
    # A person ahead walking away faster than the robot drives.
    assert monitor((0.6, 0.0, 0.0), [[1.0, 0.0]], [[1.0, 0.0]])[1] == ""


def test_a_person_in_the_way_slows_or_turns_the_robot():
    command, did = monitor((0.6, 0.0, 0.0), [[1.2, 0.0]], [[0.0, 0.0]])
    assert did in ("slowed", "turned")
    # Whatever it picked keeps the margin over the horizon.
    steps = round(ON.horizon / 0.1)
    path = predict(ROBOT, (0.0, 0.0, 0.0), (0.6, 0.0, 0.0), np.array([command]), steps, 0.1)
    assert np.hypot(path[0, :, 0] - 1.2, path[0, :, 1]).min() - 0.45 >= ON.margin


def test_only_slowing_when_turns_are_off():
    cfg = ShieldConfig(enabled=True, turns=())
    command, did = monitor((0.6, 0.0, 0.4), [[1.2, 0.0]], [[0.0, 0.0]], cfg=cfg)
    assert did == "slowed" and command[0] < 0.6
    assert command[1:] == (0.0, 0.4)  # the policy's turn rate kept


def test_a_turn_aside_keeps_off_the_scan_and_away_from_the_person():
    # A person walking at the robot head-on: stopping is not enough, it steps aside.
    ahead, coming = [[1.5, 0.0]], [[-1.0, 0.0]]
    command, did = monitor((0.6, 0.0, 0.0), ahead, coming)
    assert did == "turned" and command[2] != 0.0
    # With a wall of scan points all along the right, it turns left.
    right = np.stack([np.linspace(-1, 3, 81), np.full(81, -0.45)], 1)
    command, did = monitor((0.6, 0.0, 0.0), ahead, coming, scan=right)
    assert did == "turned" and command[2] > 0.0
    # With the wall on the left, right.
    command, did = monitor((0.6, 0.0, 0.0), ahead, coming, scan=right * [1, -1])
    assert did == "turned" and command[2] < 0.0
    # A person ahead and a little to the left: the turn is to the right, away from them.
    command, did = monitor((0.6, 0.0, 0.0), [[1.5, 0.2]], coming)
    assert did == "turned" and command[2] < 0.0


def test_a_person_closing_from_behind_does_not_freeze_the_robot():
    # Nothing keeps the margin; stopping is the worst choice, so the robot keeps moving.
    command, _ = monitor((0.6, 0.0, 0.0), [[-0.6, 0.0]], [[1.2, 0.0]])
    assert command[0] > 0.0


def test_non_finite_people_are_refused_not_passed_as_safe():
    with pytest.raises(ValueError, match="people velocities must be finite"):
        monitor((0.6, 0.0, 0.0), [[0.8, 0.0]], [[np.nan, 0.0]])
    with pytest.raises(ValueError, match="people positions must be finite"):
        monitor((0.6, 0.0, 0.0), [[np.inf, 0.0]], [[0.0, 0.0]])


def test_candidates_start_with_the_policys_turn_rate():
    rows, scales = candidates(ON, ROBOT, (0.4, 0.0, 0.2))
    own = len(ON.scales)
    assert rows[:own].tolist() == [[0.4 * s, 0.0, 0.2] for s in ON.scales]
    assert scales[:own].tolist() == list(ON.scales)
    moving = [s for s in ON.scales if s > 0]
    assert len(rows) == own + len(ON.turns) * len(moving)
    assert rows[own].tolist() == [moving[0] * ROBOT.v_max, 0.0, ON.turns[0] * ROBOT.w_max]


@pytest.mark.parametrize("kind", ["unicycle", "holonomic"])
def test_action_of_inverts_twist(kind):
    robot = make_robot(RobotConfig(kind=kind, v_min=-0.3))
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, robot.action_space().shape)
        assert robot.action_of(robot.twist(a)) == pytest.approx(a)


def _head_on(shield: bool, monitor_reward: float = 0.0) -> tuple[bool, list[dict]]:
    env = NavEnv(
        {
            "randomize_obstacles": False,
            "pedestrians": {"count": 0},
            "shield": {"enabled": shield},
            "reward": {"monitor": monitor_reward},
        }
    )
    env.reset(
        seed=0,
        options={
            "start": [2.6, 2.0, 0.0],
            "goal": [6.0, 2.0],
            "pedestrians": [{"id": 1, "position": [3.9, 2.0], "speed": 0.0}],
        },
    )
    infos = []
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0]))  # full ahead
        infos.append(info)
        if terminated or truncated:
            break
    return infos[-1]["collision_pedestrian"], infos


def test_the_env_keeps_a_robot_driving_at_a_person_off_them():
    hit, infos = _head_on(shield=False)
    assert hit  # without the monitor, full ahead meets the person
    assert all(i["shield"] == "" for i in infos)
    assert infos[0]["executed_action"] == [1.0, 0.0]
    hit, infos = _head_on(shield=True)
    assert not hit
    changed = [i for i in infos if i["shield"]]
    assert changed and all(i["executed_action"] != [1.0, 0.0] for i in changed)
    assert all(i["executed_action"] == [1.0, 0.0] for i in infos if not i["shield"])


def test_a_bad_action_is_still_refused_with_the_monitor_on():
    env = NavEnv({"pedestrians": {"count": 2}, "shield": {"enabled": True}})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))


def test_the_monitor_reward_is_paid_on_the_steps_it_changed():
    _, infos = _head_on(shield=True, monitor_reward=-0.5)
    paid = [i["reward_terms"]["monitor"] for i in infos]
    assert paid == [-0.5 if i["shield"] else 0.0 for i in infos]
    assert -0.5 in paid
    _, infos = _head_on(shield=True)  # off by default
    assert all(i["reward_terms"]["monitor"] == 0.0 for i in infos)


def test_a_contact_says_who_closed_the_gap():
    hit, infos = _head_on(shield=False)  # the robot drives full ahead at a person standing
    assert hit
    robot, person = infos[-1]["pedestrian_contact"]
    assert robot > 0.3 and person == pytest.approx(0.0)
    assert all(i["pedestrian_contact"] == [0.0, 0.0] for i in infos[:-1])


def test_a_person_walking_into_a_standing_robot_closed_the_gap():
    # A walker that does not see the robot (CrowdNav's invisible robot) walks straight on.
    env = NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0, "see_robot": False}})
    walker = {"id": 1, "position": [4.6, 2.0], "goal": [1.0, 2.0], "speed": 1.0}
    env.reset(
        seed=0, options={"start": [2.6, 2.0, 0.0], "goal": [6.0, 2.0], "pedestrians": [walker]}
    )
    for _ in range(60):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0]))  # stand still
        if terminated or truncated:
            break
    assert info["collision_pedestrian"]
    robot, person = info["pedestrian_contact"]
    assert robot == pytest.approx(0.0) and person > 0.3


def test_people_contacts_splits_by_who_closed_the_gap(tmp_path, capsys):
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).parents[1] / "benchmarks" / "people_contacts.py"
    spec = importlib.util.spec_from_file_location("people_contacts", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    base = {"scenario": "crowd", "method": "lim2n"}
    episodes = [
        {
            **base,
            "collision_pedestrian": True,
            "contact_robot_closing": 0.5,
            "contact_person_closing": 0.1,
        },
        {
            **base,
            "collision_pedestrian": True,
            "contact_robot_closing": -0.2,
            "contact_person_closing": 0.6,
        },
        {**base, "collision_pedestrian": True},  # a run older than the contact fields
        {**base, "collision_pedestrian": False},
    ]
    row = module.split(episodes)[("crowd", "lim2n")]
    assert (row["episodes"], row["people"], row["robot"], row["person"], row["away"]) == (
        4,
        3,
        1,
        1,
        1,
    )
    assert row["unknown"] == 1
    (tmp_path / "episodes.json").write_text(json.dumps(episodes))
    assert module.main([str(tmp_path)]) == 0
    assert "| crowd | lim2n | 4 | 3 (75%) | 50% | 50% | 50% |" in capsys.readouterr().out
    (tmp_path / "episodes.json").write_text("{")
    assert module.main([str(tmp_path)]) == 2


BACK = ShieldConfig(enabled=True, reverse=0.3)


def test_backing_up_is_checked_against_the_robot_and_the_scan():
    from lim2n.envs.config import EnvConfig

    with pytest.raises(ConfigError, match=r"shield\.reverse"):
        ShieldConfig(reverse=-0.1)
    with pytest.raises(ConfigError, match=r"at most robot\.v_max"):
        EnvConfig.load({"shield": {"reverse": 0.8}})
    with pytest.raises(ConfigError, match="sees behind"):
        EnvConfig.load({"shield": {"reverse": 0.3}, "lidar": {"fov": 4.7, "num_beams": 270}})
    assert EnvConfig.load({"shield": {"reverse": 0.3}}).shield.reverse == 0.3


def test_candidates_back_up_only_when_asked():
    rows, scales = candidates(BACK, ROBOT, (0.4, 0.0, 0.2))
    forward = len(candidates(ON, ROBOT, (0.4, 0.0, 0.2))[0])
    back = rows[forward:]
    assert len(back) and np.all(back[:, 0] < 0) and np.all(scales[forward:] < 0)
    assert back[:, 0].min() == pytest.approx(-0.3)  # never faster than shield.reverse


def test_a_robot_that_may_back_up_backs_away_from_a_person_it_cannot_pass():
    # A person walking fast at a robot that stands in a corridor (walls 0.45 m each side):
    # no forward step keeps the margin; backing away keeps the largest gap.
    walls = np.concatenate(
        [np.stack([np.linspace(-3, 3, 121), np.full(121, y)], 1) for y in (-0.45, 0.45)]
    )
    ahead, coming = [[1.6, 0.0]], [[-0.8, 0.0]]
    command, did = monitor((0.6, 0.0, 0.0), ahead, coming, velocity=(0.0, 0.0, 0.0), scan=walls)
    assert did != "backed" and command[0] >= 0.0
    command, did = monitor(
        (0.6, 0.0, 0.0), ahead, coming, velocity=(0.0, 0.0, 0.0), scan=walls, cfg=BACK
    )
    assert did == "backed" and command[0] < 0.0
    # A wall right behind: the step back is not taken.
    behind = np.stack([np.full(21, -0.3), np.linspace(-0.45, 0.45, 21)], 1)
    command, did = monitor(
        (0.6, 0.0, 0.0),
        ahead,
        coming,
        velocity=(0.0, 0.0, 0.0),
        scan=np.concatenate([walls, behind]),
        cfg=BACK,
    )
    assert did != "backed" and command[0] >= 0.0
    # Where a forward step aside keeps the margin, the robot does not back up.
    command, did = monitor((0.6, 0.0, 0.0), [[1.5, 0.0]], [[-1.0, 0.0]], cfg=BACK)
    assert did == "turned" and command[0] > 0.0


@pytest.mark.parametrize("kind", ["unicycle", "holonomic"])
def test_drive_takes_a_twist_within_the_base_limits(kind):
    robot = make_robot(RobotConfig(kind=kind))
    robot.reset((0.0, 0.0, 0.0))
    for _ in range(20):
        robot.drive((-5.0, 0.0, 9.0), 0.1)  # beyond every limit
    assert robot.v == pytest.approx(-ROBOT.v_max) and robot.w == pytest.approx(ROBOT.w_max)
    with pytest.raises(ValueError, match="twist must be finite"):
        robot.drive((np.nan, 0.0, 0.0), 0.1)
    # step(action) is drive(twist(action)): the same state either way.
    a, b = make_robot(RobotConfig(kind=kind)), make_robot(RobotConfig(kind=kind))
    a.reset((0.0, 0.0, 0.0))
    b.reset((0.0, 0.0, 0.0))
    action = np.array([0.3, -0.4, 0.2][: a.action_space().shape[0]])
    for _ in range(5):
        a.step(action, 0.1)
        b.drive(b.twist(action), 0.1)
    assert a.pose == b.pose and (a.v, a.vy, a.w) == (b.v, b.vy, b.w)


def test_the_env_backs_the_robot_away_when_the_monitor_may():
    def run(reverse: float) -> tuple[list[dict], float]:
        env = NavEnv(
            {
                "randomize_obstacles": False,
                "pedestrians": {"count": 0, "see_robot": False},
                "shield": {"enabled": True, "reverse": reverse, "turns": []},
            }
        )
        walker = {"id": 1, "position": [4.4, 2.0], "goal": [1.0, 2.0], "speed": 0.8}
        env.reset(
            seed=0, options={"start": [2.6, 2.0, 0.0], "goal": [6.0, 2.0], "pedestrians": [walker]}
        )
        infos, v_min = [], 0.0
        for _ in range(15):
            _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0]))  # stand still
            infos.append(info)
            v_min = min(v_min, env.robot.v)
            if terminated or truncated:
                break
        return infos, v_min

    infos, v_min = run(0.0)
    assert v_min == 0.0 and all(i["shield"] != "backed" for i in infos)
    infos, v_min = run(0.3)
    backed = [i for i in infos if i["shield"] == "backed"]
    assert backed and v_min < 0.0
    # The executed action shows a step back as the slowest action the policy has.
    assert all(i["executed_action"][0] == -1.0 for i in backed)


def test_backing_up_waits_until_no_forward_step_is_safe():
    # The policy turns in place; a person comes from the left. A forward turn keeps the
    # margin, so the robot does not back up, whatever the cost of turning the other way.
    command, did = monitor(
        (0.0, 0.0, 1.5), [[0.0, 1.45]], [[0.49, -0.83]], velocity=(0.0, 0.0, 0.0), cfg=BACK
    )
    assert did != "backed" and command[0] >= 0.0
    rng = np.random.default_rng(1)
    for _ in range(300):
        own = (float(rng.uniform(0, 0.6)), 0.0, float(rng.uniform(-1.5, 1.5)))
        xy = rng.uniform(-2, 2, (1, 2))
        v = rng.uniform(-1.2, 1.2, (1, 2))
        plain, _ = monitor(own, xy, v, velocity=(0.0, 0.0, 0.0))
        backing, did = monitor(own, xy, v, velocity=(0.0, 0.0, 0.0), cfg=BACK)
        assert (did == "backed") == (backing[0] < 0.0)
        if did == "backed":
            # Only where the monitor without reversing had no safe forward step either.
            steps = round(ON.horizon / 0.1)
            path = predict(ROBOT, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.array([plain]), steps, 0.1)
            people = xy[0] + 0.1 * np.arange(1, steps + 1)[:, None] * v[0]
            gap = np.hypot(*(path[0] - people).T).min() - 0.45
            assert gap < ON.margin


def test_a_step_is_the_old_integration_bit_for_bit():
    # twist() may land an ulp above v_max; step() integrates it as it is (drive() clamps).
    robot = make_robot(RobotConfig(v_min=-0.25, v_max=0.3))
    robot.reset((0.0, 0.0, 0.0))
    for _ in range(10):
        robot.step(np.array([1.0, 0.0]), 0.1)
    assert robot.v == robot.twist(np.array([1.0, 0.0]))[0]


def test_stand_last_steps_round_a_person_who_waits_instead_of_halting():
    # A person standing 0.77 m away, 67 deg to the left, as a guided VIP waits for its robot
    # (a trace of Benchmark v2's doorway_flat guiding test): each slowed
    # command closes on them, so the default monitor halts the robot, and a person who waits
    # for it keeps it halted for ever.
    person, still = [[0.3, 0.71]], [[0.0, 0.0]]
    halting = ShieldConfig(enabled=True, stand_last=False)
    command, did = monitor((0.6, 0.0, 0.0), person, still, velocity=(0.0, 0.0, 0.0), cfg=halting)
    assert (did, command[0]) == ("slowed", 0.0)
    cfg = ON
    assert cfg.stand_last
    command, did = monitor((0.6, 0.0, 0.0), person, still, velocity=(0.0, 0.0, 0.0), cfg=cfg)
    assert did == "turned" and command[0] > 0.0 and command[2] < 0.0  # away, to the right
    steps = round(cfg.horizon / 0.1)
    path = predict(ROBOT, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.array([command]), steps, 0.1)
    assert (np.hypot(path[0, :, 0] - 0.3, path[0, :, 1] - 0.71) - 0.45).min() >= cfg.margin
    # With the scan closing every way aside, it halts after all.
    wall = np.array([[x, y] for x in np.linspace(-1, 1, 41) for y in (-0.3, 0.3)])
    command, did = monitor(
        (0.6, 0.0, 0.0), person, still, velocity=(0.0, 0.0, 0.0), scan=wall, cfg=cfg
    )
    assert command[0] == 0.0 and did == "slowed"


def test_stand_last_turns_a_creeping_robot_aside_at_the_slowest_turn_speed():
    person, still = [[0.3, 0.71]], [[0.0, 0.0]]
    # The policy creeps (0.08 m/s): the monitor that halts first halts it; with stand_last it
    # turns aside at the slowest turn speed that keeps the margin (0.25 * v_max), away from
    # the person.
    creep = (0.077, 0.0, 0.38)
    halting = ShieldConfig(enabled=True, stand_last=False)
    assert monitor(creep, person, still, velocity=(0.0, 0.0, 0.0), cfg=halting) == (
        (0.0, 0.0, 0.38),
        "slowed",
    )
    command, did = monitor(creep, person, still, velocity=(0.0, 0.0, 0.0))
    assert did == "turned" and command[0] == pytest.approx(0.25 * ROBOT.v_max)
    assert command[2] < 0.0


def test_predict_takes_a_command_per_step():
    held = np.array([[0.6, 0.0, 0.0], [0.3, 0.0, 1.0]])
    steps = 12
    same = predict(
        ROBOT, (1.0, 2.0, 0.5), (0.2, 0.0, 0.0), np.repeat(held[:, None], steps, 1), steps, 0.1
    )
    assert np.allclose(same, predict(ROBOT, (1.0, 2.0, 0.5), (0.2, 0.0, 0.0), held, steps, 0.1))
    # A plan that changes half way follows the first command up to the change, then parts.
    plan = np.repeat(held[:1, None], steps, 1)
    plan[0, 6:] = (0.0, 0.0, 1.5)
    path = predict(ROBOT, (0.0, 0.0, 0.0), (0.6, 0.0, 0.0), plan, steps, 0.1)[0]
    straight = predict(ROBOT, (0.0, 0.0, 0.0), (0.6, 0.0, 0.0), held[:1], steps, 0.1)[0]
    assert np.allclose(path[:6], straight[:6]) and not np.allclose(path[6:], straight[6:])
