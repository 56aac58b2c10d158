"""What the page is told of a plan: the fused plan, and each part drawn with its source."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lim2n.envs.static_map import StaticMap
from lim2n.plan import ParseFn, Plan, fuse, parse_text, read_sketch
from lim2n.sketch.strokes import SketchConfig, SketchResult


@dataclass(frozen=True)
class Told:
    """The plan the robot will be told, and the items the page draws."""

    plan: Plan
    items: tuple[dict[str, Any], ...] = ()
    """Display items ``{"source": "text" | "sketch", "kind", "name", geometry...}``."""

    @property
    def clarify(self) -> str | None:
        """The question the robot asks instead of running, if any."""
        return self.plan.clarify

    def to_dict(self) -> dict[str, Any]:
        """The page's view: the fused plan in the ``lim2n parse`` shape under ``plan``, the
        mission it runs (None while a question stands) and the items to draw."""
        return {
            "clarify": self.clarify,
            "mission": None if self.clarify else self.plan.mission().to_dict(),
            "told": list(self.items),
            "plan": self.plan.to_json(),
        }


def tell(
    instruction: str,
    strokes: list[Any],
    clicks: list[Any],
    map_name: str,
    parse: ParseFn,
    backend: str,
    sketch_config: SketchConfig | None = None,
    via_radius: float = 0.5,
    smap: StaticMap | None = None,
) -> Told:
    """The instruction and the sketch fused (:func:`lim2n.plan.fuse`), as the page shows it;
    ``smap`` is ``map_name`` already loaded (the server keeps its maps)."""
    sketch = read_sketch(strokes, clicks, smap or map_name, sketch_config)
    plan = fuse(parse_text(instruction, map_name, backend, parse, via_radius), sketch, via_radius)
    return Told(plan, () if plan.clarify else _items(plan, sketch))


def _items(plan: Plan, sketch: SketchResult | None) -> tuple[dict[str, Any], ...]:
    """The text's constraints, via points and named goal, then the sketch's items."""
    src = plan.sources
    items: list[dict[str, Any]] = [
        {"source": "text", **c.to_dict()}
        for c, s in zip(plan.constraints, src.constraints, strict=True)
        if s == "text"
    ]
    items += [
        {"source": "text", "kind": "via", **v.to_dict()}
        for v, s in zip(plan.via, src.via, strict=True)
        if s == "text"
    ]
    if src.goal == "text" and plan.goal is not None and plan.goal_name:
        items.append(
            {"source": "text", "kind": "goal", "name": plan.goal_name, "xy": list(plan.goal)}
        )
    if sketch is not None:
        items += [{"source": "sketch", **i.to_dict()} for i in sketch.items]
    return tuple(items)
