"""Informed consent: show the text, ask, and find out whether consent for a version is on record.

Consent is recorded as an ``events.jsonl`` event ``consent`` with ``version``, ``given`` and the text's
SHA-256 (:func:`consent_event_fields`). The latest ``consent`` event for a version decides, so a later
``given: false`` (withdrawal) revokes an earlier ``given: true``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from coadapt_study.protocol.study import ConsentConfig
from coadapt_study.recording.readers import read_events

#: Name of the consent event in ``events.jsonl``.
CONSENT_EVENT = "consent"

_YES = frozenset({"yes", "y"})
_NO = frozenset({"no", "n"})


def request_consent(cfg: ConsentConfig, ask: Callable[[str], str], say: Callable[[str], None]) -> bool:
    """Show the consent text (version ``cfg.version``) and ask until the answer is yes or no."""
    say(cfg.text.rstrip())
    say(f"(Consent form version {cfg.version})")
    while True:
        reply = ask("Do you consent? [yes/no] ").strip().casefold()
        if reply in _YES:
            return True
        if reply in _NO:
            return False
        say("Please answer yes or no.")


def consent_event_fields(cfg: ConsentConfig, given: bool) -> dict[str, Any]:
    """Fields of the ``consent`` event: ``recorder.event(CONSENT_EVENT, **consent_event_fields(cfg, ok))``."""
    return {"version": cfg.version, "given": bool(given), "text_sha256": cfg.text_sha256}


def consent_given(events: Iterable[Mapping[str, Any]], version: str) -> bool:
    """Whether the latest ``consent`` event for ``version`` in ``events`` gave consent."""
    given = False
    for event in events:
        if event.get("event") == CONSENT_EVENT and str(event.get("version")) == str(version):
            given = event.get("given") is True
    return given


def consent_recorded(folder: str | Path, version: str) -> bool:
    """Whether the participant folder's ``events.jsonl`` records consent for ``version``."""
    return consent_given(read_events(folder), version)
