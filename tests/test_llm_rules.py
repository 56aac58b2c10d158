"""The rules backend on the instruction table, and its plans driving the env."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from lim2n.envs.constraints import constraints_from, mission_from
from lim2n.llm import parse_instruction

TABLE = Path(__file__).parent / "data" / "instructions.yaml"
CASES: list[dict[str, Any]] = yaml.safe_load(TABLE.read_text())
KINDS = {"po": "potential_obstacle", "sz": "safety_zone"}
PLAN_KEYS = {"task", "vip", "goal", "via", "constraints", "clarify"}


def expected(case: dict[str, Any]) -> dict[str, Any]:
    return {
        "task": case.get("task", "goto"),
        "vip": case.get("vip"),
        "goal": case.get("goal"),
        "via": case.get("via", []),
        "constraints": [[n, KINDS[k], m] for n, k, m in case.get("constraints", [])],
    }


def summary(plan: dict[str, Any]) -> dict[str, Any]:
    return {
        "task": plan["task"],
        "vip": plan["vip"],
        "goal": plan["goal"]["name"],
        "via": [v["name"] for v in plan["via"]],
        "constraints": [[c["name"], c["kind"], c["margin"]] for c in plan["constraints"]],
    }


def test_table_is_big_and_varied() -> None:
    assert len(CASES) >= 60
    assert sum(1 for c in CASES if c.get("clarify")) >= 10
    assert {c.get("task", "goto") for c in CASES} == {"goto", "follow", "guide"}


@pytest.mark.parametrize("case", CASES, ids=[c["text"][:48] for c in CASES])
def test_instruction_to_plan(case: dict[str, Any]) -> None:
    plan = parse_instruction(case["text"], "apartment")
    assert set(plan) == PLAN_KEYS
    want = expected(case)
    if case.get("clarify"):
        assert plan["clarify"], f"expected a question, got {summary(plan)}"
        for word in case["clarify"]:
            assert word.lower() in plan["clarify"].lower(), plan["clarify"]
        assert plan["task"] == want["task"]
        assert plan["vip"] == want["vip"]
        return
    assert plan["clarify"] is None, plan["clarify"]
    assert summary(plan) == want
    # Every plan that needs no answer runs: it is a valid mission with valid constraints.
    mission = mission_from(plan)
    assert mission.task == want["task"]
    assert len(constraints_from(plan["constraints"])) == len(want["constraints"])


def test_benchmark_tests_parse_to_their_expected_plans() -> None:
    """The instructions of the benchmark tests give exactly the plans tests.yaml expects
    (minus constraints that come from the sketch)."""
    tests = yaml.safe_load(
        (Path(__file__).parents[1] / "lim2n/envs/scenarios/tests.yaml").read_text()
    )["tests"]
    for t in tests:
        plan = parse_instruction(t["instruction"])
        exp = t["expected"]
        assert plan["task"] == exp["task"]
        assert plan["vip"] == exp.get("vip")
        if "goal" in exp:
            assert plan["goal"] == exp["goal"], t["id"]
        assert plan["via"] == exp.get("via", []), t["id"]
        told = [c for c in exp.get("constraints", []) if not c["name"].startswith("sketch")]
        assert plan["constraints"] == told, t["id"]


def test_plan_is_deterministic() -> None:
    text = "Guide VIP 5 to the fridge via the bookshelf and keep 30 cm from the box"
    assert parse_instruction(text) == parse_instruction(text)


def test_clarification_plan_is_not_runnable() -> None:
    from lim2n.envs.constraints import ConstraintError

    plan = parse_instruction("Go to the piano")
    with pytest.raises(ConstraintError, match="clarification"):
        mission_from(plan)


def test_plan_resets_the_env() -> None:
    """A parsed plan goes straight into ``env.reset`` (DESIGN.md data flow)."""
    from lim2n.envs import NavEnv

    plan = parse_instruction(
        "Go to the sofa by way of the bookshelf. Don't walk on the carpet, and keep "
        "0.5 m away from the box."
    )
    env = NavEnv({"randomize_obstacles": False, "pedestrians": {"count": 0}})
    try:
        _, info = env.reset(
            seed=0,
            options={
                "start": [8.3, 3.3, 3.14],
                "mission": plan,
                "constraints": plan["constraints"],
            },
        )
        assert isinstance(info, dict)
    finally:
        env.close()


def test_empty_and_bad_input() -> None:
    with pytest.raises(ValueError, match="empty instruction"):
        parse_instruction("   ")
    with pytest.raises(TypeError):
        parse_instruction(None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown backend"):
        parse_instruction("go to the fridge", backend="magic")
    with pytest.raises(ValueError, match="no options"):
        parse_instruction("go to the fridge", model="x")
