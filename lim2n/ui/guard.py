"""The UI server's door: who may call it (Host, Origin), how big a body, how much slow work.

Three guards, each answering a refusal as JSON ``{"error": message}``:

* :class:`HostGuard` (ASGI) — the Host header, and the Origin header when there is one,
  must name this server: ``localhost``, ``127.0.0.1``, ``[::1]``, the address it is bound
  to, or a name of ``UIConfig.allowed_hosts``, at the port it listens on. A page on
  another site whose name was made to resolve to this machine (DNS rebinding) sends its
  own name and is refused with 403.
* :class:`BodyLimit` (ASGI) — a request body must declare its length and stay under the
  cap (413), before any of it is read.
* :class:`Work` — slow, blocking work (speech-to-text, parsing, sketch geometry, starting
  an env) runs in a worker thread, never in the event loop, at most ``size`` at once
  (429 beyond) and at most a given time (504 after). A thread that overruns keeps its
  place until it really ends, so stuck work can never pile up threads.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable, Iterable
from typing import Any, TypeVar
from urllib.parse import urlsplit

import anyio
import anyio.to_thread
from starlette.responses import JSONResponse

from lim2n.ui.config import host_entry

T = TypeVar("T")

LOOPBACK = ("localhost", "127.0.0.1", "[::1]")
"""Names of this machine that are always accepted."""
WILDCARD = ("", "0.0.0.0", "::", "[::]")
"""Bind addresses that are no name of the server (every interface)."""
_HOST_HEADER = re.compile(r"^(\[[0-9a-f:.]+\]|[a-z0-9._-]+)(?::([0-9]{1,5}))?$")


class Overloaded(RuntimeError):
    """The server cannot take this request now (429) or gave up on it (504)."""

    def __init__(self, status: int, message: str, retry_after: int | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.retry_after = retry_after

    def response(self) -> JSONResponse:
        headers = {"Retry-After": str(self.retry_after)} if self.retry_after else None
        return JSONResponse({"error": str(self)}, status_code=self.status, headers=headers)


def host_name(address: str) -> str:
    """A bind address or name as a Host header writes it: lower case, IPv6 in brackets."""
    name = address.strip().lower()
    if ":" in name and not name.startswith("["):
        name = f"[{name}]"
    return name


def _split_host(value: str) -> tuple[str, int] | None:
    """A Host header's name and port (80 when it names none), or None when it is no host."""
    m = _HOST_HEADER.match(value.strip().lower())
    if m is None:
        return None
    port = int(m.group(2)) if m.group(2) else 80
    return (m.group(1), port) if 0 < port < 65536 else None


def _split_origin(value: str) -> tuple[str, int] | None:
    """An Origin header's host and port when it is ``http://host[:port]``, else None."""
    try:
        parts = urlsplit(value.strip())
        port = parts.port or 80
    except ValueError:
        return None
    if parts.scheme.lower() != "http" or not parts.hostname or parts.path not in ("", "/"):
        return None
    if parts.query or parts.fragment or parts.username or parts.password:
        return None
    return host_name(parts.hostname), port


class HostGuard:
    """ASGI middleware: Host (and Origin, when sent) must name this server, else 403.

    ``names`` are the accepted names beside :data:`LOOPBACK`, each ``name`` or
    ``name:port``; ``port`` is the port the server listens on (default: the one the request
    came in on, ``scope["server"]``). The address the request came in on counts as a name
    too, unless it is a wildcard."""

    def __init__(self, app: Any, names: Iterable[str] = (), port: int | None = None) -> None:
        self.app = app
        self.port = port
        self.names: list[tuple[str, int | None]] = [(n, None) for n in LOOPBACK]
        for entry in names:
            name, p = host_entry(host_name(entry) if entry.count(":") > 1 else entry)
            self.names.append((name, p))

    def allowed(self, scope: Any) -> tuple[set[tuple[str, int]], str]:
        """The (name, port) pairs this request may name, and the address to show."""
        server = scope.get("server") or None
        port = self.port or (int(server[1]) if server and server[1] else 80)
        pairs = {(n, p or port) for n, p in self.names}
        if server and str(server[0]).lower() not in WILDCARD:
            pairs.add((host_name(str(server[0])), port))
        shown = f"http://127.0.0.1:{port}/" if port != 80 else "http://127.0.0.1/"
        return pairs, shown

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        problem = self.problem(scope)
        if problem:
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008})
                return
            await JSONResponse({"error": problem}, status_code=403)(scope, receive, send)
            return
        await self.app(scope, receive, send)

    def problem(self, scope: Any) -> str | None:
        """Why this request is refused, or None."""
        pairs, shown = self.allowed(scope)
        hosts = [v for k, v in scope.get("headers") or [] if k == b"host"]
        origins = [v for k, v in scope.get("headers") or [] if k == b"origin"]
        hint = f"open the UI at {shown} (or add the name to UIConfig.allowed_hosts)"
        if len(hosts) != 1:
            return f"send exactly one Host header naming this server; {hint}"
        host = hosts[0].decode("latin-1")
        if _split_host(host) not in pairs:
            return f"Host header {host[:100]!r} does not name this server; {hint}"
        if len(origins) > 1:
            return "send at most one Origin header"
        if origins:
            origin = origins[0].decode("latin-1")
            if _split_origin(origin) not in pairs:
                return (
                    f"Origin header {origin[:100]!r} is not this server's page "
                    f"(http://<host>:<port> of this server); {hint}"
                )
        return None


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
        lengths = [v for k, v in scope.get("headers") or [] if k == b"content-length"]
        chunked = any(k == b"transfer-encoding" for k, _ in scope.get("headers") or [])
        status, message = 0, ""
        if len(lengths) > 1:
            status, message = 400, "send one Content-Length header"
        elif not lengths:
            if chunked:
                status, message = 411, "send the body with a Content-Length header"
        elif not lengths[0].isdigit() or len(lengths[0]) > 18:
            status, message = 400, "bad Content-Length header"
        elif int(lengths[0]) > cap:
            n = int(lengths[0])
            status, message = 413, f"request body of {n} bytes is over the {cap}-byte cap"
        if status:
            await JSONResponse({"error": message}, status_code=status)(scope, receive, send)
            return
        await self.app(scope, receive, send)


class Work:
    """Blocking work off the event loop: at most ``size`` at once, each under a time cap."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._places = threading.BoundedSemaphore(size)

    async def run(self, fn: Callable[[], T], seconds: float, what: str, setting: str) -> T:
        """``fn()`` in a worker thread; Overloaded(429) when ``size`` are already running,
        Overloaded(504) after ``seconds`` (``setting`` names the UIConfig field)."""
        if not self._places.acquire(blocking=False):
            raise Overloaded(
                429,
                f"the server is busy with {self.size} slow request(s) (sketches, plans, speech, "
                f"run starts; UIConfig.max_workers); try {what} again in a moment",
                retry_after=2,
            )
        lock = threading.Lock()
        state = {"started": False, "given_up": False}

        def job() -> T:
            with lock:
                if state["given_up"]:
                    raise RuntimeError("given up before it started")
                state["started"] = True
            try:
                return fn()
            finally:
                # The place is free only when the work has really ended.
                self._places.release()

        try:
            with anyio.fail_after(seconds):
                return await anyio.to_thread.run_sync(job, abandon_on_cancel=True)
        except TimeoutError:
            raise Overloaded(
                504,
                f"{what} took longer than {seconds:g} s (UIConfig.{setting}) and was given up",
            ) from None
        finally:
            with lock:
                if not state["started"]:
                    state["given_up"] = True
                    self._places.release()
