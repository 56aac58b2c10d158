"""Semantic map (names, aliases, text) and the function library (shapely geometry)."""

from __future__ import annotations

import math
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from shapely.geometry import Point

from lim2n.envs.static_map import MapError, StaticMap
from lim2n.envs.world import World, WorldConfig
from lim2n.llm import parse_instruction
from lim2n.llm.functions import FunctionError, FunctionLibrary
from lim2n.llm.interpreter import ConstraintSpec, PlanSpec, interpret
from lim2n.llm.semantic_map import SemanticMap, singular, words

APARTMENT = SemanticMap.load("apartment")
LIB = FunctionLibrary(APARTMENT)

TWO_TABLES = """\
name: two_tables
size: [8.0, 6.0]
objects:
  - {name: dining_table, center: [2.0, 3.0], size: [1.4, 0.9]}
  - {name: coffee_table, center: [5.5, 3.0], size: [1.0, 0.6], aliases: [low table]}
  - {name: rug, center: [5.5, 1.2], size: [1.6, 1.0], laser_visible: false}
people:
  - {name: Sam, id: 7}
"""


@pytest.fixture()
def two_tables(tmp_path: Path) -> Path:
    p = tmp_path / "two_tables.yaml"
    p.write_text(TWO_TABLES)
    return p


def test_singular_and_words() -> None:
    assert [singular(w) for w in ("shelves", "boxes", "glass", "couches", "rugs", "tables")] == [
        "shelf", "box", "glass", "couch", "rug", "table",
    ]  # fmt: skip
    assert words("The TV-Stands") == ["the", "tv", "stand"]


@pytest.mark.parametrize(
    ("phrase", "name"),
    [
        ("the Fridge", "fridge"),
        ("REFRIGERATOR", "fridge"),
        ("the dining tables", "dining_table"),
        ("a couch", "sofa"),
        ("bookcases", "bookshelf"),
        ("glass_cabinet", "glass_cabinet"),
        ("the rugs", "carpet"),
        ("cupboard", "glass_cabinet"),
    ],
)
def test_resolve_names_aliases_plurals(phrase: str, name: str) -> None:
    match = APARTMENT.resolve(phrase)
    assert match is not None and match.objects == (name,)


def test_resolve_unknown_and_ambiguous(two_tables: Path) -> None:
    assert APARTMENT.resolve("the piano") is None
    smap = SemanticMap.load(two_tables)
    match = smap.resolve("the table")
    assert match is not None and not match.exact
    assert match.objects == ("coffee_table", "dining_table")
    exact = smap.resolve("low table")
    assert exact is not None and exact.objects == ("coffee_table",)


def test_text_rendering_names_everything() -> None:
    text = APARTMENT.to_text()
    for o in APARTMENT.static_map.objects:
        assert f"- {o.name}:" in text
    assert "yaw 0.4 rad" in text  # the armchair is turned
    assert "the laser cannot see it" in text  # the carpet
    assert "Robin (VIP id 1)" in text and "Alex (VIP id 2)" in text
    assert len(text.splitlines()) == 1 + len(APARTMENT.object_names) + 1


def test_map_errors_name_file_entry_field(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("size: [5, 5]\nobjects:\n  - {name: box, center: [1, 1], size: [0.5, -1]}\n")
    with pytest.raises(MapError, match=r"bad.yaml: objects\[0\] \(box\).size"):
        SemanticMap.load(bad)
    with pytest.raises(MapError, match="no such file"):
        parse_instruction("go to the box", tmp_path / "missing.yaml")


def test_expand_location_is_the_rotated_footprint_buffered() -> None:
    chair = APARTMENT.object("armchair")
    poly = LIB.expand_location("armchair", 0.0)
    assert poly.area == pytest.approx(0.8 * 0.8)
    # The footprint is turned by the yaw: its first edge runs at 0.4 rad.
    (x0, y0), (x1, y1) = np.asarray(poly.exterior.coords)[:2]
    assert math.atan2(y1 - y0, x1 - x0) == pytest.approx(chair.yaw)
    grown = LIB.expand_location("chair", 0.5)  # an alias works too
    assert grown.contains(poly)
    # Buffered by r: every boundary point is r from the footprint.
    for x, y in np.asarray(grown.exterior.coords):
        assert poly.distance(Point(x, y)) == pytest.approx(0.5, abs=0.02)
    with pytest.raises(FunctionError, match="r must be >= 0"):
        LIB.expand_location("box", -1.0)
    with pytest.raises(FunctionError, match="no object 'piano'"):
        LIB.expand_location("piano", 0.2)


def test_potential_obstacle_and_safety_zone() -> None:
    carpet = LIB.potential_obstacle("rug")
    assert carpet.name == "carpet" and carpet.margin == 0.0
    assert carpet.polygon.equals(APARTMENT.object("carpet").shape)
    zone = LIB.safety_zone("glass_cabinet", 0.5)
    assert zone.region.equals_exact(LIB.expand_location("glass_cabinet", 0.5), 1e-9)
    assert zone.to_dict()["polygon"] == [[9.47, 2.0], [9.97, 2.0], [9.97, 3.2], [9.47, 3.2]]


@pytest.mark.parametrize("name", APARTMENT.object_names)
def test_approach_point_is_free_reachable_and_near(name: str) -> None:
    world = World(WorldConfig(map="apartment"))
    xy = np.array(LIB.approach_point(name))
    robot_radius, extra = 0.2, 0.15
    assert world.is_free(xy, robot_radius + extra)
    assert APARTMENT.object(name).shape.distance(Point(*xy)) <= 1.0
    # Reachable: the disc of the robot gets from the room's middle to it.
    assert world.connected([np.array([5.0, 3.0]), xy], robot_radius + extra, [])


def test_approach_point_faces_the_room() -> None:
    # The fridge stands in a corner: the goal is in front of it, not against a wall.
    x, y = LIB.approach_point("fridge")
    assert y < APARTMENT.object("fridge").shape.bounds[1]
    # The bookshelf stands against the left wall: the goal is to its right.
    x, y = LIB.approach_point("bookshelf")
    assert x > APARTMENT.object("bookshelf").shape.bounds[2]


def test_via_point_carries_the_name_and_radius() -> None:
    v = LIB.via_point("shelf", radius=0.4)
    assert v.name == "bookshelf" and v.radius == 0.4 and v.xy == LIB.approach_point("bookshelf")


def test_no_free_spot_is_a_clear_error(tmp_path: Path) -> None:
    tight = tmp_path / "tight.yaml"
    tight.write_text(
        "size: [2.0, 2.0]\nobjects:\n  - {name: crate, center: [1.0, 1.0], size: [1.6, 1.6]}\n"
    )
    lib = FunctionLibrary(SemanticMap(StaticMap.load(tight)))
    with pytest.raises(FunctionError, match="no free spot"):
        lib.approach_point("crate")
    plan = parse_instruction("go to the crate", tight)
    assert plan["clarify"] and "no free spot" in plan["clarify"]


def test_ambiguous_reference_asks_naming_candidates(two_tables: Path) -> None:
    plan = parse_instruction("Go to the table", two_tables)
    assert plan["clarify"] == "Which table do you mean: the dining table or the coffee table?"
    plan = parse_instruction("go to the low table and avoid the rug", two_tables)
    assert plan["clarify"] is None and plan["goal"]["name"] == "coffee_table"
    assert plan["constraints"][0]["kind"] == "potential_obstacle"
    assert parse_instruction("follow Sam", two_tables)["vip"] == 7


def test_interpreter_builds_safety_zones_with_expand_location() -> None:
    """The safety zones of a plan come from the paper's ``expand_location(name, r)``; the
    plan JSON keeps the footprint, with the margin beside it."""
    lib = FunctionLibrary(APARTMENT)
    spec = PlanSpec(
        goal="fridge",
        constraints=[
            ConstraintSpec("glass_cabinet", 0.5),
            ConstraintSpec("box"),
            ConstraintSpec("rug"),
        ],
    )
    with mock.patch.object(
        FunctionLibrary,
        "expand_location",
        autospec=True,
        side_effect=FunctionLibrary.expand_location,
    ) as spy:
        plan = interpret(spec, lib)
    assert spy.call_args_list == [mock.call(lib, "glass_cabinet", 0.5), mock.call(lib, "box", 0.3)]
    zone = plan["constraints"][0]
    assert zone == {
        "kind": "safety_zone",
        "name": "glass_cabinet",
        "margin": 0.5,
        "polygon": [[9.47, 2.0], [9.97, 2.0], [9.97, 3.2], [9.47, 3.2]],
    }
    assert plan["constraints"][2]["kind"] == "potential_obstacle"  # the carpet: no zone
    # A zone the env would grow differently from expand_location is never handed out.
    with (
        mock.patch.object(FunctionLibrary, "expand_location", return_value=Point(0, 0).buffer(1)),
        pytest.raises(AssertionError, match="expand_location"),
    ):
        lib.safety_zone("box", 0.3)


def test_a_missing_goal_asks_and_keeps_the_rest_of_the_plan() -> None:
    plan = parse_instruction("pass the bookshelf and keep clear of the box", "apartment")
    assert plan["clarify"].startswith("Where should I go after the bookshelf?")
    assert plan["goal"] == {"name": None, "xy": None}
    assert [v["name"] for v in plan["via"]] == ["bookshelf"]
    assert [c["name"] for c in plan["constraints"]] == ["box"]


def test_only_the_where_questions_are_answered_by_a_goal() -> None:
    from lim2n.llm import clarify

    smap = SemanticMap.load("apartment")
    for question in (
        clarify.where_to_go(smap),
        clarify.where_after(smap, "bookshelf"),
        clarify.where_to_guide(smap, 1),
        clarify.where_to_guide(smap, None),
    ):
        assert clarify.asks_for_goal(question), question
    for question in (
        clarify.who_question(smap, "follow"),
        clarify.go_and_avoid(smap, "box"),
        clarify.not_on_map(smap, "piano"),
        clarify.margin_too_large(smap, "box", 5.0, 2.0),
        clarify.which_destination(smap, "sofa", "armchair"),
    ):
        assert not clarify.asks_for_goal(question), question
