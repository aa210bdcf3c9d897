"""A headless synthetic session with the participant pages, screenshots and the Rerun recording.

One session (short protocol: 1 s episodes, one episode per block) runs with ``--display --screenshot-dir D
--rerun-save D/s.rrd``; the tests check the PNGs, read the recording back with the ``rerun`` CLI and check
that a session without the flags never imports the Rerun SDK.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from coadapt_study.recording.readers import read_episodes, read_events, read_questionnaires
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_short_protocol

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def session(tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("pages")
    protocol = write_short_protocol(base / "protocols", episodes=(1, 1, 1))
    shots = base / "shots"
    opts = SessionOptions(
        participant="P01", protocol_path=protocol, device="synthetic", data=base / "data", display=True,
        screenshot_dir=shots, rerun_save=shots / "s.rrd",
    )  # fmt: skip
    term = Terminal(echo=False)
    result = run_session(opts, term)
    return {"base": base, "shots": shots, "result": result, "term": term, "protocol": protocol}


def _rerun(args: list[str], tmp: Path) -> subprocess.CompletedProcess:
    from coadapt_study.live.rerun_view import private_viewer_config, rerun_executable

    env = {**os.environ, **private_viewer_config(tmp / "rerun-config")}  # no usage data from the CLI either
    return subprocess.run([rerun_executable(), *args], env=env, capture_output=True, text=True, timeout=120)


def _non_blank(path: Path) -> bool:
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    return img.std() > 10.0


def test_screenshots_of_consent_and_questionnaire_pages_are_written_and_not_blank(session) -> None:
    shots = session["shots"]
    names = {p.stem for p in shots.glob("*.png")}
    assert {"consent", "instructions", "pre_review", "post_task2_review", "task1", "task2"} <= names
    items = sorted(n for n in names if n.startswith("pre_0"))
    assert len(items) == 5  # one page per pre-questionnaire item
    for name in ["consent", *items[:2], "task1"]:
        assert _non_blank(shots / f"{name}.png"), name
        assert Image.open(shots / f"{name}.png").size == (1280, 720)


def test_the_synthetic_participant_answered_through_the_pages(session) -> None:
    folder = session["result"].folder
    answers = read_questionnaires(folder, history=True)
    pre = answers[answers["questionnaire"] == "pre"]
    assert list(pre["item"]) == [
        "prior_joystick_use", "prior_video_games", "prior_robot_interaction", "age_band", "gender",
    ]  # fmt: skip
    log = "\n".join(session["term"].log)
    assert "[page pre_01_prior_joystick_use]" in log and "[page consent]" in log
    assert "## " not in log  # the mirror shows rendered text, not raw Markdown
    assert any(e["event"] == "consent" and e["given"] for e in read_events(folder))


def test_rerun_recording_verifies_and_holds_force_and_press_entities(session, tmp_path) -> None:
    rrd = session["shots"] / "s.rrd"
    assert rrd.stat().st_size > 0
    verify = _rerun(["rrd", "verify", str(rrd)], tmp_path)
    assert verify.returncode == 0, verify.stderr
    printed = _rerun(["rrd", "print", str(rrd)], tmp_path)
    assert printed.returncode == 0, printed.stderr
    for entity in ("/force/measured", "/force/reference", "/press/human", "/press/ai", "/stiffness/z",
                   "/feedback/rumble", "/feedback/dominance", "/reward/total", "/session/markers",
                   "/scene/camera"):  # fmt: skip
        assert entity in printed.stdout, entity
    # one /force/measured value per agent tick of the human episodes (the channel's ticks), none lost
    rows = sum(
        int(m.group(1))
        for m in re.finditer(
            r"with (\d+) rows .* - /force/measured - data columns: \[Scalars:scalars\]", printed.stdout
        )
    )
    episodes = read_episodes(session["result"].folder)
    assert rows == int(episodes.loc[episodes["phase"] == "human", "steps"].sum()) > 0


def test_a_session_without_the_flags_never_imports_rerun(tmp_path) -> None:
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(1, 1, 1))
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from coadapt_study.study.session.run import SessionOptions, run_session\n"
        "from coadapt_study.study.terminal import Terminal\n"
        f"run_session(SessionOptions(participant='P02', protocol_path=Path({str(protocol)!r}), "
        f"data=Path({str(tmp_path / 'data')!r})), Terminal(echo=False))\n"
        "print('rerun' in sys.modules, 'coadapt_study.live.rerun_view' in sys.modules)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "False False"
