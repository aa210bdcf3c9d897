"""``coadapt serve --ray local``: a synthetic participant's whole session runs in a Ray actor and writes
the same files as a session in a local worker process."""

from __future__ import annotations

import secrets
import threading
import time
from multiprocessing import AuthenticationError
from multiprocessing.connection import Listener
from pathlib import Path

import pytest

from coadapt_study.recording.readers import read_episodes, read_events, read_manifest
from coadapt_study.serve import ray_worker
from coadapt_study.serve.worker import WorkerSpec
from tests.serve.conftest import SHORT_SETS, start_server


def _actor_running() -> bool:
    """Whether a process of this machine is a session actor (Ray titles its workers ``ray::Class.method``)."""
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if b"ray::SessionActor" in cmdline.read_bytes():
                return True
        except OSError:
            continue
    return False


def test_serve_with_ray_local_runs_a_synthetic_session_to_completion_in_an_actor(tmp_path):
    data, log = tmp_path / "participants", tmp_path / "serve.log"
    server = start_server(data, SHORT_SETS, log, extra=("--ray", "local", "--synthetic", "1"), startup_s=120)
    try:
        deadline = time.monotonic() + 150
        seen_actor = False
        while time.monotonic() < deadline and "P901: " not in log.read_text():
            seen_actor = seen_actor or _actor_running()
            time.sleep(0.5)
        text = log.read_text()
    finally:
        server.proc.terminate()
        server.proc.wait(60)
    assert seen_actor, "no ray::SessionActor process ran the session"
    summary = next(line for line in text.splitlines() if line.startswith("P901: "))
    assert "The study is complete" in summary, text[-2000:]
    folder = data / "P901"
    manifest = read_manifest(folder)
    assert manifest["status"] == "completed" and manifest["transport"] == "web"
    human = read_episodes(folder).query("phase == 'human'")
    assert sorted(human["episode"]) == [1, 2]
    events = [e["event"] for e in read_events(folder)]
    assert events.count("consent") == 1 and events[-1] == "session_ended"


def _echo_worker(conn, spec, browser) -> None:
    """A stand-in for the worker body: says who it runs, echoes one message back, then exits."""
    conn.send(("send", {"participant": spec.participant, "browser": browser}))
    conn.send(("echo", conn.recv()))
    conn.send(("exit", {"status": "done"}))


def test_an_actor_connects_back_with_its_session_key_and_carries_the_worker_tuples(monkeypatch, tmp_path):

    monkeypatch.setattr(ray_worker, "run_worker", _echo_worker)
    key = secrets.token_bytes(ray_worker.AUTHKEY_BYTES)
    spec = WorkerSpec("P21", tmp_path, None, ())
    with Listener(("127.0.0.1", 0), authkey=key) as listener:
        actor = threading.Thread(
            target=ray_worker.SessionActor().run, args=(listener.address, key, spec, {"pad_id": "054c"})
        )
        actor.start()
        conn = listener.accept()
        assert conn.recv() == ("send", {"participant": "P21", "browser": {"pad_id": "054c"}})
        conn.send(("input", {"seq": 1}))
        assert conn.recv() == ("echo", ("input", {"seq": 1}))
        assert conn.recv() == ("exit", {"status": "done"})
        actor.join(10)


def test_an_actor_with_another_key_is_refused(tmp_path):

    spec = WorkerSpec("P21", tmp_path, None, ())
    errors: list[BaseException] = []

    def wrong_key() -> None:
        try:
            ray_worker.SessionActor().run(listener.address, secrets.token_bytes(32), spec, {})
        except BaseException as exc:
            errors.append(exc)

    with Listener(("127.0.0.1", 0), authkey=secrets.token_bytes(32)) as listener:
        actor = threading.Thread(target=wrong_key)
        actor.start()
        with pytest.raises(AuthenticationError):
            listener.accept()
        actor.join(10)
    assert errors and isinstance(errors[0], AuthenticationError)
