"""The one plan: fusing text and sketch, its JSON, and the same plan from every entry point."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from lim2n.cli import main
from lim2n.envs.constraints import Mission, ViaPoint
from lim2n.envs.scenarios import BenchmarkTest, Scenario
from lim2n.envs.static_map import StaticMap
from lim2n.plan import (
    CLICKED_GOAL,
    ROUTE_END,
    Plan,
    PlanError,
    Sources,
    fuse,
    make_plan,
)
from lim2n.sketch import interpret

MAP = StaticMap.load("apartment")
ROUTE = [[4.5, 2.5], [4.5, 4.5], [7.0, 4.5]]
PUDDLE = [[5.1, 3.7], [5.5, 3.6], [5.9, 3.7], [6.0, 4.0], [5.9, 4.3], [5.5, 4.4], [5.1, 4.3],
          [5.0, 4.0], [5.12, 3.72]]  # fmt: skip


# -- fusion rules -----------------------------------------------------------------------------
def test_route_without_a_click_ends_at_its_last_point() -> None:
    result = interpret({"strokes": [ROUTE], "clicks": []}, MAP)
    plan = fuse(None, result)
    mission = plan.mission()
    assert mission.goal == pytest.approx((7.0, 4.5))
    assert mission.via[0].xy == pytest.approx((4.5, 2.5))
    assert plan.sources.goal == "route" and plan.goal_name == ROUTE_END
    assert set(plan.sources.via) == {"sketch"}


def test_clicks_are_goals_and_the_last_one_is_the_mission_goal() -> None:
    result = interpret(
        {"strokes": [[[4.5, 2.5], [4.5, 4.5]]], "clicks": [[9.0, 6.4], [8.0, 6.0]]}, MAP
    )
    assert [i.kind for i in result.items] == ["route", "goal", "goal"]
    mission = fuse(None, result).mission()
    assert mission.goal == (8.0, 6.0)
    # The 2 m trace is split into legs of at most waypoint_max_spacing: 3 via points.
    assert [v.xy for v in mission.via] == [(4.5, 2.5), (4.5, 3.5), (4.5, 4.5)]


def test_no_goal_at_all_is_a_clear_error() -> None:
    with pytest.raises(PlanError, match="no goal"):
        fuse(None, interpret({"strokes": [], "clicks": []}, MAP))
    with pytest.raises(PlanError, match="no goal"):
        make_plan("", "apartment")


def test_a_click_answers_where_to_go_and_keeps_the_texts_constraints() -> None:
    plan = make_plan("avoid the carpet", "apartment", clicks=[[9.0, 6.4]])
    assert plan.clarify is None
    assert plan.goal == (9.0, 6.4) and plan.goal_name == CLICKED_GOAL
    assert plan.sources.goal == "click"
    assert [
        (c.name, s) for c, s in zip(plan.constraints, plan.sources.constraints, strict=True)
    ] == [("carpet", "text")]
    assert plan.mission().goal == (9.0, 6.4)


def test_a_traced_route_answers_where_to_go_too() -> None:
    plan = make_plan("don't step on the carpet", "apartment", [ROUTE])
    assert plan.clarify is None and plan.goal == pytest.approx((7.0, 4.5))
    assert [c.name for c in plan.constraints] == ["carpet"]


def test_without_a_sketch_the_question_stands() -> None:
    plan = make_plan("avoid the carpet", "apartment")
    assert plan.clarify and plan.clarify.startswith("Where should I go")
    with pytest.raises(PlanError, match="clarification"):
        plan.mission()


def test_a_click_does_not_answer_whom_to_follow() -> None:
    plan = make_plan("follow", "apartment", clicks=[[9.0, 6.4]])
    assert plan.clarify and "Whom" in plan.clarify


def test_the_click_wins_over_the_named_goal_and_via_points_keep_their_order() -> None:
    plan = make_plan(
        "go to the sofa by way of the bookshelf",
        "apartment",
        [[[4.5, 2.5], [4.5, 3.0]]],
        [[9.0, 6.4]],
    )
    assert plan.goal == (9.0, 6.4) and plan.sources.goal == "click"
    assert plan.via[0].name == "bookshelf"
    assert plan.sources.via == ("text",) + ("sketch",) * (len(plan.via) - 1)


def test_task_and_vip_come_from_the_text() -> None:
    plan = make_plan("guide Robin", "apartment", clicks=[[9.0, 6.4]])
    assert plan.task == "guide" and plan.vip == 1 and plan.clarify is None
    assert plan.mission().goal == (9.0, 6.4)


def test_sketch_constraints_follow_the_texts() -> None:
    plan = make_plan("go to the fridge, avoid the carpet", "apartment", [PUDDLE])
    assert [c.name for c in plan.constraints] == ["carpet", "sketch_1"]
    assert plan.sources.constraints == ("text", "sketch")


# -- JSON ---------------------------------------------------------------------------------------
def test_json_round_trip() -> None:
    plan = make_plan("guide Robin to the fridge, passing by the bookshelf, keep clear of the box",
                     "apartment")  # fmt: skip
    data = plan.to_json()
    assert list(data) == ["task", "vip", "goal", "via", "constraints", "clarify"]
    again = Plan.from_json(json.dumps(data))
    assert again.to_json() == data
    assert again.mission() == plan.mission()


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ("{nope", "not valid JSON"),
        ([1, 2], "expected a JSON object"),
        ({"task": "dance"}, "task"),
        ({"task": "goto", "goal": {"xy": [1.0, "x"]}}, "goal"),
        ({"task": "goto", "vip": True}, "vip"),
        ({"task": "goto", "goals": []}, "unknown field 'goals'"),
        ({"task": "goto", "via": [{"xy": [float("nan"), 1.0]}]}, "via"),
        ({"task": "goto", "constraints": [{"kind": "wall", "polygon": [[0, 0], [1, 0], [1, 1]]}]},
         "kind"),
        ({"task": "goto", "clarify": 3}, "clarify"),
    ],
)  # fmt: skip
def test_malformed_plans_say_what_is_wrong(data: Any, needle: str) -> None:
    with pytest.raises(PlanError, match=needle):
        Plan.from_json(data)


def test_a_plan_from_a_mission_and_without_constraint_info() -> None:
    mission = Mission("goto", (9.0, 6.4), "fridge", (ViaPoint((1.0, 3.6), "bookshelf"),))
    plan = Plan.of(mission, interpret({"strokes": [PUDDLE], "clicks": []}, MAP).constraints)
    assert plan.mission() == mission and len(plan.constraints) == 1
    bare = plan.without_constraint_info()
    assert bare.via == () and bare.constraints == () and bare.goal == (9.0, 6.4)
    assert bare.sources == Sources(goal=None)


# -- the same plan from every entry point -----------------------------------------------------
CASES = [
    ("avoid the carpet", {"strokes": [], "clicks": [[9.0, 6.4]]}),
    ("", {"strokes": [ROUTE], "clicks": []}),
    ("go to the fridge, avoid the carpet", {"strokes": [PUDDLE], "clicks": []}),
    ("guide Robin to the sofa by way of the bookshelf", {"strokes": [], "clicks": []}),
    *[(t.instruction, dict(t.sketch)) for t in Scenario.load("static").tests],
]


def _cli_plan(text: str, sketch: dict[str, Any], tmp_path: Path, capsys: Any) -> dict[str, Any]:
    args = ["plan", "--map", "apartment", "--text", text]
    if sketch.get("strokes") or sketch.get("clicks"):
        path = tmp_path / "strokes.json"
        path.write_text(json.dumps({"strokes": [], "clicks": [], **sketch}))
        args += ["--sketch", str(path)]
    assert main(args) == 0
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    return out


def _benchmark_plan(text: str, sketch: dict[str, Any]) -> dict[str, Any]:
    from lim2n.bench.runner import parsed_plan

    test = BenchmarkTest(
        id="x", name="x", start=(0.9, 1.0, 0.0), instruction=text, sketch=sketch,
        expected=Mission("goto", (1.0, 1.0)), expected_constraints=(), hazards=(),
        checkpoints=(),
    )  # fmt: skip
    return parsed_plan(test, "apartment", "rules").to_json()


@pytest.mark.parametrize(("text", "sketch"), CASES)
def test_ui_cli_and_benchmark_give_the_same_plan(
    text: str, sketch: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from lim2n.ui.app import build

    cli = _cli_plan(text, sketch, tmp_path, capsys)
    r = TestClient(build()).post("/api/plan", json={"instruction": text, **sketch})
    assert r.status_code == 200, r.json()
    assert r.json()["plan"] == cli
    if cli["clarify"] is None:
        assert _benchmark_plan(text, sketch) == cli


def test_the_browser_runs_to_the_click_while_avoiding_the_carpet() -> None:
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from lim2n.ui.app import build

    client = TestClient(build())
    r = client.post(
        "/api/run",
        json={"instruction": "avoid the carpet", "clicks": [[9.0, 6.4]], "speed": 0},
    )
    data = r.json()
    assert r.status_code == 200 and data["status"] == "started", data
    assert data["mission"]["goal"]["xy"] == [9.0, 6.4]
    told = {(t["source"], t["kind"], t["name"]) for t in data["told"]}
    assert ("text", "potential_obstacle", "carpet") in told
    assert told == {("text", "potential_obstacle", "carpet"), ("sketch", "goal", "goal")}


# -- bad input at the door (issue 17) --------------------------------------------------------
def test_plan_json_goes_through_the_guarded_reader() -> None:
    with pytest.raises(PlanError, match="the plan: nested more than 64 levels deep"):
        Plan.from_json("[" * 70 + "]" * 70, "the plan")
    with pytest.raises(PlanError, match="the plan: nested too deeply to read"):
        Plan.from_json("[" * 100_000 + "]" * 100_000, "the plan")


def test_plan_errors_are_input_errors() -> None:
    from lim2n.errors import InputError

    assert issubclass(PlanError, InputError)
    with pytest.raises(InputError, match="the instruction must be text, got int"):
        make_plan(5, MAP)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("strokes", "clicks", "needle"),
    [
        ("abc", [], "'strokes' must be a list, got str"),
        ([], {"x": 1}, "'clicks' must be a list, got dict"),
        ([], [[10**400, 1.0]], "click 0 (clicks[0]): expected [x, y]"),
        ([[[1.0, 1.0], [2.0, float("nan")]]], [], "strokes[0][1]): coordinates must be finite"),
    ],
)
def test_make_plan_refuses_bad_strokes_and_clicks_by_name(
    strokes: Any, clicks: Any, needle: str
) -> None:
    from lim2n.sketch import SketchError

    with pytest.raises(SketchError) as err:
        make_plan("go to the sofa", MAP, strokes, clicks)
    assert needle in str(err.value)


def test_lim2n_plan_reads_the_sketch_through_the_guarded_reader(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "sketch.json"
    bad.write_bytes(b'{"strokes": [], "clicks": [[1, 1]]}\xff')
    assert main(["plan", "--map", "apartment", "--text", "go", "--sketch", str(bad)]) != 0
    err = capsys.readouterr().err
    assert "sketch.json: not UTF-8 text" in err and "\n" not in err.strip()
