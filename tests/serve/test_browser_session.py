"""End to end in a real browser: Debian's chromium, driven by Playwright, runs a short study session
against ``coadapt serve``: consent, the pad check with its vibration check, one pre-questionnaire item,
the training, two Task 1 trials, the post-questionnaire item, the end page.

The pad is injected: an init script replaces ``navigator.getGamepads`` with one DualShock-like pad whose
stick and buttons the test sets, and whose ``vibrationActuator.playEffect`` records every call. The test
then holds the captured rumble against eq. 13 of the force errors the server recorded, and runs
``coadapt analyze`` on the data. With ``COADAPT_SCREENSHOTS=DIR`` every page is saved as a PNG (the docs'
pictures come from this).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.readers import read_episodes, read_events, read_manifest, read_steps
from tests.serve.conftest import SHORT_SETS, Server, start_server

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]  # fmt: skip

#: The pad the page sees: a standard-mapping DualShock 4 whose state window.__pad holds.
PAD_SCRIPT = """
(() => {
  const buttons = Array.from({length: 17}, () => ({pressed: false, touched: false, value: 0}));
  window.__pad = {axes: [0, 0, 0, 0], buttons};
  window.__rumbles = [];
  const actuator = {
    type: "dual-rumble", effects: ["dual-rumble", "trigger-rumble"],
    playEffect(type, params) {
      window.__rumbles.push({type, ...params});
      return Promise.resolve("complete");
    },
    reset() { return Promise.resolve("complete"); },
  };
  const pad = {
    id: "Wireless Controller (STANDARD GAMEPAD Vendor: 054c Product: 09cc)", index: 0, connected: true,
    mapping: "standard", get axes() { return window.__pad.axes.slice(); },
    get buttons() { return window.__pad.buttons.map((b) => ({...b})); },
    get timestamp() { return performance.now(); }, vibrationActuator: actuator,
  };
  navigator.getGamepads = () => [pad, null, null, null];
})();
"""

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium")


def _page_id(page) -> str:
    return page.locator("#page").get_attribute("data-page-id") or ""


def _wait_page(page, page_id: str, timeout_ms: float = 60_000) -> None:
    page.wait_for_function(
        "id => { const p = document.querySelector('#page'); return p.dataset.pageId === id && !p.hidden; }",
        arg=page_id, timeout=timeout_ms,
    )  # fmt: skip


def _tap(page, button: int) -> None:
    """Press and release a pad button, each held for three input ticks."""
    page.evaluate(f"window.__pad.buttons[{button}].pressed = true")
    page.wait_for_timeout(80)
    page.evaluate(f"window.__pad.buttons[{button}].pressed = false")
    page.wait_for_timeout(80)


class Shots:
    def __init__(self, page) -> None:
        self.page = page
        folder = os.environ.get("COADAPT_SCREENSHOTS")
        self.folder = Path(folder) if folder else None

    def __call__(self, name: str) -> None:
        if self.folder is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
            self.page.screenshot(path=str(self.folder / f"{name}.png"))


def test_a_browser_with_a_pad_runs_a_short_session_and_its_rumble_follows_eq_13(
    server: Server, tmp_path
) -> None:
    from playwright.sync_api import sync_playwright

    link = server.link("P21")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
        # the test's own wait predicates are evaluated as strings, which the page's CSP refuses
        page = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
        page.add_init_script(PAD_SCRIPT)
        page.goto(link)
        shot = Shots(page)

        # the page says it waits until the session's worker sends its first page (a worker takes seconds
        # to start); consent: the protocol's text, agreed by mouse
        assert page.locator("#waiting").is_visible()
        _wait_page(page, "consent")
        assert page.locator("#waiting").is_hidden()
        consent = (Path("protocols") / "consent-v1.md").read_text().splitlines()[0].lstrip("# ").strip()
        assert consent in page.locator("#page").inner_text()
        assert not (server.data / "P21").exists()  # nothing is recorded before consent
        shot("consent")
        page.get_by_role("button", name="I agree").click()

        # pad check (found, can rumble), then the vibration check: a pattern plays, answered by the pad
        _wait_page(page, "pad_check")
        page.wait_for_function("document.querySelector('.padstatus').innerText.includes('Controller found')")
        shot("pad_check")
        _tap(page, 0)
        _wait_page(page, "rumble_check")
        page.wait_for_function("window.__rumbles.length >= 3")
        shot("rumble_check")
        _tap(page, 14)  # d-pad left: "Yes, I felt it"
        _tap(page, 0)

        # instructions by keyboard; the one pre item: pad d-pad right selects the middle point, Enter
        # confirms; on the review, Escape goes back to the item, Enter returns, the mouse submits
        _wait_page(page, "instructions")
        shot("instructions")
        page.keyboard.press("Enter")
        _wait_page(page, "pre_01_prior_joystick_use")
        _tap(page, 15)
        page.wait_for_selector("#page button.selected")
        shot("questionnaire_item")
        page.keyboard.press("Enter")
        _wait_page(page, "pre_review")
        page.keyboard.press("Escape")
        _wait_page(page, "pre_01_prior_joystick_use")
        assert page.locator("#page button.selected").inner_text() == "Sometimes"
        page.keyboard.press("Enter")
        _wait_page(page, "pre_review")
        shot("questionnaire_review")
        page.get_by_role("button", name="Submit answers").click()

        # training (the feedback demonstration rumbles through the sweep), the start of Task 1
        _wait_page(page, "training")
        shot("training")
        page.keyboard.press("Enter")
        _wait_page(page, "feedback_demo")
        page.wait_for_function(
            "document.querySelector('#page').innerText.includes('That was the whole range')", timeout=60_000
        )
        shot("feedback_demo")
        page.keyboard.press("Enter")
        _wait_page(page, "start_task1")
        shot("start_task1")
        page.keyboard.press("Enter")

        # two trials: ✕ starts each; the stick is held at -0.7 (67 N after the dead zone)
        page.evaluate("window.__pad.axes[3] = -0.7")
        for trial in (1, 2):
            page.wait_for_function("window.__coadapt.prompt === 'Press ✕ to start'", timeout=60_000)
            page.wait_for_timeout(300)
            if trial == 2:
                shot("task_start")
            _tap(page, 0)
            page.wait_for_timeout(600)
            if trial == 1:
                shot("task_running")
                # ≥ 30 fps is held as the page's drawing budget: the 95th percentile of a frame's drawing
                # time within 1/30 s. The frames the browser delivers per second depend on the machine's
                # load as well (a headless chromium starved by a loaded CI machine drops animation frames
                # whatever the page does); they are printed, and must show the canvas being redrawn.
                page.wait_for_function(
                    "window.__coadapt.fpsWindows >= 1 && window.__coadapt.drawMs.length >= 20"
                )
                fps, cost = page.evaluate("[window.__coadapt.fps, window.__coadapt.drawMs]")
                assert float(np.quantile(cost, 0.95)) < 1000.0 / 30.0, (
                    f"a frame takes {max(cost):.1f} ms to draw"
                )
                assert fps > 0.0
                print(
                    f"task screen: {fps:.0f} frames/s delivered, drawing p95 {np.quantile(cost, 0.95):.2f} ms"
                )
            if trial == 1:
                page.wait_for_timeout(900)
                shot("task_learning")

        # the post-questionnaire item and the end page
        _wait_page(page, "post_task2_01_task_difficulty", timeout_ms=90_000)
        page.get_by_role("button", name="Agree", exact=True).click()
        page.get_by_role("button", name="Review ✕").click()
        _wait_page(page, "post_task2_review")
        page.get_by_role("button", name="Submit answers").click()
        _wait_page(page, "end")
        shot("end")
        assert "complete" in page.locator("#page").inner_text()
        rumbles = page.evaluate("window.__rumbles")
        browser.close()

    folder = server.data / "P21"
    manifest = read_manifest(folder)
    assert (
        manifest["transport"] == "web" and manifest["device"] == "web" and manifest["status"] == "completed"
    )
    assert manifest["rumble_capable"] is True and manifest["rumble_felt"] is True
    assert "Chrome" in manifest["user_agent"] and "054c" in manifest["pad_id"]
    assert manifest["latency"]["ticks"] == 100 and manifest["latency"]["rtt_ms"]["p95"] < 150

    # every agent tick's rumble reached playEffect, in order, with the eq. 13 intensity of the force
    # error the server recorded at that tick (rumble_low_weight = 1: strongMagnitude is the intensity)
    feedback = ProtocolSource.of(None, server.sets).load().human.feedback
    captured = np.array([r["strongMagnitude"] for r in rumbles if r["type"] == "dual-rumble"])
    episodes = read_episodes(folder)
    human = episodes[episodes["phase"] == "human"].sort_values("episode")
    assert list(human["episode"]) == [1, 2]
    for row in human.itertuples():
        steps = read_steps(folder, row.task, row.phase, row.episode)
        expected = np.array([vibrotactile_intensity(e, feedback) for e in steps["force_error_n"]])
        assert len(expected) == 50 and expected.max() > 0.0
        starts = [
            k for k in range(len(captured) - 49) if np.allclose(captured[k : k + 50], expected, atol=1e-9)
        ]
        assert starts, f"episode {row.episode}: its 50 eq. 13 intensities are not among the playEffect calls"
        # the participant's press (the stick at -0.7 = 67.4 N) was applied, one tick late
        assert steps["f_human_n"].iloc[0] == 0.0 and steps["f_human_n"].iloc[10:].max() > 60.0

    ticks = (folder / "web_ticks.csv").read_text().splitlines()
    assert len(ticks) == 1 + 100
    events = [e["event"] for e in read_events(folder)]
    assert events.index("consent") < events.index("questionnaire_started") and events[-1] == "session_ended"

    out = subprocess.run(
        [sys.executable, "-m", "coadapt_study", "analyze", "--data", str(server.data),
         "--out", str(tmp_path / "an")],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "1 participant(s)" in out.stdout
    screening = [
        json.loads(x) for x in (server.data / "_online" / "screening.jsonl").read_text().splitlines()
    ]
    assert screening == [{**screening[0], "participant": "P21", "passed": True}]


def _to_task1(page) -> None:
    """Consent, pad and vibration checks, the pre item, training: up to the Task 1 start page, confirmed."""
    _wait_page(page, "consent")
    page.get_by_role("button", name="I agree").click()
    _wait_page(page, "pad_check")
    page.wait_for_function("document.querySelector('.padstatus').innerText.includes('Controller found')")
    _tap(page, 0)
    _wait_page(page, "rumble_check")
    page.wait_for_function("window.__rumbles.length >= 3")
    _tap(page, 14)
    _tap(page, 0)
    _wait_page(page, "instructions")
    page.keyboard.press("Enter")
    _wait_page(page, "pre_01_prior_joystick_use")
    _tap(page, 15)
    page.wait_for_selector("#page button.selected")
    page.keyboard.press("Enter")
    _wait_page(page, "pre_review")
    page.get_by_role("button", name="Submit answers").click()
    _wait_page(page, "training")
    page.keyboard.press("Enter")
    _wait_page(page, "feedback_demo")
    page.wait_for_function(
        "document.querySelector('#page').innerText.includes('That was the whole range')", timeout=60_000
    )
    page.keyboard.press("Enter")
    _wait_page(page, "start_task1")
    page.keyboard.press("Enter")


def _start_trial(page) -> None:
    """Wait for the trial's start prompt (a page in between is confirmed with Enter) and press ✕."""
    page.wait_for_function(
        "window.__coadapt.prompt === 'Press ✕ to start' || "
        "(document.querySelector('#page').dataset.pageId === 'start_task1' && "
        "!document.querySelector('#page').hidden)",
        timeout=90_000,
    )
    if _page_id(page) == "start_task1" and page.locator("#page").is_visible():
        page.keyboard.press("Enter")
        page.wait_for_function("window.__coadapt.prompt === 'Press ✕ to start'", timeout=60_000)
    page.wait_for_timeout(300)
    _tap(page, 0)


#: The reload test's protocol: the short session with 3 s trials, so that a reload made as soon as the
#: server has started trial 2 lands inside it however loaded the machine is.
RELOAD_SETS = (
    *(x for x in SHORT_SETS if not x.startswith("tasks.task1.duration_s")),
    "tasks.task1.duration_s=3.0",
)


def _wait_started(folder: Path, session: int, episode: int, timeout_s: float = 60.0) -> None:
    """Until the server has logged the start of human ``episode`` in ``session`` (events.jsonl)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if (folder / "events.jsonl").exists() and any(
            e["event"] == "episode_started"
            and e["phase"] == "human"
            and (e["session"], e["episode"]) == (session, episode)
            for e in read_events(folder)
        ):
            return
        time.sleep(0.05)
    raise AssertionError(f"trial {episode} of session {session} did not start within {timeout_s:.0f} s")


def test_a_reload_mid_task_1_resumes_on_the_same_link_and_redoes_the_trial_in_flight(tmp_path) -> None:
    from playwright.sync_api import sync_playwright

    server = start_server(tmp_path / "participants", RELOAD_SETS, tmp_path / "serve.log")
    link = server.link("P22")
    folder = server.data / "P22"
    ticks = round(3.0 * ProtocolSource.of(None, RELOAD_SETS).load().learning.agent_rate_hz)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
            page = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
            page.add_init_script(PAD_SCRIPT)
            page.goto(link)
            _to_task1(page)
            page.evaluate("window.__pad.axes[3] = -0.7")
            _start_trial(page)  # trial 1 runs to its end and is recorded
            page.wait_for_function("window.__coadapt.prompt === 'Episode running'", timeout=30_000)
            page.wait_for_function("window.__coadapt.prompt === 'Press ✕ to start'", timeout=90_000)
            assert list(read_episodes(folder)["episode"]) == [1]
            _start_trial(page)
            _wait_started(folder, 1, 2)  # trial 2 runs on the server: the reload cuts it
            page.reload()
            assert page.url == link  # the same token
            _start_trial(page)  # the resumed session asks no consent or check again: straight to Task 1
            # the resumed session (a new session number) shows how to answer once before its first
            # questionnaire, as any session does
            page.wait_for_function(
                "['instructions', 'post_task2_01_task_difficulty'].includes("
                "document.querySelector('#page').dataset.pageId) && !document.querySelector('#page').hidden",
                timeout=90_000,
            )
            if _page_id(page) == "instructions":
                page.keyboard.press("Enter")
            _wait_page(page, "post_task2_01_task_difficulty")
            page.get_by_role("button", name="Agree", exact=True).click()
            page.get_by_role("button", name="Review ✕").click()
            _wait_page(page, "post_task2_review")
            page.get_by_role("button", name="Submit answers").click()
            _wait_page(page, "end")
            browser.close()
    finally:
        server.proc.terminate()
        server.proc.wait(30)

    manifest = read_manifest(folder)
    assert manifest["status"] == "completed" and manifest["transport"] == "web"
    episodes = read_episodes(folder)
    human = episodes[episodes["phase"] == "human"]
    assert sorted(human["episode"]) == [1, 2]  # each trial recorded once: the one in flight was redone
    for row in human.itertuples():
        assert len(read_steps(folder, row.task, row.phase, row.episode)) == ticks
    records = read_events(folder)
    events = [e["event"] for e in records]
    assert events.count("consent") == 1 and "session_interrupted" in events and "block_resumed" in events
    # trial 2 began, the reload cut it, and the resumed session (session 2) ran it again
    human_starts = [e for e in records if e["event"] == "episode_started" and e["phase"] == "human"]
    assert [(e["session"], e["episode"]) for e in human_starts] == [(1, 1), (1, 2), (2, 2)]
    assert events.count("session_ended") == 1
