"""``coadapt serve --ray ADDRESS``: each live session's worker as a Ray actor instead of a local process.

The actor runs the same :func:`~coadapt_study.serve.worker.run_worker` as the process of
:func:`~coadapt_study.serve.worker.start_worker`, and talks to the app over the same connection of small
tuples: a :mod:`multiprocessing.connection` socket the app opens for that one session (on the address Ray
knows this machine by, so an actor on another node of the cluster reaches it), authenticated by a fresh
32-byte key (HMAC challenge of :class:`multiprocessing.connection.Listener`). The app's side is a
:class:`~multiprocessing.connection.Connection` like a pipe's end, so the hub relays an actor's session
exactly as a process's; :class:`ActorHandle` gives it the ``join``/``is_alive``/``terminate`` of a process.

An actor asks Ray for one CPU (``num_cpus=1``): a session runs its physics, controller and PPO at real
time on one core, so a cluster of C free CPUs holds C live sessions and queues the next until one ends.
``local`` starts a Ray instance on this machine (as ``coadapt compare --ray local``).
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from multiprocessing.connection import Client, Connection, Listener
from typing import Any

from coadapt_study.errors import OnlineError
from coadapt_study.serve.worker import WorkerSpec, run_worker

log = logging.getLogger("coadapt.serve")

#: Seconds an actor gets to start and connect back before its session is refused.
CONNECT_TIMEOUT_S = 120.0
#: Bytes of the per-session key authenticating the actor's connection.
AUTHKEY_BYTES = 32


class SessionActor:
    """The Ray actor of one live session (wrapped by ``ray.remote`` in :class:`RayWorkers`)."""

    def run(
        self, address: tuple[str, int], authkey: bytes, spec: WorkerSpec, browser: dict[str, Any]
    ) -> None:
        """Connect back to the app and run the session's worker body until it ends."""
        conn = Client(address, authkey=authkey)
        try:
            run_worker(conn, spec, browser)
        finally:
            conn.close()


class ActorHandle:
    """A session's actor seen as a process: what :class:`~coadapt_study.serve.hub.Hub` calls on it."""

    def __init__(self, ray: Any, actor: Any, done: Any) -> None:
        self._ray, self._actor, self._done = ray, actor, done

    def is_alive(self) -> bool:
        ready, _ = self._ray.wait([self._done], timeout=0)
        return not ready

    def join(self, timeout: float | None = None) -> None:
        """Wait for the session to end; an ended session's actor is released (its CPU freed at once)."""
        ready, _ = self._ray.wait([self._done], timeout=timeout)
        if ready:
            self._ray.kill(self._actor)

    def terminate(self) -> None:
        self._ray.kill(self._actor)


class RayWorkers:
    """Starts session actors on the Ray cluster at ``address`` (``local``: a Ray instance here)."""

    def __init__(self, address: str) -> None:
        # here: Ray is the optional [cluster] extra, imported only with --ray
        try:
            import ray
        except ImportError:
            raise OnlineError("--ray needs Ray: pip install 'coadapt-study[cluster]'") from None
        kwargs = {"include_dashboard": False, "log_to_driver": False, "ignore_reinit_error": True}
        try:
            if address == "local":
                ray.init(**kwargs)
            else:
                ray.init(address=address, **kwargs)
        except Exception as exc:
            raise OnlineError(f"--ray {address}: cannot connect to Ray ({exc})") from None
        self.ray = ray
        self.host = ray.util.get_node_ip_address() if address != "local" else "127.0.0.1"
        self._actor_class = ray.remote(num_cpus=1)(SessionActor)

    def start(self, spec: WorkerSpec, browser: dict[str, Any]) -> tuple[ActorHandle, Connection]:
        """A new actor running ``spec``'s session and the app's end of its connection (blocks until the
        actor has connected: call it off the event loop)."""
        authkey = secrets.token_bytes(AUTHKEY_BYTES)
        listener = Listener((self.host, 0), authkey=authkey)
        try:
            actor = self._actor_class.remote()
            done = actor.run.remote(listener.address, authkey, spec, browser)
            conn = self._accept(listener, done, spec.participant)
        finally:
            listener.close()
        log.info("%s: the session runs in a Ray actor", spec.participant)
        return ActorHandle(self.ray, actor, done), conn

    def _accept(self, listener: Listener, done: Any, participant: str) -> Connection:
        got: list[Connection | BaseException] = []

        def accept() -> None:
            try:
                got.append(listener.accept())
            except BaseException as exc:  # the listener closed under it, or the key did not match
                got.append(exc)

        thread = threading.Thread(target=accept, daemon=True, name=f"ray-accept-{participant}")
        thread.start()
        deadline = time.monotonic() + CONNECT_TIMEOUT_S
        while thread.is_alive() and time.monotonic() < deadline:
            thread.join(0.2)
            ready, _ = self.ray.wait([done], timeout=0)
            if ready and thread.is_alive():  # the actor ended without connecting
                break
        if got and isinstance(got[0], Connection):
            return got[0]
        raise OnlineError(
            f"{participant}: the session's Ray actor did not connect within {CONNECT_TIMEOUT_S:.0f} s"
        )

    def shutdown(self) -> None:
        """Disconnect from Ray (a ``local`` instance stops)."""
        self.ray.shutdown()
