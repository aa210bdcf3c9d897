"""A person at the keyboard goes through every participant page of a session in the (dummy) window.

A background thread plays the participant: it posts ◀ (left) and Enter key events to the window, which on
every page gives a valid answer (consent: focus "I agree", confirm; a Likert item: the middle point; a
choice: the first option; optional free text: skipped; info, review and start pages: confirm).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import threading
import time
from pathlib import Path

import pytest

from coadapt_study.errors import ConsentError
from coadapt_study.human.devices.base import pygame_with_events
from coadapt_study.recording.readers import read_events, read_questionnaires
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_short_protocol


class KeyPresser(threading.Thread):
    """Posts ◀ then Enter every ``period_s`` until stopped (SDL's event queue is thread-safe)."""

    def __init__(self, period_s: float = 0.05) -> None:
        super().__init__(daemon=True)
        self.period_s = period_s
        self.stop = threading.Event()
        self.pg = pygame_with_events()

    def run(self) -> None:
        pg = self.pg
        while not self.stop.is_set():
            for key in (pg.K_LEFT, pg.K_RETURN):
                pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=0, unicode="", scancode=0))
            time.sleep(self.period_s)


def test_keyboard_participant_answers_consent_questionnaires_and_starts_episodes_in_the_window(
    tmp_path: Path,
) -> None:
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(1, 1, 1))
    shots = tmp_path / "shots"
    opts = SessionOptions(
        participant="P05", protocol_path=protocol, device="keyboard", data=tmp_path / "data",
        screenshot_dir=shots,
    )  # fmt: skip
    presser = KeyPresser()
    presser.pg.event.clear()
    presser.start()
    try:
        result = run_session(opts, Terminal(echo=False))
    finally:
        presser.stop.set()
        presser.join()
    assert [b.task for b in result.blocks] == [1, 2]
    answers = read_questionnaires(result.folder, history=True)
    pre = dict(zip(answers.loc[answers["questionnaire"] == "pre", "item"], answers["value"], strict=False))
    assert pre["prior_joystick_use"] == "3" and pre["age_band"] == "18-24"  # middle point, first option
    post = answers[answers["questionnaire"] == "post_task2"]
    likert = post[~post["item"].str.startswith("comments")]
    assert len(likert) and set(likert["value"]) == {"3"}
    events = [e["event"] for e in read_events(result.folder)]
    assert events.count("episode_started") == 4  # 1 human + 1 test episode per task
    names = {p.stem for p in shots.glob("*.png")}
    assert {
        "consent",
        "instructions",
        "pre_review",
        "start_task1",
        "task1_start",
        "break_before_task2",
    } <= names


class DeclinePresser(KeyPresser):
    """Posts ▶ (focus "I do not agree") then Enter."""

    def run(self) -> None:
        pg = self.pg
        while not self.stop.is_set():
            for key in (pg.K_RIGHT, pg.K_RETURN):
                pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=0, unicode="", scancode=0))
            time.sleep(self.period_s)


def test_declining_on_the_consent_page_records_nothing(tmp_path: Path) -> None:
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(1, 1, 1))
    data = tmp_path / "data"
    presser = DeclinePresser()
    presser.pg.event.clear()
    presser.start()
    try:
        with pytest.raises(ConsentError, match="not given"):
            run_session(
                SessionOptions(participant="P06", protocol_path=protocol, device="keyboard", data=data),
                Terminal(echo=False),
            )
    finally:
        presser.stop.set()
        presser.join()
    assert not (data / "P06").exists()
