"""The UI server's API with FastAPI's TestClient: schemas, limits, plans, live runs."""

from __future__ import annotations

import io
import json
import wave
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the UI needs the 'ui' extra: pip install 'lim2n[ui]'")
pytest.importorskip("httpx", reason="FastAPI's TestClient needs httpx (the 'ui' extra)")

from fastapi.testclient import TestClient

from lim2n.ui.app import build
from lim2n.ui.config import UIConfig
from lim2n.ui.episode import Episode
from lim2n.ui.picker import FREE, choice
from lim2n.ui.told import tell

CARPET = [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]
LOOP = [
    [5.1, 3.7],
    [5.5, 3.6],
    [5.9, 3.7],
    [6.0, 4.0],
    [5.9, 4.3],
    [5.5, 4.4],
    [5.1, 4.3],
    [5.0, 4.0],
    [5.12, 3.72],
]


def fake_parse(text: str, map_name: str, backend: str) -> dict[str, Any]:
    """A stand-in for lim2n.llm.parse_instruction: the DESIGN.md plan shape."""
    if "somewhere" in text:
        return {"task": "goto", "vip": None, "goal": {"name": None, "xy": None}, "via": [],
                "constraints": [], "clarify": "Where should I go?"}  # fmt: skip
    return {
        "task": "goto",
        "vip": None,
        "goal": {"name": "fridge", "xy": [9.3, 6.4]},
        "via": [],
        "constraints": [
            {"kind": "potential_obstacle", "name": "carpet", "margin": 0.0, "polygon": CARPET}
        ],
        "clarify": None,
    }


def fake_transcribe(path: Path, map_name: str) -> str:
    with wave.open(str(path), "rb") as w:
        assert w.getframerate() == 16000
    return "go to the fridge"


@pytest.fixture
def client() -> TestClient:
    return TestClient(
        build(UIConfig(max_body_bytes=64 * 1024), parse=fake_parse, transcribe=fake_transcribe)
    )


def events(client: TestClient, run_id: str) -> list[tuple[str, dict[str, Any]]]:
    out = []
    with client.stream("GET", f"/api/runs/{run_id}/events") as stream:
        assert stream.headers["content-type"].startswith("text/event-stream")
        name = ""
        for line in stream.iter_lines():
            if line.startswith("event:"):
                name = line.split(":", 1)[1].strip()
            elif line.startswith("data:"):
                out.append((name, json.loads(line.split(":", 1)[1])))
    return out


def wav_bytes(seconds: float = 0.5, rate: int = 16000) -> bytes:
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(b"\x00\x00" * int(seconds * rate))
    return buf.getvalue()


# -- pages and the map ----------------------------------------------------------------------
def test_page_and_info(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200 and "<canvas" in page.text
    info = client.get("/api/info").json()
    ids = [s["id"] for s in info["scenarios"]]
    assert ids[0] == "static/1" and "pedestrian/6" in ids and "free" in ids
    assert "planner" in info["policy"]


def test_map_has_the_raster_picture_and_semantic_labels(client: TestClient) -> None:
    m = client.get("/api/map", params={"scenario": "static/6"}).json()
    names = {o["name"]: o for o in m["objects"]}
    assert names["carpet"]["laser_visible"] is False and names["fridge"]["laser_visible"]
    assert m["start"] == [8.8, 6.6, 3.14] and len(m["clutter"]) == 2
    assert m["sketch"]["strokes"], "test 6 comes with its sketched puddle"
    png = client.get("/api/map.png", params={"scenario": "static/6"})
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("scenario", ["nope", "static/99", "../../etc/passwd", "a" * 100])
def test_unknown_scenarios_are_4xx(client: TestClient, scenario: str) -> None:
    r = client.get("/api/map", params={"scenario": scenario})
    assert 400 <= r.status_code < 500 and "error" in r.json()


# -- sketch ---------------------------------------------------------------------------------
def test_sketch_endpoint_interprets_strokes(client: TestClient) -> None:
    r = client.post(
        "/api/sketch",
        json={"strokes": [LOOP, [[4.5, 2.5], [4.5, 5.0]]], "clicks": [[9.0, 6.4]]},
    )
    assert r.status_code == 200
    kinds = [i["kind"] for i in r.json()["items"]]
    assert kinds == ["potential_obstacle", "route", "goal"]
    assert r.json()["items"][0]["strokes"] == [0]


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ({"strokes": [[[1, 1], [2, 2]], [[3, 3]]]}, "stroke 1 (strokes[1]): has 1 point"),
        ({"strokes": [[[1, 1], [20, 2]]]}, "lies outside map"),
        ({"strokes": "x"}, "strokes"),
        ({"strokes": [[[1, 1, 1]]]}, "strokes.0.0"),
        ({"strokes": [], "path": "/etc/passwd"}, "path"),
        ({"clicks": [["a", 1]]}, "clicks.0.0"),
        ({"strokes": [[[1, 1], [2, 2]]] * 65}, "strokes"),
    ],
)
def test_bad_sketch_bodies_are_422_with_a_message(
    client: TestClient, body: dict[str, Any], needle: str
) -> None:
    r = client.post("/api/sketch", json=body)
    assert r.status_code == 422
    assert needle in r.json()["error"]
    # The server keeps serving.
    assert client.get("/api/info").status_code == 200


def test_malformed_json_and_oversized_bodies(client: TestClient) -> None:
    r = client.post(
        "/api/sketch", content=b"{not json", headers={"content-type": "application/json"}
    )
    assert r.status_code == 422 and "error" in r.json()
    big = json.dumps({"strokes": [[[1.0, 1.0]] * 3000] * 3}).encode()
    r = client.post("/api/sketch", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "cap" in r.json()["error"]
    r = client.get("/api/sketch")
    assert r.status_code == 405 and "error" in r.json()
    assert client.get("/no/such/page").status_code == 404


# -- plans and runs -------------------------------------------------------------------------
def test_plan_merges_text_and_sketch(client: TestClient) -> None:
    r = client.post(
        "/api/plan",
        json={"scenario": "static/1", "instruction": "go to the fridge, avoid the carpet",
              "strokes": [LOOP]},
    )  # fmt: skip
    assert r.status_code == 200
    data = r.json()
    assert data["clarify"] is None
    told = {(t["source"], t["kind"], t["name"]) for t in data["told"]}
    assert ("text", "potential_obstacle", "carpet") in told
    assert ("sketch", "potential_obstacle", "sketch_1") in told
    assert data["mission"]["goal"]["xy"] == [9.3, 6.4]


def test_a_clarification_question_is_shown_instead_of_running(client: TestClient) -> None:
    r = client.post("/api/run", json={"scenario": "static/1", "instruction": "go somewhere"})
    assert r.status_code == 200
    assert r.json()["status"] == "clarify" and r.json()["clarify"] == "Where should I go?"
    assert "run_id" not in r.json()


def test_no_goal_is_a_4xx_with_what_to_do(client: TestClient) -> None:
    r = client.post("/api/run", json={"scenario": "static/1"})
    assert r.status_code == 422 and "no goal" in r.json()["error"]


def test_goal_inside_furniture_is_refused(client: TestClient) -> None:
    r = client.post("/api/run", json={"scenario": "static/1", "clicks": [[9.6, 7.35]]})
    assert r.status_code == 422 and "not free space" in r.json()["error"]


@pytest.mark.parametrize(
    "body",
    [
        {"speed": -1},
        {"speed": 1000},
        {"seed": -3},
        {"driver": "ghost"},
        {"instruction": "x" * 2000},
    ],
)
def test_bad_run_bodies_are_422(client: TestClient, body: dict[str, Any]) -> None:
    r = client.post("/api/run", json={"scenario": "static/1", "clicks": [[9.0, 6.4]], **body})
    assert r.status_code == 422 and r.json()["error"]


def test_run_streams_frames_and_the_outcome(client: TestClient) -> None:
    r = client.post(
        "/api/run",
        json={"scenario": "static/1", "instruction": "go to the fridge", "speed": 0},
    )
    assert r.status_code == 200 and r.json()["status"] == "started"
    run_id = r.json()["run_id"]
    got = events(client, run_id)
    names = [n for n, _ in got]
    assert names[0] == "start" and names[-1] == "outcome" and names.count("frame") > 5
    start = got[0][1]
    frame = got[1][1]
    assert len(frame["scan"]) == len(start["angles"])
    assert len(frame["robot"]) == 3 and frame["trail"]
    outcome = got[-1][1]
    assert outcome["success"] is True
    assert {"alpha", "beta", "gamma", "time_s", "path_m"} <= set(outcome)
    assert outcome["path_m"] > 3.0 and outcome["time_s"] > 0
    # A finished run cannot be watched again.
    assert client.get(f"/api/runs/{run_id}/events").status_code == 409


def test_pedestrian_scenario_streams_people(client: TestClient) -> None:
    r = client.post(
        "/api/run", json={"scenario": "pedestrian/1", "clicks": [[4.5, 3.5]], "speed": 0}
    )
    got = events(client, r.json()["run_id"])
    frames = [d for n, d in got if n == "frame"]
    assert len(frames[0]["peds"]) == 3


def test_manual_driving_and_stop(client: TestClient) -> None:
    r = client.post(
        "/api/run",
        json={"scenario": "static/1", "clicks": [[9.0, 6.4]], "driver": "manual", "speed": 0},
    )
    run_id = r.json()["run_id"]
    assert client.post(f"/api/runs/{run_id}/control", json={"linear": 1, "angular": 0}).json()
    bad = client.post(f"/api/runs/{run_id}/control", json={"linear": 3, "angular": 0})
    assert bad.status_code == 422
    assert client.post(f"/api/runs/{run_id}/stop", json={}).status_code == 200
    got = events(client, run_id)
    assert got[-1][0] == "outcome" and got[-1][1]["stopped"] is True


def test_unknown_runs_are_404_and_ids_are_checked(client: TestClient) -> None:
    assert client.get("/api/runs/" + "0" * 32 + "/events").status_code == 404
    assert client.post("/api/runs/../../x/stop", json={}).status_code == 404
    assert client.post("/api/runs/zz/stop", json={}).status_code == 422


def test_episode_manual_speed_is_real_time() -> None:
    from lim2n.policies.registry import PolicyRef
    from lim2n.ui.picker import make_env

    c = choice("static/1")
    told = tell("", [], [[9.0, 6.4]], c.map, fake_parse, "rules")
    env = make_env(c, PolicyRef("planner"))
    ep = Episode(env, told, None, seed=0, speed=0.0, driver="manual")
    assert ep.speed == 1.0


def test_people_monitor_switches_the_shield_on_for_free_runs_and_scenarios() -> None:
    from lim2n.policies.registry import PolicyRef
    from lim2n.ui.picker import make_env

    for entry in ("static/1", "crowd/5"):
        c = choice(entry)
        plain = make_env(c, PolicyRef("planner"))
        watched = make_env(c, PolicyRef("planner"), people_monitor=True)
        assert not plain.config.shield.enabled and watched.config.shield.enabled
        # Nothing else changes: the scenario's episode length stays its own.
        assert watched.config.max_steps == plain.config.max_steps
    free = make_env(choice(FREE, "apartment"), PolicyRef("planner"), people_monitor=True)
    assert free.config.shield.enabled


def test_the_people_monitor_is_on_unless_switched_off() -> None:
    from lim2n.cli import build_parser
    from lim2n.ui.config import UIConfig

    assert UIConfig().people_monitor
    parser = build_parser()
    assert parser.parse_args(["ui"]).people_monitor
    assert not parser.parse_args(["ui", "--no-people-monitor"]).people_monitor


# -- voice ------------------------------------------------------------------------------------
def test_transcribe_accepts_a_short_wav(client: TestClient) -> None:
    r = client.post("/api/transcribe", content=wav_bytes(), headers={"content-type": "audio/wav"})
    assert r.status_code == 200 and r.json() == {"text": "go to the fridge"}


@pytest.mark.parametrize(
    ("content", "kind", "status"),
    [
        (b"RIFF....not a wav", "audio/wav", 422),
        (wav_bytes(), "application/json", 415),
        (wav_bytes(seconds=40), "audio/wav", 422),
        (wav_bytes(rate=96000), "audio/wav", 422),
        (b"\x00" * (3 * 1024 * 1024), "audio/wav", 413),
    ],
)
def test_transcribe_refuses_bad_uploads(
    client: TestClient, content: bytes, kind: str, status: int
) -> None:
    r = client.post("/api/transcribe", content=content, headers={"content-type": kind})
    assert r.status_code == status and r.json()["error"]


def test_missing_language_layer_is_503_not_a_crash(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys
    import types

    # An install without the language layer: lim2n.llm has no parser and no speech-to-text.
    monkeypatch.setitem(sys.modules, "lim2n.llm", types.ModuleType("lim2n.llm"))
    c = TestClient(build(UIConfig()))
    r = c.post("/api/plan", json={"scenario": "static/1", "instruction": "go to the fridge"})
    assert r.status_code == 503 and "lim2n.llm" in r.json()["error"]
    r = c.post("/api/transcribe", content=wav_bytes(), headers={"content-type": "audio/wav"})
    assert r.status_code == 503 and "asr" in r.json()["error"]
    # Sketch-only runs need no language layer.
    assert (
        c.post("/api/plan", json={"scenario": "static/1", "clicks": [[9, 6.4]]}).status_code == 200
    )
