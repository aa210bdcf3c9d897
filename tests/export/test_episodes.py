"""episodes.py: parsing a request, selecting the recorded episodes, reading one as transitions."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.errors import ExportError
from coadapt_study.export.episodes import (
    DEFAULT_PHASES,
    INFO_FIELDS,
    find_participants,
    info_units,
    parse_participants,
    parse_phases,
    read_episode,
    select,
)


def test_phases_and_participants_parse_from_comma_lists():
    assert parse_phases(None) == list(DEFAULT_PHASES) == ["human"]
    assert parse_phases("human, test,human") == ["human", "test"]
    assert parse_participants("P01,P02") == ["P01", "P02"] and parse_participants(None) is None
    with pytest.raises(ExportError, match="phase 'bogus': not one of human, test, autonomous, probe"):
        parse_phases("human,bogus")
    with pytest.raises(ExportError, match="participant ' , ': give one or more"):
        parse_participants(" , ")


def test_select_groups_episodes_by_task_in_participant_order(recorded):
    found = find_participants(recorded, None)
    chosen = select(found, ["test", "human"])
    assert list(chosen) == [1, 2]
    assert [(r["phase"], r["episode"]) for _, r in chosen[1]] == [
        ("human", 1),
        ("human", 2),
        ("human", 3),
        ("test", 1),
    ]


def test_read_episode_gives_transitions_with_the_recorded_values(recorded):
    (p,) = find_participants(recorded, ["P01"])
    row = select([p], ["human"])[1][0][1]
    ep = read_episode(p, row, (33, 2), full_steps=50, diverged=False)
    assert ep.observations.shape == (51, 33) and ep.actions.shape == (50, 2)
    np.testing.assert_array_equal(ep.observations[-1], ep.observations[-2])
    assert set(ep.infos) == set(INFO_FIELDS) and all(len(v) == 51 for v in ep.infos.values())
    assert ep.truncations.sum() == 1 and ep.terminations.sum() == 0
    named = read_episode(p, row, (33, 2), full_steps=50, diverged=True)
    assert named.terminations[-1] and not named.truncations.any() and named.metadata["diverged"]


def test_a_steps_file_that_does_not_fit_the_env_is_refused(recorded):
    (p,) = find_participants(recorded, ["P01"])
    row = select([p], ["human"])[1][0][1]
    with pytest.raises(
        ExportError, match="P01 task 1 human episode 1: 2 action_ai columns, the env's space has 6"
    ):
        read_episode(p, row, (33, 6), full_steps=50, diverged=False)
    with pytest.raises(ExportError, match=r"episodes\.csv says 49 ticks, its steps file holds 50"):
        read_episode(p, {**row, "steps": 49}, (33, 2), full_steps=50, diverged=False)


def test_info_fields_carry_the_data_dictionarys_units():
    units = info_units()
    assert list(units) == list(INFO_FIELDS)
    assert units["f_human_n"].endswith("(N)") and "policy's action" in units["action_ai"]
