"""Consent is asked explicitly and read back from the participant's events."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.protocol.study import ConsentConfig
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.study.session.consent import (
    CONSENT_EVENT,
    consent_event_fields,
    consent_given,
    consent_recorded,
    request_consent,
)


@pytest.fixture
def cfg(tmp_path: Path) -> ConsentConfig:
    (tmp_path / "consent-v1.md").write_text("# Consent\nYou may withdraw at any time.\n")
    return ConsentConfig.model_validate(
        {"file": "consent-v1.md", "version": "1"}, context={"base_dir": tmp_path}
    )


def run(cfg: ConsentConfig, replies: list[str]) -> tuple[bool, list[str]]:
    shown: list[str] = []
    it = iter(replies)
    return request_consent(cfg, lambda _prompt: next(it), shown.append), shown


def test_refused_consent_returns_false(cfg: ConsentConfig) -> None:
    assert run(cfg, ["no"])[0] is False


def test_consent_shows_text_and_version_and_reasks_until_yes_or_no(cfg: ConsentConfig) -> None:
    given, shown = run(cfg, ["maybe", "", "YES"])
    assert given is True
    assert "withdraw at any time" in shown[0] and "version 1" in shown[1]
    assert shown.count("Please answer yes or no.") == 2


def test_recorded_consent_is_found_per_version(cfg: ConsentConfig, tmp_path: Path) -> None:
    rec = ParticipantRecorder(tmp_path, "P01", 1, "visual")
    rec.create({})
    assert not consent_recorded(rec.folder, "1")
    rec.event(CONSENT_EVENT, **consent_event_fields(cfg, True))
    assert consent_recorded(rec.folder, "1")
    assert not consent_recorded(rec.folder, "2")


def test_later_withdrawal_revokes_consent() -> None:
    events = [
        {"event": "consent", "version": "1", "given": True},
        {"event": "consent", "version": "1", "given": False},
    ]
    assert not consent_given(events, "1")
    assert consent_given(events[:1], "1")
