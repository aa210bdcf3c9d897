"""``--set personas.NAME.SECTION.FIELD=VALUE``: the persona file edited for one run, validated like it."""

from __future__ import annotations

import pytest
import yaml

from coadapt_study.errors import ProtocolError
from coadapt_study.human.cohort_device import make_cohort_device
from coadapt_study.human.personas import sample_cohort
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.protocol.overrides import parse_override
from coadapt_study.protocol.persona_overrides import apply_persona_overrides
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.protocol.synthetic import default_personas_path, load_personas

KEY = "personas.all.learning.prior_guess_mean_n"


def _guesses(personas) -> dict[str, float]:
    return {name: p.learning.prior_guess_mean_n for name, p in personas.personas.items()}


def test_all_writes_the_field_into_every_persona_and_nothing_else():
    shipped = load_personas()
    edited = ProtocolSource.of(None, [f"{KEY}=7.5"]).personas()
    assert set(_guesses(shipped).values()) != {7.5}
    assert _guesses(edited) == {name: 7.5 for name in shipped.personas}
    for name in shipped.personas:  # every other number of the persona is the file's
        a = shipped.personas[name].model_dump()
        b = edited.personas[name].model_dump()
        a["learning"].pop("prior_guess_mean_n"), b["learning"].pop("prior_guess_mean_n")
        assert a == b
    assert edited.jitter == shipped.jitter and edited.cohort_weights == shipped.cohort_weights


def test_a_named_persona_is_edited_alone():
    edited = ProtocolSource.of(None, ["personas.average.learning.prior_guess_mean_n=3"]).personas()
    shipped = load_personas()
    assert edited.personas["average"].learning.prior_guess_mean_n == 3
    others = [n for n in shipped.personas if n != "average"]
    assert others and all(edited.personas[n] == shipped.personas[n] for n in others)


def test_persona_overrides_leave_the_protocol_as_it_is_and_protocol_overrides_reach_it():
    source = ProtocolSource.of(None, [f"{KEY}=0", "learning.ppo.clip_range=0.1"])
    assert [str(o) for o in source.persona_overrides] == [f"{KEY}=0"]
    assert [str(o) for o in source.protocol_overrides] == ["learning.ppo.clip_range=0.1"]
    protocol = source.load()
    assert protocol.learning.ppo.clip_range == 0.1
    assert protocol.model_dump() == load_protocol(None, source.protocol_overrides).model_dump()


def test_without_persona_overrides_the_persona_set_is_the_shipped_file():
    assert ProtocolSource.of(None, ["learning.ppo.clip_range=0.1"]).personas() == load_personas()


def test_a_persona_override_is_part_of_the_runs_identity():
    plain, edited = ProtocolSource.of(None), ProtocolSource.of(None, [f"{KEY}=0"])
    other = ProtocolSource.of(None, [f"{KEY}=1"])
    assert len({plain.sha256(), edited.sha256(), other.sha256()}) == 3
    assert edited.override_texts == [f"{KEY}=0"]


@pytest.mark.parametrize(
    ("item", "message"),
    [
        (f"{KEY}=-1", "personas.yaml --set personas.all.learning.prior_guess_mean_n=-1: personas."),
        (f"{KEY}=-1", "prior_guess_mean_n: Input should be greater than or equal to 0 (got -1)"),
        ("personas.all.learning.prior_guess=1", "prior_guess: Extra inputs are not permitted"),
        ("personas.nobody.learning.prior_guess_mean_n=1", "has no persona 'nobody'; valid: "),
        ("personas.average=1", "expected personas.NAME.SECTION.FIELD"),
        (f"{KEY}=many", "Input should be a valid number"),
    ],
)
def test_a_bad_persona_override_is_one_line_naming_it_when_the_protocol_loads(item, message):
    with pytest.raises(ProtocolError) as err:
        ProtocolSource.of(None, [item]).load()
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_all_is_refused_in_a_file_that_has_a_persona_called_all():
    data = yaml.safe_load(default_personas_path().read_text())
    data["personas"]["all"] = data["personas"][data["default"]]
    with pytest.raises(ProtocolError, match="has a persona called 'all'; name it"):
        apply_persona_overrides(data, [parse_override(f"{KEY}=1")], "p.yaml")


def test_the_cohort_participant_is_drawn_from_the_edited_persona_file():
    source = ProtocolSource.of(None, [f"{KEY}=0"])
    shipped = sample_cohort(4, 0)
    edited = sample_cohort(4, 0, source.personas())
    assert [d.persona for d in edited] == [d.persona for d in shipped]  # same draws, same seeds
    assert [d.seed for d in edited] == [d.seed for d in shipped]
    assert all(d.params.learning.prior_guess_mean_n == 0.0 for d in edited)  # jitter scales 0 to 0
    assert all(d.params.learning.prior_guess_mean_n > 0.0 for d in shipped)
    device = make_cohort_device("0:2", load_protocol().human.device, 0.05, source.personas())
    assert device.params.learning.prior_guess_mean_n == 0.0
