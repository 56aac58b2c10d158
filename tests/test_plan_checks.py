"""Safety cross-checks on every plan, ambiguity that asks, and mild misspellings of names.

Schema validity is not correctness: a plan whatever backend made it (here fed straight into
``interpret`` as a :class:`PlanSpec`, the way the OpenAI-compatible backend hands it over)
must not send the robot onto what the same instruction keeps it away from.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st

from lim2n.envs.constraints import constraints_from
from lim2n.envs.static_map import StaticMap
from lim2n.llm import (
    ConstraintSpec,
    FunctionLibrary,
    PlanSpec,
    SemanticMap,
    function_library,
    interpret,
    parse_instruction,
)
from lim2n.llm import clarify as questions
from lim2n.llm.checks import check_plan, hazard_question
from lim2n.llm.semantic_map import edit_distance, typo_budget
from lim2n.plan import Plan, make_plan

APARTMENT = SemanticMap.load("apartment")
LIB = function_library(APARTMENT)
WHICH_CHAIR = "Which chair do you mean: chair 1, chair 2 or the baby chair?"

CHAIRS_YAML = """\
name: chairs
size: [8.0, 6.0]
objects:
  - {name: chair_1, center: [1.5, 1.5], size: [0.5, 0.5]}
  - {name: chair_2, center: [3.5, 1.5], size: [0.5, 0.5]}
  - {name: baby_chair, center: [5.5, 1.5], size: [0.5, 0.5]}
  - {name: stool, center: [7.2, 1.5], size: [0.4, 0.4]}
  - {name: stove, center: [7.4, 4.0], size: [0.6, 0.6]}
  - {name: sofa, center: [2.0, 5.0], size: [2.0, 0.9]}
  - {name: carpet, center: [4.0, 3.5], size: [2.0, 1.0], laser_visible: false}
people:
  - {name: Robin, id: 1}
"""

POCKET_YAML = """\
name: pocket
size: [6.0, 4.0]
walls:
  - [[4.0, 0.0], [4.0, 2.0]]
  - [[4.0, 2.0], [6.0, 2.0]]
objects:
  - {name: box, center: [1.5, 2.0], size: [0.6, 0.6]}
  - {name: safe, center: [5.0, 1.0], size: [0.4, 0.4]}
"""


@pytest.fixture(scope="module")
def chairs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A map with chair 1, chair 2 and a baby chair (and a stool next to a stove)."""
    path = tmp_path_factory.mktemp("chairs") / "chairs.yaml"
    path.write_text(CHAIRS_YAML)
    return path


@pytest.fixture(scope="module")
def pocket(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A map whose lower-right corner (x > 4, y < 2) is walled off, with a safe in it."""
    path = tmp_path_factory.mktemp("pocket") / "pocket.yaml"
    path.write_text(POCKET_YAML)
    return path


def plan_of(spec: PlanSpec, lib: FunctionLibrary = LIB) -> dict[str, object]:
    return interpret(spec, lib)


# -- the goal is never what the same instruction avoids ---------------------------------------
def test_goal_on_the_avoided_carpet_asks_naming_it() -> None:
    """The 135M model's plan for "don't step on the carpet": goal carpet, avoid the carpet."""
    for kind in (None, "potential_obstacle", "safety_zone"):
        spec = PlanSpec(goal="carpet", constraints=[ConstraintSpec("carpet", kind=kind)])
        plan = plan_of(spec)
        assert plan["clarify"] == questions.go_and_avoid(APARTMENT, "carpet")
        assert "carpet" in plan["clarify"]
    # An alias or a misspelling of the same place is the same place.
    spec = PlanSpec(goal="rug", constraints=[ConstraintSpec("carpett")])
    assert plan_of(spec)["clarify"] == questions.go_and_avoid(APARTMENT, "carpet")


def test_goal_clear_of_the_avoided_place_plans() -> None:
    plan = plan_of(PlanSpec(goal="sofa", constraints=[ConstraintSpec("carpet")]))
    assert plan["clarify"] is None and plan["goal"]["name"] == "sofa"
    assert [c["name"] for c in plan["constraints"]] == ["carpet"]


def test_goal_inside_a_told_zone_asks_naming_both() -> None:
    goal = LIB.approach_point("sofa")
    zone = LIB.expand_location("carpet", 2.0)
    assert zone.contains(shapely.Point(goal))  # the sofa's spot lies within 2 m of the carpet
    plan = plan_of(PlanSpec(goal="sofa", constraints=[ConstraintSpec("carpet", 2.0)]))
    assert plan["clarify"] == questions.goal_in_hazard(APARTMENT, "sofa", "carpet", "goal")
    assert "sofa" in plan["clarify"] and "carpet" in plan["clarify"]
    # A safety zone round a laser-visible object the same.
    zone = LIB.expand_location("kitchen_counter", 2.0)
    assert zone.contains(shapely.Point(LIB.approach_point("fridge")))
    plan = plan_of(PlanSpec(goal="fridge", constraints=[ConstraintSpec("counter", 2.0)]))
    assert plan["clarify"] == questions.goal_in_hazard(
        APARTMENT, "fridge", "kitchen_counter", "goal"
    )


def test_goal_outside_a_small_zone_plans() -> None:
    plan = plan_of(PlanSpec(goal="sofa", constraints=[ConstraintSpec("carpet", 0.3)]))
    assert plan["clarify"] is None
    plan = plan_of(PlanSpec(goal="fridge", constraints=[ConstraintSpec("counter", 1.0)]))
    assert plan["clarify"] is None


def test_via_point_inside_a_told_zone_asks() -> None:
    spec = PlanSpec(goal="fridge", via=["sofa"], constraints=[ConstraintSpec("carpet", 2.0)])
    plan = plan_of(spec)
    assert plan["clarify"] == questions.goal_in_hazard(APARTMENT, "sofa", "carpet", "via point")
    spec = PlanSpec(goal="fridge", via=["sofa"], constraints=[ConstraintSpec("carpet", 0.2)])
    assert plan_of(spec)["clarify"] is None


def test_rules_instruction_into_a_hazard_asks() -> None:
    plan = parse_instruction("go to the sofa and keep 2 m away from the carpet")
    assert plan["clarify"] and "sofa" in plan["clarify"] and "carpet" in plan["clarify"]
    plan = parse_instruction("go to the sofa and keep 20 cm away from the carpet")
    assert plan["clarify"] is None and plan["goal"]["name"] == "sofa"


# -- reachable -----------------------------------------------------------------------------
def test_reachable_points_and_blocked_ones(pocket: Path) -> None:
    lib = FunctionLibrary(SemanticMap(StaticMap.load(pocket)))
    assert lib.reachable(lib.approach_point("box"))
    assert not lib.reachable((1.5, 2.0))  # inside the box
    assert not lib.reachable((5.0, 1.6))  # free but walled off
    assert not lib.reachable((-3.0, 1.0))  # off the map
    assert not lib.reachable((float("nan"), 1.0))
    # The safe stands in the pocket: no reachable spot by it, so the plan asks.
    plan = interpret(PlanSpec(goal="safe"), lib)
    assert plan["clarify"] and "safe" in plan["clarify"]


def test_check_plan_asks_for_a_stop_that_cannot_be_reached(pocket: Path) -> None:
    lib = FunctionLibrary(SemanticMap(StaticMap.load(pocket)))
    ok = {"goal": {"name": "box", "xy": list(lib.approach_point("box"))}, "via": []}
    assert check_plan(ok, [], lib) is None
    walled = {"goal": {"name": "safe", "xy": [5.0, 1.6]}, "via": []}
    question = check_plan(walled, [], lib)
    assert question == questions.unreachable(lib.smap, "safe", (5.0, 1.6))
    inside = {"goal": {"name": None, "xy": None}, "via": [{"name": "box", "xy": [1.5, 2.0]}]}
    assert check_plan(inside, [], lib) == questions.unreachable(lib.smap, "box", (1.5, 2.0))


# -- a plan that arrives as JSON -----------------------------------------------------------
def _carpet_json(goal_xy: list[float], goal_name: str = "spot") -> dict[str, object]:
    return {
        "task": "goto",
        "vip": None,
        "goal": {"name": goal_name, "xy": goal_xy},
        "via": [],
        "constraints": [
            {
                "kind": "potential_obstacle",
                "name": "carpet",
                "margin": 0.0,
                "polygon": [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]],
            }
        ],
        "clarify": None,
    }


def test_plan_from_json_with_the_goal_in_a_hazard_asks() -> None:
    plan = Plan.from_json(_carpet_json([2.6, 4.2]))
    assert plan.clarify and "carpet" in plan.clarify and "spot" in plan.clarify
    with pytest.raises(ValueError, match="clarification"):
        plan.mission()
    named = Plan.from_json(_carpet_json([9.0, 6.4], goal_name="carpet"))
    assert named.clarify == questions.go_and_avoid(None, "carpet")
    data = _carpet_json([9.0, 6.4])
    data["via"] = [{"name": "middle", "xy": [2.0, 4.0]}]
    via = Plan.from_json(data)
    assert via.clarify and "via point" in via.clarify and "middle" in via.clarify


def test_plan_from_json_clear_of_hazards_runs() -> None:
    plan = Plan.from_json(_carpet_json([9.0, 6.4]))
    assert plan.clarify is None
    assert plan.mission().goal == (9.0, 6.4)
    given_question = {**_carpet_json([2.6, 4.2]), "clarify": "Which one?"}
    assert Plan.from_json(given_question).clarify == "Which one?"  # its own question stands


def test_a_click_on_the_avoided_carpet_asks() -> None:
    plan = make_plan("avoid the carpet", "apartment", clicks=[[2.6, 4.2]])
    assert plan.clarify and "carpet" in plan.clarify
    plan = make_plan("avoid the carpet", "apartment", clicks=[[9.0, 6.4]])
    assert plan.clarify is None and plan.goal == (9.0, 6.4)


def test_hazard_question_without_constraints_is_none() -> None:
    assert hazard_question("sofa", (1.0, 1.0), [], []) is None
    assert hazard_question(None, None, [], constraints_from([])) is None


# -- a shared head noun asks which ---------------------------------------------------------
@pytest.mark.parametrize(
    "text", ["go to the chair", "Go to the chairs", "take me to the seat", "go to a chair"]
)
def test_shared_head_noun_asks_which_naming_candidates(chairs: Path, text: str) -> None:
    plan = parse_instruction(text, chairs)
    said = "seat" if "seat" in text else "chair"
    assert plan["clarify"] == WHICH_CHAIR.replace("Which chair", f"Which {said}")
    assert plan["goal"]["xy"] is None


@pytest.mark.parametrize(
    ("text", "goal"),
    [
        ("go to the baby chair", "baby_chair"),
        ("go to the second chair", "chair_2"),
        ("head to the babychair", "baby_chair"),
    ],
)
def test_a_modifier_that_singles_one_out_does_not_ask(chairs: Path, text: str, goal: str) -> None:
    plan = parse_instruction(text, chairs)
    assert plan["clarify"] is None and plan["goal"]["name"] == goal


def test_a_numbered_name_never_plans_another_chair(chairs: Path) -> None:
    """ "chair 2" plans chair 2 or asks naming it, never the baby chair."""
    plan = parse_instruction("go to chair 2", chairs)
    assert plan["goal"]["name"] == "chair_2" or (
        plan["clarify"] is not None and "chair 2" in plan["clarify"]
    )


def test_interpret_asks_which_for_a_head_noun(chairs: Path) -> None:
    lib = function_library(SemanticMap.load(chairs))
    assert interpret(PlanSpec(goal="chair"), lib)["clarify"] == WHICH_CHAIR
    assert interpret(PlanSpec(goal="the chair"), lib)["clarify"] == WHICH_CHAIR
    spec = PlanSpec(goal="sofa", constraints=[ConstraintSpec("chair")])
    assert interpret(spec, lib)["clarify"] == WHICH_CHAIR
    for name, canon in (
        ("chair 2", "chair_2"),
        ("chair_1", "chair_1"),
        ("baby chair", "baby_chair"),
    ):
        plan = interpret(PlanSpec(goal=name), lib)
        assert plan["clarify"] is None and plan["goal"]["name"] == canon


def test_a_name_not_on_the_map_asks_naming_the_places() -> None:
    plan = plan_of(PlanSpec(goal="piano"))
    assert plan["clarify"] == questions.not_on_map(APARTMENT, "piano")
    assert "sofa" in plan["clarify"] and "fridge" in plan["clarify"]
    plan = parse_instruction("go to the piano")
    assert plan["clarify"] and "piano" in plan["clarify"] and "sofa" in plan["clarify"]


def test_which_object_wording() -> None:
    assert questions.one_of(APARTMENT, ["sofa"]) == "the sofa"
    assert questions.one_of(APARTMENT, ["sofa", "box"]) == "the sofa or the box"
    assert questions.which_object(APARTMENT, "thing", ["box", "sofa", "fridge"]) == (
        "Which thing do you mean: the fridge, the sofa or the box?"
    )


# -- mild misspellings ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("word", "name"),
    [
        ("refridgerator", "fridge"),
        ("sofaa", "sofa"),
        ("bokshelf", "bookshelf"),
        ("tabel", "dining_table"),
        ("carpett", "carpet"),
        ("telivision", "tv_stand"),
        ("the Sofaa", "sofa"),
        ("glass cabinett", "glass_cabinet"),
    ],
)
def test_a_mild_misspelling_matches_when_unique(word: str, name: str) -> None:
    match = APARTMENT.resolve(word)
    assert match is not None and match.objects == (name,)


@pytest.mark.parametrize(
    "word",
    [
        "soft",  # a real word one letter from "sofa"
        "sofar",  # "so far" run together
        "bx",  # short
        "bax",  # three letters: never corrected
        "tvv",
        "xofa",  # another first letter
        "refrigeratorrrr",  # too many edits
        "couch2",
        "touch",
    ],
)
def test_what_must_not_match_as_a_misspelling(word: str) -> None:
    assert APARTMENT.resolve(word) is None


def test_a_misspelling_equally_close_to_two_names_asks(chairs: Path) -> None:
    smap = SemanticMap.load(chairs)
    match = smap.resolve("stoce")
    assert match is not None and match.objects == ("stove",)
    match = smap.resolve("stooe")  # one letter from the stool and from the stove
    assert match is not None and set(match.objects) == {"stool", "stove"}
    plan = parse_instruction("go to the stooe", chairs)
    assert plan["clarify"] and "stool" in plan["clarify"] and "stove" in plan["clarify"]
    plan = interpret(PlanSpec(goal="stooe"), function_library(smap))
    assert plan["clarify"] == "Which stooe do you mean: the stool or the stove?"


@pytest.mark.parametrize(
    ("text", "goal"),
    [
        ("go to the refridgerator", "fridge"),
        ("please drive to the sofaa", "sofa"),
        ("head over to the bokshelf", "bookshelf"),
    ],
)
def test_misspelt_instructions_plan(text: str, goal: str) -> None:
    plan = parse_instruction(text)
    assert plan["clarify"] is None and plan["goal"]["name"] == goal


def test_misspelt_names_from_any_backend() -> None:
    plan = plan_of(PlanSpec(goal="refridgerator", constraints=[ConstraintSpec("carpett")]))
    assert plan["clarify"] is None and plan["goal"]["name"] == "fridge"
    assert [c["name"] for c in plan["constraints"]] == ["carpet"]


def test_edit_distance_and_budget() -> None:
    assert edit_distance("sofa", "sofa", 1) == 0
    assert edit_distance("sfoa", "sofa", 1) == 1  # a swap is one edit
    assert edit_distance("sofaa", "sofa", 1) == 1
    assert edit_distance("refridgerater", "refrigerator", 2) == 2
    assert edit_distance("abc", "xyz", 1) == 2  # past the limit: limit + 1
    assert [typo_budget(n) for n in (2, 3, 4, 8, 9, 13)] == [0, 0, 1, 1, 2, 2]


# -- property: no plan sends the robot into what it avoids -----------------------------------
_CHAIRS_MAP: list[SemanticMap] = []


def _maps() -> list[SemanticMap]:
    if not _CHAIRS_MAP:
        import tempfile

        path = Path(tempfile.mkdtemp()) / "chairs.yaml"
        path.write_text(CHAIRS_YAML)
        _CHAIRS_MAP.append(SemanticMap(StaticMap.load(path)))
    return [APARTMENT, _CHAIRS_MAP[0]]


NEIGHBOURS = {
    "apartment": ["sofa", "carpet", "fridge", "kitchen_counter", "armchair", "tv_stand"],
    "chairs": ["chair_1", "chair_2", "baby_chair", "carpet", "sofa", "stool", "stove"],
}
"""Places close enough that a wide margin round one takes in the spot by another."""


def _names(smap: SemanticMap) -> list[str]:
    aliases = [a for o in smap.static_map.objects for a in o.aliases]
    return [*smap.place_names, *aliases, "chair", "piano", "sofaa"]


@st.composite
def specs(draw: st.DrawFn) -> tuple[SemanticMap, PlanSpec]:
    smap = draw(st.sampled_from(_maps()))
    # Half the plans name only neighbouring places, with wide margins: clashes are common.
    near = draw(st.booleans())
    name = st.sampled_from(NEIGHBOURS[smap.name] if near else _names(smap))
    widths = st.sampled_from([1.5, 2.0] if near else [0.0, 0.2, 0.5, 1.0, 2.0])
    margin = widths if near else st.one_of(st.none(), widths)
    kind = st.sampled_from([None, "potential_obstacle", "safety_zone"])
    constraint = st.builds(ConstraintSpec, name, margin, kind)
    if near:  # a goal and something kept well away from: the clash the checks must catch
        spec = PlanSpec(
            goal=draw(name),
            via=draw(st.lists(name, max_size=2)),
            constraints=draw(st.lists(constraint, min_size=1, max_size=2)),
        )
        return smap, spec
    spec = PlanSpec(
        task=draw(st.sampled_from(["goto", "goto", "guide", "follow"])),
        vip=draw(st.sampled_from([None, 1])),
        goal=draw(st.one_of(st.none(), name)),
        via=draw(st.lists(name, max_size=3)),
        constraints=draw(st.lists(constraint, max_size=3)),
    )
    return smap, spec


@given(specs())
def test_no_plan_stops_in_what_it_avoids(case: tuple[SemanticMap, PlanSpec]) -> None:
    smap, spec = case
    lib = function_library(smap)
    plan = interpret(spec, lib)
    if plan["clarify"] is not None:
        assert isinstance(plan["clarify"], str) and plan["clarify"].strip()
        return
    told = constraints_from(plan["constraints"])
    names = {c.name for c in told}
    stops = [(v["name"], v["xy"]) for v in plan["via"]]
    if plan["goal"]["xy"] is not None:
        stops.append((plan["goal"]["name"], plan["goal"]["xy"]))
    for name, xy in stops:
        assert name not in names
        assert lib.reachable(xy)
        for c in told:
            assert c.region.distance(shapely.Point(xy)) >= lib.robot_radius - 1e-6, (name, c.name)
    # And the plan is a sound Plan as JSON (the map-free check agrees).
    assert Plan.from_json(plan).clarify is None


_LETTERS = "abcdefghijklmnopqrstuvwxyz"


@st.composite
def one_edit(draw: st.DrawFn) -> tuple[str, str]:
    """A map word of five letters or more with one edit after its first letter."""
    word = draw(st.sampled_from(sorted(w for w in APARTMENT._vocab if len(w) >= 5)))
    i = draw(st.integers(1, len(word) - 1))
    c = draw(st.sampled_from(_LETTERS))
    op = draw(st.sampled_from(["insert", "delete", "substitute", "swap"]))
    if op == "insert":
        typo = word[:i] + c + word[i:]
    elif op == "delete":
        typo = word[:i] + word[i + 1 :]
    elif op == "substitute":
        typo = word[:i] + c + word[i + 1 :]
    else:
        typo = word[: i - 1] + word[i] + word[i - 1] + word[i + 1 :] if i >= 2 else word
    return word, typo


@given(one_edit())
def test_one_edit_of_a_map_word_is_found(case: tuple[str, str]) -> None:
    from lim2n.llm.semantic_map import COMMON_WORDS, _two_words

    word, typo = case
    found = APARTMENT.correct(typo)
    if typo in APARTMENT._vocab or typo == word:
        return  # the edit made another (or the same) map word: no correction needed
    if typo in COMMON_WORDS or len(typo) < 4:
        assert found == ()
        return
    if _two_words(typo):
        assert found == ()  # "sofar" is "so far", not a misspelt sofa
        return
    assert word in found  # with any other map word just as close: then the caller asks


@given(st.text(alphabet=_LETTERS, min_size=0, max_size=14))
def test_corrections_stay_within_the_budget(word: str) -> None:
    for fix in APARTMENT.correct(word):
        assert fix in APARTMENT._vocab and fix[0] == word[0]
        assert edit_distance(word, fix, 2) <= typo_budget(min(len(word), len(fix)))
    match = APARTMENT.resolve(word)
    assert match is None or set(match.objects) <= set(APARTMENT.place_names)
