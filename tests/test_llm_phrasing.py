"""Constructions the rules parser used to read wrongly, found writing benchmark tests for the
held-out homes (studio, doorway_flat): each reported sentence, and variants of its
construction on those maps and the apartment.

- "on (your / the) way to X, <via verb> Y": X is the goal, Y a stop before it;
- "head into ROOM and stop at X": X is the goal, the room is passed on the way;
- "give X a wide berth (of DIST)": a safety zone round X (the parser's wide margin unless a
  distance is said);
- "do not get closer than / no closer than DIST to X (on the way to Y)": a zone round X, Y
  the goal;
- a distance binds to the object it names ("within 40 cm of the table"), not to an object
  coordinated before it ("without touching the mat or ...").
"""

from __future__ import annotations

import pytest

from lim2n.llm.rules import WIDE_MARGIN
from lim2n.plan import parse_text

PO, SZ = "potential_obstacle", "safety_zone"

# (map, instruction, task, goal, via in order, constraints as (kind, name, margin))
Case = tuple[str, str, str, str, list[str], list[tuple[str, str, float]]]

REPORTED: list[Case] = [
    ("studio", "On your way to the daybed, stop by the ottoman.", "goto", "daybed",
     ["ottoman"], []),
    ("doorway_flat", "On your way to the tv bench, swing by the coffee table.", "goto",
     "media_console", ["coffee_table"], []),
    ("doorway_flat", "Head into the bedroom and stop at the wardrobe.", "goto", "wardrobe",
     ["bedroom"], []),
    ("studio", "Go to the fridge but give the plant a wide berth.", "goto", "mini_fridge",
     [], [(SZ, "potted_plant", WIDE_MARGIN)]),
    ("doorway_flat", "Go to the dresser and give the bed a wide berth of half a metre.", "goto",
     "dresser", [], [(SZ, "double_bed", 0.5)]),
    ("studio",
     "Don't get closer than 40 cm to the bistro table on the way to the mini fridge.",
     "goto", "mini_fridge", [], [(SZ, "bistro_table", 0.4)]),
    ("studio",
     "Get to the mini fridge without touching the mat or coming within 40 cm of the bistro "
     "table.", "goto", "mini_fridge", [], [(PO, "yoga_mat", 0.0), (SZ, "bistro_table", 0.4)]),
]  # fmt: skip

ON_THE_WAY: list[Case] = [
    ("apartment", "On your way to the fridge, stop at the box.", "goto", "fridge", ["box"], []),
    ("apartment", "On the way to the sofa, pass by the armchair and then the dining table.",
     "goto", "sofa", ["armchair", "dining_table"], []),
    ("apartment", "Go past the bookshelf on your way to the tv stand.", "goto", "tv_stand",
     ["bookshelf"], []),
    ("apartment", "En route to the kitchen counter, swing by the glass cabinet.", "goto",
     "kitchen_counter", ["glass_cabinet"], []),
    ("apartment", "Please stop at the box on your way back to the fridge.", "goto", "fridge",
     ["box"], []),
    ("apartment", "On your way to the fridge stop by the box", "goto", "fridge", ["box"], []),
    ("apartment", "Go to the sofa, on the way to the fridge.", "goto", "fridge", ["sofa"], []),
    ("apartment", "On your way to the fridge, avoid the carpet and pass the box.", "goto",
     "fridge", ["box"], [(PO, "carpet", 0.0)]),
    ("apartment", "Guide VIP 3 to the sofa, and on the way to the sofa stop by the box.",
     "guide", "sofa", ["box"], []),
    ("studio", "On your way over to the work desk, drop by the coat rack.", "goto",
     "work_desk", ["coat_rack"], []),
]  # fmt: skip

ROOM_THEN_STOP: list[Case] = [
    ("doorway_flat", "Go into the living room and stop at the loveseat.", "goto", "loveseat",
     ["living_room"], []),
    ("studio", "Head over to the kitchenette and stop by the mini fridge.", "goto",
     "mini_fridge", ["kitchenette"], []),
    ("studio", "Go to the sleeping nook and stop at the daybed.", "goto", "daybed",
     ["sleeping_nook"], []),
    # A stop on the way is no final stop: the room stays the goal.
    ("studio", "Go to the work corner, stopping at the daybed.", "goto", "work_corner",
     ["daybed"], []),
    ("studio", "Go to the work corner but stop at the ottoman first.", "goto", "work_corner",
     ["ottoman"], []),
    ("doorway_flat", "Go into the bedroom.", "goto", "bedroom", [], []),
]  # fmt: skip

WIDE_BERTH: list[Case] = [
    ("apartment", "Go to the sofa and give the box a wide berth.", "goto", "sofa", [],
     [(SZ, "box", WIDE_MARGIN)]),
    ("apartment", "Head to the tv stand, giving the dining table a berth of 50 cm.", "goto",
     "tv_stand", [], [(SZ, "dining_table", 0.5)]),
    ("apartment", "Go to the armchair and give a wide berth to the glass cabinet.", "goto",
     "armchair", [], [(SZ, "glass_cabinet", WIDE_MARGIN)]),
    ("apartment", "Go to the armchair and give the box plenty of room.", "goto", "armchair",
     [], [(SZ, "box", WIDE_MARGIN)]),
    ("apartment", "Go to the armchair and give the box some space.", "goto", "armchair", [],
     [(SZ, "box", 0.3)]),
    ("apartment", "Go to the fridge. Give the sofa a wide berth.", "goto", "fridge", [],
     [(SZ, "sofa", WIDE_MARGIN)]),
    ("studio", "Go to the daybed and give the floor lamp 40 cm.", "goto", "daybed", [],
     [(SZ, "floor_lamp", 0.4)]),
    ("apartment", "Go to the fridge. The box is in the way, give it a wide berth.", "goto",
     "fridge", [], [(SZ, "box", WIDE_MARGIN)]),
    # The wide margin of "keep well away from it" reaches a thing said to be there too.
    ("apartment", "Go to the fridge. There is a box, keep well away from it.", "goto",
     "fridge", [], [(SZ, "box", WIDE_MARGIN)]),
    ("apartment", "Go to the fridge and give me a call.", "goto", "fridge", [], []),
]  # fmt: skip

NO_CLOSER: list[Case] = [
    ("apartment", "Do not get closer than 50 cm to the box on the way to the sofa.", "goto",
     "sofa", [], [(SZ, "box", 0.5)]),
    ("apartment",
     "Never get closer than half a metre to the armchair on your way to the fridge.", "goto",
     "fridge", [], [(SZ, "armchair", 0.5)]),
    ("apartment", "No closer than 1 m to the glass cabinet on the way to the tv stand, please.",
     "goto", "tv_stand", [], [(SZ, "glass_cabinet", 1.0)]),
    ("apartment", "On the way to the fridge, don't get closer than 40 cm to the box.", "goto",
     "fridge", [], [(SZ, "box", 0.4)]),
    # "closer" is a word of the cue, not a misspelt "closet" (the wardrobe's alias).
    ("doorway_flat", "Go to the dresser and don't get closer than 40 cm to the bed.", "goto",
     "dresser", [], [(SZ, "double_bed", 0.4)]),
    ("doorway_flat",
     "No closer than 30 cm to the coffee table on the way to the loveseat, please.", "goto",
     "loveseat", [], [(SZ, "coffee_table", 0.3)]),
]  # fmt: skip

DISTANCE_BINDING: list[Case] = [
    ("apartment",
     "Get to the sofa without stepping on the carpet or coming within 50 cm of the box.",
     "goto", "sofa", [], [(PO, "carpet", 0.0), (SZ, "box", 0.5)]),
    ("apartment",
     "Go to the fridge, avoiding the carpet and staying 40 cm away from the armchair.",
     "goto", "fridge", [], [(PO, "carpet", 0.0), (SZ, "armchair", 0.4)]),
    ("apartment",
     "Go to the fridge without touching the carpet or getting within 1 m of the dining table.",
     "goto", "fridge", [], [(PO, "carpet", 0.0), (SZ, "dining_table", 1.0)]),
    # A distance after its object, naming no other, is still that object's.
    ("apartment", "Avoid the box by 40 cm and go to the sofa.", "goto", "sofa", [],
     [(SZ, "box", 0.4)]),
    ("apartment", "Keep 40 cm from the box and the armchair and go to the sofa.", "goto",
     "sofa", [], [(SZ, "box", 0.4), (SZ, "armchair", 0.4)]),
]  # fmt: skip

ALL = REPORTED + ON_THE_WAY + ROOM_THEN_STOP + WIDE_BERTH + NO_CLOSER + DISTANCE_BINDING


@pytest.mark.parametrize(
    ("map_name", "text", "task", "goal", "via", "constraints"),
    ALL,
    ids=[f"{c[0]}: {c[1]}" for c in ALL],
)
def test_plan(
    map_name: str,
    text: str,
    task: str,
    goal: str,
    via: list[str],
    constraints: list[tuple[str, str, float]],
) -> None:
    plan = parse_text(text, map_name)
    assert plan is not None
    assert plan.clarify is None
    assert plan.task == task
    assert plan.goal_name == goal
    assert [v.name for v in plan.via] == via
    got = sorted((c.kind, c.name, round(c.margin, 3)) for c in plan.constraints)
    assert got == sorted((k, n, round(m, 3)) for k, n, m in constraints)


def test_the_way_to_without_on_is_no_trip_end() -> None:
    """ "Show Jordan the way to the bedside table": "the way to" alone is no "on the way"."""
    plan = parse_text("Show Jordan the way to the bedside table.", "doorway_flat")
    assert plan is not None and plan.clarify is None
    assert (plan.task, plan.goal_name, plan.via) == ("guide", "nightstand", ())
