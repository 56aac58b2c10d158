"""The one plan every entry point tells the robot, and the fusion of an instruction and a sketch.

A :class:`Plan` is what the robot is told: the task (``goto``, ``follow``, ``guide``), the
VIP, the goal, the via points in order, the constraints (potential obstacles and safety
zones), a clarification question when it cannot run yet, and where each part came from.
:func:`fuse` makes one from the parsed instruction and the interpreted sketch, by the same
rules for the browser UI, the benchmark, the hardware bridge and ``lim2n plan``:

* task and VIP come from the text;
* the goal is the clicked one, else the one the text names, else the end of a traced route;
* via points are the text's, then the routes' in drawing order;
* constraints are the text's and the sketch's;
* a question of the text stands only when the sketch does not answer it: a click or a
  traced route answers "where should I go?", nothing in a sketch answers "whom should I
  follow?".

:meth:`Plan.to_json` and :meth:`Plan.from_json` read and write the ``lim2n parse`` JSON shape
(DESIGN.md), which is also what ``lim2n plan`` prints and what the UI's ``POST /api/plan``
answers under ``"plan"``.

Example:
    >>> from lim2n.plan import Plan, make_plan
    >>> plan = make_plan("avoid the carpet", "apartment", clicks=[[9.0, 6.4]])
    >>> plan.clarify is None, plan.goal, plan.sources.goal
    (True, (9.0, 6.4), 'click')
    >>> [c.name for c in plan.constraints]
    ['carpet']
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from lim2n.config import ConfigError, check_keys, parse_json
from lim2n.envs.constraints import (
    PLAN_KEYS,
    TASKS,
    Constraint,
    ConstraintError,
    Mission,
    TaskName,
    ViaPoint,
    constraints_from,
    mission_fields,
)
from lim2n.errors import InputError

if TYPE_CHECKING:
    from lim2n.envs.static_map import StaticMap
    from lim2n.sketch.strokes import SketchConfig, SketchResult

Source = Literal["text", "sketch"]
"""Where a via point or a constraint came from."""
TEXT: Source = "text"
SKETCH: Source = "sketch"
GoalSource = Literal["text", "click", "route"]
"""Where the goal came from: named in the text, clicked, or the end of a traced route."""
ParseFn = Callable[[str, Any, str], Any]
"""``(text, map, backend) -> plan`` in the ``lim2n parse`` JSON shape; ``map`` as the caller
of :func:`make_plan` gave it (a name, a path or a loaded map)."""

CLICKED_GOAL = "clicked goal"
ROUTE_END = "end of the traced route"
NO_GOAL = "no goal: click on the map (Goal tool), trace a route, or name a place in the instruction"
NO_DRAWING = (
    "You mention something you drew, but there is no loop drawn on the map: draw a loop "
    "round it, or name it."
)
"""The question when the text keeps away from a drawing ("avoid the area I circled") and
the sketch has no closed loop to say where it is."""


class PlanError(InputError):
    """The instruction and the sketch do not make a runnable plan; the message says why."""


@dataclass(frozen=True)
class Sources:
    """Where each part of a plan came from (for drawing and for reports)."""

    goal: GoalSource | None = None
    via: tuple[Source, ...] = ()
    """One per via point, in order."""
    constraints: tuple[Source, ...] = ()
    """One per constraint, in order."""


@dataclass(frozen=True)
class Plan:
    """What the robot is told. With ``clarify`` set it may be partial, and nothing runs."""

    task: TaskName = "goto"
    vip: int | None = None
    goal: tuple[float, float] | None = None
    goal_name: str = ""
    via: tuple[ViaPoint, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    clarify: str | None = None
    sources: Sources = field(default_factory=Sources)
    drawing: bool = field(default=False, compare=False)
    """The text keeps away from something the user drew ("avoid the area I circled"),
    which only the sketch's loops place: :func:`fuse` asks for one when there is none. Set
    by :func:`parse_text`; no part of what the robot is told (and not in the JSON)."""

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise PlanError(f"plan task must be one of {TASKS}, got {self.task!r}")
        if self.sources.via and len(self.sources.via) != len(self.via):
            raise PlanError("plan sources: one source per via point")
        if self.sources.constraints and len(self.sources.constraints) != len(self.constraints):
            raise PlanError("plan sources: one source per constraint")

    @classmethod
    def of(cls, mission: Mission, constraints: Sequence[Constraint] = ()) -> Plan:
        """The plan that tells ``mission`` and ``constraints`` (a scenario's expected plan)."""
        return cls(
            task=mission.task,
            vip=mission.vip,
            goal=mission.goal,
            goal_name=mission.goal_name,
            via=mission.via,
            constraints=tuple(constraints),
        )

    # -- the robot's side --------------------------------------------------------------
    def mission(self) -> Mission:
        """The env's :class:`Mission`; PlanError when the plan asks a question or lacks what
        its task needs."""
        if self.clarify:
            raise PlanError(
                f"the plan asks for clarification ({self.clarify!r}); answer it before running"
            )
        try:
            return Mission(self.task, self.goal, self.goal_name, self.via, self.vip)
        except ConstraintError as exc:
            raise PlanError(str(exc)) from exc

    def reset_options(self) -> dict[str, Any]:
        """``env.reset(options=...)`` that tells the robot this plan."""
        return {"mission": self.mission(), "constraints": list(self.constraints)}

    def without_constraint_info(self) -> Plan:
        """The target only, as set "in code" for the paper's RL w/o CI: no via points and no
        constraints."""
        return replace(
            self, via=(), constraints=(), sources=replace(self.sources, via=(), constraints=())
        )

    # -- JSON ----------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The ``lim2n parse`` JSON shape (DESIGN.md)."""
        return {
            "task": self.task,
            "vip": self.vip,
            "goal": {
                "name": self.goal_name or None,
                "xy": None if self.goal is None else [self.goal[0], self.goal[1]],
            },
            "via": [v.to_dict() for v in self.via],
            "constraints": [c.to_dict() for c in self.constraints],
            "clarify": self.clarify,
        }

    @classmethod
    def from_json(cls, data: Any, where: str = "plan", via_radius: float = 0.5) -> Plan:
        """A plan from the ``lim2n parse`` JSON shape (a dict, its JSON text, or a Plan
        itself), its parts said to come from the text. Every part is checked, and a
        malformed one is a PlanError naming it; ``via_radius`` (m) is the passing radius of
        via points that give none."""
        if isinstance(data, Plan):
            return data
        if isinstance(data, str):
            try:
                data = parse_json(data, where)
            except ConfigError as exc:
                raise PlanError(f"{exc}: {data[:80]!r}") from None
        if not isinstance(data, dict):
            raise PlanError(
                f"{where}: expected a JSON object in the lim2n parse shape, got "
                f"{type(data).__name__}"
            )
        check_keys(data, PLAN_KEYS, where, PlanError, "field")
        try:
            fields = mission_fields(data, where, via_radius)
            constraints = constraints_from(data.get("constraints"), f"{where}.constraints")
        except ConstraintError as exc:
            raise PlanError(str(exc)) from exc
        clarify = data.get("clarify")
        if clarify is not None and not isinstance(clarify, str):
            raise PlanError(f"{where}.clarify: expected a question or null, got {clarify!r}")
        if fields["task"] not in TASKS:
            raise PlanError(f"{where}.task: expected one of {TASKS}, got {fields['task']!r}")
        # Whatever made the JSON, a goal or via point in a told hazard asks, never runs.
        question = clarify or _hazard(
            fields["goal_name"], fields["goal"], fields["via"], constraints
        )
        return cls(
            **fields,
            constraints=constraints,
            clarify=question or None,
            sources=Sources(
                goal="text" if fields["goal"] is not None else None,
                via=(TEXT,) * len(fields["via"]),
                constraints=(TEXT,) * len(constraints),
            ),
        )


# -- fusion ------------------------------------------------------------------------------
def fuse(text: Plan | None, sketch: SketchResult | None, via_radius: float = 0.5) -> Plan:
    """The plan of an instruction (``text``, already parsed) and a sketch, by the rules in
    this module's docstring. The result either runs (:meth:`Plan.mission` succeeds) or asks
    a question; anything else is a PlanError saying what to add."""
    base = text if text is not None else Plan()
    route = sketch.via(via_radius) if sketch is not None else ()
    click = sketch.goal if sketch is not None else None
    goal, goal_name = base.goal, base.goal_name
    goal_from = base.sources.goal or ("text" if goal is not None else None)
    via = base.via + route
    via_src: tuple[Source, ...] = (*_sources(base.sources.via, base.via), *(SKETCH,) * len(route))
    if click is not None:
        goal, goal_name, goal_from = click, CLICKED_GOAL, "click"
    elif goal is None and base.task != "follow" and route:
        goal, goal_name, goal_from = via[-1].xy, ROUTE_END, "route"
        via, via_src = via[:-1], via_src[:-1]
    sketched = sketch.constraints if sketch is not None else ()
    clarify = base.clarify
    if clarify and base.goal is None and goal is not None and _asks_for_goal(clarify):
        clarify = None
    if clarify is None and base.drawing and not sketched:
        clarify = NO_DRAWING  # "avoid the area I circled", and no loop drawn
    plan = Plan(
        task=base.task,
        vip=base.vip,
        goal=goal,
        goal_name=goal_name,
        via=via,
        constraints=base.constraints + sketched,
        clarify=clarify,
        sources=Sources(
            goal=goal_from,
            via=via_src,
            constraints=(
                *_sources(base.sources.constraints, base.constraints),
                *(SKETCH,) * len(sketched),
            ),
        ),
    )
    if plan.clarify is None:
        # A click or a route must not land in a zone the text or the sketch keeps out of.
        question = _hazard(
            goal_name if goal_from == "text" else "",
            goal if plan.task != "follow" else None,
            via,
            plan.constraints,
        )
        if question is not None:
            return replace(plan, clarify=question)
    if plan.clarify is None:
        if plan.goal is None and plan.task in ("goto", "guide"):
            raise PlanError(NO_GOAL)
        plan.mission()
    return plan


def _sources(given: tuple[Source, ...], items: tuple[Any, ...]) -> tuple[Source, ...]:
    """The sources of a text plan's items (a plan built by hand names none: text)."""
    return given if len(given) == len(items) else (TEXT,) * len(items)


def _hazard(
    goal_name: str,
    goal: tuple[float, float] | None,
    via: Sequence[ViaPoint],
    constraints: Sequence[Constraint],
) -> str | None:
    """The language layer's map-free safety check (:func:`lim2n.llm.checks.hazard_question`):
    the question when the goal or a via point is a place the plan keeps away from or lies
    inside one of its constraints, else None."""
    if not constraints or (goal is None and not via):
        return None
    from lim2n.llm.checks import hazard_question

    return hazard_question(goal_name, goal, [(v.name, v.xy) for v in via], constraints)


def _asks_for_goal(question: str) -> bool:
    from lim2n.llm.clarify import asks_for_goal

    return asks_for_goal(question)


def parse_text(
    text: str,
    map: Any,
    backend: str = "rules",
    parse: ParseFn | None = None,
    via_radius: float = 0.5,
) -> Plan | None:
    """The text's plan (None for an empty text): ``parse`` (default: the language layer with
    ``backend``) on ``map``, checked as :meth:`Plan.from_json` checks it."""
    if not isinstance(text, str):
        raise PlanError(f"the instruction must be text, got {type(text).__name__}")
    if not text.strip():
        return None
    raw = (parse or _parse_instruction)(text.strip(), map, backend)
    plan = Plan.from_json(raw, "the parsed plan", via_radius)
    return replace(plan, drawing=True) if _refers_to_drawing(text, map) else plan


def _refers_to_drawing(text: str, map: Any) -> bool:
    """Whether the text keeps away from something drawn on the map
    (:func:`lim2n.llm.rules.refers_to_drawing`)."""
    from lim2n.llm.rules import refers_to_drawing

    return refers_to_drawing(text, map)


def read_sketch(
    strokes: Sequence[Any],
    clicks: Sequence[Any],
    map: StaticMap | str | Path,
    config: SketchConfig | None = None,
) -> SketchResult | None:
    """The sketch layer's reading of strokes and clicks in map metres (None for no sketch);
    a SketchError names the stroke or click it cannot read."""
    from lim2n.sketch.strokes import SketchError, interpret_strokes

    for what, given in (("strokes", strokes), ("clicks", clicks)):
        if not isinstance(given, list | tuple):
            raise SketchError(f"sketch: {what!r} must be a list, got {type(given).__name__}")
    if not strokes and not clicks:
        return None
    from lim2n.envs.static_map import StaticMap

    smap = map if isinstance(map, StaticMap) else StaticMap.load(map)
    return interpret_strokes(list(strokes), list(clicks), smap, config)


def make_plan(
    text: str,
    map: StaticMap | str | Path,
    strokes: Sequence[Any] = (),
    clicks: Sequence[Any] = (),
    *,
    backend: str = "rules",
    parse: ParseFn | None = None,
    sketch_config: SketchConfig | None = None,
    via_radius: float = 0.5,
) -> Plan:
    """The fused plan of an instruction and a sketch on ``map`` (a built-in name, a map YAML
    path or a loaded map): :func:`fuse` of :func:`parse_text` and :func:`read_sketch`. Empty
    text and no sketch is a PlanError."""
    return fuse(
        parse_text(text, map, backend, parse, via_radius),
        read_sketch(strokes, clicks, map, sketch_config),
        via_radius,
    )


def _parse_instruction(text: str, map: Any, backend: str) -> dict[str, Any]:
    try:
        from lim2n.llm import parse_instruction
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            "planning from text needs the language layer (lim2n.llm): pip install 'lim2n[llm]'"
        ) from exc
    plan: dict[str, Any] = parse_instruction(text, map=map, backend=backend)
    return plan


__all__ = [
    "CLICKED_GOAL",
    "NO_DRAWING",
    "NO_GOAL",
    "PLAN_KEYS",
    "ROUTE_END",
    "GoalSource",
    "ParseFn",
    "Plan",
    "PlanError",
    "Source",
    "Sources",
    "fuse",
    "make_plan",
    "parse_text",
    "read_sketch",
]
