"""A real ``coadapt serve`` on a free loopback port with a short protocol, and participants' links."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest

from coadapt_study.serve.server import invite
from coadapt_study.testing.ports import free_port

#: A short study: Task 1 only (2 trials of 1 s), one pre- and one post-questionnaire item, the
#: vibrotactile condition only (the pad must rumble), the post-questionnaire right after Task 1.
SHORT_SETS: tuple[str, ...] = (
    "tasks.task1.duration_s=1.0",
    "study.blocks.0.max_episodes=2",
    "study.blocks.0.questionnaire_after=post_task2",
    "study.blocks.1.selected_only=true",
    "study.pre_questionnaire.items=[{id: prior_joystick_use, type: likert, group: prior_experience, "
    "text: 'How often have you used a game controller before today?', "
    "anchors: [Never, Rarely, Sometimes, Often, Very often]}]",
    "study.post_questionnaire.items=[{id: task_difficulty, type: likert, group: difficulty, "
    "text: 'The tasks were difficult to perform.', anchors: [Strongly disagree, Disagree, "
    "Neither agree nor disagree, Agree, Strongly agree]}]",
    "study.conditions=[{id: vibrotactile_visual, label: vibrotactile + visual, vibrotactile: true, cap: 5}]",
)


@dataclass
class Server:
    """A running server: its base URL, data folder, the admin token it printed, its --set items."""

    base: str
    data: Path
    admin_token: str
    sets: tuple[str, ...]
    proc: subprocess.Popen

    def link(self, participant: str) -> str:
        return invite(self.data, participant, None, self.sets, self.base)


def start_server(
    data: Path, sets: tuple[str, ...], log: Path, extra: tuple[str, ...] = (), startup_s: float = 60.0
) -> Server:
    port = free_port()
    args = [sys.executable, "-m", "coadapt_study", "serve", "--data", str(data), "--port", str(port), *extra]
    for item in sets:
        args += ["--set", item]
    out = log.open("w")
    proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env={**os.environ})
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + startup_s
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if httpx.get(f"{base}/healthz", timeout=1).text == "ok":
                break
        except httpx.HTTPError:
            time.sleep(0.2)
    else:
        proc.kill()
        raise RuntimeError(f"coadapt serve did not start: {log.read_text()}")
    admin = next(line.split("token=")[1] for line in log.read_text().splitlines() if "token=" in line)
    return Server(base, data, admin.strip(), sets, proc)


@pytest.fixture()
def server(tmp_path: Path) -> Iterator[Server]:
    srv = start_server(tmp_path / "participants", SHORT_SETS, tmp_path / "serve.log")
    yield srv
    srv.proc.terminate()
    try:
        srv.proc.wait(30)
    except subprocess.TimeoutExpired:
        srv.proc.kill()
