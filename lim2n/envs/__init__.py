"""Gymnasium environments: world, lidar, robot, observation types and the navigation envs.

Names are imported on first use (PEP 562), so that ``from lim2n.envs.static_map import
StaticMap`` (the language and sketch layers) does not load numba and OpenCV.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lim2n.envs.config import EnvConfig, ObservationConfig, RenderConfig, RewardConfig
    from lim2n.envs.lidar import Lidar, LidarConfig, cast_rays
    from lim2n.envs.nav_env import NavEnv, ResetError, StepOutcome
    from lim2n.envs.observation import ObservationType, register_observation
    from lim2n.envs.pedestrian_model import PedestrianBatch, PedestrianModel
    from lim2n.envs.robot import RobotConfig, UnicycleRobot
    from lim2n.envs.state import NavState, RenderState
    from lim2n.envs.static_map import MapError, StaticMap, builtin_maps
    from lim2n.envs.world import World, WorldConfig

_WHERE = {
    "EnvConfig": "config",
    "ObservationConfig": "config",
    "RenderConfig": "config",
    "RewardConfig": "config",
    "Lidar": "lidar",
    "LidarConfig": "lidar",
    "cast_rays": "lidar",
    "NavEnv": "nav_env",
    "ResetError": "nav_env",
    "StepOutcome": "nav_env",
    "NavState": "state",
    "RenderState": "state",
    "PedestrianBatch": "pedestrian_model",
    "PedestrianModel": "pedestrian_model",
    "ObservationType": "observation",
    "register_observation": "observation",
    "RobotConfig": "robot",
    "UnicycleRobot": "robot",
    "MapError": "static_map",
    "StaticMap": "static_map",
    "builtin_maps": "static_map",
    "World": "world",
    "WorldConfig": "world",
}

__all__ = [
    "EnvConfig",
    "Lidar",
    "LidarConfig",
    "MapError",
    "NavEnv",
    "NavState",
    "ObservationConfig",
    "ObservationType",
    "PedestrianBatch",
    "PedestrianModel",
    "RenderConfig",
    "RenderState",
    "ResetError",
    "RewardConfig",
    "RobotConfig",
    "StaticMap",
    "StepOutcome",
    "UnicycleRobot",
    "World",
    "WorldConfig",
    "builtin_maps",
    "cast_rays",
    "register_observation",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'lim2n.envs' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"lim2n.envs.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
