"""The browser UI server (FastAPI): the page, the map, sketch/plan/run endpoints, live runs.

``POST /api/plan`` answers the fused plan (:func:`lim2n.plan.fuse`) in the ``lim2n parse``
shape under ``"plan"``: the same plan ``lim2n plan`` prints for the same text and sketch.

Every body is validated by a pydantic schema with size limits; bodies over the cap get 413
before they are read; no endpoint takes a file path; every error is a 4xx JSON
``{"error": message}`` and the server keeps serving. Runs stream as server-sent events.
"""

from __future__ import annotations

import importlib
import io
import tempfile
import wave
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

try:
    import uvicorn
    from fastapi import FastAPI, HTTPException, Query, Request
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
    from pydantic import BaseModel, ConfigDict, Field
except ImportError as exc:  # pragma: no cover - depends on the install
    raise ImportError("the browser UI needs FastAPI and uvicorn: pip install 'lim2n[ui]'") from exc

from lim2n.plan import ParseFn, PlanError
from lim2n.policies.registry import PolicyRef
from lim2n.sketch.strokes import SketchError, interpret_strokes
from lim2n.ui.config import UIConfig, Unavailable
from lim2n.ui.episode import Episode
from lim2n.ui.picker import Choice, choice, choices, make_env
from lim2n.ui.picture import load_map, map_info, map_picture
from lim2n.ui.runs import Runs
from lim2n.ui.told import Told, tell

TranscribeFn = Callable[[Path, str], str]
"""``(wav_path, map_name) -> text``."""

MAX_STROKES = 64
MAX_POINTS = 4000
MAX_CLICKS = 16
ScenarioId = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_./-]+$")]
Point = tuple[float, float]
Stroke = Annotated[list[Point], Field(max_length=MAX_POINTS)]
RunId = Annotated[str, Field(pattern=r"^[0-9a-f]{32}$")]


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

    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    speed: Annotated[float, Field(ge=0.0, le=50.0, allow_inf_nan=False)] = 4.0
    """Times real time; 0 runs as fast as the server computes."""
    driver: Literal["policy", "manual"] = "policy"


class ControlBody(_Body):
    """Manual driving: forward speed share of v_max and turn rate share of w_max."""

    linear: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]
    angular: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)]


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


class BodyLimit:
    """ASGI middleware: a request body must declare its length and stay under the cap."""

    def __init__(self, app: Any, limit: int, audio_limit: int, audio_paths: tuple[str, ...]):
        self.app = app
        self.limit = limit
        self.audio_limit = audio_limit
        self.audio_paths = audio_paths

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        cap = self.audio_limit if scope["path"] in self.audio_paths else self.limit
        headers = dict(scope.get("headers") or [])
        raw = headers.get(b"content-length")
        status, message = 0, ""
        if raw is None:
            if headers.get(b"transfer-encoding"):
                status, message = 411, "send the body with a Content-Length header"
        elif not raw.isdigit():
            status, message = 400, "bad Content-Length header"
        elif int(raw) > cap:
            status, message = 413, f"request body of {int(raw)} bytes is over the {cap}-byte cap"
        if status:
            await JSONResponse({"error": message}, status_code=status)(scope, receive, send)
            return
        await self.app(scope, receive, send)


def _static(name: str) -> str:
    return resources.files("lim2n.ui").joinpath("static", name).read_text(encoding="utf-8")


def create_app(
    config: UIConfig | None = None,
    parse: ParseFn | None = None,
    transcribe: TranscribeFn | None = None,
) -> FastAPI:
    """The UI app. ``parse`` and ``transcribe`` default to ``lim2n.llm`` (imported when first
    used); tests pass their own."""
    cfg = config or UIConfig()
    # A map that cannot be read fails here, naming the file and the field, not on a click.
    free_map = load_map(cfg.map)
    policy = PolicyRef(cfg.policy)
    parse_fn: ParseFn = parse or _default_parse
    transcribe_fn: TranscribeFn = transcribe or _default_transcribe
    runs = Runs(cfg.max_runs)
    app = FastAPI(title="lim2n UI", docs_url=None, redoc_url=None, openapi_url=None)

    def _pick(scenario: str) -> Choice:
        try:
            return choice(scenario, cfg.map)
        except PlanError as exc:
            raise HTTPException(404, str(exc)) from exc

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        first = errors[0] if errors else {"loc": (), "msg": "invalid request"}
        loc = ".".join(str(p) for p in first.get("loc", ()) if p != "body")
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        return JSONResponse(
            {"error": f"{loc or 'request'}: {first.get('msg')}{more}"}, status_code=422
        )

    @app.exception_handler(HTTPException)
    async def _http(request: Request, exc: HTTPException) -> JSONResponse:
        return JSONResponse({"error": str(exc.detail)}, status_code=exc.status_code)

    @app.exception_handler(404)
    async def _not_found(request: Request, exc: Exception) -> JSONResponse:
        detail = getattr(exc, "detail", None) or f"no such page {request.url.path}"
        return JSONResponse({"error": str(detail)}, status_code=404)

    @app.exception_handler(405)
    async def _not_allowed(request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse(
            {"error": f"{request.method} is not allowed on {request.url.path}"}, status_code=405
        )

    def _sketch_error(exc: SketchError) -> JSONResponse:
        return JSONResponse(
            {"error": str(exc), "stroke": exc.stroke, "click": exc.click}, status_code=422
        )

    @app.get("/", response_class=HTMLResponse)
    def index() -> HTMLResponse:
        return HTMLResponse(
            _static("index.html"),
            headers={
                "Cache-Control": "no-store",
                "Content-Security-Policy": (
                    "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
                    "script-src 'self' 'unsafe-inline'; connect-src 'self'"
                ),
            },
        )

    @app.get("/api/info")
    def info() -> dict[str, Any]:
        return {
            "policy": policy.label,
            "map": cfg.map,
            "map_name": free_map.name,
            "scenarios": [{"id": c.id, "label": c.label} for c in choices(cfg.map)],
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
        return map_info(_pick(scenario), cfg.pixels_per_metre)

    @app.get("/api/map.png")
    def get_map_png(scenario: Annotated[ScenarioId, Query()] = "free") -> Response:
        png = map_picture(_pick(scenario), cfg.pixels_per_metre)
        return Response(png, media_type="image/png", headers={"Cache-Control": "max-age=60"})

    @app.post("/api/sketch", response_model=None)
    def sketch(body: SketchBody) -> dict[str, Any] | JSONResponse:
        c = _pick(body.scenario)
        try:
            result = interpret_strokes(
                [list(map(list, s)) for s in body.strokes],
                [list(p) for p in body.clicks],
                load_map(c.map),
                cfg.sketch,
            )
        except SketchError as exc:
            return _sketch_error(exc)
        return {
            "items": [{**i.to_dict(), "strokes": list(i.strokes)} for i in result.items],
        }

    def _tell(body: PlanBody) -> tuple[Choice, Told]:
        c = _pick(body.scenario)
        try:
            return c, tell(
                body.instruction,
                [list(map(list, s)) for s in body.strokes],
                [list(p) for p in body.clicks],
                c.map,
                parse_fn,
                cfg.backend,
                cfg.sketch,
            )
        except SketchError:
            raise
        except Unavailable as exc:
            raise HTTPException(503, str(exc)) from exc
        except (PlanError, ValueError) as exc:
            raise HTTPException(422, str(exc)) from exc

    @app.post("/api/plan", response_model=None)
    def plan(body: PlanBody) -> dict[str, Any] | JSONResponse:
        try:
            _, told = _tell(body)
        except SketchError as exc:
            return _sketch_error(exc)
        return told.to_dict()

    @app.post("/api/run", response_model=None)
    def run(body: RunBody) -> dict[str, Any] | JSONResponse:
        try:
            c, told = _tell(body)
        except SketchError as exc:
            return _sketch_error(exc)
        if told.clarify:
            return {"status": "clarify", **told.to_dict()}
        try:
            env = make_env(c, policy)
            act = None if body.driver == "manual" else policy.make(env)
            ep = Episode(env, told, act, body.seed, body.speed, body.driver)
        except ValueError as exc:
            raise HTTPException(422, f"cannot start this run: {exc}") from exc
        runs.add(ep)
        return {"status": "started", "run_id": ep.id, **told.to_dict()}

    def _run(run_id: str) -> Episode:
        ep = runs.get(run_id)
        if ep is None:
            raise HTTPException(404, f"no run {run_id!r} (finished runs are dropped)")
        return ep

    @app.get("/api/runs/{run_id}/events")
    def events(run_id: RunId) -> StreamingResponse:
        ep = _run(run_id)
        if ep.streaming or ep.finished:
            raise HTTPException(409, "this run is already being watched or is over")
        return StreamingResponse(
            ep.events(),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
        )

    @app.post("/api/runs/{run_id}/control")
    def control(run_id: RunId, body: ControlBody) -> dict[str, Any]:
        ep = _run(run_id)
        if ep.driver != "manual":
            raise HTTPException(409, "this run is driven by the policy, not by hand")
        ep.control(body.linear, body.angular)
        return {"ok": True}

    @app.post("/api/runs/{run_id}/stop")
    def stop(run_id: RunId) -> dict[str, Any]:
        _run(run_id).stop_requested = True
        return {"ok": True}

    @app.post("/api/transcribe")
    async def transcribe_audio(request: Request, scenario: ScenarioId = "free") -> dict[str, Any]:
        kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if kind not in ("audio/wav", "audio/x-wav", "audio/wave"):
            raise HTTPException(415, f"send the recording as audio/wav, not {kind or 'nothing'}")
        data = await request.body()
        if len(data) > cfg.max_audio_bytes:
            raise HTTPException(413, f"recording over the {cfg.max_audio_bytes}-byte cap")
        _check_wav(data, cfg.max_audio_seconds)
        c = _pick(scenario)
        with tempfile.TemporaryDirectory(prefix="lim2n-voice-") as tmp:
            path = Path(tmp) / "speech.wav"
            path.write_bytes(data)
            try:
                text = transcribe_fn(path, c.map)
            except Unavailable as exc:
                raise HTTPException(503, str(exc)) from exc
            except (ValueError, RuntimeError, OSError) as exc:
                raise HTTPException(422, f"could not transcribe the recording: {exc}") from exc
        return {"text": text}

    return app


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
    except (wave.Error, EOFError) as exc:
        raise HTTPException(422, f"not a PCM WAV recording ({exc})") from exc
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
    """Serve the UI until interrupted."""
    if not 0 < port < 65536:
        raise ValueError(f"port must be in 1..65535, got {port}")
    wrapped = build(config)
    if host not in ("127.0.0.1", "localhost", "::1"):
        print(f"lim2n ui: warning: serving on {host}, reachable from other machines")
    print(f"lim2n ui: open http://{host}:{port}/ (Ctrl+C stops)")
    uvicorn.run(wrapped, host=host, port=port, log_level="warning")


def build(config: UIConfig | None = None, **kwargs: Any) -> Any:
    """The app wrapped in the body-size limit, as ``serve`` runs it (for tests and ASGI
    servers: ``uvicorn 'lim2n.ui.app:build' --factory``)."""
    cfg = config or UIConfig()
    return BodyLimit(
        create_app(cfg, **kwargs), cfg.max_body_bytes, cfg.max_audio_bytes, ("/api/transcribe",)
    )
