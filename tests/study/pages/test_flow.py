"""Questionnaire pages in the participant window, driven by SDL's virtual PS4 pad, the keyboard and the mouse.

The page flow runs synchronously; whenever it waits for input it calls its ``sleep``, which here plays
the participant's next action (press or release a pad button, post a pygame key event, click).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from collections.abc import Callable, Iterator
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.display.window import StudyDisplay
from coadapt_study.human.devices.base import pygame_with_events
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.protocol.loader import default_protocol_path, load_protocol, shipped_protocol
from coadapt_study.protocol.study import Questionnaire
from coadapt_study.recording.readers import read_events, read_questionnaires
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.sim.scene import build_scene
from coadapt_study.study.pages.flow import PageFlow, ScreenshotSink
from coadapt_study.study.pages.mirror import PageMirror
from coadapt_study.study.terminal import Terminal

#: The labels of a 5-point agreement scale (a protocol names its own).
AGREE = ["Strongly disagree", "Disagree", "Neutral", "Agree", "Strongly agree"]
Q = Questionnaire.model_validate(
    {
        "id": "pre",
        "title": "Before the experiment",
        "instructions": "A few questions.",
        "items": [
            {
                "id": "comfortable",
                "type": "likert",
                "text": "I feel comfortable with game pads.",
                "anchors": AGREE,
            },
            {
                "id": "age_band",
                "type": "choice",
                "optional": True,
                "text": "Age",
                "options": ["18-24", "25-34"],
            },
            {"id": "trusted_robot", "type": "likert", "text": "I trust robots.", "anchors": AGREE},
            {"id": "comments", "type": "free_text", "optional": True, "text": "Comments?"},
        ],
    }
)
CROSS, CIRCLE, DPAD_RIGHT, LEFT_X = 0, 1, 14, 0


@pytest.fixture(scope="module")
def display() -> Iterator[StudyDisplay]:
    protocol = load_protocol(default_protocol_path())
    scene = build_scene(protocol.robot, protocol.scene)
    with StudyDisplay(scene.model, 1280, 720, headless=True, render_scale=0.25) as d:
        yield d


@pytest.fixture
def pad() -> Iterator:
    """SDL's virtual DualShock 4, attached for one test (no real pad may be present)."""
    from coadapt_study.human.devices.virtual import VirtualPad

    pg = pygame_with_events()
    pg.event.pump()
    if pg.joystick.get_count():
        pytest.skip("a joystick is attached: this test needs a machine without game pads")
    with VirtualPad() as virtual:
        pg.event.pump()
        yield virtual
    pg.event.pump()


@pytest.fixture
def rec(tmp_path: Path) -> ParticipantRecorder:
    r = ParticipantRecorder(tmp_path, "P01", 1, "visual_only")
    r.create({})
    return r


class Script:
    """Plays one action each time the flow waits for input; fails the test if the actions run out."""

    def __init__(self, actions: list[Callable[[], None]]) -> None:
        self.actions = list(actions)
        self.idle = 0

    def __call__(self, _seconds: float) -> None:
        self.idle += 1
        if not self.actions:
            raise AssertionError("the flow still waits for input after the last scripted action")
        self.actions.pop(0)()


def recorder_fn(rec: ParticipantRecorder, qid: str) -> Callable[[str, object, bool], None]:
    def record(item: str, value, revised: bool) -> None:
        rec.answer(qid, item, value, revised=revised)
        if revised:
            rec.event("answer_changed", questionnaire=qid, item=item)

    return record


def test_virtual_pad_answers_goes_back_with_circle_and_the_change_supersedes(
    display, rec, pad, tmp_path
) -> None:

    def press(button: int) -> list[Callable[[], None]]:
        return [lambda: pad.set_button(button, True), lambda: pad.set_button(button, False)]

    def stick_right() -> list[Callable[[], None]]:
        return [lambda: pad.set_axis(LEFT_X, 0.9), lambda: pad.set_axis(LEFT_X, 0.0)]

    actions = [
        *press(DPAD_RIGHT), *press(DPAD_RIGHT), *press(CROSS),  # item 1: middle (3), then 4
        *press(CROSS),  # item 2 (optional choice): skipped
        *stick_right(), *press(CROSS),  # item 3: the stick selects the middle point, 3
        *press(CIRCLE),  # item 4: back to item 3, which shows 3
        *press(DPAD_RIGHT), *press(CROSS),  # change item 3 to 4
        *press(CROSS),  # item 4 (optional free text): skipped
        press(CROSS)[0],  # review: submit (the cursor starts on the submit button)
    ]  # fmt: skip
    script = Script(actions)
    term = Terminal(echo=False)
    with DualShockDevice(shipped_protocol().human.device.dualshock, 100.0) as device:
        flow = PageFlow(
            display, device, mirror=PageMirror(term), sleep=script,
            screenshots=ScreenshotSink(tmp_path / "shots"),
        )  # fmt: skip
        given = flow.questionnaire(Q, recorder_fn(rec, "pre"))
    assert given == {"comfortable": 4, "age_band": None, "trusted_robot": 4, "comments": None}
    history = read_questionnaires(rec.folder, history=True).fillna("")
    assert list(zip(history["item"], history["value"], strict=True)) == [
        ("comfortable", "4"), ("age_band", ""), ("trusted_robot", "3"), ("trusted_robot", "4"),
        ("comments", ""),
    ]  # fmt: skip
    last = read_questionnaires(rec.folder).fillna("")
    assert dict(zip(last["item"], last["value"], strict=True)) == {
        "comfortable": "4", "age_band": "", "trusted_robot": "4", "comments": "",
    }  # fmt: skip
    changed = [e for e in read_events(rec.folder) if e["event"] == "answer_changed"]
    assert [e["item"] for e in changed] == ["trusted_robot"]
    assert flow.visited == [
        "pre_01_comfortable", "pre_02_age_band", "pre_03_trusted_robot", "pre_04_comments",
        "pre_03_trusted_robot", "pre_04_comments", "pre_review",
    ]  # fmt: skip
    assert not script.actions
    shots = sorted(p.name for p in (tmp_path / "shots").iterdir())
    assert shots == [f"{page}.png" for page in sorted(set(flow.visited))]
    assert any("item 3 of 4" in line for line in term.log)


def test_keyboard_and_mouse_answer_type_text_and_change_an_answer_from_the_review(display, rec) -> None:
    pg = pygame_with_events()
    pg.event.clear()

    def key(k: int) -> Callable[[], None]:
        return lambda: pg.event.post(pg.event.Event(pg.KEYDOWN, key=k, mod=0, unicode="", scancode=0))

    def text(t: str) -> Callable[[], None]:
        return lambda: pg.event.post(pg.event.Event(pg.TEXTINPUT, text=t))

    flow_ref: list[PageFlow] = []

    def click(target: tuple) -> Callable[[], None]:
        def do() -> None:
            (hit,) = [h for h in flow_ref[0].drawn.hits if h.target == target]
            x, y, w, h = hit.rect
            pg.event.post(pg.event.Event(pg.MOUSEBUTTONDOWN, button=1, pos=(x + w // 2, y + h // 2)))

        return do

    actions = [
        key(pg.K_RIGHT), key(pg.K_RIGHT), key(pg.K_LEFT), key(pg.K_RETURN),  # item 1: 3
        key(pg.K_DOWN), key(pg.K_DOWN), key(pg.K_RETURN),  # item 2: "25-34"
        key(pg.K_RETURN),  # item 3: nothing chosen, refused
        click(("option", 4)), click(("next",)),  # item 3: 5 by mouse
        text("more breaks"), key(pg.K_BACKSPACE), key(pg.K_RETURN),  # item 4: "more break"
        key(pg.K_UP), key(pg.K_RETURN),  # review: the last item, change it
        text("s"), key(pg.K_RETURN),  # "more breaks", back to the review
        key(pg.K_RETURN),  # submit
    ]  # fmt: skip
    script = Script(actions)
    term = Terminal(echo=False)
    flow = PageFlow(display, None, mirror=PageMirror(term), sleep=script)
    flow_ref.append(flow)
    refused: list[str] = []
    original_show = flow._show

    def show(page) -> None:
        if getattr(page, "message", ""):
            refused.append(page.message)
        original_show(page)

    flow._show = show  # type: ignore[method-assign]
    given = flow.questionnaire(Q, recorder_fn(rec, "pre"))
    assert given == {"comfortable": 3, "age_band": "25-34", "trusted_robot": 5, "comments": "more breaks"}
    history = read_questionnaires(rec.folder, history=True).fillna("")
    assert list(zip(history["item"], history["value"], strict=True)) == [
        ("comfortable", "3"), ("age_band", "25-34"), ("trusted_robot", "5"), ("comments", "more break"),
        ("comments", "more breaks"),
    ]  # fmt: skip
    assert read_questionnaires(rec.folder).set_index("item").loc["comments", "value"] == "more breaks"
    assert any("choose an answer" in m for m in refused)
    assert not script.actions


def test_resumed_questionnaire_asks_only_the_unanswered_items_with_their_positions(display, rec) -> None:
    pg = pygame_with_events()
    pg.event.clear()

    def key(k: int) -> Callable[[], None]:
        return lambda: pg.event.post(pg.event.Event(pg.KEYDOWN, key=k, mod=0, unicode="", scancode=0))

    script = Script([key(pg.K_RIGHT), key(pg.K_RETURN), key(pg.K_RETURN), key(pg.K_RETURN)])
    flow = PageFlow(display, None, sleep=script)
    given = flow.questionnaire(Q, recorder_fn(rec, "pre"), answered={"comfortable", "age_band"})
    assert given == {"trusted_robot": 3, "comments": None}
    assert flow.visited == ["pre_03_trusted_robot", "pre_04_comments", "pre_review"]


def test_recorder_refuses_a_revision_of_an_item_never_answered(rec) -> None:
    from coadapt_study.errors import RecordingError

    with pytest.raises(RecordingError, match="revised before any answer"):
        rec.answer("pre", "comfortable", 3, revised=True)
    rec.answer("pre", "comfortable", 3)
    with pytest.raises(RecordingError, match="already answered"):
        rec.answer("pre", "comfortable", 4)


def test_analysis_loading_uses_the_last_answer(tmp_path) -> None:
    from coadapt_study.analysis.loading import _load_questionnaires

    r = ParticipantRecorder(tmp_path, "P02", 1, "visual_only")
    r.create({})
    r.answer("post", "trusted_robot", 2)
    r.answer("post", "trusted_robot", 5, revised=True)
    frame = _load_questionnaires(r.folder, "P02", [], "post")
    assert list(frame["value"]) == ["5"]
    assert isinstance(frame, pd.DataFrame)
