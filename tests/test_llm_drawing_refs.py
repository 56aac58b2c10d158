"""References to the user's drawing ("avoid the area I circled"): the sketch places them.

A phrase in a keep-away role whose head is the drawing gives the text no constraint and no
question; the fused plan keeps away from the sketch's loop. With no loop drawn the plan asks
for one (:data:`lim2n.plan.NO_DRAWING`); a map object named with a drawing verb stays the
text's constraint.
"""

from __future__ import annotations

import pytest

from lim2n.llm.rules import RulesBackend, refers_to_drawing
from lim2n.llm.semantic_map import SemanticMap
from lim2n.plan import NO_DRAWING, make_plan, parse_text

# Closed loops in free floor, clear of every object (a potential obstacle each).
L_FLAT_LOOP = [[2.5, 2.6], [3.0, 2.5], [3.4, 2.8], [3.3, 3.3], [2.8, 3.4], [2.4, 3.1], [2.5, 2.6]]
APARTMENT_LOOP = [[5.0, 3.6], [6.0, 3.6], [6.0, 4.4], [5.0, 4.4], [5.0, 3.7]]
LOOPS = {"l_flat": L_FLAT_LOOP, "apartment": APARTMENT_LOOP}
GOALS = {"l_flat": "recliner", "apartment": "fridge"}

REPORTED = [
    "Go to the {goal} and avoid the wet patch I circled.",
    "Go to the {goal} and keep off the spill I drew.",
    "Go to the {goal}, avoiding the area I circled.",
    "Go to the {goal} and avoid the area I drew.",
    "Go to the {goal} without driving through the circled area.",
    "Go to the {goal} but avoid the marked area.",
    "Go to the {goal} and avoid the sketch.",
    "Go to the {goal} and avoid the drawn region.",
]
NEW_FORMS = [
    "Go to the {goal} and keep out of the puddle that I circled on the map.",
    "Go to the {goal} and stay away from the spot you marked.",
    "Go to the {goal}, steering clear of the zone I outlined in red.",
    "Go to the {goal} and avoid the bit I have just highlighted.",
    "Go to the {goal} and avoid the area I've circled.",
    "Go to the {goal}. Keep clear of the highlighted spot.",
    "Go to the {goal} and avoid my drawing.",
    "Go to the {goal} and avoid the circles I drew.",
    "Go to the {goal} and avoid the outline I drew on the map.",
    "Go to the {goal} and stay off the mess I scribbled.",
    "Go to the {goal} and do not drive over the place I marked.",
    "Go to the {goal} and avoid the region marked on the map.",
    "Go to the {goal} and avoid the spot I drew a circle around.",
    "Go to the {goal} but do not go near the part I sketched earlier.",
    "Go to the {goal}. Stay away from the area I marked off.",
    "Go to the {goal}, there is a spill I circled.",
    "Avoid the area I circled and go to the {goal}.",
    "Go to the {goal} and keep off where I marked.",
    "Go to the {goal} and avoid everything I circled.",
    "Go to the {goal} and avoid the red circle.",
    "Go to the {goal} and avoid the area I circled, and do not touch it.",
    # These worked before; they still do, and now say they refer to the drawing.
    "Go to the {goal} and avoid what I drew.",
    "Go to the {goal} and keep out of what I circled.",
    "Go to the {goal} and avoid the circle.",
]
SENTENCES = [(m, s) for m in LOOPS for s in REPORTED + NEW_FORMS]


def _ids(cases: list[tuple[str, str]]) -> list[str]:
    return [f"{m}:{s.format(goal='X')}" for m, s in cases]


@pytest.mark.parametrize(("map_name", "sentence"), SENTENCES, ids=_ids(SENTENCES))
def test_the_sketch_supplies_the_constraint(map_name: str, sentence: str) -> None:
    text = sentence.format(goal=GOALS[map_name])
    plan = make_plan(text, map_name, [LOOPS[map_name]], backend="rules")
    assert plan.clarify is None
    assert plan.goal_name == GOALS[map_name]
    assert plan.sources.goal == "text"
    assert [c.kind for c in plan.constraints] == ["potential_obstacle"]
    assert plan.sources.constraints == ("sketch",)
    plan.mission()  # it runs


@pytest.mark.parametrize(("map_name", "sentence"), SENTENCES, ids=_ids(SENTENCES))
def test_without_a_loop_the_plan_asks_for_one(map_name: str, sentence: str) -> None:
    text = sentence.format(goal=GOALS[map_name])
    plan = make_plan(text, map_name, [], clicks=[], backend="rules")
    assert plan.clarify == NO_DRAWING
    assert plan.constraints == ()


def test_the_text_alone_names_no_constraint_and_asks_nothing() -> None:
    # The parse itself (no sketch yet) keeps the goal and flags the drawing for fuse.
    text = "Go to the recliner and avoid the area I circled."
    plan = parse_text(text, "l_flat")
    assert plan is not None
    assert plan.clarify is None and plan.goal_name == "recliner" and plan.constraints == ()
    assert plan.drawing
    assert refers_to_drawing(text, "l_flat")


def test_a_traced_route_is_no_loop_to_keep_away_from() -> None:
    route = [[2.0, 3.0], [4.0, 3.0], [6.0, 3.5]]
    plan = make_plan("Go to the recliner and avoid the area I drew.", "l_flat", [route])
    assert plan.clarify == NO_DRAWING


def test_a_clicked_goal_and_a_loop_answer_both() -> None:
    plan = make_plan("Avoid the area I circled.", "l_flat", [L_FLAT_LOOP], clicks=[[1.5, 4.0]])
    assert plan.clarify is None and plan.sources.goal == "click"
    assert plan.sources.constraints == ("sketch",)


def test_named_constraints_and_the_drawing_together() -> None:
    plan = make_plan(
        "Go to the recliner and avoid the kitchen and the area I circled.", "l_flat", [L_FLAT_LOOP]
    )
    assert plan.clarify is None
    assert [c.name for c in plan.constraints] == ["kitchen", "sketch_1"]
    assert plan.sources.constraints == ("text", "sketch")
    plan = make_plan("Go to the recliner and avoid the kitchen and the area I circled.", "l_flat")
    assert plan.clarify == NO_DRAWING


@pytest.mark.parametrize(
    ("map_name", "text", "name"),
    [
        ("l_flat", "Go to the recliner and avoid the breakfast bar I circled.", "breakfast_bar"),
        ("l_flat", "Go to the recliner, keep off the hall runner that I marked on the map.",
         "hall_runner"),
        ("apartment", "Go to the fridge and avoid the box I circled.", "box"),
    ],
)  # fmt: skip
def test_a_named_map_object_wins_over_the_drawing_verb(map_name: str, text: str, name: str) -> None:
    # The user named a real object and said how they showed it: the name is unambiguous
    # and works with or without a sketch, so it stays the text's constraint (a loop drawn
    # round it adds the sketch's own), and no drawing is asked for when none is there.
    plan = make_plan(text, map_name, [LOOPS[map_name]])
    assert plan.clarify is None
    assert [c.name for c in plan.constraints] == [name, "sketch_1"]
    assert plan.sources.constraints == ("text", "sketch")
    alone = make_plan(text, map_name)
    assert alone.clarify is None and [c.name for c in alone.constraints] == [name]
    assert not refers_to_drawing(text, map_name)


@pytest.mark.parametrize(
    "text",
    ["Go to the recliner and avoid it.", "Go to the recliner and avoid this."],
)
def test_pronouns_keep_their_reading(text: str) -> None:
    # "it" is the recliner, as before: a contradiction to ask about, sketch or not.
    for strokes in ([], [L_FLAT_LOOP]):
        plan = make_plan(text, "l_flat", strokes)
        assert plan.clarify is not None and "keep away from it" in plan.clarify
    assert not refers_to_drawing(text, "l_flat")


@pytest.mark.parametrize(
    "text",
    [
        "Go to the recliner and avoid the kitchen.",
        "Go to the recliner and avoid the drawers.",  # the chest of drawers, not "drew"
        "Go to the recliner and pass the breakfast bar.",
    ],
)
def test_no_drawing_no_question(text: str) -> None:
    plan = make_plan(text, "l_flat")
    assert plan.clarify is None
    assert not refers_to_drawing(text, "l_flat")


def test_a_drawing_is_no_destination() -> None:
    # Only keep-away roles read the drawing; "go to the spot I marked" still asks where.
    plan = make_plan("Go to the spot I marked.", "l_flat", [L_FLAT_LOOP])
    assert plan.clarify is not None and "spot i marked" in plan.clarify


def test_a_room_named_like_a_drawing_is_still_asked_about() -> None:
    plan = make_plan("Go to the fridge and avoid the drawing room.", "apartment")
    assert plan.clarify is not None and "drawing room" in plan.clarify


def test_explain_shows_the_drawing() -> None:
    rows = RulesBackend(SemanticMap.load("l_flat")).explain(
        "Go to the recliner and avoid the wet patch I circled."
    )
    assert [(r.role, r.name) for r in rows] == [
        ("task", "goto"),
        ("goal", "recliner"),
        ("avoid", None),
    ]
    assert rows[-1].words == "avoid the wet patch i circled (= the drawing)"
