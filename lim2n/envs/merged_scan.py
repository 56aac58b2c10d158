"""The merged laser map: told constraints as virtual obstacles in the laser scan.

The laser cannot see a carpet or the margin round a glass cabinet, so the robot is told them;
:class:`RegionSet` holds their outlines ready for the compiled caster, and :func:`merge_scan`
takes the element-wise minimum of the real scan and a cast against those outlines. The
simulator (:class:`~lim2n.envs.nav_env.NavEnv`) and the real robot (:mod:`lim2n.hw`) both use
these two, so the policy sees the same merged scan in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lim2n.envs.constraints import Constraint, vertices
from lim2n.envs.lidar import Lidar
from lim2n.envs.static_map import polygon_segments
from lim2n.envs.types import FloatArray


@dataclass
class RegionSet:
    """Constraint regions ready for the compiled caster and the failure checks."""

    names: list[str]
    polygons: list[FloatArray]
    """Corner arrays (k, 2) of each region."""
    segments: FloatArray
    """All region edges (m, 4), for ray casting."""

    @classmethod
    def of(cls, constraints: tuple[Constraint, ...]) -> RegionSet:
        """The regions of ``constraints`` (a safety zone's region is its buffered footprint)."""
        polys = [vertices(c.region) for c in constraints]
        segs = (
            np.ascontiguousarray(np.concatenate([polygon_segments(p) for p in polys]))
            if polys
            else np.zeros((0, 4))
        )
        return cls([c.name for c in constraints], polys, segs)


def merge_scan(
    real_scan: FloatArray,
    pose: tuple[float, float, float],
    virtual_segments: FloatArray,
    lidar: Lidar,
) -> FloatArray:
    """The merged laser scan: the element-wise minimum of ``real_scan`` and a noise-free cast
    of the same lidar against ``virtual_segments`` (the told constraints' outlines).

    Works the same on a real robot's scan (``lim2n.hw``) as on a simulated one.
    """
    if virtual_segments.shape[0] == 0:
        return real_scan
    virtual = lidar.scan(pose, virtual_segments)
    return np.minimum(real_scan, virtual)
