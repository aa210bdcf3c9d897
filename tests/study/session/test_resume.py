"""A session stopped at any step boundary resumes to the data the uninterrupted session records: every
questionnaire answer (Likert included) and every episode (study/session/resume.py).

The stop is a crash raised right after one record is committed (the line is on disk, as with ``kill -9``
at that moment), or once right before it (the training page's device state saved, its event not): after
consent, inside and after the pre-questionnaire, after the training page, inside
and between episodes, after the first block, between the blocks, and inside the post-questionnaire.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.recording import recorder as recorder_module
from coadapt_study.recording.readers import read_episodes, read_questionnaires
from coadapt_study.testing.protocols import write_short_protocol

EPISODE_COLUMNS = ["task", "phase", "episode", "return", "force_mae_n", "dominance", "f_human_mean_n"]


class Crash(BaseException):
    """Stands in for the process dying right after a record was committed."""


def _session(protocol: Path, data: Path, resume: bool = False):
    from coadapt_study.study.session.run import SessionOptions, run_session
    from coadapt_study.study.terminal import Terminal

    opts = SessionOptions(participant="P05", protocol_path=protocol, device="synthetic:erratic:4", data=data,
                          seed=21, resume=resume, display=False)  # fmt: skip
    return run_session(opts, Terminal(echo=False))


def _event(name: str, **fields: object) -> Callable[[str, str], bool]:
    def match(file: str, line: str) -> bool:
        return (
            file == "events.jsonl"
            and f'"event": "{name}"' in line
            and all(f'"{k}": {v!r}'.replace("'", '"') in line for k, v in fields.items())
        )

    return match


def _row(file_name: str, prefix: str, nth: int = 1) -> Callable[[str, str], bool]:
    seen = []

    def match(file: str, line: str) -> bool:
        if file == file_name and prefix in line:
            seen.append(line)
            return len(seen) == nth
        return False

    return match


#: Where the session is stopped: right after the record these match is committed.
STOPS: dict[str, Callable[[], Callable[[str, str], bool]]] = {
    "after consent": lambda: _event("consent"),
    "inside the pre-questionnaire": lambda: _row("questionnaires.csv", ",pre,", 2),
    "after the pre-questionnaire": lambda: _event("questionnaire_finished", questionnaire="pre"),
    "after the training page": lambda: _event("training_done"),
    "before the training page is committed": lambda: _event("training_done"),
    "inside the first episode": lambda: _event("episode_started", task=1, phase="human", episode=1),
    "between episodes": lambda: _row("episodes.csv", ",1,human,1,"),
    "inside a later episode": lambda: _event("episode_started", task=1, phase="human", episode=2),
    "after the first block": lambda: _event("block_finished", task=1),
    "inside the second block's first episode": lambda: _event("episode_started", task=2, episode=1),
    "inside the post-questionnaire": lambda: _row("questionnaires.csv", ",post_task2,", 3),
}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[Path, pd.DataFrame, pd.DataFrame]:
    root = tmp_path_factory.mktemp("uninterrupted")
    protocol = write_short_protocol(root / "protocols", episodes=(2, 1, 1))
    _session(protocol, root / "participants")
    folder = root / "participants" / "P05"
    return protocol, read_episodes(folder), read_questionnaires(folder)


@pytest.mark.parametrize("stop", list(STOPS))
def test_a_session_stopped_at_a_step_boundary_resumes_to_the_uninterrupted_data(
    tmp_path, monkeypatch, uninterrupted, stop
) -> None:
    protocol, episodes, answers = uninterrupted
    data = tmp_path / "participants"
    real_append = recorder_module.append_line
    match = STOPS[stop]()
    fired = []

    def append_then_die(path, line, **kwargs):
        hit = not fired and match(Path(path).name, line)
        if not (hit and stop.startswith("before")):
            real_append(path, line, **kwargs)
        if hit:
            fired.append(line)
            raise Crash(stop)

    monkeypatch.setattr(recorder_module, "append_line", append_then_die)
    with pytest.raises(Crash):
        _session(protocol, data)
    monkeypatch.undo()
    assert fired, f"the session never reached {stop!r}"
    _session(protocol, data, resume=True)
    folder = data / "P05"
    if stop == "before the training page is committed":  # its saved state was set aside, not reused
        assert list((folder / "models").glob("device_training.state.npz.orphan-*"))
    cols = ["questionnaire", "item", "value"]
    pd.testing.assert_frame_equal(
        read_questionnaires(folder)[cols].reset_index(drop=True), answers[cols].reset_index(drop=True)
    )
    pd.testing.assert_frame_equal(
        read_episodes(folder)[EPISODE_COLUMNS].reset_index(drop=True),
        episodes[EPISODE_COLUMNS].reset_index(drop=True),
        check_exact=True,
    )
