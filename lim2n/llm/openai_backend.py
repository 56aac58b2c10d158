"""The ``openai`` backend: any OpenAI-compatible chat server, answering in the plan schema.

Works with OpenAI, vLLM, Ollama and llama.cpp's server through the official ``openai``
SDK. The prompt holds the text semantic map and the function library; the answer must
follow the per-map JSON schema (:mod:`lim2n.llm.schema`), sent in the dialect the server
understands (``schema_dialect``):

* ``openai`` — ``response_format: {type: json_schema, json_schema: {...}}`` (OpenAI, vLLM);
  a server that refuses that form and names ``json_object`` (llama-cpp-python: HTTP 500
  "Input should be 'text' or 'json_object'") is asked again, once, in the llama.cpp form,
  and that form is kept for the backend's later requests;
* ``llama.cpp`` — ``response_format: {type: json_object, schema: ...}`` (llama.cpp's server
  and llama-cpp-python, which turn the schema into a grammar; margins go as an enum of
  0.05 m steps, as the grammar ignores a number's bounds);
* ``ollama`` — the schema in ``format``;
* ``none`` — no server-side constraint: the schema and an example answer are in the prompt,
  and only our validation holds the answer to them.

An answer wrapped in prose or a Markdown code fence is read from its first JSON object.

Whatever comes back is parsed and validated here; an invalid answer gets one repair round
with the validation error, then a clear :class:`LLMError` (or a clarification when the
model insisted on an object that is not on the map). Never a wrong plan.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

from lim2n.config import ConfigError, brief, parse_json, read_text
from lim2n.llm import clarify
from lim2n.llm.interpreter import MAX_MARGIN, PlanSpec
from lim2n.llm.semantic_map import SemanticMap

Dialect = Literal["openai", "llama.cpp", "ollama", "none"]
DIALECTS: tuple[str, ...] = ("openai", "llama.cpp", "ollama", "none")


class LLMError(RuntimeError):
    """The LLM server could not be reached or gave no valid plan; the message says why."""


@dataclass
class OpenAIConfig:
    """Where the LLM is and how to talk to it; unset fields come from the environment.

    Environment: ``LIM2N_LLM_BASE_URL`` (or ``OPENAI_BASE_URL``), ``LIM2N_LLM_MODEL``,
    ``LIM2N_LLM_API_KEY`` (or ``OPENAI_API_KEY``), ``LIM2N_LLM_SCHEMA_DIALECT``,
    ``LIM2N_LLM_CACHE`` (a folder).
    """

    base_url: str | None = None
    """e.g. http://127.0.0.1:8080/v1; None: the SDK's default (api.openai.com)."""
    model: str = ""
    """Model name; default ``gpt-4o-mini``."""
    api_key: str | None = None
    """Local servers ignore it; a placeholder is sent when none is set."""
    schema_dialect: Dialect | None = None
    """How the server takes the JSON schema (see the module docstring); default openai."""
    timeout: float = 30.0
    """Seconds per request."""
    max_tokens: int = 600
    """Upper bound on the answer's length (a plan is ~200 tokens)."""
    cache_dir: str | None = None
    """Folder for replayable answers keyed by (prompt, schema and its version, model,
    dialect, base URL); only answers that passed validation are kept. None: no cache."""
    strict: bool = True
    """OpenAI dialect: ask for strict schema adherence."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Extra request fields for a particular server (``extra_body``)."""

    def __post_init__(self) -> None:
        env = os.environ.get
        self.base_url = self.base_url or env("LIM2N_LLM_BASE_URL") or env("OPENAI_BASE_URL")
        self.model = self.model or env("LIM2N_LLM_MODEL") or "gpt-4o-mini"
        self.api_key = (
            self.api_key or env("LIM2N_LLM_API_KEY") or env("OPENAI_API_KEY") or "not-needed"
        )
        dialect = self.schema_dialect or env("LIM2N_LLM_SCHEMA_DIALECT") or "openai"
        if dialect not in DIALECTS:
            raise ConfigError(
                f"schema_dialect must be one of {', '.join(DIALECTS)}, got {brief(dialect)}"
            )
        self.schema_dialect = dialect  # type: ignore[assignment]
        self.cache_dir = self.cache_dir or env("LIM2N_LLM_CACHE") or None
        self._check()

    def _check(self) -> None:
        """Each option of the right type and range; a ConfigError names the option (and the
        environment variable it may have come from)."""
        url = self.base_url
        if url is not None and not (
            isinstance(url, str) and url.startswith(("http://", "https://")) and len(url) < 2000
        ):
            raise ConfigError(
                f"base_url (or LIM2N_LLM_BASE_URL): expected an http:// or https:// URL such "
                f"as http://127.0.0.1:8080/v1, got {brief(url)}"
            )
        for name in ("model", "api_key"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip() or len(value) > 1000:
                raise ConfigError(f"{name}: expected a non-empty string, got {brief(value)}")
        timeout = self.timeout
        if (
            isinstance(timeout, bool)
            or not isinstance(timeout, int | float)
            or not (math.isfinite(timeout) and 0 < timeout <= MAX_TIMEOUT)
        ):
            raise ConfigError(
                f"timeout: expected seconds > 0 and <= {MAX_TIMEOUT:g}, got {brief(timeout)}"
            )
        tokens = self.max_tokens
        if isinstance(tokens, bool) or not isinstance(tokens, int) or not 1 <= tokens <= 100_000:
            raise ConfigError(f"max_tokens: expected an integer 1..100000, got {brief(tokens)}")
        if self.cache_dir is not None and not isinstance(self.cache_dir, str | os.PathLike):
            raise ConfigError(f"cache_dir: expected a folder path, got {brief(self.cache_dir)}")
        if not isinstance(self.strict, bool):
            raise ConfigError(f"strict: expected true or false, got {brief(self.strict)}")
        if not isinstance(self.extra, dict) or not all(isinstance(k, str) for k in self.extra):
            raise ConfigError(
                f"extra: expected a mapping of request field names, got {brief(self.extra)}"
            )


MAX_TIMEOUT = 600.0
"""Longest wait in s for one answer (a plan is a few hundred tokens)."""
MAX_ANSWER_BYTES = 1024 * 1024
"""Largest cached answer read back (an answer is capped by ``max_tokens`` anyway)."""


EXAMPLE = {
    "task": "goto",
    "vip": None,
    "goal": "NAME",
    "via": [],
    "constraints": [{"kind": "safety_zone", "object": "NAME", "margin": 0.3}],
    "clarify": None,
}
"""The shape of an answer, shown in the prompt when the server does not enforce the schema."""


FUNCTIONS = """\
You do not compute coordinates. You name map objects; these library functions, run for
you, turn the names into geometry:
- goal_point(object): a free spot in front of the object: the end goal.
- via_point(object): a free spot beside the object the robot must pass, in order.
- potential_obstacle(object, margin): the footprint of something the laser cannot see
  (a carpet): the robot must not touch it; margin is extra metres (usually 0).
- expand_location(object, r): the footprint grown by r metres: a safety zone to stay out of.
"""

RULES = f"""\
Answer with one JSON object that follows the given schema, nothing else.
- task: "goto" (go somewhere), "follow" (follow a person), "guide" (lead a person to a place).
- vip: the id of the person to follow or guide ("VIP 5", "person three" -> 5, 3; a name in
  the people list -> its id); null for goto.
- goal: the destination object (null for follow); via: objects to pass first, in order.
- constraints: objects to avoid. kind "potential_obstacle" for objects the laser cannot
  see, otherwise "safety_zone"; margin in metres as said (cm -> m; "half a metre" -> 0.5),
  or 0.3 if no distance is given (0 for a potential obstacle). Largest margin: {MAX_MARGIN:g}.
- Never guess. If the user names something not on the map, a reference fits several
  objects, guide has no destination or follow/guide has no person, set clarify to a short
  question naming the candidates (and leave the rest empty); otherwise clarify is null.
"""


REGION_RULES = """\
- Regions (rooms, areas) are places too: as goal or via, the robot goes to a free spot
  inside the region ("go to the kitchen", "wait in the hallway"); as a constraint ("keep out
  of the bedroom") use kind "potential_obstacle", margin 0 unless a distance is said.
"""
"""Added to :data:`RULES` for a map with regions (a map without keeps the prompt it had)."""


class OpenAIBackend:
    """Parse instructions with an OpenAI-compatible chat model for one semantic map."""

    def __init__(self, smap: SemanticMap, **options: Any) -> None:
        known = {f.name for f in fields(OpenAIConfig)}
        bad = sorted(str(k) for k in set(options) - known)
        if bad:
            raise ConfigError(
                f"unknown openai backend option(s) {', '.join(bad)}; expected any of "
                f"{', '.join(sorted(known))}"
            )
        self.config = OpenAIConfig(**options)
        self.smap = smap
        try:
            import openai
        except ImportError as exc:
            raise ImportError(
                "the openai backend needs the openai SDK: pip install 'lim2n[llm]'"
            ) from exc
        from lim2n.llm import schema

        self._openai = openai
        self._schema_mod = schema
        self.schema = schema.plan_json_schema(smap)
        self.dialect: Dialect = self.config.schema_dialect or "openai"
        """The dialect in use: the configured one, or llama.cpp after an ``openai``-dialect
        request was refused in favour of ``json_object``."""
        self.client = openai.OpenAI(
            base_url=self.config.base_url,
            api_key=self.config.api_key,
            timeout=self.config.timeout,
            max_retries=0,  # one repair round is ours to spend; no silent re-sends
        )

    def system_prompt(self) -> str:
        """The system message: role, the semantic map, the function library, the rules."""
        rules = RULES + (REGION_RULES if self.smap.region_names else "")
        prompt = (
            "You turn a user's instruction for a home robot into a navigation plan.\n\n"
            f"Semantic map (metres):\n{self.smap.to_text()}\n\n{FUNCTIONS}\n{rules}"
        )
        if self.config.schema_dialect == "none":
            # Nothing on the server holds the model to the schema: it has to see it.
            prompt += (
                "\nThe JSON schema of the answer:\n"
                f"{json.dumps(self.schema, separators=(',', ':'))}\n"
                "An answer has this shape (NAME: a name from the map; every key present):\n"
                f"{json.dumps(EXAMPLE)}\n"
            )
        return prompt

    def parse(self, text: str) -> PlanSpec:
        """The plan in names for ``text``; raises LLMError when no valid plan comes back."""
        messages: list[dict[str, str]] = [
            {"role": "system", "content": self.system_prompt()},
            {"role": "user", "content": text},
        ]
        cache = self._cache_path(messages)
        if cache is not None and cache.is_file():
            spec, _, _ = self._check(read_text(cache, "cached LLM answer", MAX_ANSWER_BYTES))
            if spec is not None:
                return spec
            # An answer that no longer validates (an older schema) is asked for afresh.
        answer, cut = self._ask(messages)
        spec, error, unknown = self._check(answer, cut)
        if spec is not None:
            self._store(cache, answer)
            return spec
        # One repair round: show the model its answer and what was wrong with it.
        messages += [
            {"role": "assistant", "content": answer},
            {
                "role": "user",
                "content": f"That answer is invalid: {error}. Reply with the corrected JSON "
                "object only, following the schema.",
            },
        ]
        answer, cut = self._ask(messages)
        spec, error2, unknown2 = self._check(answer, cut)
        if spec is not None:
            # Replayed for the instruction itself, so a replay needs no repair round.
            self._store(cache, answer)
            return spec
        if unknown2 or unknown:
            name = (unknown2 or unknown)[0]
            return PlanSpec(clarify=clarify.not_on_map(self.smap, name))
        raise LLMError(
            f"the model {self.config.model!r} gave no valid plan after one repair round: "
            f"{error2}. Try a larger model, a schema_dialect the server enforces (see "
            "lim2n.llm.openai_backend), or the offline rules backend"
        )

    # -- internals ---------------------------------------------------------------------
    def _check(self, answer: str, cut: bool = False) -> tuple[PlanSpec | None, str, list[str]]:
        """(spec, error, unknown object names) for one raw answer; ``cut``: the server
        stopped it at max_tokens."""
        try:
            data = _decode(answer)
        except ConfigError as exc:
            error = str(exc).removeprefix("answer: ")
            if cut:
                where = self.config.base_url or "api.openai.com"
                error += (
                    f" (the LLM server at {where} cut the answer off at max_tokens="
                    f"{self.config.max_tokens}, finish_reason 'length'; raise max_tokens or "
                    "use a schema_dialect the server enforces)"
                )
            return None, error, []
        if not isinstance(data, dict):
            return None, f"expected a JSON object, got {type(data).__name__}", []
        try:
            plan = self._schema_mod.validate_answer(self.smap, data)
        except self._schema_mod.ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"]) or "answer"
            return None, f"{where}: {first['msg']}", self._unknown_names(data)
        return self._schema_mod.to_spec(plan), "", []

    def _unknown_names(self, data: dict[str, Any]) -> list[str]:
        """Place names in an answer that are not on the map (a hallucination)."""
        names = set(self.smap.place_names)
        said: list[Any] = [data.get("goal")]
        via = data.get("via")
        if isinstance(via, list):
            said += via
        cons = data.get("constraints")
        if isinstance(cons, list):
            said += [c.get("object") for c in cons if isinstance(c, dict)]
        return [s for s in said if isinstance(s, str) and s and s not in names]

    def _request(self, messages: list[dict[str, str]]) -> dict[str, Any]:
        cfg = self.config
        req: dict[str, Any] = {
            "model": cfg.model,
            "messages": messages,
            "temperature": 0,
            "max_tokens": cfg.max_tokens,
        }
        extra: dict[str, Any] = dict(cfg.extra)
        if self.dialect == "openai":
            req["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": "lim2n_plan", "schema": self.schema, "strict": cfg.strict},
            }
        elif self.dialect == "llama.cpp":
            # Not the SDK's typed form, so it goes in the body as is.
            extra["response_format"] = {
                "type": "json_object",
                "schema": self._schema_mod.grammar_schema(self.schema),
            }
        elif self.dialect == "ollama":
            extra["format"] = self.schema
        if extra:
            req["extra_body"] = extra
        return req

    def _ask(self, messages: list[dict[str, str]]) -> tuple[str, bool]:
        """The server's answer text, and whether it was cut off at max_tokens."""
        openai = self._openai
        try:
            resp = self._create(messages)
        except openai.APIStatusError as exc:
            if not (self.dialect == "openai" and _wants_json_object(exc)):
                raise self._status_error(exc) from exc
            # llama-cpp-python: "Input should be 'text' or 'json_object'". The same schema,
            # in the form that server takes, once; later requests use it from the start.
            self.dialect = "llama.cpp"
            try:
                resp = self._create(messages)
            except openai.APIStatusError as exc2:
                raise self._status_error(exc2) from exc2
        return _content(resp, self._where())

    def _where(self) -> str:
        return self.config.base_url or "api.openai.com"

    def _create(self, messages: list[dict[str, str]]) -> Any:
        """One chat completion request; every failure but an HTTP status is an LLMError."""
        openai = self._openai
        where = self._where()
        try:
            return self.client.chat.completions.create(**self._request(messages))
        except openai.APIStatusError:
            raise
        except openai.APITimeoutError as exc:
            raise LLMError(
                f"the LLM server at {where} did not answer within {self.config.timeout:g} s; "
                "check that it is running and not overloaded, or raise timeout"
            ) from exc
        except openai.APIConnectionError as exc:
            if _cut_short(exc):
                raise LLMError(
                    f"the LLM server at {where} closed the connection without a complete "
                    f"answer ({_short(str(exc.__cause__), 120)}); it may have crashed or "
                    "cut its reply short: check the server's log"
                ) from exc
            raise LLMError(
                f"cannot reach the LLM server at {where}: {_short(str(exc))}; check base_url "
                "(LIM2N_LLM_BASE_URL) and that the server is running"
            ) from exc
        except (openai.APIError, ValueError, TypeError, AttributeError) as exc:
            # A body that is not JSON (the SDK's json.loads), one the SDK could not make a
            # completion of, or another API failure.
            raise LLMError(
                f"the LLM server at {where} gave an answer that is not an OpenAI chat "
                f"completion ({_short(str(exc))}); check that base_url points at an "
                "OpenAI-compatible /v1 API"
            ) from exc

    def _status_error(self, exc: Any) -> LLMError:
        hint = ""
        if exc.status_code == 500 and self.dialect == "openai":
            hint = " (llama.cpp servers want schema_dialect='llama.cpp')"
        elif exc.status_code in (401, 403):
            hint = " (check api_key, LIM2N_LLM_API_KEY)"
        elif exc.status_code == 404:
            hint = " (check the model name and that base_url ends in /v1)"
        return LLMError(
            f"the LLM server at {self._where()} answered HTTP {exc.status_code}{hint}: "
            f"{_short(str(exc))}"
        )

    def _cache_path(self, messages: list[dict[str, str]]) -> Path | None:
        """Where the answer to ``messages`` is kept: one file per everything that shapes
        it, so an answer never replays for another server, model, dialect or schema."""
        if not self.config.cache_dir:
            return None
        key = json.dumps(
            {
                "messages": messages,
                "schema": self.schema,
                "schema_version": self._schema_mod.SCHEMA_VERSION,
                "model": self.config.model,
                "dialect": self.config.schema_dialect,
                "base_url": self._where(),
                "max_tokens": self.config.max_tokens,
            },
            sort_keys=True,
        )
        digest = hashlib.sha256(key.encode("utf-8")).hexdigest()
        return Path(self.config.cache_dir) / f"{digest}.json"

    def _store(self, cache: Path | None, answer: str) -> None:
        """Keep a validated answer for replay (a failure to write loses only the replay)."""
        if cache is None:
            return
        try:
            cache.parent.mkdir(parents=True, exist_ok=True)
            cache.write_text(answer, encoding="utf-8")
        except OSError as exc:
            raise LLMError(
                f"cannot write the LLM answer cache {cache}: {exc.strerror or exc}; check "
                "cache_dir (LIM2N_LLM_CACHE)"
            ) from exc


def _wants_json_object(exc: Any) -> bool:
    """Whether an HTTP error refuses the ``json_schema`` response format for ``json_object``
    (llama-cpp-python's pydantic check of ``response_format.type``)."""
    text = str(exc)
    return exc.status_code in (400, 422, 500) and "json_object" in text


def _cut_short(exc: Exception) -> bool:
    """Whether a connection error is a reply that stopped part way (the server died, or
    sent less than its Content-Length), not a server that was never reached."""
    # By class name: SDK versions differ in the HTTP library (httpx, or a vendored copy).
    seen: BaseException | None = exc
    for _ in range(8):
        seen = seen.__cause__ or seen.__context__ if seen is not None else None
        if seen is None:
            return False
        if type(seen).__name__ in ("RemoteProtocolError", "ReadError"):
            return True
    return False


def _decode(answer: str) -> Any:
    """The JSON in an answer: the whole text, else the first ``{...}`` in it (models wrap
    JSON in prose or a Markdown fence when nothing enforces the format).

    The guarded parser throughout: a deeply nested answer is refused, not a RecursionError.
    """
    try:
        return parse_json(answer, "answer")
    except ConfigError as exc:
        error = exc
    first = answer.find("{")
    if first < 0:
        raise error
    try:
        _, end = json.JSONDecoder().raw_decode(answer, first)
    except (ValueError, RecursionError):
        raise error from None
    return parse_json(answer[first:end], "answer")


def _content(resp: Any, where: str) -> tuple[str, bool]:
    """The text of the first choice of a chat completion and whether the server cut it off
    at max_tokens, or an LLMError saying what the server sent instead (the SDK hands on
    whatever JSON, or text, it got)."""
    choices = getattr(resp, "choices", None)
    if not isinstance(choices, list):
        raise LLMError(
            f"the LLM server at {where} gave an answer that is not an OpenAI chat completion "
            f"(no 'choices' list: {_short(repr(resp), 120)}); check that base_url points at "
            "an OpenAI-compatible /v1 API"
        )
    if not choices:
        raise LLMError(
            f"the LLM server at {where} returned no choices; check the model name and the "
            "server's log"
        )
    message = getattr(choices[0], "message", None)
    content = getattr(message, "content", None)
    if content is None:
        content = ""
    if not isinstance(content, str):
        raise LLMError(
            f"the LLM server at {where} sent a message whose content is "
            f"{type(content).__name__}, not text; check the server's chat template"
        )
    return content, getattr(choices[0], "finish_reason", None) == "length"


def _short(text: str, limit: int = 200) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
