"""From a validated plan of names to the DESIGN.md plan JSON, through the function library.

Backends (the offline rules or an LLM) produce a :class:`PlanSpec`: the task, the VIP id
and *names* of map objects with margins. Nothing they produce is executed; this
interpreter checks the names against the map, asks for clarification where the plan is
incomplete or contradictory, and calls the function library for every coordinate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

from lim2n.llm.functions import FunctionError, FunctionLibrary
from lim2n.llm.semantic_map import SemanticMap

Task = Literal["goto", "follow", "guide"]
Kind = Literal["potential_obstacle", "safety_zone"]

MAX_MARGIN = 2.0
"""Largest margin in m a plan may ask for; more would wall off most of a room."""
MAX_ITEMS = 8
"""Most via points and most constraints in one plan (also the JSON schema's caps)."""
DEFAULT_SAFETY_MARGIN = 0.3
"""Margin in m kept from a laser-visible object when the user gives no distance."""


@dataclass
class ConstraintSpec:
    """Keep away from (or off) a named object; ``kind`` None lets the map decide."""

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


def places(smap: SemanticMap) -> str:
    """The map's objects as a list for a question ("fridge, kitchen counter, ...")."""
    return ", ".join(smap.spoken_name(n) for n in smap.object_names)


def people_list(smap: SemanticMap) -> str:
    """The map's people for a question ("Robin (VIP 1), Alex (VIP 2)")."""
    return ", ".join(f"{p.name} (VIP {p.id})" for p in smap.people)


def who_question(smap: SemanticMap, verb: str) -> str:
    """Ask which person to follow or guide, naming the candidates."""
    known = people_list(smap)
    return f"Whom should I {verb}? Give a VIP number" + (f" or a name: {known}." if known else ".")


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
            return ask(
                f"There is no {name!r} on the map. Which of these do you mean: {places(smap)}?"
            )
    if len(spec.via) > MAX_ITEMS or len(spec.constraints) > MAX_ITEMS:
        return ask(f"That is more than {MAX_ITEMS} places or constraints; please split it up.")
    if spec.vip is not None and not (0 <= spec.vip < 10_000):
        return ask(f"{spec.vip} is not a valid VIP number. {who_question(smap, spec.task)}")
    if spec.task in ("follow", "guide") and spec.vip is None:
        return ask(who_question(smap, spec.task))
    if spec.task in ("goto", "guide") and spec.goal is None:
        whom = ""
        if spec.task == "guide" and spec.vip is not None:
            person = smap.person_by_id(spec.vip)
            whom = f" {person.name} (VIP {spec.vip})" if person else f" VIP {spec.vip}"
        if spec.task == "guide":
            return ask(f"Where should I guide{whom} to? Places on the map: {places(smap)}.")
        if spec.via:
            return ask(
                f"Where should I go after {_say(smap, spec.via[-1])}? "
                f"Places on the map: {places(smap)}."
            )
        return ask(f"Where should I go? Places on the map: {places(smap)}.")

    goal = _canon(smap, spec.goal) if spec.goal else None
    via = [_canon(smap, v) for v in spec.via]
    avoided: dict[str, ConstraintSpec] = {}
    for c in spec.constraints:
        avoided.setdefault(_canon(smap, c.object), c)
    for name in ([goal] if goal else []) + via:
        if name in avoided:
            return ask(
                f"You asked me both to go to the {smap.spoken_name(name)} and to keep away "
                "from it. Which one should I do?"
            )

    try:
        if goal is not None and spec.task != "follow":
            plan["goal"] = {"name": goal, "xy": list(lib.approach_point(goal))}
        if spec.task != "follow":
            plan["via"] = [lib.via_point(v).to_dict() for v in _dedupe(via, goal)]
        constraints = []
        for name, c in avoided.items():
            margin = c.margin
            if margin is not None and not (math.isfinite(margin) and 0 <= margin <= MAX_MARGIN):
                return ask(
                    f"{margin:g} m from the {smap.spoken_name(name)} is more than I can keep "
                    f"(at most {MAX_MARGIN:g} m). How far should I stay away?"
                )
            kind = c.kind or (
                "safety_zone" if smap.object(name).laser_visible else "potential_obstacle"
            )
            if kind == "potential_obstacle":
                constraints.append(lib.potential_obstacle(name, margin or 0.0).to_dict())
            else:
                r = DEFAULT_SAFETY_MARGIN if margin is None else margin
                constraints.append(lib.safety_zone(name, r).to_dict())
    except FunctionError as exc:
        return ask(f"{exc}. Where else should I go?")
    plan["constraints"] = constraints
    return plan


def _find(smap: SemanticMap, name: str) -> str | None:
    try:
        return smap.object(name).name
    except KeyError:
        return None


def _canon(smap: SemanticMap, name: str) -> str:
    found = _find(smap, name)
    assert found is not None  # checked in interpret before
    return found


def _say(smap: SemanticMap, name: str) -> str:
    return "the " + smap.spoken_name(_canon(smap, name))


def _dedupe(via: list[str], goal: str | None) -> list[str]:
    """Via points without immediate repeats and without the goal at the end."""
    out: list[str] = []
    for v in via:
        if not out or out[-1] != v:
            out.append(v)
    while out and out[-1] == goal:
        out.pop()
    return out
