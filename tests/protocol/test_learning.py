"""``learning.evaluation.sustain_tests``: the k of the sustained endpoint, in both shipped protocols."""

from __future__ import annotations

import pytest
import yaml

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.learning import EvaluationConfig
from coadapt_study.protocol.loader import default_protocol_path, load_protocol, repo_protocols_dir
from coadapt_study.protocol.overrides import parse_overrides

SHIPPED = ["coadaptation.yaml", "coadaptation-easy.yaml"]


@pytest.mark.parametrize("name", SHIPPED)
def test_both_shipped_protocols_ask_for_three_consecutive_passes(name: str) -> None:
    assert load_protocol(repo_protocols_dir() / name).learning.evaluation.sustain_tests == 2


def test_the_field_says_where_its_value_comes_from() -> None:
    text = EvaluationConfig.model_fields["sustain_tests"].description or ""
    assert "sustain_tests + 1 consecutive passing" in text and "trials-to-criterion" in text
    assert "0: the first pass" in text


def test_k_zero_is_accepted_and_a_negative_k_is_refused_in_one_line() -> None:
    zero = load_protocol(default_protocol_path(), parse_overrides(["learning.evaluation.sustain_tests=0"]))
    assert zero.learning.evaluation.sustain_tests == 0
    with pytest.raises(ProtocolError) as err:
        load_protocol(default_protocol_path(), parse_overrides(["learning.evaluation.sustain_tests=-1"]))
    text = str(err.value)
    assert (
        "\n" not in text
        and "learning.evaluation.sustain_tests" in text
        and "greater than or equal to 0" in text
    )


def test_a_protocol_without_the_field_is_refused_naming_it(tmp_path) -> None:
    src = default_protocol_path()
    data = yaml.safe_load(src.read_text())
    del data["learning"]["evaluation"]["sustain_tests"]
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    consent = data["study"]["consent"]["file"]
    (tmp_path / consent).write_text((src.parent / consent).read_text())
    with pytest.raises(ProtocolError, match=r"learning\.evaluation\.sustain_tests"):
        load_protocol(path)
