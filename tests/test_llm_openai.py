"""The openai backend against a local OpenAI-compatible HTTP server (real HTTP, real SDK)."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("openai", reason="the openai backend needs the llm extra")
pytest.importorskip("pydantic", reason="the plan schema needs the llm extra")

from lim2n.llm import parse_instruction
from lim2n.llm.openai_backend import LLMError, OpenAIBackend
from lim2n.llm.schema import grammar_schema, plan_json_schema
from lim2n.llm.semantic_map import SemanticMap

GOOD = {
    "task": "guide",
    "vip": 5,
    "goal": "fridge",
    "via": ["bookshelf"],
    "constraints": [
        {"kind": "potential_obstacle", "object": "carpet", "margin": 0.0},
        {"kind": "safety_zone", "object": "glass_cabinet", "margin": 0.5},
    ],
    "clarify": None,
}


class FakeLLM:
    """Answers each chat request with the next scripted reply; records the requests."""

    def __init__(self) -> None:
        self.replies: list[Any] = []
        self.requests: list[dict[str, Any]] = []
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:  # keep pytest output clean
                pass

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                fake.requests.append(body)
                reply = fake.replies.pop(0) if fake.replies else "{}"
                if isinstance(reply, tuple) and reply[0] == "sleep":
                    time.sleep(reply[1])
                    reply = json.dumps(GOOD)
                if isinstance(reply, tuple) and reply[0] == "status":
                    message = reply[2] if len(reply) > 2 else "schema form not supported"
                    self._send(reply[1], {"error": {"message": message}})
                    return
                finish = "stop"
                if isinstance(reply, tuple) and reply[0] == "length":
                    finish, reply = "length", reply[1]  # cut off at max_tokens
                content = reply if isinstance(reply, str) else json.dumps(reply)
                self._send(
                    200,
                    {
                        "id": "chatcmpl-test",
                        "object": "chat.completion",
                        "created": 0,
                        "model": body.get("model", "test"),
                        "choices": [
                            {
                                "index": 0,
                                "message": {"role": "assistant", "content": content},
                                "finish_reason": finish,
                            }
                        ],
                        "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2},
                    },
                )

            def _send(self, code: int, payload: dict[str, Any]) -> None:
                data = json.dumps(payload).encode()
                try:
                    self.send_response(code)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (the timeout test)

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture()
def llm() -> Iterator[FakeLLM]:
    fake = FakeLLM()
    yield fake
    fake.close()


def parse(llm: FakeLLM, text: str = "guide vip 5 to the fridge", **opts: Any) -> dict[str, Any]:
    return parse_instruction(
        text, "apartment", backend="openai", base_url=llm.url, model="test-model", **opts
    )


def test_valid_plan(llm: FakeLLM) -> None:
    llm.replies = [GOOD]
    plan = parse(llm)
    assert plan["clarify"] is None
    assert (plan["task"], plan["vip"], plan["goal"]["name"]) == ("guide", 5, "fridge")
    assert [v["name"] for v in plan["via"]] == ["bookshelf"]
    assert [(c["kind"], c["name"], c["margin"]) for c in plan["constraints"]] == [
        ("potential_obstacle", "carpet", 0.0),
        ("safety_zone", "glass_cabinet", 0.5),
    ]
    # Coordinates come from the function library, the same as the rules backend's.
    rules = parse_instruction("guide vip 5 to the fridge")
    assert plan["goal"] == rules["goal"]
    (req,) = llm.requests
    assert req["model"] == "test-model" and req["temperature"] == 0
    assert req["response_format"]["type"] == "json_schema"
    assert req["response_format"]["json_schema"]["schema"] == plan_json_schema(
        SemanticMap.load("apartment")
    )
    system = req["messages"][0]["content"]
    assert "expand_location" in system and "glass_cabinet" in system and "Robin" in system


def test_invalid_json_is_repaired_once(llm: FakeLLM) -> None:
    llm.replies = ["{'task': goto", GOOD]
    plan = parse(llm)
    assert plan["goal"]["name"] == "fridge"
    repair = llm.requests[1]["messages"]
    assert repair[-2] == {"role": "assistant", "content": "{'task': goto"}
    assert "not valid JSON" in repair[-1]["content"]


def test_invalid_json_twice_is_a_clear_error(llm: FakeLLM) -> None:
    llm.replies = ["not json", "still not json"]
    with pytest.raises(LLMError, match="no valid plan after one repair round: not valid JSON"):
        parse(llm)
    assert len(llm.requests) == 2


def test_schema_violation_is_an_error_not_a_plan(llm: FakeLLM) -> None:
    too_far = {**GOOD, "constraints": [{"kind": "safety_zone", "object": "box", "margin": 9}]}
    llm.replies = [too_far, {**GOOD, "task": "dance"}]
    with pytest.raises(LLMError, match="task"):
        parse(llm)
    assert "margin" in llm.requests[1]["messages"][-1]["content"]


def test_hallucinated_object_becomes_a_clarification(llm: FakeLLM) -> None:
    llm.replies = [{**GOOD, "goal": "piano"}, {**GOOD, "goal": "piano"}]
    plan = parse(llm, "guide vip 5 to the piano")
    assert plan["clarify"] and "'piano'" in plan["clarify"] and "fridge" in plan["clarify"]
    assert plan["goal"] == {"name": None, "xy": None} and plan["constraints"] == []


def test_model_clarification_is_passed_on(llm: FakeLLM) -> None:
    ask = {**GOAL_NONE, "clarify": "Which table do you mean?"}
    llm.replies = [ask]
    plan = parse(llm, "go to the table")
    assert plan["clarify"] == "Which table do you mean?"


GOAL_NONE = {"task": "goto", "vip": None, "goal": None, "via": [], "constraints": []}


def test_incomplete_plan_asks_instead_of_running(llm: FakeLLM) -> None:
    llm.replies = [{**GOAL_NONE, "task": "follow", "clarify": None}]
    plan = parse(llm, "follow")
    assert plan["clarify"] and "Robin" in plan["clarify"]


def test_timeout_is_a_clear_error(llm: FakeLLM) -> None:
    llm.replies = [("sleep", 3.0)]
    with pytest.raises(LLMError, match=r"did not answer within 0\.5 s"):
        parse(llm, timeout=0.5)


def test_unreachable_server_is_a_clear_error() -> None:
    with pytest.raises(LLMError, match="cannot reach the LLM server"):
        parse_instruction(
            "go to the fridge", backend="openai", base_url="http://127.0.0.1:9/v1", timeout=2
        )


@pytest.mark.parametrize("dialect", ["llama.cpp", "ollama", "none"])
def test_schema_dialects(llm: FakeLLM, dialect: str) -> None:
    llm.replies = [GOOD]
    parse(llm, schema_dialect=dialect)
    (req,) = llm.requests
    schema = plan_json_schema(SemanticMap.load("apartment"))
    if dialect == "llama.cpp":
        assert req["response_format"] == {"type": "json_object", "schema": grammar_schema(schema)}
    elif dialect == "ollama":
        assert req["format"] == schema and "response_format" not in req
    else:
        assert "response_format" not in req and "format" not in req


def test_http_500_names_the_llama_cpp_dialect(llm: FakeLLM) -> None:
    llm.replies = [("status", 500)]
    with pytest.raises(LLMError, match=r"HTTP 500 \(llama.cpp servers want"):
        parse(llm)


def test_cache_replays_without_the_server(llm: FakeLLM, tmp_path: Path) -> None:
    llm.replies = [GOOD]
    first = parse(llm, cache_dir=str(tmp_path))
    assert len(list(tmp_path.glob("*.json"))) == 1
    llm.close()
    again = parse_instruction(
        "guide vip 5 to the fridge",
        backend="openai",
        base_url=llm.url,
        model="test-model",
        cache_dir=str(tmp_path),
    )
    assert again == first


def test_schema_enums_and_caps() -> None:
    schema = plan_json_schema(SemanticMap.load("apartment"))
    props = schema["properties"]
    names = props["goal"]["anyOf"][0]["enum"]
    assert "fridge" in names and "carpet" in names and len(names) == 10
    assert props["via"]["maxItems"] == 8 and props["constraints"]["maxItems"] == 8
    margin = props["constraints"]["items"]["properties"]["margin"]
    assert margin["minimum"] == 0 and margin["maximum"] == 2.0
    assert schema["additionalProperties"] is False
    assert set(schema["required"]) == set(props)
    assert "$ref" not in json.dumps(schema)


def test_config_errors() -> None:
    smap = SemanticMap.load("apartment")
    with pytest.raises(ValueError, match="unknown openai backend option"):
        OpenAIBackend(smap, temperature=1)
    with pytest.raises(ValueError, match="schema_dialect"):
        OpenAIBackend(smap, schema_dialect="xml")


def test_config_from_environment(monkeypatch: pytest.MonkeyPatch, llm: FakeLLM) -> None:
    monkeypatch.setenv("LIM2N_LLM_BASE_URL", llm.url)
    monkeypatch.setenv("LIM2N_LLM_MODEL", "env-model")
    monkeypatch.setenv("LIM2N_LLM_SCHEMA_DIALECT", "ollama")
    llm.replies = [GOOD]
    parse_instruction("guide vip 5 to the fridge", backend="openai")
    assert llm.requests[0]["model"] == "env-model" and "format" in llm.requests[0]


# -- garbage from the server (issue 17) ------------------------------------------------------
class RawServer:
    """Answers every request with one fixed HTTP 200 body, whatever it is."""

    def __init__(self, body: bytes, ctype: str = "application/json", length: int = 0) -> None:
        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                pass

            def do_POST(self) -> None:
                self.rfile.read(int(self.headers["Content-Length"]))
                self.send_response(200)
                self.send_header("Content-Type", ctype)
                # A declared length past the body: a reply that stops part way.
                self.send_header("Content-Length", str(length or len(body)))
                self.end_headers()
                self.wfile.write(body)
                self.close_connection = True

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/v1"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.mark.parametrize(
    ("body", "ctype", "needle"),
    [
        (b"<html>hello</html>", "text/html", "not an OpenAI chat completion"),
        (b"<html><body>It works</body></html>", "text/html; charset=utf-8", "no 'choices'"),
        (b"<html>hello</html>", "application/json", "not an OpenAI chat completion"),
        (b'{"choices": [{"message": {"con', "application/json", "not an OpenAI chat"),
        (b"{not json", "application/json", "not an OpenAI chat completion"),
        (b'{"foo": 1}', "application/json", "no 'choices' list"),
        (b'{"choices": "abc"}', "application/json", "no 'choices' list"),
        (b"[1, 2]", "application/json", "no 'choices' list"),
        (b'{"choices": []}', "application/json", "returned no choices"),
        (b'{"choices": [{"message": {"content": 5}}]}', "application/json", "is int, not text"),
    ],
)
def test_a_server_that_answers_garbage_gets_a_message_saying_what_was_wrong(
    body: bytes, ctype: str, needle: str
) -> None:
    server = RawServer(body, ctype)
    try:
        with pytest.raises(LLMError, match=r"the LLM server at http://127\.0\.0\.1") as err:
            parse_instruction("go to the fridge", backend="openai", base_url=server.url)
    finally:
        server.close()
    assert needle in str(err.value)
    assert "check" in str(err.value)  # and what to do


@pytest.mark.parametrize(
    ("margin", "needle"),
    [
        ("NaN", "Input should be a finite number"),
        ("Infinity", "Input should be a finite number"),
        ("-0.5", "greater than or equal to 0"),
        ("1e400", "finite number"),
        ("true", "expected a number of metres"),
        ('"0.5"', "expected a number of metres"),
    ],
)
def test_a_bad_margin_from_the_model_is_an_error_not_a_plan(
    llm: FakeLLM, margin: str, needle: str
) -> None:
    answer = json.dumps({**GOAL_NONE, "goal": "fridge", "clarify": None})
    answer = answer.replace(
        '"constraints": []',
        f'"constraints": [{{"kind": "safety_zone", "object": "box", "margin": {margin}}}]',
    )
    llm.replies = [answer, answer]
    with pytest.raises(LLMError, match="no valid plan after one repair round") as err:
        parse(llm, "go to the fridge and keep away from the box")
    assert needle in str(err.value) and "constraints.0.margin" in str(err.value)
    assert "rules backend" in str(err.value)  # what to do


@pytest.mark.parametrize("vip", ["true", '"5"', "1e30"])
def test_a_bad_vip_from_the_model_is_an_error_not_a_plan(llm: FakeLLM, vip: str) -> None:
    answer = json.dumps({**GOOD, "vip": 5}).replace('"vip": 5', f'"vip": {vip}')
    llm.replies = [answer, answer]
    with pytest.raises(LLMError, match="vip"):
        parse(llm)


def test_a_deeply_nested_answer_is_repaired_not_a_crash(llm: FakeLLM) -> None:
    llm.replies = ["[" * 100_000 + "]" * 100_000, GOOD]
    plan = parse(llm)
    assert plan["goal"]["name"] == "fridge"
    assert "nested" in llm.requests[1]["messages"][-1]["content"]


@pytest.mark.parametrize(
    ("option", "needle"),
    [
        ({"timeout": float("nan")}, "timeout: expected seconds"),
        ({"timeout": "5"}, "timeout: expected seconds"),
        ({"timeout": True}, "timeout: expected seconds"),
        ({"max_tokens": -1}, "max_tokens"),
        ({"base_url": "ftp://x"}, "base_url"),
        ({"extra": [1]}, "extra"),
        ({"strict": "yes"}, "strict"),
    ],
)
def test_bad_backend_options_are_input_errors_naming_the_option(
    option: dict[str, Any], needle: str
) -> None:
    from lim2n.errors import InputError

    with pytest.raises(InputError, match=needle):
        OpenAIBackend(SemanticMap.load("apartment"), **option)


# -- a real llama.cpp server's ways (issue 18), each reproduced by the fake server ------------
LLAMA_CPP_PYTHON_500 = (
    "1 validation error: {'type': 'literal_error', 'loc': ('body', 'response_format', "
    "'type'), 'msg': \"Input should be 'text' or 'json_object'\", 'input': 'json_schema'}"
)


def test_openai_dialect_turns_to_json_object_when_the_server_asks_for_it(llm: FakeLLM) -> None:
    smap = SemanticMap.load("apartment")
    backend = OpenAIBackend(smap, base_url=llm.url, model="m", schema_dialect="openai")
    llm.replies = [("status", 500, LLAMA_CPP_PYTHON_500), GOOD, GOOD]
    assert backend.parse("guide vip 5 to the fridge").goal == "fridge"
    schema = plan_json_schema(smap)
    first, second = llm.requests
    assert first["response_format"]["type"] == "json_schema"
    assert second["response_format"] == {"type": "json_object", "schema": grammar_schema(schema)}
    assert backend.dialect == "llama.cpp"
    backend.parse("guide vip 5 to the fridge")  # later requests use that form at once
    assert len(llm.requests) == 3
    assert llm.requests[2]["response_format"]["type"] == "json_object"


def test_a_server_that_refuses_both_forms_is_a_clear_error(llm: FakeLLM) -> None:
    llm.replies = [("status", 500, LLAMA_CPP_PYTHON_500), ("status", 500, "boom")]
    with pytest.raises(LLMError, match=r"answered HTTP 500: .*boom"):
        parse(llm)
    assert len(llm.requests) == 2


def test_schema_lengths_stay_within_llama_cpp_grammar_depth() -> None:
    # llama.cpp nests one grammar group per character of maxLength; its server crashed on
    # every request at 300 (depth limit 256); 100 and 200 were measured to work.
    def lengths(node: Any) -> Iterator[int]:
        if isinstance(node, dict):
            for key, value in node.items():
                if key in ("maxLength", "maxItems") and isinstance(value, int):
                    yield value
                yield from lengths(value)
        elif isinstance(node, list):
            for value in node:
                yield from lengths(value)

    for name in ("apartment", "tests/data/language/maps/home.yaml"):
        schema = plan_json_schema(SemanticMap.load(name))
        found = list(lengths(schema))
        assert found and max(found) <= 200
        assert schema["properties"]["clarify"]["anyOf"][0]["maxLength"] == 200


def test_none_dialect_shows_the_schema_and_an_example_in_the_prompt(llm: FakeLLM) -> None:
    llm.replies = [GOOD, GOOD]
    parse(llm, schema_dialect="none")
    parse(llm, schema_dialect="llama.cpp")
    none_prompt = llm.requests[0]["messages"][0]["content"]
    enforced_prompt = llm.requests[1]["messages"][0]["content"]
    schema = json.dumps(plan_json_schema(SemanticMap.load("apartment")), separators=(",", ":"))
    assert schema in none_prompt and '"constraints": [{"kind": "safety_zone"' in none_prompt
    assert schema not in enforced_prompt and "JSON schema of the answer" not in enforced_prompt


@pytest.mark.parametrize(
    "wrap",
    [
        "```json\n{}\n```",
        "Here is the plan:\n{}\nI hope this helps!",
        "{} ",
    ],
)
def test_an_answer_wrapped_in_prose_or_a_fence_is_read(llm: FakeLLM, wrap: str) -> None:
    llm.replies = [wrap.format(json.dumps(GOOD))]
    plan = parse(llm, schema_dialect="none")
    assert plan["goal"]["name"] == "fridge" and len(llm.requests) == 1


def test_prose_without_an_object_gets_the_repair_round(llm: FakeLLM) -> None:
    llm.replies = ["Sure, I will go to the fridge {oops", GOOD]
    assert parse(llm, schema_dialect="none")["goal"]["name"] == "fridge"
    assert "not valid JSON" in llm.requests[1]["messages"][-1]["content"]


def test_an_answer_cut_off_at_max_tokens_names_the_server(llm: FakeLLM) -> None:
    cut = json.dumps(GOOD)[:40]
    llm.replies = [("length", cut), ("length", cut)]
    with pytest.raises(LLMError, match=r"the LLM server at http://127\.0\.0\.1:\d+/v1 cut") as e:
        parse(llm, max_tokens=20)
    assert "max_tokens=20" in str(e.value) and "finish_reason 'length'" in str(e.value)


def test_a_reply_that_stops_part_way_names_the_server() -> None:
    server = RawServer(b'{"choices": [{"message": {"con', length=4000)
    try:
        with pytest.raises(LLMError, match="closed the connection without a complete answer"):
            parse_instruction("go to the fridge", backend="openai", base_url=server.url)
    finally:
        server.close()


@pytest.mark.parametrize("no", ["false", "False", "null", "None", "none", "", "  ", "n/a", False])
def test_a_clarify_that_says_no_question_is_no_question(llm: FakeLLM, no: Any) -> None:
    llm.replies = [{**GOOD, "clarify": no}]
    plan = parse(llm)
    assert plan["clarify"] is None and plan["goal"]["name"] == "fridge"
    assert len(llm.requests) == 1


def test_a_real_question_is_still_one(llm: FakeLLM) -> None:
    llm.replies = [{**GOAL_NONE, "clarify": "  Nothing to note? Which table?  "}]
    assert parse(llm, "go to the table")["clarify"] == "Nothing to note? Which table?"


def test_the_cache_key_holds_dialect_server_and_model(llm: FakeLLM, tmp_path: Path) -> None:
    llm.replies = [GOOD] * 4
    parse(llm, cache_dir=str(tmp_path))
    parse(llm, cache_dir=str(tmp_path))  # replayed
    assert len(llm.requests) == 1
    parse(llm, cache_dir=str(tmp_path), schema_dialect="none")  # another dialect: asked
    assert len(llm.requests) == 2
    parse_instruction(  # another model: asked
        "guide vip 5 to the fridge",
        backend="openai",
        base_url=llm.url,
        model="other",
        cache_dir=str(tmp_path),
    )
    assert len(llm.requests) == 3
    other = FakeLLM()  # another server, same everything else: asked
    try:
        other.replies = [GOOD]
        parse(other, cache_dir=str(tmp_path))
        assert len(other.requests) == 1
    finally:
        other.close()
    assert len(list(tmp_path.glob("*.json"))) == 4


def test_an_invalid_answer_is_never_cached(llm: FakeLLM, tmp_path: Path) -> None:
    llm.replies = ["not json", {**GOOD, "task": "dance"}]
    with pytest.raises(LLMError):
        parse(llm, cache_dir=str(tmp_path))
    assert list(tmp_path.iterdir()) == []
    llm.replies = [GOOD]
    assert parse(llm, cache_dir=str(tmp_path))["goal"]["name"] == "fridge"  # asked again
    assert len(llm.requests) == 3


def test_a_repaired_answer_replays_without_a_repair_round(llm: FakeLLM, tmp_path: Path) -> None:
    llm.replies = ["not json", GOOD]
    first = parse(llm, cache_dir=str(tmp_path))
    assert len(list(tmp_path.glob("*.json"))) == 1
    llm.close()  # the replay needs no server
    assert parse(llm, cache_dir=str(tmp_path)) == first


def test_a_stale_cached_answer_is_asked_for_again(llm: FakeLLM, tmp_path: Path) -> None:
    llm.replies = [GOOD, GOOD]
    parse(llm, cache_dir=str(tmp_path))
    (cached,) = tmp_path.glob("*.json")
    cached.write_text('{"task": "dance"}')  # e.g. written for an older schema
    assert parse(llm, cache_dir=str(tmp_path))["goal"]["name"] == "fridge"
    assert len(llm.requests) == 2 and json.loads(cached.read_text()) == GOOD


def test_the_prompt_map_has_regions_and_people(llm: FakeLLM) -> None:
    home = SemanticMap.load("tests/data/language/maps/home.yaml")
    text = home.to_text()
    for region in home.region_names:
        assert f"- {region}: region spanning" in text
    for person in home.static_map.people:
        assert f"{person.name} (VIP id {person.id})" in text
    llm.replies = [{**GOAL_NONE, "goal": "kitchen", "clarify": None}]
    plan = parse_instruction("go to the kitchen", home, backend="openai", base_url=llm.url)
    assert plan["goal"]["name"] == "kitchen"
    system = llm.requests[0]["messages"][0]["content"]
    assert text in system and "Regions (rooms, areas) are places too" in system


def test_the_grammar_schema_bounds_margins_with_an_enum() -> None:
    schema = plan_json_schema(SemanticMap.load("apartment"))
    grammar = grammar_schema(schema)
    margin = grammar["properties"]["constraints"]["items"]["properties"]["margin"]
    assert "type" not in margin and "maximum" not in margin
    assert margin["enum"][:3] == [0, 0.05, 0.1] and margin["enum"][-1] == 2
    assert 0.3 in margin["enum"] and 1.5 in margin["enum"] and len(margin["enum"]) == 41
    # Everything else is the plan schema as it is.
    del grammar["properties"]["constraints"]["items"]["properties"]["margin"]
    del schema["properties"]["constraints"]["items"]["properties"]["margin"]
    assert grammar == schema
