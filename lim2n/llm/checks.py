"""Safety cross-checks on a finished plan, whatever backend made it: no stop in a hazard.

Schema validity is not correctness: a small LLM answered "don't step on the carpet" with the
goal *carpet*. The interpreter (:func:`lim2n.llm.interpreter.interpret`) runs
:func:`check_plan` on every plan it builds, and :meth:`lim2n.plan.Plan.from_json` runs the
map-free part (:func:`hazard_question`) on a plan that arrives as JSON from anywhere else.
A failed check is a clarification question naming what clashes, never a silent plan:

* the goal or a via point is a place the same plan keeps away from (by name);
* the goal or a via point lies on a potential obstacle or inside a safety zone of the plan
  (the robot's centre, or with a map its body, would be inside the told hazard);
* with a map, the goal or a via point is a spot the robot can stand on and reach from the
  map's main free area.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import shapely

from lim2n.llm import clarify

if TYPE_CHECKING:
    from lim2n.envs.constraints import Constraint
    from lim2n.llm.functions import FunctionLibrary
    from lim2n.llm.semantic_map import SemanticMap


@dataclass(frozen=True)
class Stop:
    """A point the robot is sent to: the goal or a via point."""

    what: str
    """ "goal" or "via point"."""
    name: str
    """The place's name as the plan gives it ("" when it gives none)."""
    xy: tuple[float, float]


def stops(
    goal_name: str | None,
    goal_xy: Sequence[float] | None,
    via: Iterable[tuple[str, Sequence[float]]],
) -> list[Stop]:
    """The goal (when it has a point) and the via points as :class:`Stop` s, goal first."""
    out = []
    if goal_xy is not None:
        out.append(Stop("goal", goal_name or "", (float(goal_xy[0]), float(goal_xy[1]))))
    out += [Stop("via point", name or "", (float(xy[0]), float(xy[1]))) for name, xy in via]
    return out


def clash(
    points: Sequence[Stop], constraints: Sequence[Constraint], body: float = 0.0
) -> tuple[Stop, Constraint] | None:
    """The first stop that is a constraint's place (same name) or lies in its region, the
    region grown by ``body`` m (the robot's radius: its body would touch the hazard); None
    when every stop is clear."""
    for stop in points:
        for c in constraints:
            if stop.name and stop.name == c.name:
                return stop, c
    for stop in points:
        p = shapely.Point(stop.xy)
        for c in constraints:
            region = c.region
            inside = region.contains(p) or (body > 0 and region.distance(p) < body - 1e-9)
            if inside:
                return stop, c
    return None


def hazard_question(
    goal_name: str | None,
    goal_xy: Sequence[float] | None,
    via: Iterable[tuple[str, Sequence[float]]],
    constraints: Sequence[Constraint],
    smap: SemanticMap | None = None,
) -> str | None:
    """The question for a plan whose goal or via point is something it keeps away from or
    lies inside one of its constraints' regions (the map-free check), else None."""
    found = clash(stops(goal_name, goal_xy, via), constraints)
    if found is None:
        return None
    stop, c = found
    return _question(smap, stop, c)


def check_plan(
    plan: dict[str, object], constraints: Sequence[Constraint], lib: FunctionLibrary
) -> str | None:
    """The question to ask about the interpreter's finished ``plan`` (the ``lim2n parse``
    JSON shape, ``constraints`` its constraint objects), else None: no stop is a place it
    keeps away from, none lies where the robot's body would touch a told hazard, and each
    is a spot the robot can stand on and reach."""
    goal = plan.get("goal")
    goal_name = goal_xy = None
    if isinstance(goal, dict):
        goal_name, goal_xy = goal.get("name"), goal.get("xy")
    via_items = plan.get("via")
    via = [(v["name"], v["xy"]) for v in via_items] if isinstance(via_items, list) else []
    points = stops(goal_name if isinstance(goal_name, str) else None, _xy(goal_xy), via)
    found = clash(points, constraints, body=lib.robot_radius)
    if found is not None:
        return _question(lib.smap, *found)
    for stop in points:
        if not lib.reachable(stop.xy):
            return clarify.unreachable(lib.smap, stop.name or stop.what, stop.xy)
    return None


def _xy(value: object) -> tuple[float, float] | None:
    if isinstance(value, list | tuple) and len(value) == 2:
        return float(value[0]), float(value[1])
    return None


def _question(smap: SemanticMap | None, stop: Stop, c: Constraint) -> str:
    if stop.name and stop.name == c.name:
        return clarify.go_and_avoid(smap, c.name)
    place = stop.name or f"point ({stop.xy[0]:g}, {stop.xy[1]:g})"
    return clarify.goal_in_hazard(smap, place, c.name, stop.what)
