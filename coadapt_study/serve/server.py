"""Starting the server (``coadapt serve``) and inviting participants (``coadapt invite``): the library
functions behind the two commands.

Everything that can be refused is refused before the server listens: the protocol with its ``--set``
overrides, the data folder, the host and port. The server binds to ``127.0.0.1`` unless told otherwise (a
public study sits behind a TLS reverse proxy: ``docs/online.md``), caps WebSocket frames at the protocol's
``online.max_message_bytes`` in uvicorn itself, and keeps no access log (a participant's link is their
credential; a logged URL would leak it).
"""

from __future__ import annotations

import logging
import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import uvicorn

from coadapt_study.errors import OnlineError
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.serve.app import ServeSettings, build_app
from coadapt_study.serve.hub import Hub
from coadapt_study.serve.tokens import AdminToken, TokenStore
from coadapt_study.study.participants import validate_participant_id

#: The first participant id of ``--synthetic`` demo participants (P901, P902, ...).
SYNTHETIC_FIRST_ID = 901


@dataclass
class ServeOptions:
    """What ``coadapt serve`` was asked to do."""

    data: Path
    protocol_path: Path | None = None
    overrides: tuple[str, ...] = ()
    host: str = "127.0.0.1"
    port: int = 8000
    max_sessions: int | None = None
    allowed_origins: tuple[str, ...] = ()
    synthetic: int = 0
    speed: float = 1.0
    ray: str | None = None  # a Ray cluster address (or "local"): each session's worker is an actor there
    admin: AdminToken = field(default_factory=AdminToken)


def load_online_protocol(protocol_path: Path | None, overrides: tuple[str, ...]) -> Protocol:
    """The protocol a server runs (validated as ``coadapt protocol check`` does, without the physics)."""
    return ProtocolSource.of(protocol_path, overrides).load()


def invite(
    data: Path,
    participant: str,
    protocol_path: Path | None = None,
    overrides: tuple[str, ...] = (),
    base_url: str = "http://127.0.0.1:8000",
) -> str:
    """A new link for ``participant`` (an id the protocol accepts): ``BASE/s/<token>``."""
    protocol = load_online_protocol(protocol_path, overrides)
    pid = validate_participant_id(participant, protocol.study.participant_id)
    data = Path(data)
    if data.exists() and not data.is_dir():
        raise OnlineError(f"--data {data}: is a file, not a data folder")
    token = TokenStore(data).invite(pid)
    return f"{base_url.rstrip('/')}/s/{token}"


def check_port(host: str, port: int) -> None:
    """OnlineError unless ``host:port`` can be bound now."""
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((host, port))
    except OSError as exc:
        raise OnlineError(
            f"--host {host} --port {port}: cannot listen there ({exc.strerror or exc})"
        ) from None


def make_server(opts: ServeOptions) -> uvicorn.Server:
    """The uvicorn server of ``opts`` (not yet started); refuses bad settings first."""
    protocol = load_online_protocol(opts.protocol_path, opts.overrides)
    data = Path(opts.data)
    if data.exists() and not data.is_dir():
        raise OnlineError(f"--data {data}: is a file, not a data folder")
    check_port(opts.host, opts.port)
    settings = ServeSettings(
        data=data,
        online=protocol.online,
        protocol_path=opts.protocol_path,
        overrides=opts.overrides,
        allowed_origins=opts.allowed_origins,
        admin=opts.admin,
        speed=opts.speed,
        max_sessions=opts.max_sessions,
    )
    hub = None
    if opts.ray is not None:
        from coadapt_study.serve.ray_worker import RayWorkers  # imports Ray: only with --ray

        workers = RayWorkers(opts.ray)
        hub = Hub(
            data,
            opts.protocol_path,
            opts.overrides,
            protocol.online.ping_interval_ms,
            opts.speed,
            starter=workers.start,
        )
    config = uvicorn.Config(
        build_app(settings, hub),
        host=opts.host,
        port=opts.port,
        access_log=False,
        log_level="warning",
        ws_max_size=protocol.online.max_message_bytes,
        ws_ping_interval=None,
        lifespan="on",
    )
    logging.getLogger("coadapt.serve").setLevel(logging.INFO)
    return uvicorn.Server(config)


def synthetic_links(opts: ServeOptions, count: int) -> list[tuple[str, str]]:
    """``count`` demo participants (P901, ...) invited on this server: ``(participant, link)``."""
    base = f"http://{opts.host}:{opts.port}"
    out = []
    for k in range(count):
        pid = f"P{SYNTHETIC_FIRST_ID + k}"
        out.append((pid, invite(opts.data, pid, opts.protocol_path, opts.overrides, base)))
    return out


def run_server(opts: ServeOptions, say: Callable[[str], None]) -> None:
    """Serve until interrupted; with ``synthetic`` > 0, that many synthetic participants connect over the
    WebSocket (:mod:`.client`) once the server listens."""
    server = make_server(opts)
    say(f"coadapt serve: http://{opts.host}:{opts.port}  (data: {opts.data})")
    say(f"admin dashboard: http://{opts.host}:{opts.port}/admin?token={opts.admin.token}")
    if opts.synthetic:
        from coadapt_study.serve.client import run_synthetic_clients  # the client's own imports

        links = synthetic_links(opts, opts.synthetic)

        def clients() -> None:
            while not server.started:
                threading.Event().wait(0.05)
            protocol = load_online_protocol(opts.protocol_path, opts.overrides)
            for pid, summary in run_synthetic_clients(links, protocol):
                say(f"{pid}: {summary}")

        threading.Thread(target=clients, daemon=True, name="synthetic-clients").start()
    server.run()
