"""The WebSocket messages between the participant's page and the server, validated on arrival.

Every message is one JSON object with a ``type``. The app parses the browser's bytes with
:func:`parse_client_message` (size checked first, then this schema, extra fields refused) and hands only
the validated model to the session worker; anything else closes the socket with code 1008 (policy
violation). Times are milliseconds: the page's ``performance.timeOrigin + performance.now()``, the
server's ``time.time()``.

From the page: :class:`Hello` (once, first), :class:`Input` (one per agent tick: the right stick and the
buttons pressed since the last one), :class:`Menu` (a move on a page), :class:`Pong` (the answer to a
ping). To the page: ``page``, ``scene``, ``rumble``, ``ping``, ``notice`` and ``end`` (built by the
worker and the hub as plain dicts; the page ignores nothing it is sent).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from coadapt_study.errors import OnlineError
from coadapt_study.human.devices.base import MenuAction, MenuEvent

#: A time stamp in ms since the Unix epoch (a page's clock may be off by hours; never negative or huge).
TimeMs = Annotated[float, Field(ge=0.0, le=1e14, allow_inf_nan=False)]
#: WebSocket close code for a message that breaks the schema, the size or the rate bound (RFC 6455).
POLICY_VIOLATION = 1008


class ClientMessage(BaseModel):
    """A message from the page: strict, frozen, no extra fields."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Hello(ClientMessage):
    """What the page found: the browser, the pad and whether it can rumble (``playEffect``)."""

    type: Literal["hello"]
    user_agent: Annotated[str, Field(max_length=512)]
    pad_id: Annotated[str, Field(max_length=256)] = Field(description="Gamepad.id, empty without a pad")
    rumble: bool = Field(description="the pad has a vibrationActuator that plays 'dual-rumble'")
    t_client_ms: TimeMs


class Input(ClientMessage):
    """The pad at one agent tick: the right stick's vertical axis and the buttons pressed since the last.

    ``axis`` is ``Gamepad.axes[3]`` (-1 forward .. +1 back, as SDL reports it); ``connected`` is False when
    the page lost the pad.
    """

    type: Literal["input"]
    seq: Annotated[int, Field(ge=0, le=2**53)]
    t_client_ms: TimeMs
    axis: Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)]
    confirm: bool = False
    end_early: bool = False
    pause: bool = False
    connected: bool = True


#: What a click may name (``index``: which option or review row).
TARGETS: tuple[str, ...] = ("agree", "decline", "next", "back", "submit", "option", "row")
Target = Literal["agree", "decline", "next", "back", "submit", "option", "row"]


class Menu(ClientMessage):
    """One move on a page (:class:`~coadapt_study.human.devices.base.MenuAction`): from the pad, the
    keyboard or the mouse. A click names its target (``option`` 2, ``next``) instead of a pixel."""

    type: Literal["menu"]
    action: MenuAction
    text: Annotated[str, Field(max_length=256)] = ""
    target: Target | None = None
    index: Annotated[int, Field(ge=0, le=999)] = 0
    amount: Annotated[int, Field(ge=-20, le=20)] = 0


def click_event(target: str, index: int = 0) -> MenuEvent:
    """The click on ``target`` as the page flow's :class:`MenuEvent` (its ``pos`` carries the target's
    number in :data:`TARGETS` and ``index``)."""
    return MenuEvent(MenuAction.CLICK, pos=(TARGETS.index(target), index))


def menu_event(fields: dict) -> MenuEvent:
    """The :class:`MenuEvent` of a validated ``menu`` message's fields (``Menu.model_dump()``)."""
    action = MenuAction(fields["action"])
    if action == MenuAction.CLICK:
        return click_event(fields.get("target") or "next", int(fields.get("index", 0)))
    return MenuEvent(action, text=str(fields.get("text", "")), amount=int(fields.get("amount", 0)))


class Pong(ClientMessage):
    """The page's answer to ping ``id``, stamped with its clock when it answered."""

    type: Literal["pong"]
    id: Annotated[int, Field(ge=0, le=2**53)]
    t_client_ms: TimeMs


AnyClientMessage = Annotated[Hello | Input | Menu | Pong, Field(discriminator="type")]
ClientMessageType = Hello | Input | Menu | Pong
_ADAPTER: TypeAdapter[Hello | Input | Menu | Pong] = TypeAdapter(AnyClientMessage)


class BadMessageError(OnlineError):
    """A browser message that breaks the schema or a bound (the socket is closed with 1008)."""


def parse_client_message(raw: str | bytes, max_bytes: int) -> Hello | Input | Menu | Pong:
    """The validated message in ``raw``; :class:`BadMessageError` (one line, the first problem) otherwise."""
    size = len(raw.encode() if isinstance(raw, str) else raw)
    if size > max_bytes:
        raise BadMessageError(f"message of {size} bytes is over the {max_bytes}-byte bound")
    try:
        return _ADAPTER.validate_json(raw)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first.get("loc", ())) or "message"
        raise BadMessageError(f"invalid message: {where}: {first.get('msg', 'invalid')}") from None
