"""protocol_page.py: every protocol field, with its type, unit, bounds, default and description."""

from __future__ import annotations

from coadapt_study.docsite.protocol_page import (
    MISSING,
    bounds_text,
    model_fields,
    protocol_page,
    type_text,
    unit_of,
)
from coadapt_study.protocol.schema import Protocol


def _rows(page: str) -> dict[tuple[str, str], list[str]]:
    """{(section, field): cells} of the page's tables."""
    rows, section = {}, None
    for line in page.splitlines():
        if line.startswith("## "):
            section = line[3:].split(" {#")[0]
        elif line.startswith("| `") and section:
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            rows[(section, cells[0].strip("`"))] = cells
    return rows


def test_every_field_of_every_model_has_a_row():
    schema = Protocol.model_json_schema()
    rows = _rows(protocol_page(schema))
    models = {"Protocol": schema, **schema["$defs"]}
    expected = {(name, field) for name, model in models.items() for field in model.get("properties", {})}
    assert expected == set(rows)


def test_a_field_shows_its_type_unit_bounds_and_default():
    rows = _rows(protocol_page())
    assert rows[("TaskReference", "duration_s")][1:5] == ["number", "s", "> 0, <= 120", "required"]
    assert rows[("TaskReference", "z_offset_m")][1:5] == ["number", "m", ">= 0, <= 1", "required"]
    assert rows[("TaskReference", "amplitude_m")][1:5] == ["number or null", "m", "> 0, <= 0.3", "`null`"]
    assert rows[("DualShockConfig", "rumble_duration_ms")][1:5] == ["integer", "ms", "> 0, <= 65535", "`100`"]
    assert rows[("LearningConfig", "ppo")][1] == "[PPOConfig](#ppoconfig)"
    assert rows[("RobotConfig", "torque_limits_nm")][2:4] == ["N m", "7 items"]


def test_a_schema_description_is_shown_and_a_missing_one_is_marked():
    schema = {
        "title": "Protocol",
        "properties": {
            "rate_hz": {
                "type": "number",
                "minimum": 1,
                "description": "agent ticks per second",
                "default": 50,
            },
            "bare": {"type": "integer"},
        },
    }
    rows = _rows(protocol_page(schema))
    assert rows[("Protocol", "rate_hz")] == [
        "`rate_hz`",
        "number",
        "Hz",
        ">= 1",
        "`50`",
        "agent ticks per second",
    ]
    assert rows[("Protocol", "bare")][-1] == MISSING


def test_units_come_from_the_schema_first_then_the_name():
    assert unit_of("duration_s", {"unit": "min"}) == "min"
    assert unit_of("ramp_rate_n_per_s", {}) == "N/s"
    assert unit_of("start_xy_m", {}) == "m"
    assert unit_of("gamma", {}) == ""


def test_types_and_bounds_read_nested_schemas():
    assert type_text({"anyOf": [{"$ref": "#/$defs/StudyConfig"}, {"type": "null"}]}) == (
        "[StudyConfig](#studyconfig) or null"
    )
    assert type_text({"type": "array", "items": {"type": "integer"}}) == "list of integer"
    assert bounds_text({"type": "array", "items": {"minimum": 0}, "minItems": 1}) == "items >= 1, each >= 0"
    assert model_fields({"properties": {}}) == []
