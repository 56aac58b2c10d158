"""The env's typed config: one dataclass section per part, loaded strictly from YAML."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from lim2n.config import ConfigError, from_dict, load_config, num, to_dict, validate
from lim2n.envs.constraints import RandomConstraintsConfig
from lim2n.envs.lidar import LidarConfig
from lim2n.envs.pedestrians import PedestrianConfig
from lim2n.envs.robot import RobotConfig
from lim2n.envs.shield import ShieldConfig, reverse_problem
from lim2n.envs.tasks import TaskConfig
from lim2n.envs.world import WorldConfig

MAX_REWARD = 1e6
"""The largest magnitude of any reward term: far above any sensible weight, and small enough
that a sum over a million steps stays finite in float32."""


@dataclass(frozen=True)
class RewardConfig:
    """CrowdNav-style reward (Chen et al.), every term reported in ``info["reward_terms"]``."""

    success: float = num(10.0, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid once on reaching the goal."""
    collision: float = num(-10.0, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid once on touching an obstacle (the episode ends)."""
    progress: float = num(1.0, ge=-MAX_REWARD, le=MAX_REWARD, unit="per m")
    """Per metre of distance to the task goal g^t gained in a step."""
    step: float = num(-0.01, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid every step, so that dawdling costs."""
    timeout: float = num(0.0, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid once when the step limit ends the episode."""
    hazard: float = num(-0.5, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid every step the robot touches a potential obstacle or is inside a safety zone."""
    waypoint: float = num(1.0, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid on passing each via point the robot was told."""
    proximity: float = num(0.0, ge=-MAX_REWARD, le=MAX_REWARD, unit="per m")
    """Per step, per metre the robot's rim is inside ``proximity_margin`` of an obstacle: a
    warning before the collision (0: off)."""
    proximity_margin: float = num(0.25, ge=0, le=10.0, unit="m")
    """Free distance in m to obstacles below which ``proximity`` is paid."""
    discomfort: float = num(0.0, ge=-MAX_REWARD, le=MAX_REWARD, unit="per m")
    """Per step, per metre the robot is inside a person's ``pedestrians.personal_space``
    (body to body): CrowdNav's discomfort penalty (0: off)."""
    monitor: float = num(0.0, ge=-MAX_REWARD, le=MAX_REWARD)
    """Paid every step the people monitor (the ``shield`` section) changed the policy's
    command: a policy trained with the monitor on learns to need it less (0: off)."""
    progress_metric: Literal["euclidean", "geodesic"] = "euclidean"
    """How ``progress`` measures distance to g^t: ``euclidean`` (the straight line) or
    ``geodesic`` (the path length on the known map around walls and told constraints,
    :mod:`lim2n.envs.guidance`), which has no dead ends in front of walls."""

    def __post_init__(self) -> None:
        validate(self, "reward", recursive=False)


@dataclass(frozen=True)
class ObservationConfig:
    """Which observation types make up the observation, in order, with their params."""

    types: dict[str, dict[str, Any]] = field(
        default_factory=lambda: {"scan": {}, "goal": {}, "velocity": {}}
    )
    """Type name -> params, e.g. ``{scan: {sectors: 90}, goal: {}, velocity: {}}``."""
    flatten: bool = False
    """Concatenate the parts into one Box (for an MLP) instead of a Dict space."""

    def __post_init__(self) -> None:
        from lim2n.envs.observation import parse_params

        if not isinstance(self.types, dict):
            raise ConfigError(f"observation.types: expected a mapping, got {self.types!r}")
        if not self.types:
            raise ConfigError("observation.types is empty; name at least one type, e.g. scan")
        # Store every type's params in full, so equal configs compare equal and a run
        # folder's resolved config shows the values used.
        resolved = {name: to_dict(parse_params(name, p)) for name, p in self.types.items()}
        object.__setattr__(self, "types", resolved)


@dataclass(frozen=True)
class RenderConfig:
    """How ``render()`` draws a frame."""

    pixels_per_metre: float = num(50.0, ge=1.0, le=1000.0, unit="px/m")
    """Scale of the frame; its size is the map's times this (see ``render.MAX_FRAME_PIXELS``)."""
    ray_stride: int = num(6, ge=1, le=10**9, unit="beams")
    """Draw every n-th beam."""
    trail: bool = True

    def __post_init__(self) -> None:
        validate(self, "render", recursive=False)


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a ``lim2n/Nav-v0`` world and task."""

    dt: float = num(0.1, ge=0.001, le=1.0, unit="s")
    """Control period in s."""
    max_steps: int = num(500, ge=1, le=2**31 - 1, unit="steps")
    """Steps before the episode is truncated."""
    goal_tolerance: float = num(0.3, gt=0, le=10.0, unit="m")
    """Distance in m from the robot centre to the goal that counts as reached."""
    randomize_obstacles: bool = True
    """Place the random squares and segments each episode (off: the static map only)."""
    robot: RobotConfig = field(default_factory=RobotConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    pedestrians: PedestrianConfig = field(default_factory=PedestrianConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    constraints: RandomConstraintsConfig = field(default_factory=RandomConstraintsConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    shield: ShieldConfig = field(default_factory=ShieldConfig)
    """The people monitor between the policy and the base (:mod:`lim2n.envs.shield`)."""

    def __post_init__(self) -> None:
        # Every section checks itself when it is built; this catches one built around its
        # checks (object.__setattr__) and gives direct construction the same dotted keys.
        for name, section in SECTIONS.items():
            value = getattr(self, name)
            if not isinstance(value, section):
                raise ConfigError(
                    f"{name}: expected a {section.__name__}, got {type(value).__name__}"
                )
        validate(self)
        problem = reverse_problem(self.shield, self.robot, self.lidar.fov)
        if problem:
            raise ConfigError(problem)

    @classmethod
    def load(cls, source: EnvConfig | dict[str, Any] | str | Path | None) -> EnvConfig:
        """An EnvConfig from itself, a dict, a YAML path, or None (the defaults)."""
        if source is None:
            return cls()
        if isinstance(source, cls):
            return source
        if isinstance(source, dict):
            return from_dict(cls, source)
        if isinstance(source, str | Path):
            return load_config(cls, source)
        raise ConfigError(f"config must be an EnvConfig, a dict or a YAML path, got {source!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain data, YAML-safe, that :meth:`load` turns back into this config."""
        out: dict[str, Any] = to_dict(self)
        return out

    POLICY_FIELDS = ("dt", "robot", "lidar", "observation")
    """What a trained policy is bound to: its control period, body, sensor and inputs."""

    def fixed_changes(self, other: EnvConfig) -> list[str]:
        """The settings ``other`` changes that a running env cannot take (see
        :meth:`NavEnv.reconfigure`): those that fix the spaces or the static map."""
        changed = [
            k for k in (*self.POLICY_FIELDS, "render") if getattr(other, k) != getattr(self, k)
        ]
        changed += [
            f"world.{k}"
            for k in ("map", "resolution", "obstacle_gap")
            if getattr(other.world, k) != getattr(self.world, k)
        ]
        return changed


SECTIONS: dict[str, type] = {
    "robot": RobotConfig,
    "lidar": LidarConfig,
    "world": WorldConfig,
    "pedestrians": PedestrianConfig,
    "task": TaskConfig,
    "constraints": RandomConstraintsConfig,
    "reward": RewardConfig,
    "observation": ObservationConfig,
    "render": RenderConfig,
    "shield": ShieldConfig,
}
"""EnvConfig's sections, by their key, and the dataclass each must be."""
