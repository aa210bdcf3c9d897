"""``--set KEY=VALUE``: applied like an edit of the file, validated by the same schema, errors in one line."""

from __future__ import annotations

import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.protocol.overrides import apply_overrides, parse_override, parse_overrides


def _load(*items: str):
    return load_protocol(default_protocol_path(), parse_overrides(items))


def test_overrides_change_exactly_the_fields_named() -> None:
    base = load_protocol()
    p = _load(
        "tasks.task1.reference_force_n=60", "learning.ppo.log_std_init=0", "study.blocks.0.max_episodes=3"
    )
    assert p.tasks.task1.reference_force_n == 60.0 and p.learning.ppo.log_std_init == 0.0
    assert p.study.blocks[0].max_episodes == 3
    changed = {
        ("tasks", "task1", "reference_force_n"),
        ("learning", "ppo", "log_std_init"),
    }
    assert p.model_copy(update={"study": base.study}).model_dump() != base.model_dump()
    for section, sub, name in changed:
        assert getattr(getattr(getattr(p, section), sub), name) != getattr(
            getattr(getattr(base, section), sub), name
        )
    assert p.tasks.task2 == base.tasks.task2 and p.human == base.human


def test_values_are_yaml_lists_and_mapping_keys_by_task_number() -> None:
    p = _load("learning.ppo.net_arch=[32, 16]", "learning.baseline.episodes.2=5")
    assert p.learning.ppo.net_arch == [32, 16]
    assert p.learning.baseline.episodes == {1: 600, 2: 5, 3: 400}


@pytest.mark.parametrize(
    ("item", "message"),
    [
        (
            "learning.ppo.log_std_init=5",
            "--set learning.ppo.log_std_init=5: learning.ppo.log_std_init: "
            "Input should be less than or equal to 2 (got 5)",
        ),
        (
            "tasks.task1.reference_force_n=abc",
            "--set tasks.task1.reference_force_n=abc: tasks.task1.reference_force_n: "
            "Input should be a valid number (got 'abc')",
        ),
        (
            'learning.ppo.learning_rate="0.0003"',
            '--set learning.ppo.learning_rate="0.0003": learning.ppo.learning_rate: '
            "Input should be a valid number (got '0.0003')",
        ),
        ("scene.timestep_s=.nan", "scene.timestep_s: Input should be a finite number (got nan)"),
        (
            "learning.ppo.learning_rat=0.1",
            "--set learning.ppo.learning_rat=0.1: learning.ppo.learning_rat is not a protocol field; "
            "did you mean learning.ppo.learning_rate?",
        ),
        (
            "study.post_questionnaire.items.0.txt=Hi",
            "did you mean study.post_questionnaire.items.0.text?",
        ),
        ("tasks.task1.duration_s=0.3", "--set tasks.task1.duration_s=0.3: tasks.task1: ramp_s (0.5)"),
        ("study.blocks.7.max_episodes=3", "study.blocks is a list of 3; '7' is not an index in it (0..2)"),
        ("learning.ppo.learning_rate.x=1", "learning.ppo.learning_rate is a value, not a section"),
        (
            "learning.baseline.episodes.4=5",
            "--set learning.baseline.episodes.4=5: learning.baseline.episodes.4",
        ),
        (
            "tasks.task1.amplitude_m=0.1",
            "--set tasks.task1.amplitude_m=0.1: tasks.task1: amplitude_m: a 'static'",
        ),
    ],
)
def test_a_bad_override_is_one_line_naming_key_and_value(item: str, message: str) -> None:
    with pytest.raises(ProtocolError) as err:
        _load(item)
    text = str(err.value)
    assert message in text and "\n" not in text


@pytest.mark.parametrize(
    ("items", "message"),
    [
        (["x"], "expected KEY=VALUE"),
        (["=3"], "expected KEY=VALUE"),
        (["a b=3"], "is not a dotted field path"),
        (["a.b=1", "a.b=2"], "--set a.b: given more than once"),
        (["a=[1,"], "invalid YAML"),
        (["a=" + "x" * 20_000], "longer than 10000 characters"),
    ],
)
def test_a_malformed_override_is_refused_before_loading(items: list[str], message: str) -> None:
    with pytest.raises(ProtocolError, match=message):
        parse_overrides(items)


def test_apply_creates_an_absent_optional_section_and_leaves_the_input_alone() -> None:
    data = {"study": {"blocks": [{"task": 1}]}}
    out = apply_overrides(data, [parse_override("study.participant_id.pattern=P[0-9]+")])
    assert out["study"]["participant_id"] == {"pattern": "P[0-9]+"}
    assert "participant_id" not in data["study"]


def test_overrides_are_sorted_so_their_order_does_not_matter() -> None:
    a = parse_overrides(["tasks.task1.reference_force_n=60", "learning.ppo.log_std_init=0"])
    b = parse_overrides(["learning.ppo.log_std_init=0", "tasks.task1.reference_force_n=60"])
    assert a == b and [o.key for o in a] == ["learning.ppo.log_std_init", "tasks.task1.reference_force_n"]


def test_two_spellings_of_one_index_are_one_key_given_twice():
    with pytest.raises(ProtocolError, match=r"^--set study\.blocks\.0\.max_episodes: given more than once$"):
        parse_overrides(["study.blocks.0.max_episodes=3", "study.blocks.00.max_episodes=4"])
    (o,) = parse_overrides(["study.blocks.007.max_episodes=3"])
    assert o.key == "study.blocks.7.max_episodes"


def test_a_value_yaml_cannot_read_says_to_quote_it():
    with pytest.raises(ProtocolError) as err:
        parse_overrides(["study.participant_id.pattern=[A-Z]+"])
    text = str(err.value)
    assert text.startswith("--set study.participant_id.pattern='[A-Z]+': line 1: invalid YAML")
    assert "must be quoted: --set 'study.participant_id.pattern=\"...\"'" in text and "\n" not in text


def test_an_error_inside_the_value_a_set_gave_is_one_line_naming_the_set():
    # a list too short for the field gave five "required field missing" lines blamed on the protocol file
    with pytest.raises(ProtocolError) as err:
        load_protocol(None, parse_overrides(["robot.torque_limits_nm=[1,2]"]))
    (line,) = str(err.value).splitlines()
    assert line.startswith("--set robot.torque_limits_nm=[1,2]: robot.torque_limits_nm.")
    assert line.endswith("(and 4 more errors from it)")


@pytest.mark.parametrize(
    ("item", "expected"),
    [("tasks.task1.reference_force_n=010", 10.0), ("tasks.task1.reference_force_n=0o10", 8.0)],
)
def test_a_set_value_is_read_as_written_not_as_yaml_1_1_octal(item, expected):
    assert load_protocol(None, parse_overrides([item])).tasks.task1.reference_force_n == expected


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("tasks.task1.duration_s=1:30", "Input should be a valid number (got '1:30')"),
        ("study.consent.version=!!binary aGk=", "could not determine a constructor for the tag"),
        ("human.device.force_max_n=5e-324", "is subnormal"),
    ],
)
def test_yaml_1_1_scalars_are_not_read_as_numbers_or_bytes(item, message):
    with pytest.raises(ProtocolError) as err:
        load_protocol(None, parse_overrides([item]))
    assert message in str(err.value) and "\n" not in str(err.value)
