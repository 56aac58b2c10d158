"""Instructions at the door: every stated distance kept as a margin, or asked about.

The property tests build sentences from the parser's vocabulary with random numbers in
them (huge, negative, NaN, infinite, many digits, with units cm, m, mm, feet or none) and
parse them through :func:`lim2n.plan.parse_text` on the built-in apartment. Each must give
either a plan whose constraints have finite margins within range and finite polygons on the
map, or a plan that asks a question; never a plan that went somewhere having silently
dropped a stated margin, and never an error other than an
:class:`~lim2n.errors.InputError`. The regression tests are the instructions the fuzzing
of issue 17 found.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lim2n.errors import InputError
from lim2n.llm import MAX_INSTRUCTION_CHARS, InstructionError, parse_instruction
from lim2n.llm.clarify import asks_for_goal
from lim2n.llm.functions import FunctionError
from lim2n.llm.interpreter import MAX_MARGIN
from lim2n.llm.rules import normalise
from lim2n.llm.semantic_map import SemanticMap
from lim2n.llm.words import CUES
from lim2n.plan import Plan, PlanError, make_plan, parse_text

SMAP = SemanticMap.load("apartment")
X0, Y0, X1, Y1 = SMAP.static_map.bounds
OBJECTS = SMAP.object_names
UNITS = {"cm": 0.01, "m": 1.0, "mm": 0.001, "metres": 1.0, "feet": 0.3048, "": 1.0}


@st.composite
def numbers(draw: st.DrawFn) -> tuple[str, float]:
    """A number as a user or a program might write it, and its value (NaN: unreadable)."""
    kind = draw(st.integers(0, 5))
    if kind == 0:
        x = draw(st.floats(allow_nan=True, allow_infinity=True))
        text = draw(st.sampled_from([str(x), repr(x), f"{x:g}"]))
        return text, float(text)
    if kind == 1:
        n = draw(st.integers(-(10**30), 10**30))
        return str(n), float(n)
    if kind == 2:
        digits = "9" * draw(st.integers(15, 400))
        return digits, float(digits)
    if kind == 3:
        x = draw(st.floats(0, 300, allow_nan=False).map(lambda v: round(v, 2)))
        sign = draw(st.sampled_from(["-", "\u2212", "minus ", "negative ", ""]))
        return f"{sign}{x:g}", -x if sign else x
    if kind == 4:
        return draw(st.sampled_from([(".5", 0.5), ("1e9", 1e9), ("1e-3", 1e-3), ("2E1", 20.0)]))
    return draw(st.sampled_from([("1.2.3", math.nan), ("0.1.0", math.nan), ("nan", math.nan)]))


def metres(value: float, unit: str) -> float:
    """The distance as the parser holds it: in metres, to four significant digits."""
    return float(f"{value * UNITS[unit] + 0.0:.4g}")


def assert_sound(plan: Plan) -> None:
    """Finite, in-range numbers everywhere, on the map."""
    for c in plan.constraints:
        assert math.isfinite(c.margin) and 0 <= c.margin <= MAX_MARGIN, c
        xy = np.asarray(c.region.exterior.coords)
        assert np.isfinite(xy).all()
    for x, y in [v.xy for v in plan.via] + ([plan.goal] if plan.goal else []):
        assert X0 <= x <= X1 and Y0 <= y <= Y1


@given(
    st.sampled_from(OBJECTS),
    st.sampled_from(OBJECTS),
    numbers(),
    st.sampled_from(sorted(UNITS)),
    st.sampled_from(["keep", "stay", "please keep", ""]),
    st.sampled_from(["from", "away from", "clear of"]),
    st.sampled_from(["before", "after", "none"]),
)
def test_a_stated_margin_is_kept_or_asked_about(
    avoid: str, goal: str, number: tuple[str, float], unit: str, verb: str, link: str, order: str
) -> None:
    said, value = number
    if unit == "" and link == "clear of":
        link = "from"  # "keep 0.5 clear of" is no phrasing anyone uses
    if unit == "" and not verb and said.lstrip("-").startswith(("nan", "inf")):
        verb = "keep"  # "Nan from the kitchen" may be a person; "keep nan from" is not
    keep = f"{verb} {said} {unit} {link} the {SMAP.spoken_name(avoid)}".strip()
    go = f"go to the {SMAP.spoken_name(goal)}"
    text = {"before": f"{go}, and {keep}", "after": f"{keep}, then {go}", "none": keep}[order]
    plan = parse_text(text, "apartment")
    assert plan is not None
    margin = metres(value, unit) if math.isfinite(value) else math.nan
    ok = math.isfinite(margin) and 0 <= margin <= MAX_MARGIN
    if not ok or (order != "none" and avoid == goal):
        # Asked: never a plan that runs, and never a question a click on the map answers.
        assert plan.clarify, text
        assert not asks_for_goal(plan.clarify), (text, plan.clarify)
        assert all(c.margin != margin for c in plan.constraints)
        assert_sound(plan)
        return
    assert_sound(plan)
    kept = [c for c in plan.constraints if c.name == avoid]
    assert len(kept) == 1 and kept[0].margin == pytest.approx(margin, abs=1e-12), text
    if order != "none":
        assert plan.clarify is None and plan.goal is not None, (text, plan.clarify)


WORDS = sorted({w for phrases in CUES.values() for p in phrases for w in p.split()})
WORDS += [SMAP.spoken_name(o) for o in OBJECTS] + ["the", "robin", "alex", "vip 1", "unicorn"]
WORDS += ["cm", "m", "mm", "feet", "away", "from", "-", ",", ".", "and", "then", "not"]


@given(
    st.lists(
        st.one_of(st.sampled_from(WORDS), numbers().map(lambda n: n[0])), min_size=1, max_size=25
    )
)
def test_word_salad_gives_a_sound_plan_a_question_or_an_input_error(words: list[str]) -> None:
    text = " ".join(words)
    try:
        plan = parse_text(text, "apartment")
    except InputError as exc:
        assert str(exc)
        return
    if plan is None:
        assert not text.strip()
        return
    assert_sound(plan)
    if plan.clarify is None:
        # Every distance the text gives is the margin of a constraint.
        said = [float(d) for d in re.findall(r"§d([^§]+)§", normalise(text))]
        margins = [c.margin for c in plan.constraints]
        assert all(any(d == pytest.approx(m) for m in margins) for d in said), (text, margins)


@given(st.text(max_size=200))
def test_any_text_gives_a_plan_or_an_input_error(text: str) -> None:
    try:
        plan = parse_text(text, "apartment")
    except InputError:
        return
    if plan is not None:
        assert_sound(plan)


# -- regressions: what the fuzzing of issue 17 found -----------------------------------------
@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("keep 99999999999999999999999 cm from the box", "more than the whole map"),
        ("keep nan cm from the box", "can't read that distance"),
        ("go to the sofa, keep inf m from the box", "endless distance"),
        ("go to the sofa and keep -30 cm from the box", "can't be negative (-0.3 m)"),
        ("go to the sofa and keep \u221230 cm from the box", "can't be negative"),
        ("go to the sofa and keep minus thirty cm from the box", "can't be negative"),
        ("go to the sofa, keep 1e9 m from the box", "1e+09 m is more than the whole map"),
        ("go to the sofa, keep 1.2.3 m from the box", "can't read that distance"),
        ("go to the sofa, keep 5 m from the box", "more than I can keep (at most 2 m)"),
        ("go to the sofa and keep 30 cm away", "You said 0.3 m, but not from what"),
        (
            "go to the sofa, keep 1 m from the box and 50 cm from the box",
            "two distances for the box: 1 m and 0.5 m",
        ),
    ],
)
def test_a_bad_or_dangling_distance_asks_and_never_goes(text: str, needle: str) -> None:
    plan = parse_text(text, "apartment")
    assert plan is not None and plan.clarify and needle in plan.clarify, plan
    assert not asks_for_goal(plan.clarify)
    assert plan.constraints == ()
    with pytest.raises(PlanError, match="clarification"):
        plan.mission()  # no plan that goes having dropped the margin
    # A click on the map does not answer it: the fused plan still asks.
    fused = make_plan(text, "apartment", clicks=[[9.0, 6.4]])
    assert fused.clarify == plan.clarify


def test_issue_example_no_longer_goes_to_the_box() -> None:
    plan = parse_instruction("keep 99999999999999999999999 cm from the box")
    assert plan["goal"]["name"] is None and plan["clarify"]
    assert "box" in plan["clarify"]


def test_valid_margins_are_read_as_before() -> None:
    plan = parse_text("go to the sofa, keep 30 cm from the box", "apartment")
    assert plan is not None and plan.clarify is None
    assert [(c.name, c.margin) for c in plan.constraints] == [("box", 0.3)]
    plan = parse_text("go to the sofa and keep .5 m away from the box", "apartment")
    assert plan is not None and [c.margin for c in plan.constraints] == [0.5]


def test_one_of_the_tables_holds_no_distance() -> None:
    plan = parse_text("go to one of the tables", "apartment")
    assert plan is not None and plan.goal_name == "dining_table" and plan.constraints == ()


@pytest.mark.parametrize("text", ["hello robot", "asdf qwer", "42", "please"])
def test_an_instruction_naming_nothing_on_the_map_asks_where_to_go(text: str) -> None:
    plan = parse_text(text, "apartment")
    assert plan is not None and plan.clarify
    assert "Where should I go?" in plan.clarify and "fridge" in plan.clarify


@pytest.mark.parametrize("digits", [30, 400])
def test_a_huge_vip_number_asks_and_is_not_passed_on(digits: int) -> None:
    plan = parse_text("follow vip " + "9" * digits, "apartment")
    assert plan is not None and plan.vip is None
    assert plan.clarify and plan.clarify.startswith("That number is not a valid VIP number")


def test_too_long_and_empty_instructions_are_input_errors() -> None:
    with pytest.raises(InstructionError, match="more than the 10,000"):
        parse_instruction("go to the sofa " * (MAX_INSTRUCTION_CHARS // 10))
    with pytest.raises(InstructionError, match="empty instruction"):
        parse_instruction("   ")
    with pytest.raises(InstructionError, match="unknown backend"):
        parse_instruction("go to the sofa", backend="x" * 500)
    assert issubclass(FunctionError, InputError)
