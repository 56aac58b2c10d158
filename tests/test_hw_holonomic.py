"""Holonomic (Mecanum) robot option and the RPLIDAR A1 lidar preset in the simulator."""

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lim2n  # noqa: F401  (registers the envs)
from lim2n.config import ConfigError
from lim2n.envs import EnvConfig, Lidar, LidarConfig, NavEnv, RobotConfig
from lim2n.envs.robot import HolonomicRobot, UnicycleRobot, make_robot

ROOT = Path(__file__).parent.parent
OPEN = {"randomize_obstacles": False, "pedestrians": {"count": 0}}


def test_holonomic_env_passes_check_env() -> None:
    env = gym.make("lim2n/Nav-v0", config={"robot": {"kind": "holonomic"}})
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.shape == (3,)
    assert env.observation_space["velocity"].shape == (3,)


def test_holonomic_slides_sideways_without_turning() -> None:
    env = NavEnv({**OPEN, "robot": {"kind": "holonomic"}})
    env.reset(seed=0, options={"start": [3.0, 2.2, 0.0], "goal": [7.0, 2.2]})
    for _ in range(10):
        obs, *_ = env.step(np.array([-1.0, 1.0, 0.0]))  # vx 0, full left, no turn
    r = env.robot
    assert r.theta == pytest.approx(0.0) and r.x == pytest.approx(3.0)
    assert r.vy == pytest.approx(r.config.vy_max)
    assert 0.25 < r.y - 2.2 < 10 * 0.1 * r.config.vy_max + 1e-9
    np.testing.assert_allclose(obs["velocity"], [0.0, 1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(r.world_velocity, [0.0, r.config.vy_max], atol=1e-9)


def test_holonomic_acceleration_limit_bounds_the_velocity_vector() -> None:
    cfg = RobotConfig(kind="holonomic", a_max=1.0, vy_max=0.6)
    robot = make_robot(cfg)
    assert isinstance(robot, HolonomicRobot)
    robot.reset((0.0, 0.0, 0.5))
    robot.step(np.array([1.0, 1.0, 1.0]), 0.1)  # diagonal at full speed, and turn
    assert math.hypot(robot.v, robot.vy) == pytest.approx(0.1)
    assert robot.v == pytest.approx(robot.vy)
    assert robot.w == pytest.approx(cfg.alpha_max * 0.1)
    for _ in range(20):
        robot.step(np.array([1.0, 1.0, 1.0]), 0.1)
    assert (robot.v, robot.vy, robot.w) == pytest.approx((cfg.v_max, cfg.vy_max, cfg.w_max))
    with pytest.raises(ValueError, match="3 finite numbers"):
        robot.step(np.array([0.0, 0.0]), 0.1)


def test_forward_only_by_default_and_reversing_on_request() -> None:
    fwd = HolonomicRobot(RobotConfig(kind="holonomic"))
    assert fwd.twist(np.array([-1.0, 0.0, 0.0]))[0] == 0.0
    rev = HolonomicRobot(RobotConfig(kind="holonomic", v_min=-0.3))
    assert rev.twist(np.array([-1.0, -1.0, 1.0])) == pytest.approx((-0.3, -0.4, 1.5))
    env = NavEnv({**OPEN, "robot": {"kind": "holonomic", "v_min": -0.3}})
    assert env.observation_space["velocity"].low[0] == pytest.approx(-0.5)
    # The unicycle keeps its mapping and gains the same option.
    uni = UnicycleRobot()
    assert uni.command(np.array([0.0, 0.5])) == pytest.approx((0.3, 0.75))
    assert uni.twist(np.array([0.0, 0.5])) == pytest.approx((0.3, 0.0, 0.75))


def test_robot_config_errors() -> None:
    with pytest.raises(ConfigError, match=r"robot\.kind"):
        EnvConfig.load({"robot": {"kind": "tracked"}})
    with pytest.raises(ConfigError, match="v_min"):
        EnvConfig.load({"robot": {"v_min": 0.2}})


def test_rplidar_a1_preset_from_config_and_python() -> None:
    cfg = EnvConfig.load({"lidar": {"preset": "rplidar_a1"}}).lidar
    assert (cfg.num_beams, cfg.range_min, cfg.range_max) == (360, 0.15, 12.0)
    assert cfg.noise_rel == 0.01 and cfg.dropout > 0 and cfg.preset == "rplidar_a1"
    # Keys beside the preset override it, and a resolved config loads back to itself.
    quiet = EnvConfig.load({"lidar": {"preset": "rplidar_a1", "dropout": 0.0}})
    assert quiet.lidar.dropout == 0.0 and quiet.lidar.noise_rel == 0.01
    assert EnvConfig.load(quiet.to_dict()) == quiet
    assert LidarConfig.from_preset("rplidar_a1") == cfg
    with pytest.raises(ConfigError, match=r"lidar\.preset: unknown preset 'a2'"):
        EnvConfig.load({"lidar": {"preset": "a2"}})


def test_range_proportional_noise() -> None:
    lidar = Lidar(LidarConfig(noise_rel=0.02, num_beams=720))
    near = np.array([[1.0, -50.0, 1.0, 50.0]])
    far = np.array([[8.0, -50.0, 8.0, 50.0]])
    front = np.abs(lidar.angles) < 0.3
    errs = []
    for wall in (near, far):
        noisy = lidar.scan((0.0, 0.0, 0.0), wall, rng=np.random.default_rng(0))
        clean = lidar.scan((0.0, 0.0, 0.0), wall)
        errs.append(float(((noisy - clean)[front] / clean[front]).std()))
    assert errs == pytest.approx([0.02, 0.02], rel=0.4)


def test_shipped_robot_config_trains_the_papers_robot() -> None:
    cfg = EnvConfig.load(ROOT / "configs" / "env" / "huanyubot.yaml")
    assert cfg.robot.kind == "holonomic" and cfg.lidar.preset == "rplidar_a1"
    env = NavEnv(cfg)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
