"""The UI server under fuzzing: random bodies, query strings, paths and headers, and the
regressions that fuzzing found (issue 17).

Every answer is JSON: a 200 in the documented shape, or ``{"error": str}`` with a 4xx
status. Never a 500, never plain text, never a request that hangs (hypothesis's deadline
bounds each example). Slow work never stalls the event loop; a run is never stopped to
make room for another; Host and Origin must name this server.
"""

from __future__ import annotations

import json
import re
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import quote

import pytest

pytest.importorskip("fastapi", reason="the UI needs the 'ui' extra: pip install 'lim2n[ui]'")
pytest.importorskip("httpx", reason="FastAPI's TestClient needs httpx (the 'ui' extra)")

from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_ui import wav_bytes

from lim2n.cli import main
from lim2n.config import ConfigError
from lim2n.ui.app import build
from lim2n.ui.config import UIConfig
from lim2n.ui.guard import Overloaded
from lim2n.ui.runs import Runs

GOAL = [[9.0, 6.4]]
SCENARIOS = ["free", "static/1", "static/6", "pedestrian/1", "static/99", "../x", ""]
INSTRUCTIONS = [
    "go to the fridge",
    "go to the fridge and avoid the carpet",
    "go somewhere",
    "follow Alice",
    "keep 1e308 m from the sofa",
    "NaN",
    "",
]
BODY_KEYS = ["strokes", "clicks", "scenario", "instruction", "seed", "speed", "driver"]
HEX = "0123456789abcdef"


def fake_transcribe(path: Path, map_name: str) -> str:
    return "go to the fridge"


CONFIG = UIConfig(max_body_bytes=64 * 1024, work_seconds=4.0, start_seconds=4.0, max_runs=3)


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    # The real parser (the rules backend), so random text goes the whole way.
    with TestClient(build(CONFIG, transcribe=fake_transcribe)) as c:
        yield c


# -- what an answer may be -----------------------------------------------------------------
def is_error(data: Any) -> bool:
    return isinstance(data, dict) and isinstance(data.get("error"), str) and bool(data["error"])


SHAPES = {
    "/api/sketch": lambda d: (
        isinstance(d.get("items"), list)
        and all(isinstance(i, dict) and "kind" in i for i in d["items"])
    ),
    "/api/plan": lambda d: {"clarify", "mission", "told", "plan"} <= set(d),
    "/api/run": lambda d: (
        d.get("status") in ("started", "clarify")
        and (d["status"] == "clarify" or len(d.get("run_id", "")) == 32)
    ),
    "/api/info": lambda d: {"policy", "map", "scenarios", "limits"} <= set(d),
    "/api/map": lambda d: {"bounds", "objects", "pixels_per_metre"} <= set(d),
    "/api/transcribe": lambda d: isinstance(d.get("text"), str),
    "control": lambda d: d == {"ok": True},
    "stop": lambda d: d == {"ok": True},
}


def check_answer(r: Any, shape: str) -> None:
    """A 200 in the documented shape or a 4xx ``{"error": str}``; JSON either way."""
    kind = r.headers.get("content-type", "")
    assert r.status_code != 500, r.text
    if r.status_code == 200 and shape in ("/", "/api/map.png"):
        assert kind.startswith("text/html" if shape == "/" else "image/png")
        return
    assert kind.startswith("application/json"), (r.status_code, kind, r.text[:200])
    data = r.json()
    if r.status_code == 200:
        assert SHAPES[shape](data), data
    else:
        assert 400 <= r.status_code < 500, (r.status_code, data)
        assert is_error(data), data


# -- strategies ------------------------------------------------------------------------------
junk = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**40), max_value=10**40)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=30)
    | st.sampled_from(["NaN", "nan", "Infinity", "-inf", "1e999", "1.5", "", "x" * 2000]),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)
coordinate = st.floats(-1.0, 11.0) | st.floats() | st.integers(-(10**25), 10**25) | junk
point = st.lists(coordinate, min_size=0, max_size=3)
shaped = st.fixed_dictionaries(
    {},
    optional={
        "strokes": st.lists(st.lists(point, max_size=12), max_size=3),
        "clicks": st.lists(point, max_size=2) | st.just(GOAL),
        "scenario": st.sampled_from(SCENARIOS) | st.text(max_size=12),
        "instruction": st.sampled_from(INSTRUCTIONS) | st.text(max_size=60),
        "seed": st.integers(-3, 2**40) | junk,
        "speed": st.sampled_from([0, 0.0, 4.0, -1, 51, float("nan"), "NaN"]) | junk,
        "driver": st.sampled_from(["policy", "manual", "ghost", None]),
        "linear": coordinate,
        "angular": coordinate,
    },
)
# Bodies of the right shape with values on the map, so that fuzzing reaches the sketch
# reader, the parser and the env rather than stopping at the schema; scribbles are long
# self-crossing strokes (the sketch geometry's worst case).
on_map = st.floats(-0.5, 10.5)
place = st.tuples(on_map, on_map).map(list)
scribble = st.lists(place, min_size=2, max_size=400)
plausible = st.fixed_dictionaries(
    {"scenario": st.sampled_from(["free", "static/1", "static/6", "pedestrian/1"])},
    optional={
        "strokes": st.lists(st.lists(place, min_size=2, max_size=40) | scribble, max_size=3),
        "clicks": st.lists(place, min_size=1, max_size=1),
        "instruction": st.sampled_from(INSTRUCTIONS) | st.text(max_size=60),
        "seed": st.integers(0, 2**31 - 1),
        "speed": st.floats(0.0, 50.0),
        "driver": st.sampled_from(["policy", "manual"]),
    },
)
bodies = (
    plausible
    | shaped
    | st.dictionaries(st.sampled_from(BODY_KEYS) | st.text(max_size=10), junk)
    | junk
)


def fits(path: str, body: Any) -> Any:
    """``body`` with only the keys ``path`` takes, when it is a plausible one."""
    if not isinstance(body, dict) or path == "/api/run":
        return body
    keys = {"strokes", "clicks", "scenario"} | ({"instruction"} if path == "/api/plan" else set())
    return {k: v for k, v in body.items() if k in keys or k not in BODY_KEYS}


def encode(body: Any) -> bytes:
    # Python's json writes NaN and Infinity as bare words, as a careless client would.
    return json.dumps(body, allow_nan=True).encode()


@given(path=st.sampled_from(["/api/sketch", "/api/plan", "/api/run"]), body=bodies)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_json_bodies_get_json_answers(client: TestClient, path: str, body: Any) -> None:
    body = fits(path, body)
    r = client.post(path, content=encode(body), headers={"content-type": "application/json"})
    check_answer(r, path)


@given(action=st.sampled_from(["control", "stop"]), body=bodies, run=st.booleans())
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_bodies_to_a_run_get_json_answers(
    client: TestClient, action: str, body: Any, run: bool
) -> None:
    run_id = "0" * 32
    if run:
        started = client.post(
            "/api/run", json={"scenario": "static/1", "clicks": GOAL, "driver": "manual"}
        )
        check_answer(started, "/api/run")
        run_id = started.json().get("run_id", run_id)
    r = client.post(
        f"/api/runs/{run_id}/{action}",
        content=encode(body),
        headers={"content-type": "application/json"},
    )
    check_answer(r, action)


raw_bytes = st.binary(max_size=300) | st.sampled_from([b"", b"{", b"[" * 5000, b"\xff\xfe{}"])


@given(
    path=st.sampled_from(["/api/sketch", "/api/plan", "/api/run", "/api/transcribe"]),
    content=raw_bytes,
    kind=st.sampled_from(
        ["application/json", "text/plain", "audio/wav", "", "multipart/form-data"]
    ),
)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_bytes_get_json_answers(
    client: TestClient, path: str, content: bytes, kind: str
) -> None:
    r = client.post(path, content=content, headers={"content-type": kind} if kind else {})
    check_answer(r, path)


query_part = st.sampled_from(
    ["scenario=", "static/1", "free", "%ff", "%", "&", "=", "%00", "..", "%2e%2e%2f", "[]", "+"]
) | st.text(max_size=20).map(lambda t: quote(t, safe="=&%"))


@given(
    path=st.sampled_from(["/", "/api/info", "/api/map", "/api/map.png", "events"]),
    query=st.lists(query_part, max_size=6).map("".join),
    run_id=st.text(HEX, min_size=30, max_size=33) | st.text(max_size=40),
)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_query_strings_get_json_answers(
    client: TestClient, path: str, query: str, run_id: str
) -> None:
    url = f"/api/runs/{quote(run_id, safe='')}/events" if path == "events" else path
    r = client.get(f"{url}?{query}")
    check_answer(r, path if path != "events" else "/api/info")


@given(
    method=st.sampled_from(["GET", "POST", "PUT", "DELETE", "PATCH", "OPTIONS"]),
    path=st.text(max_size=30).map(lambda t: "/" + quote(t, safe="/")),
)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_paths_and_methods_get_json_answers(
    client: TestClient, method: str, path: str
) -> None:
    r = client.request(method, path, content=b"{}", headers={"content-type": "application/json"})
    if r.status_code == 200:
        return  # a real page or endpoint, checked by the tests above
    check_answer(r, "")


LOCAL = re.compile(r"(testserver|localhost|127\.0\.0\.1|\[::1\])(:[0-9]*)?/?")
"""The names TestClient's server answers to (its own, and the loopback names)."""


@given(
    host=st.text(max_size=40) | st.sampled_from(["localhost", "127.0.0.1:80", "evil.example.com"]),
    origin=st.none() | st.text(max_size=40) | st.just("http://localhost"),
)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_random_host_and_origin_headers(client: TestClient, host: str, origin: str | None) -> None:
    headers = {"Host": host.encode("utf-8", "replace")}
    if origin is not None:
        headers["Origin"] = origin.encode("utf-8", "replace")
    r = client.get("/api/info", headers=headers)
    check_answer(r, "/api/info")
    if r.status_code == 200:  # only this machine's names are let in
        assert LOCAL.fullmatch(host.strip().lower()), host
        assert origin is None or re.fullmatch(f"http://{LOCAL.pattern}", origin.strip().lower())
    else:
        assert r.status_code == 403 and "header" in r.json()["error"]


# -- regressions -----------------------------------------------------------------------------
def test_a_slow_transcription_does_not_stall_other_requests() -> None:
    """A recording that takes long to transcribe (29 s froze the server for 84 s) runs off
    the event loop: the page, the map and the info answer while it is still going."""
    started, release, finished = threading.Event(), threading.Event(), threading.Event()

    def slow(path: Path, map_name: str) -> str:
        started.set()
        release.wait(20)
        finished.set()
        return "go to the fridge"

    answers: list[Any] = []
    with TestClient(build(UIConfig(), transcribe=slow)) as c:
        upload = threading.Thread(
            target=lambda: answers.append(
                c.post(
                    "/api/transcribe", content=wav_bytes(), headers={"content-type": "audio/wav"}
                )
            )
        )
        upload.start()
        assert started.wait(20), "the transcription did not start"
        try:
            info = c.get("/api/info")
            picture = c.get("/api/map")
            sketch = c.post("/api/sketch", json={"clicks": GOAL})
            still_going = not finished.is_set()
        finally:
            release.set()
        upload.join(20)
    assert info.status_code == picture.status_code == sketch.status_code == 200
    assert still_going, "the other requests waited for the transcription"
    assert answers and answers[0].json() == {"text": "go to the fridge"}


def test_slow_work_is_given_up_after_its_cap_and_the_pool_is_bounded() -> None:
    release = threading.Event()
    started = threading.Semaphore(0)

    def slow(path: Path, map_name: str) -> str:
        started.release()
        release.wait(20)
        return "late"

    cfg = UIConfig(transcribe_seconds=0.3, max_workers=1)
    with TestClient(build(cfg, transcribe=slow)) as c:
        try:
            r = c.post(
                "/api/transcribe", content=wav_bytes(), headers={"content-type": "audio/wav"}
            )
            assert r.status_code == 504
            assert "transcribe_seconds" in r.json()["error"] and "0.3 s" in r.json()["error"]
            # The overrunning thread still holds the one place: more slow work is refused,
            # the rest of the server answers.
            busy = c.post("/api/sketch", json={"clicks": GOAL})
            assert busy.status_code == 429 and "max_workers" in busy.json()["error"]
            assert busy.headers["retry-after"]
            assert c.get("/api/info").status_code == 200
        finally:
            release.set()
        # Once the thread really ends, its place is free again.
        for _ in range(100):
            r = c.post("/api/sketch", json={"clicks": GOAL})
            if r.status_code == 200:
                break
            release.wait(0.05)
        assert r.status_code == 200, r.json()


def test_a_slow_parser_is_given_up_too() -> None:
    release = threading.Event()

    def slow_parse(text: str, map_name: str, backend: str) -> dict[str, Any]:
        release.wait(20)
        raise AssertionError("given up long ago")

    with TestClient(build(UIConfig(work_seconds=0.2), parse=slow_parse)) as c:
        try:
            r = c.post("/api/plan", json={"instruction": "go to the fridge"})
        finally:
            release.set()
    assert r.status_code == 504 and "work_seconds" in r.json()["error"]


@pytest.mark.parametrize(
    "headers",
    [
        {"Host": "evil.example.com"},
        {"Host": "evil.example.com:8765"},
        {"Host": "127.0.0.1.evil.example.com"},
        {"Origin": "http://evil.example.com"},
        {"Origin": "http://evil.example.com:80"},
        {"Origin": "null"},
        {"Origin": "https://testserver"},
    ],
)
def test_another_site_cannot_drive_the_server(headers: dict[str, str]) -> None:
    """DNS rebinding: a page elsewhere whose name resolves to this machine sends its own
    Host (or Origin): refused before anything runs."""
    c = TestClient(build(UIConfig()))
    run = {"scenario": "static/1", "clicks": GOAL, "speed": 0}
    for r in (c.post("/api/run", json=run, headers=headers), c.get("/", headers=headers)):
        assert r.status_code == 403
        header = "Host" if "Host" in headers else "Origin"
        assert r.json()["error"].startswith(f"{header} header")


def test_the_bound_address_and_allowed_hosts_are_accepted() -> None:
    loopback = TestClient(build(UIConfig()), base_url="http://127.0.0.1:8765")
    assert loopback.get("/api/info").status_code == 200
    for name in ("localhost:8765", "[::1]:8765", "LOCALHOST:8765"):
        assert loopback.get("/api/info", headers={"Host": name}).status_code == 200, name
    ok = {"Origin": "http://localhost:8765"}
    assert loopback.post("/api/sketch", json={"clicks": GOAL}, headers=ok).status_code == 200
    # The port is part of the name.
    assert loopback.get("/api/info", headers={"Host": "localhost:9999"}).status_code == 403
    bad = {"Origin": "http://localhost:9999"}
    assert loopback.post("/api/sketch", json={}, headers=bad).status_code == 403
    # Served on another address, with one more name.
    app = build(UIConfig(allowed_hosts=("robot.local",)), host="192.168.1.5", port=8765)
    lan = TestClient(app, base_url="http://192.168.1.5:8765")
    for name in ("192.168.1.5:8765", "robot.local:8765", "127.0.0.1:8765"):
        assert lan.get("/api/info", headers={"Host": name}).status_code == 200, name
    assert lan.get("/api/info", headers={"Host": "robot.evil:8765"}).status_code == 403


@pytest.mark.parametrize(
    "hosts", [("evil example",), ("a:b",), ("fe80::1",), ("x:70000",), "robot.local", (3,)]
)
def test_bad_allowed_hosts_are_refused(hosts: Any) -> None:
    with pytest.raises(ConfigError, match=r"UIConfig\.allowed_hosts"):
        UIConfig(allowed_hosts=hosts)


def test_a_new_run_never_stops_one_still_going() -> None:
    """A fifth run used to stop another user's running episode; now it is refused (429)
    while every place holds a run still going, and takes the place of a finished one."""
    with TestClient(build(UIConfig(max_runs=2))) as c:
        body = {"scenario": "static/1", "clicks": GOAL, "driver": "manual"}
        first, second = (c.post("/api/run", json=body).json()["run_id"] for _ in range(2))
        third = c.post("/api/run", json=body)
        assert third.status_code == 429 and "max_runs" in third.json()["error"]
        for run_id in (first, second):  # both still there, neither stopped
            assert c.post(f"/api/runs/{run_id}/control", json={"linear": 0, "angular": 0}).json()
        # The first one ends (stopped by its own user, then watched to the end).
        assert c.post(f"/api/runs/{first}/stop", json={}).status_code == 200
        with c.stream("GET", f"/api/runs/{first}/events") as stream:
            assert "event: outcome" in "".join(stream.iter_text())
        fourth = c.post("/api/run", json=body)
        assert fourth.status_code == 200, fourth.json()
        assert c.get(f"/api/runs/{first}/events").status_code == 404  # the finished one went
        assert c.post(f"/api/runs/{second}/control", json={"linear": 0, "angular": 0}).json()


def test_runs_not_watched_in_time_make_room() -> None:
    now = [0.0]
    runs = Runs(1, claim_seconds=30.0, clock=lambda: now[0])

    class Ep:
        id, created, streaming, over, left = "a" * 32, 0.0, False, False, False

        def leave(self) -> None:
            self.left = True

    ep = Ep()
    with runs.place() as put:
        put(ep)  # type: ignore[arg-type]
    with pytest.raises(Overloaded, match="max_runs"), runs.place():
        pass
    now[0] = 31.0  # nobody came to watch it
    with runs.place():
        pass
    assert ep.left and runs.get(ep.id) is None and len(runs) == 0


def test_a_watcher_who_leaves_stops_the_run_and_frees_its_place() -> None:
    with TestClient(build(UIConfig(max_runs=1))) as c:
        body = {"scenario": "static/1", "clicks": GOAL, "driver": "manual"}
        run_id = c.post("/api/run", json=body).json()["run_id"]
        with c.stream("GET", f"/api/runs/{run_id}/events") as stream:
            lines = stream.iter_lines()
            assert next(lines).startswith("event: start")
        # Gone before the end: the run stopped, another may start.
        r = c.post("/api/run", json=body)
        assert r.status_code == 200, r.json()


def test_every_error_has_one_shape() -> None:
    c = TestClient(build(UIConfig(max_body_bytes=2048)), raise_server_exceptions=False)
    answers = [
        c.post("/api/sketch", json={"strokes": "x"}),  # validation
        c.get("/no/such/page"),  # 404
        c.put("/api/run"),  # 405
        c.post("/api/sketch", content=b"{" * 4096, headers={"content-type": "application/json"}),
        c.post("/api/sketch", content=b"[" * 2000, headers={"content-type": "application/json"}),
        c.post("/api/sketch", content=b"{no", headers={"content-type": "application/json"}),
        c.post("/api/transcribe", content=b"x", headers={"content-type": "text/plain"}),  # 415
        c.get("/api/runs/" + "0" * 32 + "/events"),  # 404 of a run
        c.post("/api/sketch", json={"clicks": [[True, False]]}),  # booleans are no metres
        c.post("/api/sketch", json={"clicks": [["NaN", 1.0]]}),
    ]
    statuses = [r.status_code for r in answers]
    assert statuses == [422, 404, 405, 413, 400, 422, 415, 404, 422, 422], statuses
    for r in answers:
        assert r.headers["content-type"].startswith("application/json") and is_error(r.json())
        assert "detail" not in r.json()
    assert "not valid JSON" in answers[5].json()["error"]


def test_a_crash_is_a_500_message_without_internals(caplog: pytest.LogCaptureFixture) -> None:
    def broken(text: str, map_name: str, backend: str) -> dict[str, Any]:
        raise ZeroDivisionError("secret internals")

    c = TestClient(build(UIConfig(), parse=broken), raise_server_exceptions=False)
    with caplog.at_level("ERROR", logger="lim2n.ui.app"):
        r = c.post("/api/plan", json={"instruction": "go to the fridge"})
    assert r.status_code == 500 and is_error(r.json())
    assert "secret" not in r.text and "ZeroDivision" not in r.text
    assert "secret internals" in caplog.text  # the traceback is in the log
    assert c.get("/api/info").status_code == 200


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["ui", "--map", "/etc/passwd"], "--map /etc/passwd: a map file must be a mapping"),
        (["ui", "--map", "/no/such.yaml"], "--map /no/such.yaml: map '/no/such.yaml': no such"),
        (["ui", "--policy", "nope.zip"], "--policy nope.zip: policy 'nope.zip': use"),
        (["ui", "--backend", "ghost"], "--backend ghost: 'ghost' is not one of"),
        (["ui", "--port", "70000"], "--port 70000: a port is 1..65535"),
    ],
)
def test_lim2n_ui_refuses_bad_options_before_serving(
    argv: list[str],
    needle: str,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import lim2n.ui.app

    def no_serving(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("it started serving")

    monkeypatch.setattr(lim2n.ui.app, "serve", no_serving)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    if "--map" in argv:
        assert "a map is a built-in name" in err


def test_a_huge_map_picture_is_drawn_smaller() -> None:
    from lim2n.envs.static_map import StaticMap
    from lim2n.ui.picture import picture_scale

    smap = StaticMap.load("apartment")  # 10 m x 8 m
    assert picture_scale(smap, 60, 4000) == 60
    assert picture_scale(smap, 60, 300) == 30.0


def test_a_model_that_does_not_load_is_refused_before_serving(tmp_path: Path) -> None:
    """The SAC model is loaded when the app is made (its first run took 9.4 s with no word
    in the page); one that does not load stops the start, naming the policy."""
    pytest.importorskip("stable_baselines3", reason="SAC models need the 'train' extra")
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip archive")
    with pytest.raises(ConfigError, match=r"UIConfig\.policy: .*model\.zip"):
        build(UIConfig(policy=str(bad)))


def test_warm_start_runs_one_step_before_serving() -> None:
    c = TestClient(build(UIConfig(), warm=True))
    r = c.post("/api/run", json={"scenario": "static/1", "clicks": GOAL, "speed": 0})
    assert r.status_code == 200 and r.json()["status"] == "started"
