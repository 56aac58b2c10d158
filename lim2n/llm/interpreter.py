"""From a validated plan of names to the DESIGN.md plan JSON, through the function library.

Backends (the offline rules or an LLM) produce a :class:`PlanSpec`: the task, the VIP id
and *names* of map places (objects or regions) with margins. Nothing they produce is
executed; this interpreter checks the names against the map, asks for clarification where
the plan is incomplete or contradictory, and calls the function library for every
coordinate. A region is a place, never a hazard: the goal in it is a free spot inside, and
keeping out of it is a potential obstacle over its area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import shapely

from lim2n.errors import InputError
from lim2n.llm import clarify
from lim2n.llm.checks import check_plan
from lim2n.llm.functions import FunctionError, FunctionLibrary
from lim2n.llm.semantic_map import SemanticMap, words

if TYPE_CHECKING:
    from lim2n.envs.constraints import Constraint

Task = Literal["goto", "follow", "guide"]
Kind = Literal["potential_obstacle", "safety_zone"]

MAX_MARGIN = 2.0
"""Largest margin in m a plan may ask for; more would wall off most of a room."""
MAX_ITEMS = 8
"""Most via points and most constraints in one plan (also the JSON schema's caps)."""
MAX_VIP = 9999
"""Largest VIP id a plan may name (also the JSON schema's cap)."""
DEFAULT_SAFETY_MARGIN = 0.3
"""Margin in m kept from a laser-visible object when the user gives no distance."""


class InstructionError(InputError):
    """An instruction the language layer cannot take at all (not text, empty, too long, an
    unknown backend or option); the message says what would be accepted. Anything it can
    take but not carry out is a clarification question in the plan instead."""


@dataclass
class ConstraintSpec:
    """Keep away from (or off, or out of) a named place; ``kind`` None lets the map decide
    (a region is always a potential obstacle)."""

    object: str
    margin: float | None = None
    kind: Kind | None = None


@dataclass
class PlanSpec:
    """A plan in names: what a backend understood, before any geometry."""

    task: Task = "goto"
    vip: int | None = None
    goal: str | None = None
    via: list[str] = field(default_factory=list)
    constraints: list[ConstraintSpec] = field(default_factory=list)
    clarify: str | None = None
    pickup: str | None = None
    """Where to fetch the VIP ("take Alex to the fridge from the sofa"): never a via point
    or the goal; the route ignores it."""


def empty_plan(
    task: Task = "goto", vip: int | None = None, clarify: str | None = None
) -> dict[str, Any]:
    """A DESIGN.md plan with nothing in it (used for clarification answers)."""
    return {
        "task": task,
        "vip": vip,
        "goal": {"name": None, "xy": None},
        "via": [],
        "constraints": [],
        "clarify": clarify,
    }


def interpret(spec: PlanSpec, lib: FunctionLibrary) -> dict[str, Any]:
    """The DESIGN.md plan JSON for ``spec``; ``clarify`` is set where it cannot be run."""
    smap = lib.smap
    plan = empty_plan(spec.task, spec.vip, spec.clarify)
    if spec.clarify:
        return plan

    def ask(question: str) -> dict[str, Any]:
        plan["clarify"] = question
        return plan

    for name in [spec.goal, *spec.via, *(c.object for c in spec.constraints)]:
        if name is not None and _find(smap, name) is None:
            return ask(_unplaced(smap, name))
    if len(spec.via) > MAX_ITEMS or len(spec.constraints) > MAX_ITEMS:
        return ask(clarify.too_many(MAX_ITEMS))
    if spec.vip is not None and not (0 <= spec.vip <= MAX_VIP):
        plan["vip"] = None  # the question asks for one; an invalid id is not passed on
        return ask(clarify.invalid_vip(smap, spec.vip, spec.task))
    if spec.task in ("follow", "guide") and spec.vip is None:
        return ask(clarify.who_question(smap, spec.task))

    goal = _canon(smap, spec.goal) if spec.goal else None
    via = [_canon(smap, v) for v in spec.via]
    avoided: dict[str, ConstraintSpec] = {}
    for c in spec.constraints:
        name = _canon(smap, c.object)
        first = avoided.setdefault(name, c)
        # A place named twice keeps the distance said for it; two different ones ask.
        if first.margin is None and c.margin is not None:
            avoided[name] = ConstraintSpec(first.object, c.margin, first.kind or c.kind)
        elif c.margin is not None and first.margin is not None and c.margin != first.margin:
            bad = next((m for m in (first.margin, c.margin) if not _margin_ok(m)), None)
            if bad is not None:
                return ask(clarify.bad_margin(smap, name, bad, MAX_MARGIN))
            return ask(clarify.two_margins(smap, name, first.margin, c.margin))
    for name in ([goal] if goal else []) + via:
        if name in avoided:
            return ask(clarify.go_and_avoid(smap, name))

    try:
        # Points at objects first, then the constraints, then the points in regions, which
        # keep clear of the constraints (a room's free spot may lie beside the avoided rug).
        if goal is not None and spec.task != "follow" and not smap.is_region(goal):
            plan["goal"] = {"name": goal, "xy": list(lib.approach_point(goal))}
        via_names = _dedupe(via, goal) if spec.task != "follow" else []
        vias = {v: lib.via_point(v) for v in via_names if not smap.is_region(v)}
        constraints = []
        told: list[Constraint] = []
        zones: list[shapely.Geometry] = []
        for name, c in avoided.items():
            margin = c.margin
            if margin is not None and not _margin_ok(margin):
                return ask(clarify.bad_margin(smap, name, margin, MAX_MARGIN))
            if smap.is_region(name):
                kind: Kind = "potential_obstacle"
            else:
                kind = c.kind or (
                    "safety_zone" if smap.object(name).laser_visible else "potential_obstacle"
                )
            if kind == "potential_obstacle":
                po = lib.potential_obstacle(name, margin or 0.0)
                constraints.append(po.to_dict())
                told.append(po)
                zones.append(po.region)
            else:
                r = DEFAULT_SAFETY_MARGIN if margin is None else margin
                zone = lib.safety_zone(name, r)
                constraints.append(zone.to_dict())
                told.append(zone)
                zones.append(zone.region)
        if goal is not None and spec.task != "follow" and smap.is_region(goal):
            plan["goal"] = {"name": goal, "xy": list(lib.region_point(goal, zones))}
        for v in via_names:
            if v not in vias:
                vias[v] = lib.via_point(v, keep_out=zones)
        plan["via"] = [vias[v].to_dict() for v in via_names]
        question = _inside_avoided_region(smap, lib, avoided, plan)
        # Whatever the backend said, no stop may be a hazard of the plan or be cut off.
        question = question or check_plan(plan, told, lib)
        if question:
            return ask(question)
    except FunctionError as exc:
        return ask(clarify.elsewhere(exc))
    plan["constraints"] = constraints
    if spec.task in ("goto", "guide") and spec.goal is None:
        # The rest of the plan is kept: a goal clicked or traced on the map answers this
        # question (lim2n.plan.fuse), and the constraints and via points still hold.
        if spec.task == "guide":
            return ask(clarify.where_to_guide(smap, spec.vip))
        if spec.via:
            return ask(clarify.where_after(smap, _canon(smap, spec.via[-1])))
        return ask(clarify.where_to_go(smap))
    return plan


def _margin_ok(margin: float) -> bool:
    return math.isfinite(margin) and 0 <= margin <= MAX_MARGIN


def _find(smap: SemanticMap, name: str) -> str | None:
    """The canonical place a plan's name means: a name or alias, else the one place the
    phrase names (a head noun, a mild misspelling); None when it names none or several."""
    try:
        return smap.place(name).name
    except KeyError:
        pass
    match = smap.resolve(name) if isinstance(name, str) else None
    return match.objects[0] if match is not None and len(match.objects) == 1 else None


def _unplaced(smap: SemanticMap, name: str) -> str:
    """The question for a name that is not one place of the map: which one, naming the
    candidates ("the chair" with three chairs), or which place at all."""
    match = smap.resolve(name) if isinstance(name, str) else None
    if match is not None and len(match.objects) > 1:
        said = " ".join(w for w in words(name) if w not in ("the", "a", "an")) or name
        return clarify.which_object(smap, said, match.objects)
    return clarify.not_on_map(smap, name)


def _inside_avoided_region(
    smap: SemanticMap,
    lib: FunctionLibrary,
    avoided: dict[str, ConstraintSpec],
    plan: dict[str, Any],
) -> str | None:
    """The question to ask when the goal or a via point lies in a region the plan keeps out
    of ("go to the fridge and keep out of the kitchen"), else None."""
    regions = [name for name in avoided if smap.is_region(name)]
    if not regions:
        return None
    stops = [(plan["goal"]["name"], plan["goal"]["xy"])] if plan["goal"]["xy"] else []
    stops += [(v["name"], v["xy"]) for v in plan["via"]]
    for region in regions:
        area = lib.expand_location(region, avoided[region].margin or 0.0)
        for place, xy in stops:
            if area.distance(shapely.Point(xy)) < lib.robot_radius:
                return clarify.place_in_avoided_region(smap, place, region)
    return None


def _canon(smap: SemanticMap, name: str) -> str:
    found = _find(smap, name)
    assert found is not None  # checked in interpret before
    return found


def _dedupe(via: list[str], goal: str | None) -> list[str]:
    """Via points without immediate repeats and without the goal at the end."""
    out: list[str] = []
    for v in via:
        if not out or out[-1] != v:
            out.append(v)
    while out and out[-1] == goal:
        out.pop()
    return out
