"""The inputs that move through a page besides the device: the window's keys and clicks, and scripts.

:func:`window_events` turns the window's pygame events into menu events
(:class:`~coadapt_study.human.devices.base.MenuEvent`: arrows, Enter, Escape, Backspace, typed text,
clicks, the wheel); :class:`ScriptedResponder` answers
pages from a script with the moves a person would make, one per frame, so a scripted session draws
every page as a person would see it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from coadapt_study.display.pages import ConsentPage, ItemPage, Page, ReviewPage
from coadapt_study.human.devices.base import MenuAction, MenuEvent
from coadapt_study.protocol.study import FreeTextItem, LikertItem
from coadapt_study.study.questionnaire import Answer


@dataclass
class ScriptedResponder:
    """Answers pages from a script with the moves a person would make (one move per frame).

    ``answers`` maps questionnaire id -> item id -> value (a validated answer); ``consent`` is the
    consent decision. Info pages are confirmed, review pages submitted.
    """

    answers: dict[str, dict[str, Answer]] = field(default_factory=dict)
    consent: bool = True

    def moves(self, page: Page, questionnaire: str = "") -> Iterator[MenuEvent]:
        """The next moves on ``page`` (re-planned every frame from the page's state)."""
        if isinstance(page, ConsentPage):
            want = 0 if self.consent else 1
            if page.focus != want:
                yield MenuEvent(MenuAction.LEFT if want == 0 else MenuAction.RIGHT)
            else:
                yield MenuEvent(MenuAction.CONFIRM)
        elif isinstance(page, ItemPage):
            value = self.answers.get(questionnaire, {}).get(page.item.id)
            yield from _moves_to(page, value)
        elif isinstance(page, ReviewPage):
            yield MenuEvent(MenuAction.CONFIRM if page.on_submit else MenuAction.DOWN)
        else:
            yield MenuEvent(MenuAction.CONFIRM)


def _moves_to(page: ItemPage, value: Answer) -> Iterator[MenuEvent]:
    item = page.item
    if isinstance(item, FreeTextItem):
        want = "" if value is None else str(value)
        if page.text != want:
            if want.startswith(page.text):
                yield MenuEvent(MenuAction.TEXT, text=want[len(page.text) :])
            else:
                yield MenuEvent(MenuAction.ERASE)
            return
        yield MenuEvent(MenuAction.CONFIRM)
        return
    if value is None:
        target = None
    elif isinstance(item, LikertItem):
        target = int(value) - 1
    else:
        target = list(item.options).index(value)  # type: ignore[union-attr]
    if target is None or page.selected == target:
        yield MenuEvent(MenuAction.CONFIRM)
        return
    likert = isinstance(item, LikertItem)
    current = page.selected if page.selected is not None else first_selection(page)
    if page.selected is None or target > current:
        yield MenuEvent(MenuAction.RIGHT if likert else MenuAction.DOWN)
    else:
        yield MenuEvent(MenuAction.LEFT if likert else MenuAction.UP)


def first_selection(page: ItemPage) -> int:
    """The option the first move selects: the middle Likert point, the first choice option."""
    return (len(page.options) - 1) // 2 if isinstance(page.item, LikertItem) else 0


_KEYS = {
    "K_UP": MenuAction.UP,
    "K_DOWN": MenuAction.DOWN,
    "K_LEFT": MenuAction.LEFT,
    "K_RIGHT": MenuAction.RIGHT,
    "K_RETURN": MenuAction.CONFIRM,
    "K_KP_ENTER": MenuAction.CONFIRM,
    "K_ESCAPE": MenuAction.BACK,
    "K_BACKSPACE": MenuAction.ERASE,
}


def window_events(pygame: Any, events: list[Any]) -> list[MenuEvent]:
    """Menu events from the window's pygame events (keys, typed text, clicks, the wheel)."""
    keys = {getattr(pygame, name): action for name, action in _KEYS.items()}
    out: list[MenuEvent] = []
    for e in events:
        if e.type == pygame.KEYDOWN and e.key in keys:
            out.append(MenuEvent(keys[e.key]))
        elif e.type == pygame.TEXTINPUT and e.text:
            out.append(MenuEvent(MenuAction.TEXT, text=e.text))
        elif e.type == pygame.MOUSEBUTTONDOWN and e.button == 1:
            out.append(MenuEvent(MenuAction.CLICK, pos=tuple(e.pos)))
        elif e.type == pygame.MOUSEWHEEL and e.y:
            out.append(MenuEvent(MenuAction.SCROLL, amount=int(e.y)))
    return out


def start_pressed(display: Any) -> bool:
    """Whether Enter, ✕ on the window's keyboard or a click arrived in the window since the last poll."""
    events = window_events(display.pygame, display.pump())
    return any(e.action in (MenuAction.CONFIRM, MenuAction.CLICK) for e in events)
