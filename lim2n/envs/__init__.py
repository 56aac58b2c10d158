"""Gymnasium environments: world, lidar, robot, observation types and the navigation envs."""

from lim2n.envs.config import EnvConfig, ObservationConfig, RenderConfig, RewardConfig
from lim2n.envs.lidar import Lidar, LidarConfig, cast_rays
from lim2n.envs.nav_env import NavEnv
from lim2n.envs.observation import ObservationType, register_observation
from lim2n.envs.robot import RobotConfig, UnicycleRobot
from lim2n.envs.world import MapError, StaticMap, World, WorldConfig, builtin_maps

__all__ = [
    "EnvConfig",
    "Lidar",
    "LidarConfig",
    "MapError",
    "NavEnv",
    "ObservationConfig",
    "ObservationType",
    "RenderConfig",
    "RewardConfig",
    "RobotConfig",
    "StaticMap",
    "UnicycleRobot",
    "World",
    "WorldConfig",
    "builtin_maps",
    "cast_rays",
    "register_observation",
]
