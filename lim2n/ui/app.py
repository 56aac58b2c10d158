"""The browser UI server (FastAPI): the page, the map, sketch/plan/run endpoints, live runs.

``POST /api/plan`` answers the fused plan (:func:`lim2n.plan.fuse`) in the ``lim2n parse``
shape under ``"plan"``: the same plan ``lim2n plan`` prints for the same text and sketch.

Every body is validated by a pydantic schema with size limits; bodies over the cap get 413
before they are read; no endpoint takes a file path; a request whose Host or Origin names
another site gets 403 (:mod:`lim2n.ui.guard`). Every error, whatever raised it, is JSON
``{"error": message}`` with a 4xx or 5xx status, and the server keeps serving. Slow work
(speech, parsing, sketch geometry, starting an env) runs off the event loop, a few at a
time and under a time cap, so one request never stalls the others. The map, the policy
(a SAC model is loaded here) and the other settings are checked before serving. Runs
stream as server-sent events; a new run never stops one still going (429 when all places
are taken).
"""

from __future__ import annotations

import importlib
import io
import logging
import socket
import tempfile
import wave
from collections.abc import AsyncGenerator, Callable
from functools import partial
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

try:
    import anyio
    import anyio.to_thread
    import uvicorn
    from fastapi import FastAPI, HTTPException, Query, Request
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
    from pydantic import BaseModel, ConfigDict, Field
    from starlette.exceptions import HTTPException as StarletteHTTPException
    from starlette.requests import ClientDisconnect
except ImportError as exc:  # pragma: no cover - depends on the install
    raise ImportError("the browser UI needs FastAPI and uvicorn: pip install 'lim2n[ui]'") from exc

from lim2n.config import ConfigError
from lim2n.envs.static_map import StaticMap
from lim2n.errors import InputError
from lim2n.plan import ParseFn, PlanError
from lim2n.policies.registry import PolicyRef, sb3_policy
from lim2n.sketch.strokes import SketchError, interpret_strokes
from lim2n.ui.config import UIConfig, Unavailable
from lim2n.ui.episode import Episode, sse
from lim2n.ui.guard import WILDCARD, BodyLimit, HostGuard, Overloaded, Work, host_name
from lim2n.ui.picker import FREE, Choice, choice, choices, make_env
from lim2n.ui.picture import load_map, map_info, map_picture
from lim2n.ui.runs import Runs
from lim2n.ui.told import Told, tell

log = logging.getLogger(__name__)

TranscribeFn = Callable[[Path, str], str]
"""``(wav_path, map_name) -> text``."""

MAX_STROKES = 64
MAX_POINTS = 4000
MAX_CLICKS = 16
ScenarioId = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_./-]+$")]
Coordinate = Annotated[float, Field(allow_inf_nan=False, strict=True)]
"""A finite number of metres (no true/false, no "NaN" or "1.5" strings)."""
Point = tuple[Coordinate, Coordinate]
Stroke = Annotated[list[Point], Field(max_length=MAX_POINTS)]
RunId = Annotated[str, Field(pattern=r"^[0-9a-f]{32}$")]
MAP_KINDS = (
    "a map is a built-in name (apartment), a lim2n map YAML (size, objects) or a Nav2 "
    "map_server YAML (image, resolution, origin)"
)
"""What ``--map`` and ``UIConfig.map`` take, for messages."""


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SketchBody(_Body):
    """Strokes and clicks in map metres (the DESIGN.md sketch JSON)."""

    strokes: Annotated[list[Stroke], Field(max_length=MAX_STROKES)] = []
    clicks: Annotated[list[Point], Field(max_length=MAX_CLICKS)] = []
    scenario: ScenarioId = "free"


class PlanBody(SketchBody):
    """A sketch plus the typed (or transcribed) instruction."""

    instruction: Annotated[str, Field(max_length=1000)] = ""


class RunBody(PlanBody):
    """What to run: the plan, the episode seed, the replay speed and who drives."""

    seed: Annotated[int, Field(ge=0, le=2**31 - 1, strict=True)] = 0
    speed: Annotated[float, Field(ge=0.0, le=50.0, allow_inf_nan=False, strict=True)] = 4.0
    """Times real time; 0 runs as fast as the server computes."""
    driver: Literal["policy", "manual"] = "policy"


class ControlBody(_Body):
    """Manual driving: forward speed share of v_max and turn rate share of w_max."""

    linear: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False, strict=True)]
    angular: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False, strict=True)]


def _llm(name: str, missing: str) -> Any:
    """``lim2n.llm.<name>``, imported on first use (the language layer is optional)."""
    try:
        return getattr(importlib.import_module("lim2n.llm"), name)
    except (ImportError, AttributeError) as exc:
        raise Unavailable(missing) from exc


def _default_parse(text: str, map_name: str, backend: str) -> dict[str, Any]:
    parse_instruction = _llm(
        "parse_instruction",
        "the language layer (lim2n.llm parse_instruction) is not available in this install: "
        "pip install 'lim2n[llm]'",
    )
    plan: dict[str, Any] = parse_instruction(text, map=map_name, backend=backend)
    return plan


def _default_transcribe(path: Path, map_name: str) -> str:
    transcribe = _llm(
        "transcribe",
        "speech-to-text (lim2n.llm transcribe) is not available: pip install 'lim2n[asr]'",
    )
    return str(transcribe(str(path), map=map_name))


def _static(name: str) -> str:
    return resources.files("lim2n.ui").joinpath("static", name).read_text(encoding="utf-8")


# -- checked before serving -----------------------------------------------------------------
def check_map(name: str, config: UIConfig | None = None) -> StaticMap:
    """The free-run map, with everything the page will ask of it made once: the picker, the
    picture and the semantic map. Raises the map's own error (a MapError naming the file)."""
    cfg = config or UIConfig()
    smap = load_map(name)
    free = choice(FREE, name)
    map_picture(free, cfg.pixels_per_metre, cfg.max_picture_side)
    map_info(free, cfg.pixels_per_metre, cfg.max_picture_side)
    return smap


def check_policy(name: str) -> PolicyRef:
    """The policy that drives, a SAC model loaded now (not on the first run's click)."""
    try:
        policy = PolicyRef(name)
    except ValueError as exc:
        raise ConfigError(f"UIConfig.policy: {exc}") from None
    if policy.is_model:
        try:
            policy.env_config()
            sb3_policy(policy.name)
        except Exception as exc:  # any failure to load means: do not serve
            raise ConfigError(
                f"UIConfig.policy: cannot load the SAC model {name!r}: {exc}"
            ) from exc
    return policy


def check_backend(name: str) -> None:
    """The parser backend, when the language layer is installed to say which it has."""
    try:
        known = tuple(importlib.import_module("lim2n.llm").BACKENDS)
    except (ImportError, AttributeError):
        return
    if name not in known:
        raise ConfigError(f"UIConfig.backend: {name!r} is not one of {', '.join(known)}")


def _warm(free: Choice, policy: PolicyRef, people_monitor: bool) -> None:
    """One reset and one step of a free run, so the first run's click does not wait for the
    compiled parts (lidar, crowd) to be compiled."""
    try:
        env = make_env(free, policy, people_monitor)
        obs, _ = env.reset(seed=0)
        env.step(policy.make(env)(obs))
        env.close()
    except Exception as exc:  # the scenarios may still run: say so and serve
        print(f"lim2n ui: warning: a free run on {free.map} does not start: {exc}")


# -- the app ----------------------------------------------------------------------------------
def _error(status: int, message: str, headers: Any = None, **extra: Any) -> JSONResponse:
    return JSONResponse({"error": message, **extra}, status_code=status, headers=headers)


def create_app(
    config: UIConfig | None = None,
    parse: ParseFn | None = None,
    transcribe: TranscribeFn | None = None,
    *,
    warm: bool = False,
) -> FastAPI:
    """The UI app. ``parse`` and ``transcribe`` default to ``lim2n.llm`` (imported when first
    used); tests pass their own. The map, the policy and the backend are checked (and a SAC
    model loaded) here, before anything is served; ``warm`` also runs one step of a free
    run so the first click does not wait for compilation."""
    cfg = config or UIConfig()
    if not isinstance(cfg, UIConfig):
        raise ConfigError(f"config: expected a UIConfig, got {cfg!r}")
    free_map = check_map(cfg.map, cfg)
    policy = check_policy(cfg.policy)
    check_backend(cfg.backend)
    free = choice(FREE, cfg.map)
    try:
        make_env(free, policy, cfg.people_monitor).close()
    except (InputError, ValueError) as exc:
        raise ConfigError(f"UIConfig.map: no free run can be made on {cfg.map}: {exc}") from exc
    if warm:
        _warm(free, policy, cfg.people_monitor)
    parse_fn: ParseFn = parse or _default_parse
    transcribe_fn: TranscribeFn = transcribe or _default_transcribe
    runs = Runs(cfg.max_runs, cfg.claim_seconds)
    work = Work(cfg.max_workers)
    page = _static("index.html")
    scenario_list = [{"id": c.id, "label": c.label} for c in choices(cfg.map)]
    app = FastAPI(title="lim2n UI", docs_url=None, redoc_url=None, openapi_url=None)

    def _pick(scenario: str) -> Choice:
        try:
            return choice(scenario, cfg.map)
        except PlanError as exc:
            raise HTTPException(404, str(exc)) from exc

    # -- one error shape: {"error": message} ---------------------------------------------
    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        first = errors[0] if errors else {"loc": (), "msg": "invalid request"}
        if first.get("type") == "json_invalid":
            at = first.get("loc", ("body", "?"))[-1]
            ctx: Any = first.get("ctx") or {}
            why = ctx.get("error", "") if isinstance(ctx, dict) else ""
            return _error(422, f"the request body is not valid JSON ({why} at character {at})")
        loc = ".".join(str(p) for p in first.get("loc", ()) if p != "body")
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        return _error(422, f"{loc or 'request'}: {first.get('msg')}{more}")

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        message = str(exc.detail)
        if exc.status_code == 400 and message == "There was an error parsing the body":
            message = "the request body could not be read (JSON nested too deep?)"
        elif exc.status_code == 404 and message == "Not Found":
            message = f"no such page {request.url.path[:200]}"
        elif exc.status_code == 405:
            message = f"{request.method} is not allowed on {request.url.path[:200]}"
        return _error(exc.status_code, message, exc.headers)

    @app.exception_handler(SketchError)
    async def _sketch_error(request: Request, exc: SketchError) -> JSONResponse:
        return _error(422, str(exc), stroke=exc.stroke, click=exc.click)

    @app.exception_handler(InputError)
    async def _input_error(request: Request, exc: InputError) -> JSONResponse:
        return _error(422, str(exc))

    @app.exception_handler(Unavailable)
    async def _unavailable(request: Request, exc: Unavailable) -> JSONResponse:
        return _error(503, str(exc))

    @app.exception_handler(Overloaded)
    async def _overloaded(request: Request, exc: Overloaded) -> JSONResponse:
        return exc.response()

    @app.exception_handler(ClientDisconnect)
    async def _gone(request: Request, exc: ClientDisconnect) -> JSONResponse:
        return _error(400, "the request body ended before its declared length")

    @app.exception_handler(Exception)
    async def _crash(request: Request, exc: Exception) -> JSONResponse:
        log.error("%s %s failed", request.method, request.url.path, exc_info=exc)
        return _error(
            500, "the server failed on this request (the cause is in its log); it keeps serving"
        )

    # -- pages and the map ----------------------------------------------------------------
    @app.get("/", response_class=HTMLResponse)
    async def index() -> HTMLResponse:
        return HTMLResponse(
            page,
            headers={
                "Cache-Control": "no-store",
                "Content-Security-Policy": (
                    "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
                    "script-src 'self' 'unsafe-inline'; connect-src 'self'"
                ),
            },
        )

    @app.get("/api/info")
    async def info() -> dict[str, Any]:
        return {
            "policy": policy.label,
            "map": cfg.map,
            "map_name": free_map.name,
            "scenarios": scenario_list,
            "limits": {
                "strokes": MAX_STROKES,
                "points": MAX_POINTS,
                "clicks": MAX_CLICKS,
                "audio_bytes": cfg.max_audio_bytes,
                "audio_seconds": cfg.max_audio_seconds,
            },
        }

    @app.get("/api/map")
    def get_map(scenario: Annotated[ScenarioId, Query()] = "free") -> dict[str, Any]:
        return map_info(_pick(scenario), cfg.pixels_per_metre, cfg.max_picture_side)

    @app.get("/api/map.png")
    def get_map_png(scenario: Annotated[ScenarioId, Query()] = "free") -> Response:
        png = map_picture(_pick(scenario), cfg.pixels_per_metre, cfg.max_picture_side)
        return Response(png, media_type="image/png", headers={"Cache-Control": "max-age=60"})

    # -- sketch, plan, run: slow parts off the event loop ------------------------------------
    def _strokes(body: SketchBody) -> tuple[list[Any], list[Any]]:
        return [list(map(list, s)) for s in body.strokes], [list(p) for p in body.clicks]

    def _read_sketch(body: SketchBody, c: Choice) -> dict[str, Any]:
        strokes, clicks = _strokes(body)
        result = interpret_strokes(strokes, clicks, load_map(c.map), cfg.sketch)
        return {"items": [{**i.to_dict(), "strokes": list(i.strokes)} for i in result.items]}

    @app.post("/api/sketch")
    async def sketch(body: SketchBody) -> dict[str, Any]:
        c = _pick(body.scenario)
        work_fn = partial(_read_sketch, body, c)
        return await work.run(work_fn, cfg.work_seconds, "reading the sketch", "work_seconds")

    def _tell_now(body: PlanBody, c: Choice) -> Told:
        strokes, clicks = _strokes(body)
        try:
            return tell(
                body.instruction,
                strokes,
                clicks,
                c.map,
                parse_fn,
                cfg.backend,
                cfg.sketch,
                smap=load_map(c.map),
            )
        except (SketchError, Unavailable):
            raise
        except (InputError, ValueError) as exc:
            raise HTTPException(422, str(exc)) from exc

    async def _tell(body: PlanBody) -> tuple[Choice, Told]:
        c = _pick(body.scenario)
        told = await work.run(
            partial(_tell_now, body, c), cfg.work_seconds, "the plan", "work_seconds"
        )
        return c, told

    @app.post("/api/plan")
    async def plan(body: PlanBody) -> dict[str, Any]:
        _, told = await _tell(body)
        return told.to_dict()

    def _start(c: Choice, told: Told, body: RunBody) -> Episode:
        try:
            env = make_env(c, policy, cfg.people_monitor)
            act = None if body.driver == "manual" else policy.make(env)
            return Episode(env, told, act, body.seed, body.speed, body.driver)
        except (InputError, ValueError) as exc:
            raise HTTPException(422, f"cannot start this run: {exc}") from exc

    @app.post("/api/run")
    async def run(body: RunBody) -> dict[str, Any]:
        c, told = await _tell(body)
        if told.clarify:
            return {"status": "clarify", **told.to_dict()}
        with runs.place() as put:
            start = partial(_start, c, told, body)
            ep = await work.run(start, cfg.start_seconds, "starting the run", "start_seconds")
            put(ep)
        return {"status": "started", "run_id": ep.id, **told.to_dict()}

    def _run(run_id: str) -> Episode:
        ep = runs.get(run_id)
        if ep is None:
            raise HTTPException(
                404, f"no run {run_id!r}: it never existed, or it ended and made room for another"
            )
        return ep

    @app.get("/api/runs/{run_id}/events")
    async def events(run_id: RunId) -> StreamingResponse:
        ep = _run(run_id)
        if not ep.claim():
            raise HTTPException(409, "this run is already being watched or is over")
        return _Watch(ep)

    @app.post("/api/runs/{run_id}/control")
    async def control(run_id: RunId, body: ControlBody) -> dict[str, Any]:
        ep = _run(run_id)
        if ep.driver != "manual":
            raise HTTPException(409, "this run is driven by the policy, not by hand")
        ep.control(body.linear, body.angular)
        return {"ok": True}

    @app.post("/api/runs/{run_id}/stop")
    async def stop(run_id: RunId) -> dict[str, Any]:
        _run(run_id).stop_requested = True
        return {"ok": True}

    # -- voice ---------------------------------------------------------------------------------
    def _transcribe_now(data: bytes, map_name: str) -> str:
        with tempfile.TemporaryDirectory(prefix="lim2n-voice-") as tmp:
            path = Path(tmp) / "speech.wav"
            path.write_bytes(data)
            try:
                return str(transcribe_fn(path, map_name))
            except Unavailable:
                raise
            except (ValueError, RuntimeError, OSError) as exc:
                raise HTTPException(422, f"could not transcribe the recording: {exc}") from exc

    @app.post("/api/transcribe")
    async def transcribe_audio(request: Request, scenario: ScenarioId = "free") -> dict[str, Any]:
        kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if kind not in ("audio/wav", "audio/x-wav", "audio/wave"):
            raise HTTPException(
                415, f"send the recording as audio/wav, not {kind[:60] or 'nothing'}"
            )
        c = _pick(scenario)
        data = await request.body()
        if len(data) > cfg.max_audio_bytes:
            raise HTTPException(413, f"recording over the {cfg.max_audio_bytes}-byte cap")
        _check_wav(data, cfg.max_audio_seconds)
        job = partial(_transcribe_now, data, c.map)
        text = await work.run(
            job, cfg.transcribe_seconds, "the transcription", "transcribe_seconds"
        )
        return {"text": text}

    return app


class _Watch(StreamingResponse):
    """The live stream of one run. The env steps in a worker thread, the pacing waits in the
    event loop; a watcher who goes away stops the run and frees its place."""

    def __init__(self, ep: Episode) -> None:
        self.ep = ep
        self._events = _stream(ep)
        super().__init__(
            self._events,
            media_type="text/event-stream",
            headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
        )

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        except ClientDisconnect:
            pass  # the watcher left; nobody is there to answer
        finally:
            self.ep.leave()
            await self._events.aclose()


async def _stream(ep: Episode) -> AsyncGenerator[str, None]:
    frames = ep.paced()
    try:
        while True:
            item = await anyio.to_thread.run_sync(next, frames, None)
            if item is None:
                return
            event, wait = item
            yield event
            if wait > 0:
                await anyio.sleep(wait)
    except Exception:
        log.exception("run %s failed", ep.id)
        yield sse("error", {"error": "the run failed on the server (the cause is in its log)"})
    finally:
        frames.close()


def _check_wav(data: bytes, max_seconds: float) -> None:
    """Refuse anything that is not a short PCM WAV recording."""
    try:
        with wave.open(io.BytesIO(data), "rb") as w:
            channels, width, rate, frames = (
                w.getnchannels(),
                w.getsampwidth(),
                w.getframerate(),
                w.getnframes(),
            )
    except (wave.Error, EOFError, ValueError) as exc:
        raise HTTPException(422, f"not a PCM WAV recording ({exc or 'it ends early'})") from exc
    if channels not in (1, 2) or width != 2 or not 8000 <= rate <= 48000:
        raise HTTPException(
            422,
            f"WAV must be 16-bit mono or stereo at 8-48 kHz, got {channels} channel(s), "
            f"{8 * width}-bit, {rate} Hz",
        )
    if frames == 0:
        raise HTTPException(422, "the recording is empty")
    if frames / rate > max_seconds:
        raise HTTPException(422, f"recording of {frames / rate:.0f} s is over {max_seconds:g} s")


def serve(config: UIConfig, host: str = "127.0.0.1", port: int = 8765) -> None:
    """Serve the UI until interrupted (the map and policy are checked, and a SAC model
    loaded, before the port is opened)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
        raise ConfigError(f"port must be in 1..65535, got {port!r}")
    wrapped = build(config, host=host, port=port, warm=True)
    sock = _listen(host, port)
    shown = host_name(host)
    if shown in WILDCARD:
        print(
            f"lim2n ui: warning: serving on every interface ({host}); other machines open it "
            "by this machine's IP address (a name must be in UIConfig.allowed_hosts)"
        )
        shown = "127.0.0.1"
    elif shown not in ("127.0.0.1", "localhost", "[::1]"):
        print(f"lim2n ui: warning: serving on {host}, reachable from other machines")
    print(f"lim2n ui: open http://{shown}:{port}/ (Ctrl+C stops)")
    uvicorn.Server(uvicorn.Config(wrapped, log_level="warning")).run(sockets=[sock])


def _listen(host: str, port: int) -> socket.socket:
    """The bound socket the server listens on; a port in use or an address that is not this
    machine's is a ConfigError on one line, before anything is served."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as exc:
        sock.close()
        why = exc.strerror or str(exc)
        raise ConfigError(f"--host {host} --port {port}: cannot listen there: {why}") from None
    return sock


def build(
    config: UIConfig | None = None,
    host: str | None = None,
    port: int | None = None,
    **kwargs: Any,
) -> Any:
    """The app behind its guards (Host/Origin, body size), as ``serve`` runs it (for tests
    and ASGI servers: ``uvicorn 'lim2n.ui.app:build' --factory``). ``host`` and ``port`` are
    where it is served (default: the address and port each request came in on);
    ``kwargs`` go to :func:`create_app`."""
    cfg = config or UIConfig()
    app = create_app(cfg, **kwargs)
    names = list(cfg.allowed_hosts)
    if host and host_name(host) not in WILDCARD:
        names.append(host_name(host))
    limited = BodyLimit(app, cfg.max_body_bytes, cfg.max_audio_bytes, ("/api/transcribe",))
    return HostGuard(limited, names, port)
