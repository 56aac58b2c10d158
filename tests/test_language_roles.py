"""Semantic roles in the rules parser: where the person is, ordered stops, hazards, rooms.

Each class of miss measured on paraphrases (issue 18) with several phrasings, then a
property test that composes instructions from role templates and reads the roles back.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from lim2n.llm import SemanticMap, parse_instruction
from lim2n.llm.interpreter import PlanSpec
from lim2n.llm.rules import RoleEvidence, RulesBackend

FLAT = Path(__file__).parent / "data" / "nav2" / "flat_named.yaml"  # rooms, Robin

# A 12 x 8 m house with the things the paraphrases name, two rooms and four people.
HOUSE = """\
name: roles_house
size: [12.0, 8.0]
objects:
  - {name: stove, center: [1.0, 7.0], size: [0.6, 0.6]}
  - {name: fridge, center: [2.0, 7.0], size: [0.6, 0.6]}
  - {name: counter, center: [3.5, 7.2], size: [1.5, 0.5]}
  - {name: drawer, center: [5.0, 7.2], size: [0.5, 0.5]}
  - {name: couch, center: [9.0, 1.0], size: [2.0, 0.8], aliases: [sofa]}
  - {name: center_table, center: [6.0, 4.0], size: [1.0, 1.0]}
  - {name: side_table, center: [10.5, 2.5], size: [0.5, 0.5]}
  - {name: dining_table, center: [3.0, 4.0], size: [1.4, 0.9]}
  - {name: desk, center: [11.0, 6.0], size: [1.0, 0.6]}
  - {name: vase, center: [7.5, 6.5], size: [0.3, 0.3]}
  - {name: piano, center: [9.0, 7.0], size: [1.5, 0.6]}
  - {name: cupboard, center: [0.6, 3.0], size: [0.5, 1.0]}
  - {name: bookshelf, center: [0.5, 5.5], size: [0.4, 1.2]}
  - {name: baby_chair, center: [4.5, 3.0], size: [0.5, 0.5]}
  - {name: lamp, center: [7.0, 1.0], size: [0.3, 0.3]}
  - {name: puddle, center: [5.5, 5.8], size: [0.5, 0.5], laser_visible: false, aliases: [spill]}
regions:
  - {name: living_room, polygon: [[6, 0], [12, 0], [12, 4], [6, 4]]}
  - {name: dining_room, polygon: [[0, 2], [6, 2], [6, 5], [0, 5]]}
people:
  - {name: Alex, id: 2}
  - {name: Jamie, id: 4}
  - {name: Taylor, id: 5}
  - {name: Michael, id: 7}
"""


@pytest.fixture(scope="module")
def house(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("roles") / "house.yaml"
    path.write_text(HOUSE)
    return path


@pytest.fixture(scope="module")
def rules(house: Path) -> RulesBackend:
    return RulesBackend(SemanticMap.load(house))


def roles(spec: PlanSpec) -> dict[str, Any]:
    assert spec.clarify is None, spec.clarify
    return {
        "task": spec.task,
        "vip": spec.vip,
        "goal": spec.goal,
        "via": spec.via,
        "pickup": spec.pickup,
        "avoid": [(c.object, c.margin) for c in spec.constraints],
    }


def want(
    task: str = "goto",
    vip: int | None = None,
    goal: str | None = None,
    via: list[str] | None = None,
    pickup: str | None = None,
    avoid: list[tuple[str, float | None]] | None = None,
) -> dict[str, Any]:
    return {
        "task": task,
        "vip": vip,
        "goal": goal,
        "via": via or [],
        "pickup": pickup,
        "avoid": avoid or [],
    }


PICKUP = [
    ("Please take Alex to the fridge from the drawer", want("guide", 2, "fridge", pickup="drawer")),
    ("go with Jamie who is at the couch to the stove", want("guide", 4, "stove", pickup="couch")),
    (
        "meet Taylor at the center table and escort them to the sofa",
        want("guide", 5, "couch", pickup="center_table"),
    ),
    (
        "bring Jamie from the dining table to the side table",
        want("guide", 4, "side_table", pickup="dining_table"),
    ),
    (
        "walk Alex, who's sitting on the couch, to the piano",
        want("guide", 2, "piano", pickup="couch"),
    ),
    ("Jamie is at the piano, guide her to the stove", want("guide", 4, "stove", pickup="piano")),
    (
        "fetch Taylor from the vase and bring them to the desk",
        want("guide", 5, "desk", pickup="vase"),
    ),
    (
        "escort VIP 4 from the side table to the fridge",
        want("guide", 4, "fridge", pickup="side_table"),
    ),
    (
        "take person 2 to the desk via the vase from the lamp",
        want("guide", 2, "desk", ["vase"], pickup="lamp"),
    ),
    ("follow Taylor from the couch", want("follow", 5, pickup="couch")),
    (
        "Could you collect Alex from the couch and drop them off at the piano?",
        want("guide", 2, "piano", pickup="couch"),
    ),
    (
        "Lead Alex to the stove; he is currently sitting at the desk.",
        want("guide", 2, "stove", pickup="desk"),
    ),
    (
        "Alex is waiting by the lamp; please take him over to the desk.",
        want("guide", 2, "desk", pickup="lamp"),
    ),
]

ORDER = [
    (
        "go to the desk after passing the vase and then the piano",
        want(goal="desk", via=["vase", "piano"]),
    ),
    (
        "take person 3 to the cupboard via the bookshelf and then the desk",
        want("guide", 3, "cupboard", ["bookshelf", "desk"]),
    ),
    (
        "first the vase, then the piano, and finally the desk",
        want(goal="desk", via=["vase", "piano"]),
    ),
    ("go to the desk and stop by the vase on the way", want(goal="desk", via=["vase"])),
    (
        "go to the desk, stop by the vase and the piano on the way",
        want(goal="desk", via=["vase", "piano"]),
    ),
    ("go to the piano by way of the lamp then the vase", want(goal="piano", via=["lamp", "vase"])),
    ("head to the desk via the vase, then via the piano", want(goal="desk", via=["vase", "piano"])),
    ("Go to the stove, then go to the fridge", want(goal="fridge", via=["stove"])),
    ("go via the lamp and then to the desk", want(goal="desk", via=["lamp"])),
    (
        "Start at the vase, then swing by the piano, and end at the desk.",
        want(goal="desk", via=["vase", "piano"]),
    ),
    ("go to the fridge, then the stove, then the desk", want(goal="desk", via=["fridge", "stove"])),
    (
        "Go to the desk via the vase and the piano, in that order.",
        want(goal="desk", via=["vase", "piano"]),
    ),
]

HAZARD = [
    (
        "Go to the desk. The puddle is slippery, so stay clear of it.",
        want(goal="desk", avoid=[("puddle", None)]),
    ),
    # the vase only says where the water is (water is not on this map)
    ("Drive to the desk. Careful, there's water on the floor near the vase.", want(goal="desk")),
    (
        "Please go to the stove. There is a spill on the floor, avoid it, and stay 50 cm from "
        "the dining table.",
        want(goal="stove", avoid=[("puddle", None), ("dining_table", 0.5)]),
    ),
    (
        "Go to the desk. There's a puddle near the lamp, stay away from it.",
        want(goal="desk", avoid=[("puddle", None)]),
    ),
    (
        "Head to the desk. A spill is on the floor by the vase. Keep off it.",
        want(goal="desk", avoid=[("puddle", None)]),
    ),
    ("go to the desk, there is a spill near the lamp", want(goal="desk", avoid=[("puddle", None)])),
    (
        "Go to the desk. Watch out, there is a spill, go around it.",
        want(goal="desk", avoid=[("puddle", None)]),
    ),
    (
        "Go to the piano. Someone left a spill on the floor, keep off it.",
        want(goal="piano", avoid=[("puddle", None)]),
    ),
]

NOT_CONSTRAINTS = [
    (
        "take Michael out of the baby chair and over to the counter",
        want("guide", 7, "counter", pickup="baby_chair"),
    ),
    (
        "guide Alex out of the living room to the desk",
        want("guide", 2, "desk", pickup="living_room"),
    ),
    ("go from the lamp to the desk", want(goal="desk")),
    ("take me to the desk from the lamp", want(goal="desk")),
    # ... while "keep/stay out of" still keeps out
    (
        "Follow Jamie but stay out of the dining room",
        want("follow", 4, avoid=[("dining_room", None)]),
    ),
    (
        "go to the desk and keep out of the dining room",
        want(goal="desk", avoid=[("dining_room", None)]),
    ),
]

DISTANCES = [
    ("keep two meters from the lamp and go to the desk", 2.0),
    ("go to the desk, stay 50 centimetres away from the lamp", 0.5),
    ("go to the desk, keep a 0.6 m distance from the lamp", 0.6),
    ("go to the desk keeping at least 1 meter from the lamp", 1.0),
    ("go to the desk and keep your distance from the lamp", None),
    ("go to the desk and keep 0.4 from the lamp", 0.4),
]

TASKS = [
    ("accompany Alex to the desk", want("guide", 2, "desk")),
    ("escort Jamie to the piano", want("guide", 4, "piano")),
    ("walk behind Jamie", want("follow", 4)),
    ("come along behind Taylor", want("follow", 5)),
    ("lead VIP05 to the piano", want("guide", 5, "piano")),
    ("bring person 7 to the stove", want("guide", 7, "stove")),
    ("show Michael how to get to the stove", want("guide", 7, "stove")),
]


@pytest.mark.parametrize(("text", "expected"), PICKUP, ids=[t for t, _ in PICKUP])
def test_pickup_is_never_a_stop(rules: RulesBackend, text: str, expected: dict[str, Any]) -> None:
    assert roles(rules.parse(text)) == expected


@pytest.mark.parametrize(("text", "expected"), ORDER, ids=[t for t, _ in ORDER])
def test_ordered_via_points(rules: RulesBackend, text: str, expected: dict[str, Any]) -> None:
    assert roles(rules.parse(text)) == expected


@pytest.mark.parametrize(("text", "expected"), HAZARD, ids=[t[:50] for t, _ in HAZARD])
def test_hazard_sentence_keeps_the_goal(
    rules: RulesBackend, text: str, expected: dict[str, Any]
) -> None:
    assert roles(rules.parse(text)) == expected


@pytest.mark.parametrize(("text", "expected"), NOT_CONSTRAINTS, ids=[t for t, _ in NOT_CONSTRAINTS])
def test_words_that_are_not_constraints(
    rules: RulesBackend, text: str, expected: dict[str, Any]
) -> None:
    assert roles(rules.parse(text)) == expected


@pytest.mark.parametrize(("text", "margin"), DISTANCES, ids=[t for t, _ in DISTANCES])
def test_margins_as_said(rules: RulesBackend, text: str, margin: float | None) -> None:
    assert roles(rules.parse(text)) == want(goal="desk", avoid=[("lamp", margin)])


@pytest.mark.parametrize(("text", "expected"), TASKS, ids=[t for t, _ in TASKS])
def test_person_and_task(rules: RulesBackend, text: str, expected: dict[str, Any]) -> None:
    assert roles(rules.parse(text)) == expected


@pytest.mark.parametrize(
    "text",
    [
        "pick up the person at the couch and bring them to the desk",
        "take the old man at the couch to the desk",
    ],
)
def test_pickup_without_a_person_asks_who_is_there(rules: RulesBackend, text: str) -> None:
    # The map's people have no positions, so the place alone names nobody.
    spec = rules.parse(text)
    assert spec.pickup == "couch" and spec.vip is None
    assert spec.clarify and "couch" in spec.clarify and "Alex (VIP 2)" in spec.clarify


def test_unknown_pickup_place_asks_where_to_pick_up() -> None:
    plan = parse_instruction("Please take Alex to the fridge from the drawer", "apartment")
    assert plan["clarify"] and "drawer" in plan["clarify"] and "pick" in plan["clarify"]
    assert plan["task"] == "guide" and plan["vip"] == 2


def test_plan_ignores_the_pickup_for_the_route(house: Path) -> None:
    plan = parse_instruction("bring Jamie from the dining table to the side table", house)
    assert plan["clarify"] is None
    assert plan["goal"]["name"] == "side_table" and plan["via"] == []


@pytest.mark.parametrize(
    ("map_", "text", "goal"),
    [
        ("house", "navigate to the living room", "living_room"),
        ("house", "relocate to the dining room", "dining_room"),
        (FLAT, "relocate to the kitchen", "kitchen"),
        (FLAT, "take Robin from the kitchen to the bed", "bed"),
        (FLAT, "please head into the bedroom", "bedroom"),
    ],
)
def test_rooms_are_places(house: Path, map_: Any, text: str, goal: str) -> None:
    plan = parse_instruction(text, house if map_ == "house" else map_)
    assert plan["clarify"] is None and plan["goal"]["name"] == goal


@pytest.mark.parametrize("text", ["navigate to the living room", "relocate to the dining room"])
def test_room_not_on_the_map_is_asked_about(text: str) -> None:
    plan = parse_instruction(text, "apartment")
    assert plan["clarify"] and text.split("the ")[-1] in plan["clarify"]
    # ... but a room after an object only says where the object is
    plan = parse_instruction("Drive to the fridge in the dining room", "apartment")
    assert plan["clarify"] is None and plan["goal"]["name"] == "fridge"


def test_explain_names_words_roles_and_places(rules: RulesBackend) -> None:
    rows = rules.explain(
        "Take Alex to the cupboard from the drawer via the bookshelf. "
        "There is a spill, avoid it, and keep 40 cm from the lamp."
    )
    assert RoleEvidence("task", "take", "guide") in rows
    assert RoleEvidence("person", "alex", "VIP 2") in rows
    assert RoleEvidence("goal", "to cupboard", "cupboard") in rows
    assert RoleEvidence("pickup", "from drawer", "drawer") in rows
    assert RoleEvidence("via", "via bookshelf", "bookshelf") in rows
    assert RoleEvidence("avoid", "avoid it (= spill)", "puddle") in rows
    assert RoleEvidence("avoid", "0.4 m from lamp", "lamp", 0.4) in rows


def test_parse_is_fast(rules: RulesBackend) -> None:
    import time

    text = (
        "take person 3 to the cupboard via the bookshelf and then the desk, keep 1 m from the lamp"
    )
    rules.parse(text)
    start = time.perf_counter()
    for _ in range(50):
        rules.parse(text)
    assert (time.perf_counter() - start) / 50 < 0.005


# -- composed instructions ------------------------------------------------------------

THINGS = [
    "stove",
    "fridge",
    "drawer",
    "side_table",
    "desk",
    "vase",
    "piano",
    "cupboard",
    "bookshelf",
    "lamp",
]
PEOPLE = {"Alex": 2, "Jamie": 4, "Taylor": 5, "Michael": 7}
DIST = {"50 cm": 0.5, "two meters": 2.0, "1 m": 1.0, "at least 0.6 m": 0.6, "30 centimetres": 0.3}


def spoken(name: str) -> str:
    return name.replace("_", " ")


@st.composite
def composed(draw: st.DrawFn) -> tuple[str, dict[str, Any]]:
    """An instruction built from role templates and the roles it was built from."""
    names = draw(st.permutations(THINGS))
    n_via = draw(st.integers(0, 2))
    n_avoid = draw(st.integers(0, 2))
    goal, vias, avoid = names[0], list(names[1 : 1 + n_via]), names[1 + n_via : 1 + n_via + n_avoid]
    pickup = names[-1] if draw(st.booleans()) else None
    person = draw(st.sampled_from(sorted(PEOPLE))) if pickup or draw(st.booleans()) else None
    if person is None:
        head = draw(st.sampled_from(["go to", "head to", "navigate to", "please move to"]))
        text = f"{head} the {spoken(goal)}"
    else:
        verb = draw(st.sampled_from(["take", "guide", "escort", "lead", "bring", "accompany"]))
        if pickup and draw(st.booleans()):
            text = f"{verb} {person}, who is at the {spoken(pickup)}, to the {spoken(goal)}"
        else:
            text = f"{verb} {person} to the {spoken(goal)}"
            if pickup:
                text += f" from the {spoken(pickup)}"
    if vias:
        link = draw(st.sampled_from(["via", "passing", "by way of", "after passing"]))
        text += f" {link} the {spoken(vias[0])}"
        text += "".join(f" and then the {spoken(v)}" for v in vias[1:])
    margins: list[tuple[str, float | None]] = []
    for a in avoid:
        if draw(st.booleans()):
            said = draw(st.sampled_from(sorted(DIST)))
            text += f". Keep {said} from the {spoken(a)}"
            margins.append((a, DIST[said]))
        else:
            text += f". There is a {spoken(a)} in the way, avoid it"
            margins.append((a, None))
    expected = want(
        "guide" if person else "goto",
        PEOPLE[person] if person else None,
        goal,
        vias,
        pickup if person else None,
        margins,
    )
    return text + ".", expected


@given(case=composed())
def test_composed_roles_read_back(rules: RulesBackend, case: tuple[str, dict[str, Any]]) -> None:
    text, expected = case
    assert roles(rules.parse(text)) == expected, text


def test_explain_on_the_command_line(house: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "lim2n", "parse", "--map", str(house), "--explain",
         "bring Jamie from the dining table to the side table"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    first, *table = out.stdout.splitlines()
    assert json.loads(first)["goal"]["name"] == "side_table"
    assert table[0].split() == ["role", "words", "map", "name"]
    assert any(r.split()[0] == "pickup" and r.endswith("dining_table") for r in table)
