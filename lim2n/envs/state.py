"""What the task modes, observation types and renderer read of an env, as Protocols.

Task Mode Processing (:mod:`lim2n.envs.tasks`), the observation types
(:mod:`lim2n.envs.observation`) and the renderer (:mod:`lim2n.envs.render`) are typed
against these, not against :class:`~lim2n.envs.nav_env.NavEnv`, so that anything with the
same state drives them: the simulator, and on the real robot
:class:`~lim2n.hw.observation.NavEnvAdapter`, which fills the state from sensor data. Both
are a :class:`NavState`, which mypy checks.

Members are read-only properties: a class satisfies them with a plain attribute or a
property of the same or a narrower type (the env's :class:`~lim2n.envs.pedestrians.Crowd`
is a :class:`TaskCrowd`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from lim2n.envs.types import FloatArray

if TYPE_CHECKING:
    from lim2n.envs.config import EnvConfig
    from lim2n.envs.constraints import Constraint, Mission, ViaPoint
    from lim2n.envs.guidance import Guidance
    from lim2n.envs.lidar import Lidar
    from lim2n.envs.robot import UnicycleRobot
    from lim2n.envs.tasks import TaskMode


@runtime_checkable
class CrowdView(Protocol):
    """The people around the robot, arrays indexed by slot, map frame: what the
    ``pedestrians`` observation reads."""

    @property
    def positions(self) -> FloatArray:
        """Body centres (n, 2) in m."""
        ...

    @property
    def velocities(self) -> FloatArray:
        """Velocities (n, 2) in m/s."""
        ...

    def __len__(self) -> int: ...


@runtime_checkable
class TaskCrowd(CrowdView, Protocol):
    """The crowd as Task Mode Processing reads it, and how the guiding mode steers the VIP.

    Steering is part of the interface, not an optional extra the task has to probe for: the
    simulated crowd walks a steered pedestrian where it is told, a crowd of tracked real
    persons ignores it (a real person walks on their own; the robot guides them by where it
    drives), and the task reads where the VIP actually is either way.
    """

    @property
    def ids(self) -> np.ndarray:
        """Each slot's integer id (n,)."""
        ...

    def index_of(self, pid: int) -> int:
        """The slot of the person with id ``pid``; KeyError if none has it."""
        ...

    def steer(self, slot: int, goal: FloatArray) -> None:
        """Walk the person in ``slot`` to ``goal`` (m) at their own walking speed."""
        ...

    def hold(self, slot: int) -> None:
        """Stop the person in ``slot`` where they stand, until steered again."""
        ...


@runtime_checkable
class DrawnCrowd(CrowdView, Protocol):
    """The crowd as the renderer draws it."""

    @property
    def ids(self) -> np.ndarray: ...

    @property
    def radii(self) -> FloatArray:
        """Body disc radii (n,) in m."""
        ...

    @property
    def names(self) -> Sequence[str]:
        """Display names by slot ("" for none)."""
        ...

    @property
    def is_orca(self) -> np.ndarray:
        """Whether each slot walks by ORCA (else SFM), (n,) bool."""
        ...


@runtime_checkable
class TaskState(Protocol):
    """What a task mode (:class:`~lim2n.envs.tasks.TaskMode`) reads of the env."""

    @property
    def config(self) -> EnvConfig: ...

    @property
    def robot(self) -> UnicycleRobot: ...

    @property
    def goal(self) -> FloatArray:
        """The end goal [x, y] in m, map frame."""
        ...

    @property
    def crowd(self) -> TaskCrowd: ...


@runtime_checkable
class ObservedState(Protocol):
    """What the observation types (:mod:`lim2n.envs.observation`) read of the env."""

    @property
    def robot(self) -> UnicycleRobot: ...

    @property
    def lidar(self) -> Lidar: ...

    @property
    def scan(self) -> FloatArray:
        """The merged scan, ranges in m by beam."""
        ...

    @property
    def target(self) -> FloatArray:
        """The task goal g^t [x, y] in m, map frame."""
        ...

    @property
    def guidance(self) -> Guidance | None:
        """The distance field to g^t (None where no observation or reward needs it)."""
        ...

    @property
    def crowd(self) -> CrowdView: ...

    @property
    def np_random(self) -> np.random.Generator:
        """The source of simulated sensing noise."""
        ...


@runtime_checkable
class NavState(TaskState, ObservedState, Protocol):
    """What the task modes and the observation types read together: the state a policy
    acts on. :class:`~lim2n.envs.nav_env.NavEnv` and the real robot's
    :class:`~lim2n.hw.observation.NavEnvAdapter` are both one."""

    @property
    def crowd(self) -> TaskCrowd: ...


@runtime_checkable
class RenderState(Protocol):
    """What the renderer (:class:`~lim2n.envs.render.Renderer`) draws of the env."""

    @property
    def config(self) -> EnvConfig: ...

    @property
    def robot(self) -> UnicycleRobot: ...

    @property
    def lidar(self) -> Lidar: ...

    @property
    def scan(self) -> FloatArray: ...

    @property
    def goal(self) -> FloatArray: ...

    @property
    def target(self) -> FloatArray: ...

    @property
    def crowd(self) -> DrawnCrowd: ...

    @property
    def steps(self) -> int:
        """Steps since reset."""
        ...

    @property
    def trail(self) -> Sequence[tuple[float, float]]:
        """The robot's positions since reset, (x, y) in m."""
        ...

    @property
    def mission(self) -> Mission: ...

    @property
    def task(self) -> TaskMode: ...

    @property
    def constraints(self) -> Sequence[Constraint]:
        """What the robot was told."""
        ...

    @property
    def hazards(self) -> Sequence[Constraint]:
        """The ground-truth hazards scored."""
        ...

    @property
    def checkpoints(self) -> Sequence[ViaPoint]:
        """The ground-truth checkpoints scored."""
        ...


__all__ = [
    "CrowdView",
    "DrawnCrowd",
    "NavState",
    "ObservedState",
    "RenderState",
    "TaskCrowd",
    "TaskState",
]
