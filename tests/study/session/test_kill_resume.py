"""A session killed with SIGKILL at several moments resumes without losing anything completed."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.recording.readers import read_episodes, read_events, read_manifest, read_questionnaires
from coadapt_study.testing.protocols import write_scripted_device, write_short_protocol


def _cmd(protocol: Path, data: Path, device: tuple[str, ...], *extra: str) -> list[str]:
    return [
        sys.executable, "-m", "coadapt_study", "run", "--participant", "P07", "--task", "1", *device,
        "--data", str(data), "--protocol", str(protocol), "--seed", "11", *extra,
    ]  # fmt: skip


def _device(kind: str, folder: Path) -> tuple[str, ...]:
    """``synthetic`` (the persona may end the task early) or a scripted constant 35 N (never ends early)
    with the questionnaires answered from a file."""
    if kind == "synthetic":
        return ("--device", "synthetic")
    device, answers = write_scripted_device(folder)
    return ("--device", device, "--answers", str(answers))


def _rows(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def _kill_after_rows(cmd: list[str], episodes_csv: Path, rows: int, timeout_s: float = 120.0) -> None:
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=os.environ.copy())
    t0 = time.monotonic()
    try:
        while _rows(episodes_csv) < rows:
            if proc.poll() is not None:
                pytest.fail(f"the session ended before {rows} episodes were recorded")
            if time.monotonic() - t0 > timeout_s:
                pytest.fail("timed out waiting for episodes")
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)


def _reference(root: Path, kind: str) -> pd.DataFrame:
    """The same session, never interrupted."""
    protocol = write_short_protocol(root / "protocols", episodes=(6, 2, 2))
    data = root / "participants"
    subprocess.run(_cmd(protocol, data, _device(kind, root)), check=True, capture_output=True, timeout=120)
    return read_episodes(data / "P07")


@pytest.mark.parametrize(("kind", "kill_after"), [("synthetic", 1), ("scripted", 3)])
def test_sigkill_then_resume_loses_nothing_completed(tmp_path, kind, kill_after):
    reference_run = _reference(tmp_path / "reference", kind)
    assert len(reference_run) > kill_after + 1  # the kill lands while work remains
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(6, 2, 2))
    device = _device(kind, tmp_path)
    data = tmp_path / "participants"
    folder = data / "P07"
    _kill_after_rows(_cmd(protocol, data, device), folder / "episodes.csv", kill_after)
    before = (folder / "episodes.csv").read_bytes()
    completed_before = read_episodes(folder)
    assert len(completed_before) >= kill_after
    # a second run without --resume refuses
    refused = subprocess.run(_cmd(protocol, data, device), capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "--resume" in refused.stderr
    done = subprocess.run(
        _cmd(protocol, data, device, "--resume"), capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    after = (folder / "episodes.csv").read_bytes()
    complete_lines = before[: before.rfind(b"\n") + 1]  # a line cut by the kill has no newline yet
    assert after.startswith(complete_lines)
    final = read_episodes(folder)
    # nothing completed was lost or changed
    pd.testing.assert_frame_equal(final.iloc[: len(completed_before)], completed_before)
    # every file parses
    read_manifest(folder)
    read_questionnaires(folder)
    events = read_events(folder)
    assert any(e["event"] == "session_resumed" for e in events)
    for _, row in final.iterrows():
        pd.read_parquet(folder / "steps" / f"task{row.task}_{row.phase}_ep{row.episode:03d}.parquet")
    # resumed with the completed episode's policy and random state: the same episodes as never killed
    cols = ["task", "phase", "episode", "return", "force_mae_n", "dominance"]
    pd.testing.assert_frame_equal(
        final[cols].reset_index(drop=True), reference_run[cols].reset_index(drop=True), check_exact=True
    )


def _session(protocol: Path, data: Path, resume: bool = False):
    from coadapt_study.study.session.run import SessionOptions, run_session
    from coadapt_study.study.terminal import Terminal

    opts = SessionOptions(participant="P07", task=1, protocol_path=protocol, device="synthetic", data=data,
                          seed=11, resume=resume, display=False)  # fmt: skip
    return run_session(opts, Terminal(echo=False))


class _FullDisk:
    """``open`` for the recorder's atomic writes that fails writing one steps file, as a full disk does."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.failed = 0

    def __call__(self, path, mode="r", *args, **kwargs):
        fh = open(path, mode, *args, **kwargs)  # noqa: SIM115 (returned to the caller)
        if "w" in mode and Path(path).name.endswith(self.name):
            self.failed += 1

            def write(_data: bytes) -> int:
                raise OSError(errno.ENOSPC, "No space left on device")

            fh.write = write  # type: ignore[method-assign]
        return fh


def test_a_failed_write_resumes_exactly_from_the_last_completed_episode(tmp_path, monkeypatch):
    """A full disk at episode 3's steps file: the checkpoint and state of episode 3 were already written;
    the resumed session sets them aside and restores the policy, the random state and the synthetic
    participant of episode 2, so every episode equals the uninterrupted run's."""
    from coadapt_study.errors import RecordingError
    from coadapt_study.recording import atomic

    protocol = write_short_protocol(tmp_path / "protocols", episodes=(5, 2, 2))
    _session(protocol, tmp_path / "reference")
    reference_run = read_episodes(tmp_path / "reference" / "P07")
    assert len(reference_run[reference_run["phase"] == "human"]) >= 4  # the failure lands mid-block
    data = tmp_path / "participants"
    disk = _FullDisk("task1_human_ep003.parquet")
    monkeypatch.setattr(atomic, "open", disk, raising=False)
    with pytest.raises(RecordingError, match="No space left on device"):
        _session(protocol, data)
    monkeypatch.undo()
    assert disk.failed == 1
    folder = data / "P07"
    files = [f"task1_ep00{ep}.{kind}" for ep in (1, 2, 3) for kind in ("state.npz", "zip")]
    assert sorted(p.name for p in (folder / "models").iterdir()) == sorted(
        [*files, *(f"{name}.sha256" for name in files), "device_training.state.npz",
         "device_training.state.npz.sha256"]
    )  # fmt: skip
    assert not list(folder.rglob(".tmp-*"))
    _session(protocol, data, resume=True)
    events = read_events(folder)
    aside = sorted(e["file"] for e in events if e["event"] == "orphan_renamed")
    kinds = ("state.npz", "state.npz.sha256", "zip", "zip.sha256")
    assert aside == [f"models/task1_ep003.{kind}" for kind in kinds]
    assert [e["next_episode"] for e in events if e["event"] == "block_resumed"] == [3]
    cols = ["task", "phase", "episode", "return", "force_mae_n", "dominance", "f_human_mean_n"]
    pd.testing.assert_frame_equal(
        read_episodes(folder)[cols].reset_index(drop=True),
        reference_run[cols].reset_index(drop=True),
        check_exact=True,
    )


def _kill_at_event(cmd: list[str], events: Path, needle: str, timeout_s: float = 120.0) -> None:
    """SIGKILL the session as soon as ``events.jsonl`` holds ``needle``."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=os.environ.copy())
    t0 = time.monotonic()
    try:
        while needle not in (events.read_text() if events.exists() else ""):
            if proc.poll() is not None:
                pytest.fail(f"the session ended before {needle!r} was logged")
            if time.monotonic() - t0 > timeout_s:
                pytest.fail(f"timed out waiting for {needle!r}")
            time.sleep(0.002)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)


def test_sigkill_before_the_first_episode_resumes_with_the_uninterrupted_answers(tmp_path):
    """The pre-questionnaire and the training page are recorded, no episode has finished: the resumed
    session records the same episodes and the same post-questionnaire answers (Likert included) as the
    session never killed."""
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(2, 1, 1))

    def cmd(data: Path, *extra: str) -> list[str]:
        return [sys.executable, "-m", "coadapt_study", "run", "--participant", "P02", "--device", "synthetic",
                "--data", str(data), "--protocol", str(protocol), "--seed", "4", *extra]  # fmt: skip

    reference = tmp_path / "reference"
    subprocess.run(cmd(reference), check=True, capture_output=True, timeout=240)
    data = tmp_path / "participants"
    _kill_at_event(cmd(data), data / "P02" / "events.jsonl", '"event": "episode_started"')
    assert not (data / "P02" / "episodes.csv").exists()  # killed before any episode finished
    done = subprocess.run(cmd(data, "--resume"), capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    answers = read_questionnaires(data / "P02")[["questionnaire", "item", "value"]]
    expected = read_questionnaires(reference / "P02")[["questionnaire", "item", "value"]]
    assert (expected["questionnaire"] == "post_task2").sum() > 0
    pd.testing.assert_frame_equal(answers.reset_index(drop=True), expected.reset_index(drop=True))
    cols = ["task", "phase", "episode", "return", "force_mae_n", "dominance"]
    pd.testing.assert_frame_equal(
        read_episodes(data / "P02")[cols].reset_index(drop=True),
        read_episodes(reference / "P02")[cols].reset_index(drop=True),
        check_exact=True,
    )
