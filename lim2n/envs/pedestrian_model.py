"""The one interface the crowd moves pedestrians through, whichever model (SFM, ORCA) walks them.

:class:`~lim2n.envs.pedestrians.Crowd` hands each model its pedestrians as a
:class:`PedestrianBatch` and takes back their new positions and velocities; a new motion
model is a class with a :meth:`PedestrianModel.move` method, no change to the crowd's loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from lim2n.envs.types import FloatArray


@dataclass(frozen=True)
class PedestrianBatch:
    """The pedestrians one model moves this step, and what they must keep clear of.

    Float64 arrays of the shapes given, built by the crowd: models trust them and do not
    validate (this is the env's hot loop). Map frame, metres and seconds.
    """

    positions: FloatArray
    """(N, 2) body centres in m."""
    velocities: FloatArray
    """(N, 2) in m/s."""
    goals: FloatArray
    """(N, 2) where each walks to, m."""
    preferred_speeds: FloatArray
    """(N,) walking speeds in m/s; 0 holds a pedestrian still."""
    radii: FloatArray
    """(N,) body radii in m."""
    others_pos: FloatArray
    """(K, 2) agents avoided but not moved (pedestrians of the other model, the robot)."""
    others_vel: FloatArray
    """(K, 2) their velocities in m/s."""
    others_radius: FloatArray
    """(K,) their radii in m."""
    walls: FloatArray
    """(M, 4) wall segments x0, y0, x1, y1 in m. A model that was given the episode's walls
    when it was built (ORCA, whose solver preprocesses them) ignores these."""


@runtime_checkable
class PedestrianModel(Protocol):
    """A pedestrian motion model as the crowd uses it."""

    def move(self, batch: PedestrianBatch, dt: float) -> tuple[FloatArray, FloatArray]:
        """Advance ``batch`` by ``dt`` s: the new ``(positions, velocities)``, each (N, 2)."""
        ...


__all__ = ["PedestrianBatch", "PedestrianModel"]
