"""The participant's pages in the browser: the same :class:`~coadapt_study.study.pages.PageFlow` as the
local window, with the page sent to the browser as data and the browser's moves read from the device.

:func:`page_payload` turns a page view (:mod:`coadapt_study.display.pages.views`) into a ``page``
message; its Markdown (the protocol's own consent and instruction texts) is rendered to HTML here with
markdown-it-py with raw HTML disabled, so the page inserts no HTML that the protocol did not write as
Markdown. A click names its target (:data:`TARGETS`) instead of a pixel, and :class:`WebPageFlow`
answers the flow's hit test from it.

The pad check (:meth:`WebPageFlow.pad_check`) runs after consent and before the condition is assigned:
it shows whether a pad was found and whether the browser can rumble, plays a test pattern and asks
whether it was felt.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from markdown_it import MarkdownIt

from coadapt_study.display.pages import ConsentPage, InfoPage, ItemPage, Page, ReviewPage
from coadapt_study.human.devices.base import MenuAction, MenuEvent
from coadapt_study.serve.messages import TARGETS
from coadapt_study.study.pages.flow import PageFlow

#: The rumble test pattern: (intensity 0..1, seconds) pulses and gaps, repeated while the page shows.
TEST_PATTERN: tuple[tuple[float, float], ...] = ((1.0, 0.4), (0.0, 0.3), (0.5, 0.4), (0.0, 0.9))

#: The test pattern's rumble is refreshed this often, s (each command lasts ``rumble_duration_ms``).
REFRESH_S = 0.05

_MD = MarkdownIt("commonmark", {"html": False})


def markdown_html(text: str) -> str:
    """``text`` (Markdown) as HTML, raw HTML in it escaped."""
    return _MD.render(text)


def page_payload(page: Page) -> dict[str, Any]:
    """The ``page`` message for ``page``."""
    base = {"type": "page", "page_id": page.page_id, "title": page.title, "message": page.message}
    if isinstance(page, ConsentPage):
        return {
            **base,
            "kind": "consent",
            "body_html": markdown_html(page.body),
            "version": page.version,
            "buttons": [page.agree, page.decline],
            "focus": page.focus,
        }
    if isinstance(page, InfoPage):
        return {**base, "kind": "info", "body_html": markdown_html(page.body), "button": page.button}
    if isinstance(page, ItemPage):
        item = page.item
        return {
            **base,
            "kind": "item",
            "item_type": page.kind,
            "instructions": page.instructions,
            "text": item.text,
            "options": page.options,
            "number": page.number,
            "total": page.total,
            "selected": page.selected,
            "answer_text": page.text,
            "last": page.last,
            "optional": bool(getattr(item, "optional", False)),
        }
    if isinstance(page, ReviewPage):
        rows = [{"number": r.number, "text": r.text, "answer": r.answer} for r in page.rows]
        return {**base, "kind": "review", "rows": rows, "cursor": page.cursor, "submit": page.submit}
    raise TypeError(f"no web payload for {type(page).__name__}")


@dataclass(frozen=True, slots=True)
class Screening:
    """The pad check's findings.

    Attributes:
        pad_id: the pad's ``Gamepad.id`` ("" for none).
        rumble_capable: the browser reported a ``vibrationActuator`` that plays ``dual-rumble``.
        felt: the participant's answer to "did you feel it" (None: not asked).
        needs_rumble: the protocol runs a vibrotactile condition.
    """

    pad_id: str
    rumble_capable: bool
    felt: bool | None
    needs_rumble: bool

    @property
    def passed(self) -> bool:
        """A pad, and where the protocol has rumble, a browser that rumbles and a participant who felt it."""
        return bool(self.pad_id) and (not self.needs_rumble or (self.rumble_capable and bool(self.felt)))

    @property
    def reason(self) -> str:
        """Why the check failed ("" when it passed)."""
        if not self.pad_id:
            return "no pad found"
        if self.needs_rumble and not self.rumble_capable:
            return "this browser cannot make the pad vibrate"
        if self.needs_rumble and not self.felt:
            return "the vibration was not felt"
        return ""


class WebPageFlow(PageFlow):
    """:class:`~coadapt_study.study.pages.PageFlow` with the browser as its window.

    ``display`` is the :class:`~coadapt_study.serve.display.WebDisplay` (its ``send`` carries the pages);
    ``device`` is the :class:`~coadapt_study.human.devices.web.WebDevice`, whose :meth:`navigate` gives
    the browser's moves.
    """

    _last: dict[str, Any] | None = None

    def _make_renderer(self, display: Any) -> Any:
        return None  # the browser draws the page

    def _show(self, page: Page) -> None:
        payload = page_payload(page)
        if payload != self._last:
            self.display.send(payload)
            self._last = payload
        if not self.visited or self.visited[-1] != page.page_id:
            self.visited.append(page.page_id)
            if self.mirror is not None:
                self.mirror.show(page)

    def resend(self) -> None:
        """Send the current page again on the next show (a page drawn over by the task screen)."""
        self._last = None

    def present(self, page: Page) -> None:
        """Show ``page`` without waiting; moves made meanwhile are dropped, as the local window drops the
        events of a page it only presents (a ✕ pressed during the demonstration confirms nothing later)."""
        self._show(page)
        if self.device is not None:
            self.device.navigate()

    def _events(self, page: Page) -> list[MenuEvent]:
        events = self.device.navigate() if self.device is not None else []
        if self.responder is not None and not events:
            events.extend(list(self.responder.moves(page, self._questionnaire))[:1])
        elif not events:
            self._sleep(self.poll_s)
        return events

    def _hit(self, ev: MenuEvent) -> tuple | None:
        if ev.pos is None or not 0 <= ev.pos[0] < len(TARGETS):
            return None
        kind = TARGETS[ev.pos[0]]
        return (kind, ev.pos[1]) if kind in ("option", "row") else (kind,)

    def _choose(self, page: ConsentPage, on_show: Any = None) -> bool:
        """A two-button page (◀ the first, ▶ the second): True for the first."""
        while True:
            if on_show is not None:
                on_show()
            self._show(page)
            for ev in self._events(page):
                a = ev.action
                if a in (MenuAction.LEFT, MenuAction.RIGHT):
                    page.focus, page.message = (0 if a == MenuAction.LEFT else 1), ""
                elif a == MenuAction.CLICK and self._hit(ev) in (("agree",), ("decline",)):
                    page.focus = 0 if self._hit(ev) == ("agree",) else 1
                    self._show(page)
                    return page.focus == 0
                elif a == MenuAction.CONFIRM:
                    if page.focus is None:
                        page.message = "Choose ◀ or ▶, then press ✕."
                    else:
                        self._show(page)
                        return page.focus == 0

    def pad_check(self, needs_rumble: bool, pad: Any) -> Screening:
        """The inclusion check (see the module docstring). ``pad()`` gives the browser's latest
        ``(pad_id, rumble_capable)``; the pad page is confirmed with the pad's ✕, Enter or a click."""
        body = (
            "Connect your PS4 (DualShock 4) controller by USB or Bluetooth and press any of its buttons, "
            "so that the browser finds it. The status line below shows what the browser sees.\n\n"
            "Then press ✕ on the controller (or Enter, or the button) to go on."
        )
        self.info(InfoPage("pad_check", "Controller check", body, button="Continue"))
        pad_id, capable = pad()
        felt: bool | None = None
        if pad_id and capable and needs_rumble:
            page = ConsentPage(
                "Vibration check",
                "Your controller now vibrates in a repeating pattern. **Did you feel it vibrate?**",
                "",
                page_id="rumble_check",
                agree="Yes, I felt it",
                decline="No, I did not",
            )
            pattern = _Pattern(self.device)
            felt = self._choose(page, on_show=pattern.step)
            pattern.stop()
        return Screening(pad_id, capable, felt, needs_rumble)


class _Pattern:
    """Plays :data:`TEST_PATTERN` on the device as the page loop polls (wall clock)."""

    def __init__(self, device: Any) -> None:
        self.device = device
        self.t0 = time.monotonic()
        self.period = sum(d for _, d in TEST_PATTERN)
        self.last: float | None = None
        self.sent = 0.0

    def step(self) -> None:
        t = (time.monotonic() - self.t0) % self.period
        level = 0.0
        for level, duration in TEST_PATTERN:  # noqa: B007 (the level of the slot t falls in)
            if t < duration:
                break
            t -= duration
        now = time.monotonic()
        if level != self.last or now - self.sent >= REFRESH_S:
            self.device.send_feedback(level)
            self.last, self.sent = level, now

    def stop(self) -> None:
        self.device.send_feedback(0.0)
