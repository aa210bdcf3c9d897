"""A server killed with ``kill -9`` loses at most the trial in flight: when the participant opens the
same link on the restarted server, the session continues after the last completed trial, without asking
consent, the controller check or the answered questions again. The participant is the synthetic one over
the WebSocket (:mod:`coadapt_study.serve.client`)."""

from __future__ import annotations

import os
import signal
import threading
import time

from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.readers import read_episodes, read_events, read_manifest
from coadapt_study.serve.client import synthetic_client
from tests.serve.conftest import SHORT_SETS, start_server

SETS = (
    *(s for s in SHORT_SETS if not s.startswith("study.blocks.0.max_episodes")),
    "study.blocks.0.max_episodes=3",
)


def test_a_server_killed_mid_session_resumes_the_participant_after_the_last_completed_trial(tmp_path):
    data = tmp_path / "participants"
    protocol = ProtocolSource.of(None, SETS).load()
    first = start_server(data, SETS, tmp_path / "serve1.log")
    link = first.link("P21")
    folder = data / "P21"

    thread = threading.Thread(target=lambda: synthetic_client(link, protocol).run(timeout_s=180), daemon=True)
    thread.start()
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:  # the first trial recorded, the second on its way
        if (folder / "episodes.csv").exists() and len(read_episodes(folder)) >= 1:
            break
        time.sleep(0.2)
    time.sleep(1.5)
    os.kill(first.proc.pid, signal.SIGKILL)
    first.proc.wait(10)
    thread.join(60)
    done_before = read_episodes(folder)
    assert list(done_before["episode"]) in ([1], [1, 2])
    assert read_manifest(folder).get("status") != "completed"

    second = start_server(data, SETS, tmp_path / "serve2.log")
    try:
        old_link = link.replace(first.base, second.base)
        stats = synthetic_client(old_link, protocol).run(timeout_s=180)
    finally:
        second.proc.terminate()
        second.proc.wait(30)
    assert "complete" in stats.end_text
    assert "consent" not in stats.pages and "pad_check" not in stats.pages
    assert not any(p.startswith("pre_") for p in stats.pages)  # answered before the crash
    episodes = read_episodes(folder)
    human = episodes[episodes["phase"] == "human"]
    assert sorted(human["episode"]) == [1, 2, 3]  # each trial once: the one in flight was redone
    events = [e["event"] for e in read_events(folder)]
    assert "block_resumed" in events and events.count("consent") == 1
    assert read_manifest(folder)["status"] == "completed"
