"""Any map in the language and sketch layers: regions, occupancy overlays, offset origins.

Rooms are regions (places to go to, never hazards), objects are named on a Nav2 occupancy
overlay, the map's origin need not be (0, 0), and parse, sketch and plan take one ``--map``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.ops import unary_union

from lim2n.cli import main as cli_main
from lim2n.envs.static_map import StaticMap
from lim2n.llm import FunctionLibrary, SemanticMap, parse_instruction
from lim2n.llm import clarify as questions
from lim2n.llm.functions import EXTRA_CLEARANCE, MAX_REACH, ROBOT_RADIUS
from lim2n.plan import make_plan
from lim2n.sketch import SketchError, interpret

DATA = Path(__file__).parent / "data" / "nav2"
FLAT = DATA / "flat_named.yaml"  # the Nav2 flat with fridge, bed, rug, three rooms, Robin
BARE = DATA / "flat.yaml"  # the same flat as a plain Nav2 map: nothing named
NEED = ROBOT_RADIUS + EXTRA_CLEARANCE


@pytest.fixture(scope="module")
def flat() -> StaticMap:
    return StaticMap.load(FLAT)


@pytest.fixture
def two_rooms(tmp_path: Path) -> Path:
    """A 6 x 4 m map (origin (0, 0)) of two rooms with a 1 m door, a table in the right one
    (x 4.7..5.7, y 1.5..2.5)."""
    path = tmp_path / "two_rooms.yaml"
    path.write_text(
        "name: two_rooms\nsize: [6.0, 4.0]\n"
        "walls:\n  - [[3.0, 0.0], [3.0, 1.5]]\n  - [[3.0, 2.5], [3.0, 4.0]]\n"
        "objects:\n  - {name: table, center: [5.2, 2.0], size: [1.0, 1.0]}\n"
        "regions:\n"
        "  - {name: study, polygon: [[0, 0], [3, 0], [3, 4], [0, 4]], aliases: [office]}\n"
        "  - {name: lounge_room, center: [4.5, 2.0], size: [3.0, 4.0]}\n"
    )
    return path


def free_of_grid(smap: StaticMap, xy: list[float], clearance: float) -> bool:
    """Whether no blocked (occupied or unknown) grid cell lies within ``clearance`` of xy."""
    grid = smap.grid
    assert grid is not None
    rows, cols = np.nonzero(grid.blocked)
    res = grid.resolution
    cx = grid.origin[0] + (cols + 0.5) * res
    cy = grid.origin[1] + (grid.rows - rows - 0.5) * res
    # Distance from xy to each blocked cell's square.
    dx = np.maximum(np.abs(cx - xy[0]) - res / 2, 0.0)
    dy = np.maximum(np.abs(cy - xy[1]) - res / 2, 0.0)
    return bool(np.hypot(dx, dy).min() >= clearance - 1e-6)


# -- regions as places ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "task", "vip", "region"),
    [
        ("go to the kitchen", "goto", None, "kitchen"),
        ("Head to the cooking area", "goto", None, "kitchen"),
        ("wait in the hallway", "goto", None, "corridor"),
        ("in the kitchen", "goto", None, "kitchen"),
        ("go to the hall please", "goto", None, "corridor"),
        ("take Robin to the bedroom", "guide", 1, "bedroom"),
        ("guide Robin into the sleeping room", "guide", 1, "bedroom"),
    ],
)
def test_a_region_is_a_goal_inside_it(
    flat: StaticMap, text: str, task: str, vip: int | None, region: str
) -> None:
    plan = parse_instruction(text, FLAT)
    assert plan["clarify"] is None, plan["clarify"]
    assert (plan["task"], plan["vip"], plan["goal"]["name"]) == (task, vip, region)
    xy = plan["goal"]["xy"]
    assert flat.region(region).shape.contains(Point(xy))
    # Free for the robot and its clearance: the grid's walls and unknown cells, and the
    # laser-visible objects named on the overlay.
    assert free_of_grid(flat, xy, NEED)
    for o in flat.objects:
        if o.laser_visible:
            assert o.shape.distance(Point(xy)) >= NEED - 1e-6, o.name
    assert plan["constraints"] == [] and plan["via"] == []


def test_region_goal_is_deterministic_and_well_inside(flat: StaticMap) -> None:
    first = FunctionLibrary(SemanticMap(flat)).region_point("kitchen")
    again = FunctionLibrary(SemanticMap(StaticMap.load(FLAT))).region_point("cooking area")
    assert first == again
    # The kitchen is 2.85 x 1.6 m inside its walls: the point lies near the middle line.
    kitchen = flat.region("kitchen").shape
    assert kitchen.exterior.distance(Point(first)) > 0.6


def test_region_goal_on_a_plain_map_is_the_roomiest_spot(two_rooms: Path) -> None:
    lib = FunctionLibrary(SemanticMap.load(two_rooms))
    # The study is empty: its middle.
    assert math.dist(lib.region_point("study"), (1.5, 2.0)) < 0.06
    # The lounge has a table: the point has the most room (clearance, at most the depth
    # inside the room) up to the raster's cell, checked against exact geometry.
    smap = lib.smap.static_map
    solid = unary_union(
        [LineString(w) for w in smap.walls]
        + [o.shape for o in smap.objects]
        + [LinearRing([(0, 0), (6, 0), (6, 4), (0, 4)])]
    )
    lounge = smap.region("lounge_room").shape

    def room(xy: tuple[float, float]) -> float:
        return min(solid.distance(Point(xy)), lounge.exterior.distance(Point(xy)))

    grid = [(x, y) for x in np.arange(3.0, 6.0, 0.02) for y in np.arange(0.0, 4.0, 0.02)]
    best = max(room(xy) for xy in grid if lounge.contains(Point(xy)))
    xy = lib.region_point("lounge_room")
    assert lounge.contains(Point(xy)) and room(xy) >= best - 0.08
    assert smap.object("table").shape.distance(Point(xy)) >= NEED
    assert lib.goal_point("office") == lib.region_point("study")
    plan = parse_instruction("go to the office via the lounge room", two_rooms)
    assert plan["goal"]["name"] == "study" and [v["name"] for v in plan["via"]] == ["lounge_room"]


def test_keeping_out_of_a_region_is_a_potential_obstacle(flat: StaticMap) -> None:
    plan = parse_instruction("go to the kitchen and keep out of the bedroom", FLAT)
    assert plan["clarify"] is None and plan["goal"]["name"] == "kitchen"
    (c,) = plan["constraints"]
    assert c["kind"] == "potential_obstacle" and c["name"] == "bedroom" and c["margin"] == 0.0
    assert Polygon(c["polygon"]).symmetric_difference(flat.region("bedroom").shape).area < 1e-6
    plan = parse_instruction("go to the fridge and stay 0.3 m away from the corridor", FLAT)
    (c,) = plan["constraints"]
    assert (c["kind"], c["name"], c["margin"]) == ("potential_obstacle", "corridor", 0.3)


def test_a_stop_inside_an_avoided_region_asks(flat: StaticMap) -> None:
    plan = parse_instruction("go to the fridge but keep out of the kitchen", FLAT)
    assert plan["clarify"] == questions.place_in_avoided_region(
        SemanticMap(flat), "fridge", "kitchen"
    )
    assert "fridge" in plan["clarify"] and "kitchen" in plan["clarify"]
    plan = parse_instruction("go to the kitchen and keep out of the kitchen", FLAT)
    assert plan["clarify"] and "both" in plan["clarify"]


def test_region_goal_keeps_clear_of_the_constraints(flat: StaticMap) -> None:
    plan = parse_instruction("go to the bedroom and don't step on the rug", FLAT)
    assert plan["clarify"] is None and plan["goal"]["name"] == "bedroom"
    rug = Polygon(plan["constraints"][0]["polygon"])
    assert rug.distance(Point(plan["goal"]["xy"])) >= ROBOT_RADIUS


def test_region_questions_name_the_rooms() -> None:
    plan = parse_instruction("go somewhere", FLAT)
    assert plan["clarify"] == (
        "Where should I go? Places on the map: kitchen, bedroom, corridor, fridge, bed, rug."
    )
    # "the room" is no name: a region is not named by a word that only says "area".
    assert parse_instruction("go to the room", FLAT)["goal"]["name"] is None
    plan = parse_instruction("go to the kitchen door", FLAT)
    assert plan["clarify"] and "kitchen door" in plan["clarify"] and "bedroom" in plan["clarify"]


def test_a_map_that_names_nothing_says_so() -> None:
    plan = parse_instruction("go somewhere", BARE)
    assert plan["clarify"] and "none are named" in plan["clarify"]
    assert plan["goal"]["xy"] is None


# -- objects on an occupancy overlay ----------------------------------------------------------
def test_objects_on_an_occupancy_overlay(flat: StaticMap) -> None:
    plan = parse_instruction("Go to the refrigerator and avoid the carpet", FLAT)
    assert plan["clarify"] is None and plan["goal"]["name"] == "fridge"
    xy = plan["goal"]["xy"]
    fridge = flat.object("fridge").shape
    assert 0.5 <= fridge.distance(Point(xy)) <= MAX_REACH + 1e-6
    assert free_of_grid(flat, xy, NEED)
    assert flat.region("kitchen").shape.contains(Point(xy))
    (rug,) = plan["constraints"]
    assert (rug["kind"], rug["name"]) == ("potential_obstacle", "rug")
    plan = parse_instruction("go to the kitchen and keep half a metre from the fridge", FLAT)
    (zone,) = plan["constraints"]
    assert (zone["kind"], zone["name"], zone["margin"]) == ("safety_zone", "fridge", 0.5)
    reach = Polygon(zone["polygon"]).buffer(0.5)
    assert reach.distance(Point(plan["goal"]["xy"])) >= ROBOT_RADIUS


# -- the LLM's view ---------------------------------------------------------------------------
def test_llm_prompt_and_schema_know_the_regions(flat: StaticMap) -> None:
    pytest.importorskip("pydantic")
    from lim2n.llm.schema import plan_json_schema

    smap = SemanticMap(flat)
    text = smap.to_text()
    assert text.splitlines()[0] == "map nav2_flat: 6 x 3 m, x -1..5, y -0.5..2.5"
    assert "- kitchen: region spanning x -0.9..1.95, y 0.8..2.4" in text
    assert "also called hallway, hall" in text
    schema = plan_json_schema(smap)
    names = schema["properties"]["goal"]["anyOf"][0]["enum"]
    assert names == ["fridge", "bed", "rug", "kitchen", "bedroom", "corridor"]
    constraint = schema["properties"]["constraints"]["items"]["properties"]["object"]
    assert constraint["enum"] == names and "region" in constraint["description"]
    # The apartment has no regions: its schema keeps the words it always had.
    apartment = plan_json_schema(SemanticMap.load("apartment"))
    assert apartment["properties"]["goal"]["description"] == "end goal object; null for follow"


def test_openai_prompt_adds_region_rules_only_where_there_are_regions(flat: StaticMap) -> None:
    pytest.importorskip("openai")
    from lim2n.llm.openai_backend import REGION_RULES, OpenAIBackend

    assert REGION_RULES in OpenAIBackend(SemanticMap(flat)).system_prompt()
    assert REGION_RULES not in OpenAIBackend(SemanticMap.load("apartment")).system_prompt()


# -- sketches on a map whose origin is not (0, 0) ---------------------------------------------
def test_sketch_bounds_are_the_maps(flat: StaticMap) -> None:
    result = interpret({"strokes": [], "clicks": [[-0.6, -0.1]]}, flat)
    assert result.goal == (-0.6, -0.1)
    with pytest.raises(SketchError, match=r"\(5\.3, 0\) lies outside map 'nav2_flat' "):
        interpret({"strokes": [], "clicks": [[5.3, 0.0]]}, flat)
    with pytest.raises(SketchError, match=r"-1\.\.5 x -0\.5\.\.2\.5 m"):
        interpret({"strokes": [[[0.0, 0.0], [0.5, -0.7]]], "clicks": []}, flat)


def test_an_outline_round_a_room_takes_its_name(flat: StaticMap) -> None:
    loop = [[2.1, 0.9], [4.9, 0.9], [4.9, 2.35], [2.1, 2.35], [2.1, 0.95]]
    (item,) = interpret({"strokes": [loop], "clicks": []}, flat).items
    assert item.kind == "potential_obstacle" and item.name == "bedroom"


# -- one --map for parse, sketch and plan -----------------------------------------------------
def test_cli_takes_a_nav2_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["parse", "--map", str(FLAT), "--json", "wait in the hallway"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["goal"]["name"] == "corridor"
    strokes = tmp_path / "strokes.json"
    strokes.write_text(json.dumps({"strokes": [], "clicks": [[-0.5, 0.1]]}))
    assert cli_main(["sketch", "--map", str(BARE), "--json", str(strokes)]) == 0
    (goal,) = json.loads(capsys.readouterr().out)["items"]
    assert goal["kind"] == "goal" and goal["xy"] == [-0.5, 0.1]
    args = ["plan", "--map", str(FLAT), "--text", "keep out of the bedroom", "--sketch"]
    assert cli_main([*args, str(strokes)]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["goal"]["xy"] == [-0.5, 0.1] and plan["constraints"][0]["name"] == "bedroom"
    # A broken map names the file and the field; every command says it the same way.
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"occupancy: {BARE}\nregions:\n  - {{name: hall, polygon: [[0, 0]]}}\n")
    for cmd in (["parse", "--json", "go to the hall"], ["sketch", "--json", str(strokes)]):
        assert cli_main([cmd[0], "--map", str(bad), *cmd[1:]]) == 2
        err = capsys.readouterr().err
        assert "bad.yaml: regions[0]" in err and "polygon" in err, err


def test_make_plan_on_a_nav2_map() -> None:
    plan = make_plan("take Robin to the kitchen, avoid the rug", str(FLAT))
    assert plan.clarify is None and plan.task == "guide" and plan.vip == 1
    assert plan.goal_name == "kitchen" and [c.name for c in plan.constraints] == ["rug"]
