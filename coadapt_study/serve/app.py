"""The ASGI application of ``coadapt serve`` (Starlette): routes, the Origin check and the message bounds.

Routes (nothing else answers; no route lists participants or serves a file named by the request):

- ``GET /healthz``: ``ok``;
- ``GET /s/<token>``: the participant's page, for a current link only (404 otherwise, the same answer for
  a malformed, an unknown and an old token);
- ``WS /s/<token>/ws``: the participant's session. Refused (close 1008) before anything else when the
  ``Origin`` header is not the server's own origin or one of ``allowed_origins`` (a page elsewhere cannot
  open a participant's socket with their link), or when the link is not current. The first message must be
  ``hello``; every message is size-checked, validated (:mod:`.messages`) and rate-bounded by a token bucket
  (``online.max_messages_per_s`` per second, a burst of the same size); one that fails closes the socket
  with 1008 and is logged, and the server and the other sessions go on;
- ``GET /static/<name>``: the page's own script and style, from a fixed table (no CDN);
- ``GET /admin``, ``GET /admin/sessions``: the experimenter's dashboard and its JSON, with the admin token
  (``Authorization: Bearer`` or ``?token=``).

Starlette rather than FastAPI: the app is five routes and a WebSocket whose messages are validated by
our own pydantic schema (FastAPI validates request parameters and bodies, not WebSocket messages, so it
would add a dependency and a layer without taking any of that work); FastAPI is itself Starlette
underneath, so moving to it later changes no route.
"""

from __future__ import annotations

import asyncio
import contextlib
import html
import logging
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect, WebSocketState

from coadapt_study.protocol.online import OnlineConfig
from coadapt_study.serve.hub import Hub, Live
from coadapt_study.serve.messages import POLICY_VIOLATION, BadMessageError, Hello, parse_client_message
from coadapt_study.serve.tokens import AdminToken, TokenStore

log = logging.getLogger("coadapt.serve")

#: The page's assets: URL name -> (file in coadapt_study/serve/static, media type).
STATIC: dict[str, tuple[str, str]] = {
    "app.js": ("app.js", "text/javascript; charset=utf-8"),
    "style.css": ("style.css", "text/css; charset=utf-8"),
}
#: Seconds a new socket has to send its ``hello``.
HELLO_TIMEOUT_S = 10.0
#: Headers of every page: no framing by other sites, no referrer leaking the link, scripts only from here.
SECURITY_HEADERS = {
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "X-Content-Type-Options": "nosniff",
    "Content-Security-Policy": "default-src 'self'; connect-src 'self' ws: wss:; img-src 'self' data:; "
    "style-src 'self'; script-src 'self'; frame-ancestors 'none'",
    "Cache-Control": "no-store",
}


@dataclass
class ServeSettings:
    """What the app serves: the data folder, the protocol, the online bounds, the admin token."""

    data: Path
    online: OnlineConfig
    protocol_path: Path | None = None
    overrides: tuple[str, ...] = ()
    allowed_origins: tuple[str, ...] = ()
    admin: AdminToken = field(default_factory=AdminToken)
    speed: float = 1.0
    max_sessions: int | None = None  # live sessions at once (one worker process each); None: no cap


#: WebSocket close code when the server holds ``max_sessions`` live sessions already ("try again later").
SERVER_FULL = 1013


class RateBound:
    """A token bucket: ``rate`` messages per second, bursts of up to ``rate``."""

    def __init__(self, rate: float) -> None:
        self.rate = float(rate)
        self.tokens = float(rate)
        self.t = time.monotonic()

    def allow(self) -> bool:
        """Whether one more message is within the bound now."""
        now = time.monotonic()
        self.tokens = min(self.rate, self.tokens + (now - self.t) * self.rate)
        self.t = now
        if self.tokens < 1.0:
            return False
        self.tokens -= 1.0
        return True


def _static(name: str) -> bytes:
    return resources.files("coadapt_study.serve").joinpath("static", name).read_bytes()


def _origin_ok(ws: WebSocket, allowed: tuple[str, ...]) -> bool:
    origin = ws.headers.get("origin")
    if origin is None:
        return False
    host = ws.headers.get("host", "")
    own = {f"http://{host}", f"https://{host}"}
    parts = urlsplit(origin)
    return f"{parts.scheme}://{parts.netloc}" in own | set(allowed)


def build_app(settings: ServeSettings, hub: Hub | None = None) -> Starlette:
    """The application (see the module docstring); ``hub``: the live sessions' relay (tests pass one that
    starts no workers)."""
    tokens = TokenStore(settings.data)
    if hub is None:
        hub = Hub(
            settings.data,
            settings.protocol_path,
            settings.overrides,
            settings.online.ping_interval_ms,
            settings.speed,
        )
    page = _static("index.html").decode()

    async def healthz(request: Request) -> Response:
        return PlainTextResponse("ok")

    async def participant_page(request: Request) -> Response:
        if tokens.participant_of(request.path_params["token"]) is None:
            return PlainTextResponse("not found", status_code=404)
        return HTMLResponse(page, headers=SECURITY_HEADERS)

    async def static(request: Request) -> Response:
        entry = STATIC.get(request.path_params["name"])
        if entry is None:
            return PlainTextResponse("not found", status_code=404)
        return Response(_static(entry[0]), media_type=entry[1], headers={"Cache-Control": "no-cache"})

    def _admin_ok(request: Request) -> bool:
        auth = request.headers.get("authorization", "")
        given = auth[7:] if auth.lower().startswith("bearer ") else request.query_params.get("token")
        return settings.admin.accepts(given)

    async def admin_sessions(request: Request) -> Response:
        if not _admin_ok(request):
            return PlainTextResponse("forbidden", status_code=403)
        return JSONResponse({"live": [live.row() for live in hub.live.values()]})

    async def admin(request: Request) -> Response:
        if not _admin_ok(request):
            return PlainTextResponse("forbidden", status_code=403)
        rows = "".join(
            "<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in live.row().values()) + "</tr>"
            for live in hub.live.values()
        )
        head = "".join(
            f"<th>{h}</th>"
            for h in ("participant", "page", "task", "episode", "RTT ms", "real-time factor", "connected s")
        )
        body = (
            f"<!doctype html><html><head><meta charset='utf-8'><meta http-equiv='refresh' content='2'>"
            f"<title>coadapt serve: live sessions</title><link rel='stylesheet' href='/static/style.css'>"
            f"</head><body class='admin'><h1>Live sessions ({len(hub.live)})</h1><table><tr>{head}</tr>"
            f"{rows}</table></body></html>"
        )
        return HTMLResponse(body, headers=SECURITY_HEADERS)

    async def session_socket(ws: WebSocket) -> None:
        participant = tokens.participant_of(ws.path_params["token"])
        if not _origin_ok(ws, settings.allowed_origins) or participant is None:
            log.warning(
                "refused a socket (origin %r, link %s)",
                ws.headers.get("origin"),
                "current" if participant else "not current",
            )
            await ws.close(code=POLICY_VIOLATION)
            return
        full = settings.max_sessions is not None and len(hub.live) >= settings.max_sessions
        if full and participant not in hub.live:
            await ws.close(code=SERVER_FULL)
            return
        await ws.accept()
        bound = RateBound(settings.online.max_messages_per_s)
        limit = settings.online.max_message_bytes

        async def receive() -> object:
            raw = await ws.receive()
            if raw["type"] == "websocket.disconnect":
                raise WebSocketDisconnect(raw.get("code", 1000))
            if not bound.allow():
                raise BadMessageError(f"more than {settings.online.max_messages_per_s} messages per second")
            return parse_client_message(raw.get("text") or raw.get("bytes") or b"", limit)

        live = Live(participant, ws.send_text, lambda code, reason: ws.close(code=code, reason=reason))
        try:
            hello = await asyncio.wait_for(receive(), HELLO_TIMEOUT_S)
            if not isinstance(hello, Hello):
                raise BadMessageError(f"the first message must be hello, not {type(hello).__name__.lower()}")
            await hub.attach(live, hello)
            while True:
                hub.from_browser(live, await receive())
        except BadMessageError as exc:
            log.warning("%s: closing the socket (1008): %s", participant, exc)
            await hub.detach(live, f"policy violation: {exc}")
            if ws.client_state == WebSocketState.CONNECTED:
                await ws.close(code=POLICY_VIOLATION, reason=str(exc)[:120])
        except (WebSocketDisconnect, TimeoutError):
            await hub.detach(live, "the browser disconnected")
        except RuntimeError:  # the socket was closed by the hub (session ended, taken over)
            await hub.detach(live, "the socket closed")

    routes = [
        Route("/healthz", healthz),
        Route("/s/{token}", participant_page),
        WebSocketRoute("/s/{token}/ws", session_socket),
        Route("/static/{name}", static),
        Route("/admin", admin),
        Route("/admin/sessions", admin_sessions),
    ]

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        yield
        await hub.close_all()

    app = Starlette(routes=routes, lifespan=lifespan)
    app.state.hub = hub
    return app
