"""The participant's pages in the task window: consent, instructions, questionnaires, breaks.

:class:`PageFlow` shows one page at a time in the :class:`~coadapt_study.display.StudyDisplay` and moves
through it on :class:`~coadapt_study.human.devices.base.MenuEvent` s from three sources at once: the
window (keyboard: arrows, Enter, Escape, Backspace, typed text; mouse: clicks and the wheel), the input
device (:meth:`HumanDevice.navigate`: the PS4 pad's d-pad / stick, ✕, ○) and, for a participant who answers
from a script (the synthetic participant, an answers file), a :class:`ScriptedResponder` that makes the
same moves a person would, so every page is drawn as a person would see it (those inputs:
:mod:`.inputs`; the pages' texts: :mod:`.texts`).

Questionnaires: one item per page with a progress line, a review page before submitting, going back to
change an answer. Each answer is handed to ``record(item, value, revised)`` the moment it is confirmed;
changing an answer later calls it again with ``revised=True`` (the recorder appends a new row that
supersedes the old one). Likert and choice items start with nothing selected; the first move selects the
middle point (Likert) or the first option (choice), so no answer is given by default.

Every page is mirrored to the experimenter's terminal (:class:`~coadapt_study.study.mirror.PageMirror`)
and, with ``screenshot_dir``, saved once per distinct page as ``<page_id>.png`` when it is confirmed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any

from coadapt_study.display.errors import DisplayError
from coadapt_study.display.pages import ConsentPage, InfoPage, ItemPage, Page, PageRenderer, ReviewPage
from coadapt_study.display.pages.render import Drawn
from coadapt_study.display.pages.views import ReviewRow
from coadapt_study.human.devices.base import HumanDevice, MenuAction, MenuEvent
from coadapt_study.protocol.study import (
    ChoiceItem,
    ConsentConfig,
    FreeTextItem,
    LikertItem,
    Questionnaire,
    QuestionnaireItem,
)
from coadapt_study.study.pages.inputs import ScriptedResponder, first_selection, window_events
from coadapt_study.study.questionnaire import Answer, parse_answer

#: Seconds between two polls of the inputs while a person looks at a page (about the display's 60 Hz).
POLL_S = 1.0 / 60.0

ANSWERED = object()  # marker for "keep the recorded value"


def answer_label(item: QuestionnaireItem, value: Answer) -> str:
    """How an answer reads on the review page: ``"Agree (4)"``, the option, the text, ``(no answer)``."""
    if value is None or value == "":
        return "(no answer)"
    if isinstance(item, LikertItem):
        return f"{item.anchors[int(value) - 1]} ({int(value)})"
    return str(value)


def item_page_id(q: Questionnaire, number: int, item: QuestionnaireItem) -> str:
    """``pre_03_prior_robot_interaction``: the questionnaire, the item's position and id."""
    return f"{q.id}_{number:02d}_{item.id}"


class ScreenshotSink:
    """Saves the window's frame once per distinct page id as ``DIR/<page_id>.png``.

    Args:
        folder: the screenshot folder (created on the first save).
        on_saved: called with each written path (the session records an event).
    """

    def __init__(self, folder: str | Path, on_saved: Callable[[Path], None] | None = None) -> None:
        self.folder = Path(folder)
        self.on_saved = on_saved
        self.saved: dict[str, Path] = {}

    def request(self, display: Any, page_id: str) -> Path | None:
        """Have the display save its *next* frame as ``<page_id>.png`` (unless saved already), without
        waiting for it: for the task screen in the middle of a paced episode."""
        if page_id in self.saved:
            return None
        path = self.folder / f"{page_id}.png"
        display.request_screenshot(path)
        self.saved[page_id] = path
        if self.on_saved is not None:
            self.on_saved(path)
        return path

    def take(self, display: Any, page_id: str) -> Path | None:
        """Save the last drawn frame as ``<page_id>.png`` unless that page was saved already."""
        if page_id in self.saved or not display.frames_drawn:
            return None
        path = display.screenshot(self.folder / f"{page_id}.png")
        self.saved[page_id] = path
        if self.on_saved is not None:
            self.on_saved(path)
        return path


class PageFlow:
    """Shows participant pages in the window and returns what the participant chose.

    Args:
        display: the open :class:`~coadapt_study.display.StudyDisplay`.
        device: the open input device (its :meth:`~HumanDevice.navigate` is polled), or None.
        mirror: shows each page in the experimenter's terminal, or None.
        responder: answers from a script instead of waiting for a person, or None.
        screenshots: saves each distinct page once, or None.
        poll_s: wait between polls while a person is answering, s (no waiting with a responder).
        clock / sleep: injectable for tests.
    """

    def __init__(
        self,
        display: Any,
        device: HumanDevice | None = None,
        *,
        mirror: Any = None,
        responder: ScriptedResponder | None = None,
        screenshots: ScreenshotSink | None = None,
        poll_s: float = POLL_S,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.display = display
        self.device = device
        self.mirror = mirror
        self.responder = responder
        self.screenshots = screenshots
        self.poll_s = poll_s
        self._sleep = sleep
        self.renderer = self._make_renderer(display)
        self._drawn = Drawn()
        self._questionnaire = ""
        #: Page ids in the order they were shown (one entry per visit).
        self.visited: list[str] = []

    def _make_renderer(self, display: Any) -> Any:
        """The renderer drawing pages into ``display``'s frame (a flow that draws elsewhere overrides it)."""
        self._pg = display.pygame
        return PageRenderer(self._pg, display.layout.size)

    @property
    def drawn(self) -> Drawn:
        """Click targets and scroll range of the page drawn last."""
        return self._drawn

    # -- the loop -----------------------------------------------------------------------------------------
    def _show(self, page: Page) -> None:
        self._drawn = self.display.show(lambda frame: self.renderer.draw(frame, page))
        if not self.visited or self.visited[-1] != page.page_id:
            self.visited.append(page.page_id)
            if self.mirror is not None:
                self.mirror.show(page)

    def _events(self, page: Page) -> list[MenuEvent]:
        """The inputs since the last frame; with a responder, its next move (the window still works)."""
        events = window_events(self._pg, self.display.pump())
        if self.display.quit_requested:
            raise DisplayError("the participant window was closed")
        if self.device is not None and self.device.is_open:
            events.extend(self.device.navigate())
        if self.responder is not None and not events:
            events.extend(list(self.responder.moves(page, self._questionnaire))[:1])
        elif not events:
            self._sleep(self.poll_s)
        return events

    def _confirmed(self, page: Page) -> None:
        if self.screenshots is not None:
            self.screenshots.take(self.display, page.page_id)

    def _scroll(self, page: InfoPage | ConsentPage, steps: int) -> None:
        page.scroll = min(max(0, page.scroll - steps * self._drawn.scroll_step), self._drawn.max_scroll)

    # -- pages ----------------------------------------------------------------------------------------------
    def present(self, page: Page) -> None:
        """Draw ``page`` once without waiting for input (e.g. a step of the feedback demonstration)."""
        self._show(page)
        self.display.pump()

    def info(self, page: InfoPage) -> None:
        """Show an info page until it is confirmed (✕, Enter, a click on its button)."""
        while True:
            self._show(page)
            for ev in self._events(page):
                a = ev.action
                if self._scrolled(page, ev):
                    continue
                if a == MenuAction.CONFIRM or (a == MenuAction.CLICK and self._hit(ev) == ("next",)):
                    self._confirmed(page)
                    if self.mirror is not None:
                        self.mirror.note(f"{page.title}: confirmed")
                    return

    def consent(self, cfg: ConsentConfig, title: str = "Informed consent") -> bool:
        """The consent form with agree / decline; True when the participant agreed."""
        page = ConsentPage(title, cfg.text, cfg.version)
        while True:
            self._show(page)
            for ev in self._events(page):
                a = ev.action
                if self._scrolled(page, ev):
                    continue
                if a in (MenuAction.LEFT, MenuAction.RIGHT):
                    page.focus = 0 if a == MenuAction.LEFT else 1
                    page.message = ""
                elif a == MenuAction.CLICK and self._hit(ev) in (("agree",), ("decline",)):
                    page.focus = 0 if self._hit(ev) == ("agree",) else 1
                    return self._consent_decided(page)
                elif a == MenuAction.CONFIRM:
                    if page.focus is None:
                        page.message = "Choose ◀ “I agree” or ▶ “I do not agree”, then press ✕."
                    else:
                        return self._consent_decided(page)

    def _scrolled(self, page: Any, ev: Any) -> bool:
        """Up/down and the mouse wheel scroll a long page; True when ``ev`` was such a move."""
        if ev.action in (MenuAction.UP, MenuAction.DOWN):
            self._scroll(page, 1 if ev.action == MenuAction.UP else -1)
        elif ev.action == MenuAction.SCROLL:
            self._scroll(page, ev.amount)
        else:
            return False
        return True

    def _consent_decided(self, page: ConsentPage) -> bool:
        self._show(page)
        self._confirmed(page)
        given = page.focus == 0
        if self.mirror is not None:
            self.mirror.note(f"consent (version {page.version}): {'given' if given else 'declined'}")
        return given

    def questionnaire(
        self,
        q: Questionnaire,
        record: Callable[[str, Answer, bool], None],
        answered: Collection[str] = frozenset(),
    ) -> dict[str, Answer]:
        """Ask every item of ``q`` not in ``answered``; returns the final answers of this call.

        ``record(item_id, value, revised)`` is called on every confirmed answer (see the module docstring).
        """
        self._questionnaire = q.id
        numbered = [(n, item) for n, item in enumerate(q.items, start=1) if item.id not in answered]
        if not numbered:
            return {}
        pages = [
            ItemPage(
                item_page_id(q, n, item),
                q.title,
                q.instructions,
                item,
                n,
                len(q.items),
                last=(k == len(numbered) - 1),
            )
            for k, (n, item) in enumerate(numbered)
        ]
        given: dict[str, Answer] = {}
        index, editing = 0, False
        while True:
            if index >= len(pages):
                choice = self._review(q, pages, given)
                if choice is None:
                    break
                index, editing = choice, True
                continue
            step = self._item(pages[index], given, record, can_go_back=index > 0 or editing)
            if step == "next":
                index = len(pages) if editing else index + 1
                editing = editing and index < len(pages)
            elif editing:
                index = len(pages)
            else:
                index = max(0, index - 1)
        self._questionnaire = ""
        return given

    def _item(
        self,
        page: ItemPage,
        given: dict[str, Answer],
        record: Callable[[str, Answer, bool], None],
        can_go_back: bool,
    ) -> str:
        """One item page until it is confirmed ("next") or left backwards ("back")."""
        item = page.item
        if item.id in given:
            page.selected, page.text = _selection_of(item, given[item.id])
        page.message = ""
        while True:
            self._show(page)
            for ev in self._events(page):
                a = ev.action
                if a == MenuAction.BACK or (a == MenuAction.CLICK and self._hit(ev) == ("back",)):
                    if can_go_back:
                        return "back"
                    page.message = "This is the first question."
                elif a == MenuAction.CONFIRM or (a == MenuAction.CLICK and self._hit(ev) == ("next",)):
                    value, reason = _value_of(page)
                    if reason is not None:
                        page.message = reason
                        continue
                    self._show(page)
                    self._confirmed(page)
                    if item.id not in given:
                        record(item.id, value, False)
                    elif given[item.id] != value:
                        record(item.id, value, True)
                    if self.mirror is not None and given.get(item.id, ANSWERED) != value:
                        change = "changed to" if item.id in given else "answer:"
                        self.mirror.note(
                            f"  [{page.number}/{page.total}] {change} {answer_label(item, value)}"
                        )
                    given[item.id] = value
                    return "next"
                elif a == MenuAction.CLICK:
                    hit = self._hit(ev)
                    if hit is not None and hit[0] == "option":
                        page.selected, page.message = hit[1], ""
                else:
                    _edit(page, ev)

    def _review(self, q: Questionnaire, pages: list[ItemPage], given: dict[str, Answer]) -> int | None:
        """The review page: the index of the item to change, or None when submitted."""
        rows = [ReviewRow(p.number, p.item.text, answer_label(p.item, given.get(p.item.id))) for p in pages]
        page = ReviewPage(f"{q.id}_review", q.title, rows, cursor=len(rows))
        while True:
            self._show(page)
            for ev in self._events(page):
                a = ev.action
                if a == MenuAction.UP:
                    page.cursor = max(0, page.cursor - 1)
                elif a == MenuAction.DOWN:
                    page.cursor = min(len(rows), page.cursor + 1)
                elif a == MenuAction.BACK:
                    return len(pages) - 1
                elif a == MenuAction.CLICK:
                    hit = self._hit(ev)
                    if hit == ("submit",):
                        page.cursor = len(rows)
                        return self._submitted(page)
                    if hit is not None and hit[0] == "row":
                        return int(hit[1])
                elif a == MenuAction.CONFIRM:
                    if page.on_submit:
                        return self._submitted(page)
                    return page.cursor

    def _submitted(self, page: ReviewPage) -> None:
        self._show(page)
        self._confirmed(page)
        if self.mirror is not None:
            self.mirror.note(f"{page.title}: answers submitted")
        return None

    def _hit(self, ev: MenuEvent) -> tuple | None:
        return self._drawn.target_at(ev.pos) if ev.pos is not None else None


def _selection_of(item: QuestionnaireItem, value: Answer) -> tuple[int | None, str]:
    if value is None:
        return None, ""
    if isinstance(item, LikertItem):
        return int(value) - 1, ""
    if isinstance(item, ChoiceItem):
        return list(item.options).index(str(value)), ""
    return None, str(value)


def _value_of(page: ItemPage) -> tuple[Answer, str | None]:
    """The page's answer, or a reason why it cannot be confirmed yet."""
    item = page.item
    if isinstance(item, FreeTextItem):
        raw = page.text.strip()
        if not raw:
            return (None, None) if item.optional else (None, "An answer is required: please type one.")
        return parse_answer(item, raw)
    if page.selected is None:
        if item.optional:
            return None, None
        hint = "◀ ▶" if isinstance(item, LikertItem) else "▲ ▼"
        return None, f"Please choose an answer ({hint} or click) before going on."
    if isinstance(item, LikertItem):
        return page.selected + 1, None
    return page.options[page.selected], None


def _edit(page: ItemPage, ev: MenuEvent) -> None:
    """Moves and typing on an item page (not confirm / back)."""
    a = ev.action
    if page.is_free_text:
        if a == MenuAction.TEXT:
            limit = page.item.max_length  # type: ignore[union-attr]
            page.text = (page.text + ev.text.replace("\n", " "))[:limit]
        elif a == MenuAction.ERASE:
            page.text = page.text[:-1]
        return
    n = len(page.options)
    likert = page.kind == "likert"
    forward = (MenuAction.RIGHT,) if likert else (MenuAction.DOWN, MenuAction.RIGHT)
    backward = (MenuAction.LEFT,) if likert else (MenuAction.UP, MenuAction.LEFT)
    if a not in forward + backward:
        return
    if page.selected is None:
        page.selected = first_selection(page)
    elif a in forward:
        page.selected = min(n - 1, page.selected + 1)
    else:
        page.selected = max(0, page.selected - 1)
    page.message = ""
