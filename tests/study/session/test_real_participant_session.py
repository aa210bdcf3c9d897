"""End to end, the configuration a real participant sits in: the PS4 pad, the display on, paced.

SDL's virtual DualShock 4 stands in for the pad and a thread stands in for the person holding it: the
right stick pushed forward all along, and on every page d-pad ◀ then ✕ (agree to the consent form, pick a
point on each scale, go on, submit, start each episode). The display window is open on SDL's dummy video
driver, the session is paced by an accelerated wall clock, and one frame is saved as a screenshot.
Afterwards every file the session wrote is read back.
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MUJOCO_GL", "egl")

import threading
from pathlib import Path

import numpy as np
import pygame
import pytest
import yaml
from stable_baselines3 import PPO

from coadapt_study.human.devices.virtual import VirtualPad
from coadapt_study.protocol import load_protocol
from coadapt_study.recording.readers import (
    read_episodes,
    read_events,
    read_manifest,
    read_questionnaires,
    read_steps,
)
from coadapt_study.study.participants import Registry
from coadapt_study.study.session.pacing import Pacing
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_short_protocol

RIGHT_Y, CROSS, DPAD_LEFT = 3, 0, 13
#: The accelerated clock: the paced session runs this many times faster than real time.
SPEED = 4.0
STICK = -0.7  # pushed forward: (0.7 - 0.08) / 0.92 of full scale = 67.4 N


class PadHolder:
    """A person at the pad: the right stick held forward; d-pad ◀ then ✕, each tapped for ``tap_s``."""

    def __init__(self, pad: VirtualPad, tap_s: float = 0.05) -> None:
        self.pad = pad
        self.tap_s = tap_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        self.pad.set_axis(RIGHT_Y, STICK)
        while not self._stop.is_set():
            for button in (DPAD_LEFT, CROSS):
                self.pad.set_button(button, True)
                self._stop.wait(self.tap_s)
                self.pad.set_button(button, False)
                self._stop.wait(self.tap_s)

    def __enter__(self) -> PadHolder:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def _protocol(folder: Path) -> Path:
    """The short protocol with the vibrotactile condition first in line (the pad must rumble)."""
    path = write_short_protocol(folder, episodes=(2, 2, 2), duration_s=1.0)
    data = yaml.safe_load(path.read_text())
    data["study"]["conditions"][1]["cap"] = 1  # visual: one place, taken by P50 below
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_pad_participant_with_the_display_on_runs_a_whole_session(tmp_path, virtual_pad) -> None:
    protocol = _protocol(tmp_path / "protocols")
    data = tmp_path / "participants"
    registry = Registry(data)
    from coadapt_study.recording.recorder import utc_now_iso
    from coadapt_study.study.participants import RegistryEntry

    registry.upsert(RegistryEntry("P50", "visual", "completed", 1, utc_now_iso()))  # visual is now full
    shot = tmp_path / "shots" / "task.png"
    opts = SessionOptions(
        participant="P01", protocol_path=protocol, device="ps4", data=data, display=True,
        screenshot=shot, pacing=Pacing.accelerated(SPEED),
    )  # fmt: skip
    terminal = Terminal(echo=False)  # nothing is typed: consent and answers come through the pad
    with PadHolder(virtual_pad):
        result = run_session(opts, terminal)

    # the session ran both default blocks with the pad's press, and scored them
    assert result.condition == "vibrotactile_visual"
    assert [b.task for b in result.blocks] == [1, 2]
    folder = data / "P01"
    manifest = read_manifest(folder)
    assert manifest["device"] == "ps4" and manifest["status"] == "completed"
    episodes = read_episodes(folder)
    assert sorted(zip(episodes["task"], episodes["phase"], episodes["episode"], strict=True)) == [
        (1, "human", 1), (1, "human", 2), (1, "test", 1), (2, "human", 1), (2, "human", 2), (2, "test", 1),
    ]  # fmt: skip
    for row in episodes.itertuples():
        steps = read_steps(folder, row.task, row.phase, row.episode)
        assert len(steps) == row.steps == 50  # 1 s at 50 Hz
        if row.phase == "human":
            # the stick's 67.4 N arrives one tick late (the unit delay), then stays; where the AI's own
            # press leaves less room below the 300 N action bound, only what fits is added
            human, ai = steps["f_human_n"].to_numpy()[1:], steps["f_ai_n"].to_numpy()[1:]
            room = np.minimum(67.4, 300.0 - ai)
            assert human == pytest.approx(room, abs=0.2)
            assert steps["f_human_n"].iloc[0] == 0.0 and row.f_human_mean_n > 40.0
        else:
            assert (steps["f_human_n"] == 0.0).all()  # the test episode is the robot alone
    # every checkpoint loads as a plain SB3 PPO model
    for task in (1, 2):
        for ep in (1, 2):
            model = PPO.load(folder / "models" / f"task{task}_ep{ep:03d}.zip", device="cpu")
            assert model.n_steps == 50
    # the pad rumbled (eq. 13 of the force error) in this vibrotactile condition
    assert len(virtual_pad.rumble_log) > 0 and any(low > 0 for low, _ in virtual_pad.rumble_log)
    study = load_protocol(protocol).study
    answers = read_questionnaires(folder)
    for q in (study.pre_questionnaire, study.post_questionnaire):
        rows = answers[answers["questionnaire"] == q.id].set_index("item")
        assert set(rows.index) == set(q.item_ids)  # optional items recorded as skipped
        for item in q.items:
            if item.type == "likert":  # ◀ picks the middle point first, each further ◀ one lower
                assert 1 <= int(rows.loc[item.id, "value"]) <= 3, item.id
    events = read_events(folder)
    names = [e["event"] for e in events]
    assert names.count("consent") == 1 and "screenshot_saved" in names
    pacing = [e for e in events if e["event"] == "pacing"]
    assert len(pacing) == 4 and all(e["ticks"] == 50 for e in pacing)
    assert all(0 <= e["late_ticks"] <= e["ticks"] for e in pacing)
    assert sum(e["frames_drawn"] for e in pacing) > 0
    assert registry.get("P01").status == "completed"
    # the screenshot is the participant's window: the scene on the left, the panel on the right
    image = pygame.surfarray.array3d(pygame.image.load(str(shot)))
    assert image.shape[:2] == (1280, 720) and np.std(image) > 10
