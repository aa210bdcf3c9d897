"""Participant ids, the registry and counterbalanced assignment."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import pytest

from coadapt_study.errors import ParticipantError
from coadapt_study.protocol.study import ConditionConfig, ParticipantIdConfig
from coadapt_study.study.participants import (
    MAX_PARTICIPANT_ID_LENGTH,
    Registry,
    assign_condition,
    choose_condition,
    validate_participant_id,
)

CONDITIONS = [
    ConditionConfig(id="vibrotactile_visual", label="vibrotactile + visual", vibrotactile=True, cap=5),
    ConditionConfig(id="visual", label="visual only", vibrotactile=False, cap=5),
]


@pytest.mark.parametrize("pid", ["P01", "P09", "P10", "P42", "P99", "P100", "P505", "P999"])
def test_valid_participant_ids(pid: str) -> None:
    assert validate_participant_id(pid, ParticipantIdConfig()) == pid


@pytest.mark.parametrize("pid", ["P00", "P0", "P1", "P1000", "p01", "P01\n", " P01", "P001", "X01", ""])
def test_invalid_participant_ids_name_id_and_pattern(pid: str) -> None:
    with pytest.raises(ParticipantError, match=r"does not match the pattern \^P"):
        validate_participant_id(pid, ParticipantIdConfig())


def test_an_id_longer_than_a_folder_name_may_be_is_refused_whatever_the_pattern_admits() -> None:
    # a 300-digit id once matched ^P[0-9]+$ and failed at the lock file ("File name too long"), leaving
    # the data folder's .locks/ behind
    cfg = ParticipantIdConfig(pattern="^P[0-9]+$")
    longest = "P" + "1" * (MAX_PARTICIPANT_ID_LENGTH - 1)
    assert validate_participant_id(longest, cfg) == longest
    with pytest.raises(ParticipantError, match=rf"301 characters, more than the {MAX_PARTICIPANT_ID_LENGTH}"):
        validate_participant_id("P" + "1" * 300, cfg)


def test_a_pattern_that_backtracks_catastrophically_is_matched_in_linear_time() -> None:
    # re.fullmatch("(P+)+Q", "P" * 40) backtracks for longer than 45 s; the automaton takes 40 steps
    cfg = ParticipantIdConfig(pattern="(P+)+Q")
    start = time.monotonic()
    with pytest.raises(
        ParticipantError, match=r"participant id 'PPPP.*' does not match the pattern \(P\+\)\+Q"
    ):
        validate_participant_id("P" * 40, cfg)
    assert validate_participant_id("P" * 39 + "Q", cfg) == "P" * 39 + "Q"
    assert time.monotonic() - start < 1.0


def test_a_long_or_control_character_id_is_shown_escaped_and_cut() -> None:
    with pytest.raises(ParticipantError) as info:
        validate_participant_id("P0\x00\x1b[31m", ParticipantIdConfig())
    assert "'P0\\x00\\x1b[31m'" in str(info.value)
    with pytest.raises(ParticipantError) as info:
        validate_participant_id("\n" * 5000, ParticipantIdConfig())
    assert len(str(info.value)) < 200 and "\n" not in str(info.value)


def test_ten_participants_split_five_five_and_the_eleventh_is_refused(tmp_path: Path) -> None:
    registry = Registry(tmp_path)
    assigned = [assign_condition(registry, CONDITIONS, f"P{n:02d}", seed=3).id for n in range(1, 11)]
    assert Counter(assigned) == {"vibrotactile_visual": 5, "visual": 5}
    for k in range(2, 11, 2):  # balanced after every pair
        assert Counter(assigned[:k])["visual"] == k // 2
    with pytest.raises(ParticipantError, match=r"P11.*full.*visual 5/5"):
        assign_condition(registry, CONDITIONS, "P11", seed=3)


def test_assignment_is_stable_and_deterministic(tmp_path: Path) -> None:
    a, b = Registry(tmp_path / "a"), Registry(tmp_path / "b")
    first = [assign_condition(a, CONDITIONS, f"P{n:02d}", seed=7).id for n in range(1, 7)]
    second = [assign_condition(b, CONDITIONS, f"P{n:02d}", seed=7).id for n in range(1, 7)]
    assert first == second
    assert assign_condition(a, CONDITIONS, "P03", seed=99).id == first[2]
    assert len(a.entries()) == 6


def test_a_withdrawn_participant_frees_a_slot_but_keeps_their_condition(tmp_path: Path) -> None:
    registry = Registry(tmp_path)
    for n in range(1, 11):
        assign_condition(registry, CONDITIONS, f"P{n:02d}", seed=0)
    registry.update("P04", status="withdrawn")
    assert choose_condition(registry, CONDITIONS, "P11", seed=0).id == registry.get("P04").condition
    assert assign_condition(registry, CONDITIONS, "P04", seed=0).id == registry.get("P04").condition


def test_registry_update_counts_sessions_and_survives_reload(tmp_path: Path) -> None:
    registry = Registry(tmp_path)
    assign_condition(registry, CONDITIONS, "P01", seed=0)
    registry.update("P01", status="in_progress", new_session=True)
    entry = Registry(tmp_path).get("P01")
    assert entry is not None and entry.status == "in_progress" and entry.sessions == 1
    assert registry.path == tmp_path / "participants.csv"
    with pytest.raises(ParticipantError, match="P02"):
        registry.update("P02", status="completed")


def test_a_registry_write_cut_by_a_kill_leaves_no_temp_file_for_long(tmp_path: Path) -> None:
    registry = Registry(tmp_path)
    assign_condition(registry, CONDITIONS, "P01", seed=0)
    stale = tmp_path / ".tmp-k1ll3d-participants.csv"
    stale.write_text("participant,condition")  # a writer killed between its temp file and the rename
    other = tmp_path / ".tmp-xyz-notes.txt"  # not the registry's
    other.write_text("x")
    assert Registry(tmp_path).get("P01") is not None  # reading takes no lock and removes nothing
    assert stale.exists()
    registry.update("P01", status="in_progress")  # the next holder of the registry's lock
    assert not stale.exists() and other.exists()
