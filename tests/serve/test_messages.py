"""The browser's messages: strict schema, bounded size, clicks by target."""

from __future__ import annotations

import json

import pytest

from coadapt_study.human.devices.base import MenuAction
from coadapt_study.serve.messages import BadMessageError, Hello, Input, menu_event, parse_client_message


def test_valid_messages_parse_into_their_models() -> None:
    tick = {"type": "input", "seq": 3, "t_client_ms": 1e12, "axis": -0.25, "confirm": True}
    assert isinstance(parse_client_message(json.dumps(tick), 2048), Input)
    hello = {"type": "hello", "user_agent": "ua", "pad_id": "", "rumble": False, "t_client_ms": 0}
    assert isinstance(parse_client_message(json.dumps(hello), 2048), Hello)


@pytest.mark.parametrize(
    ("raw", "where"),
    [
        ('{"type": "input", "seq": 1, "t_client_ms": 1, "axis": "0.5"}', "axis"),  # a string, not a number
        ('{"type": "input", "seq": -1, "t_client_ms": 1, "axis": 0}', "seq"),
        ('{"type": "input", "seq": 1, "t_client_ms": 1, "axis": NaN}', "message"),
        ('{"type": "menu", "action": "explode"}', "action"),
        ('{"type": "pong", "id": 1}', "t_client_ms"),
        ("[1, 2]", "message"),
    ],
)
def test_invalid_messages_are_refused_with_one_line_naming_the_field(raw: str, where: str) -> None:
    with pytest.raises(BadMessageError) as info:
        parse_client_message(raw, 2048)
    assert where in str(info.value) and "\n" not in str(info.value)


def test_a_message_over_the_byte_bound_is_refused_before_parsing() -> None:
    with pytest.raises(BadMessageError, match="over the 256-byte bound"):
        parse_client_message("x" * 257, 256)


def test_a_click_names_its_target_and_becomes_the_flows_click() -> None:
    event = menu_event({"action": "click", "target": "option", "index": 2})
    assert event.action == MenuAction.CLICK and event.pos == (5, 2)
    assert menu_event({"action": "text", "text": "ab"}).text == "ab"
