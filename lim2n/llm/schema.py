"""Pydantic plan models and the per-map JSON schema an LLM must answer in.

The model answers in names, never coordinates: ``goal``, ``via`` and each constraint's
``object`` are enums of the map's place names (its objects, then its regions), so a server
that enforces the schema cannot name something that is not there; margins are bounded and
arrays capped (small models otherwise repeat items until they run out of tokens). Servers
can fail open, so every answer is validated here again with the same models.
"""

from __future__ import annotations

import copy
from functools import lru_cache
from typing import Annotated, Any, Literal

try:
    from pydantic import (
        BaseModel,
        BeforeValidator,
        ConfigDict,
        Field,
        ValidationError,
        create_model,
    )
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the LLM plan schema needs pydantic: pip install 'lim2n[llm]'") from exc

from lim2n.llm.interpreter import MAX_ITEMS, MAX_MARGIN, MAX_VIP, ConstraintSpec, PlanSpec
from lim2n.llm.semantic_map import SemanticMap

MAX_CLARIFY = 200
"""Longest clarification question, in characters. llama.cpp turns ``maxLength: N`` into N
nested grammar groups and its server crashes past a depth of 256 (300 did, on every
request), so every length in the schema stays at or below this."""
SCHEMA_VERSION = 2
"""Bumped whenever the schema or its meaning changes (cached answers are keyed by it)."""
NO_QUESTION = frozenset(
    {"", "false", "null", "none", "no", "nil", "n/a", "na", "-", "0", "undefined", "no question"}
)
"""What small models write in ``clarify`` to mean "no question" (``"clarify": "false"``)."""

__all__ = [
    "ValidationError",
    "grammar_schema",
    "plan_json_schema",
    "plan_model",
    "question",
    "to_spec",
    "validate_answer",
]


def _no_bool(value: Any) -> Any:
    """JSON ``true`` or ``"5"`` is no VIP id (pydantic would read them as 1 and 5)."""
    if isinstance(value, bool | str):
        raise ValueError(f"expected an integer id or null, got {type(value).__name__}")
    return value


def _number(value: Any) -> Any:
    """A margin must be a JSON number: not ``true`` (1.0 to pydantic) nor ``"0.5"``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"expected a number of metres, got {type(value).__name__}")
    return value


def question(value: Any) -> Any:
    """The clarification question in ``value``, or None when it says there is none.

    ``false``, ``"false"``, ``"null"``, ``"None"``, ``""`` and the like are no question; any
    other string is one; other types are left for validation to refuse.
    """
    if value is None or value is False:
        return None
    if isinstance(value, str):
        text = value.strip()
        if text.strip(" .!").lower() in NO_QUESTION:
            return None
        return text
    return value


def plan_model(smap: SemanticMap) -> type[BaseModel]:
    """The pydantic model of an LLM answer for this map (place names as enums)."""
    return _plan_model(tuple(smap.place_names), bool(smap.region_names))


@lru_cache(maxsize=32)
def _plan_model(names: tuple[str, ...], regions: bool = False) -> type[BaseModel]:
    if not names:
        raise ValueError("the map has no objects or regions to name in a plan")
    # A map without regions keeps the words (and so the schema) it always had.
    thing = "object or region" if regions else "object"
    # Built at run time from the map's names, so the field types are plain values here.
    object_name: Any = Literal[names]
    strict = ConfigDict(extra="forbid")
    constraint_fields: dict[str, Any] = {
        "kind": (
            Literal["potential_obstacle", "safety_zone"],
            Field(description="potential_obstacle for things the laser cannot see"),
        ),
        "object": (object_name, Field(description=f"the map {thing} to keep away from")),
        "margin": (
            Annotated[float, BeforeValidator(_number)],
            Field(ge=0.0, le=MAX_MARGIN, allow_inf_nan=False, description="metres to keep"),
        ),
    }
    constraint: Any = create_model("Constraint", __config__=strict, **constraint_fields)
    plan_fields: dict[str, Any] = {
        "task": (Literal["goto", "follow", "guide"], ...),
        "vip": (
            Annotated[int | None, BeforeValidator(_no_bool)],
            Field(ge=0, le=MAX_VIP, description="id of the person to follow or guide"),
        ),
        "goal": (object_name | None, Field(description=f"end goal {thing}; null for follow")),
        "via": (list[object_name], Field(max_length=MAX_ITEMS, description="in order")),
        "constraints": (list[constraint], Field(max_length=MAX_ITEMS)),
        "clarify": (
            Annotated[str | None, BeforeValidator(question)],
            Field(max_length=MAX_CLARIFY, description="a question when unsure, else null"),
        ),
    }
    model: type[BaseModel] = create_model("Plan", __config__=strict, **plan_fields)
    return model


def plan_json_schema(smap: SemanticMap) -> dict[str, Any]:
    """The JSON schema of :func:`plan_model`, self-contained and strict.

    ``$ref``s are inlined and ``title``/``default`` dropped, every property is required
    and no extra ones are allowed: the subset that OpenAI's strict mode, llama.cpp's
    grammar converter and Ollama all accept.
    """
    raw = plan_model(smap).model_json_schema()
    defs = raw.pop("$defs", {})

    def clean(node: Any) -> Any:
        if isinstance(node, dict):
            if "$ref" in node:
                return clean(copy.deepcopy(defs[node["$ref"].split("/")[-1]]))
            out = {k: clean(v) for k, v in node.items() if k not in ("title", "default")}
            if out.get("type") == "object" and "properties" in out:
                out["required"] = list(out["properties"])
                out["additionalProperties"] = False
            return out
        if isinstance(node, list):
            return [clean(v) for v in node]
        return node

    schema: dict[str, Any] = clean(raw)
    return schema


MARGIN_STEP = 0.05
"""Margin resolution in m of :func:`grammar_schema` (a said margin is a round number)."""


def grammar_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """``schema`` for a server that turns it into a grammar (llama.cpp): each bounded number
    becomes an enum of the values from its minimum to its maximum in MARGIN_STEP steps.

    llama.cpp's converter keeps a number's type but drops its ``minimum``/``maximum``, so
    SmolLM2 answered margins of 3 and 4 m (above MAX_MARGIN) through the grammar; an enum
    it does enforce. Our validation still checks every answer.
    """

    def convert(node: Any) -> Any:
        if isinstance(node, dict):
            if node.get("type") == "number" and "minimum" in node and "maximum" in node:
                lo, hi = float(node["minimum"]), float(node["maximum"])
                steps = round((hi - lo) / MARGIN_STEP)
                values = [round(lo + i * MARGIN_STEP, 2) for i in range(steps + 1)]
                out = {k: v for k, v in node.items() if k not in ("type", "minimum", "maximum")}
                out["enum"] = [int(v) if v.is_integer() else v for v in values]
                return out
            return {k: convert(v) for k, v in node.items()}
        if isinstance(node, list):
            return [convert(v) for v in node]
        return node

    out: dict[str, Any] = convert(schema)
    return out


def validate_answer(smap: SemanticMap, data: Any) -> BaseModel:
    """Validate a decoded answer; raises pydantic's ValidationError."""
    return plan_model(smap).model_validate(data)


def to_spec(plan: BaseModel) -> PlanSpec:
    """The interpreter's :class:`PlanSpec` for a validated answer."""
    d = plan.model_dump()
    return PlanSpec(
        task=d["task"],
        vip=d["vip"],
        goal=d["goal"],
        via=list(d["via"]),
        constraints=[
            ConstraintSpec(object=c["object"], margin=float(c["margin"]), kind=c["kind"])
            for c in d["constraints"]
        ],
        clarify=question(d["clarify"]),
    )
