"""Draws participant pages (:mod:`.views`) into a pygame surface; returns the click targets.

Layout (fractions of the window, the study's 1280×720 in the comments): a header with the page title
and the progress line ("Item 3 of 12"), the body, and a footer with the input hints (pad, keyboard,
mouse) and the page's buttons. All sizes scale with the window height.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from coadapt_study.display.pages import style as st
from coadapt_study.display.pages.markdown import layout_markdown
from coadapt_study.display.pages.style import ScaledCanvas
from coadapt_study.display.pages.views import ConsentPage, InfoPage, ItemPage, Page, ReviewPage

Rect = tuple[int, int, int, int]

#: Input hints of the footer, per page kind (the pad's symbol, then the keyboard key).
HINT_ITEM_LIKERT = "◀ ▶ choose     ✕ / Enter  next     ○ / Esc  back     or click"
HINT_ITEM_CHOICE = "▲ ▼ choose     ✕ / Enter  next     ○ / Esc  back     or click"
HINT_ITEM_TEXT = "type your answer     ✕ / Enter  next (empty: skip)     ○ / Esc  back"
HINT_CONSENT = "▲ ▼ / wheel  scroll     ◀ ▶ choose     ✕ / Enter  confirm"
HINT_INFO = "▲ ▼ / wheel  scroll     ✕ / Enter  continue"
HINT_REVIEW = "▲ ▼ choose     ✕ / Enter  change this answer or submit     ○ / Esc  back"


@dataclass(frozen=True, slots=True)
class Hit:
    """A click target: window rectangle and what it stands for (``("option", 2)``, ``("next",)`` ...)."""

    rect: Rect
    target: tuple


@dataclass
class Drawn:
    """What :meth:`PageRenderer.draw` produced besides pixels."""

    hits: list[Hit] = field(default_factory=list)
    max_scroll: int = 0  # px the body can scroll (0 = it fits)
    scroll_step: int = 40  # px per scroll move

    def target_at(self, pos: tuple[int, int]) -> tuple | None:
        """The target under window position ``pos``, or None."""
        x, y = pos
        for hit in self.hits:
            hx, hy, hw, hh = hit.rect
            if hx <= x < hx + hw and hy <= y < hy + hh:
                return hit.target
        return None


def wrap(font: Any, text: str, width: int) -> list[str]:
    """Words of ``text`` in lines no wider than ``width`` px (a single long word stays whole)."""
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line = ""
        for word in paragraph.split():
            trial = f"{line} {word}" if line else word
            if line and font.size(trial)[0] > width:
                lines.append(line)
                line = word
            else:
                line = trial
        lines.append(line)
    return lines


def ellipsize(font: Any, text: str, width: int) -> str:
    """``text`` cut with "…" to fit ``width`` px."""
    if font.size(text)[0] <= width:
        return text
    while text and font.size(text + "…")[0] > width:
        text = text[:-1]
    return text.rstrip() + "…"


class PageRenderer(ScaledCanvas):
    """Draws one page view per call into a surface of the window's size.

    Args:
        pygame: the pygame module.
        size: the window size, px.
    """

    def __init__(self, pygame: Any, size: tuple[int, int]) -> None:
        super().__init__(pygame, size)
        w, h = size
        u = self.u
        self.margin = round(max(40, 0.0625 * w))  # 80
        self.header_h = round(76 * u)
        self.footer_top = h - round(92 * u)
        self.body_top = self.header_h + round(22 * u)
        self.body_bottom = self.footer_top - round(16 * u)
        self.body_w = w - 2 * self.margin

    # -- helpers ----------------------------------------------------------------------------------------
    def button(self, surface: Any, rect: Rect, label: str, focused: bool) -> None:
        pg = self._pg
        radius = self.px(8)
        if focused:
            pg.draw.rect(surface, st.ACCENT, rect, border_radius=radius)
            color = st.ACCENT_TEXT
        else:
            pg.draw.rect(surface, st.BOX, rect, border_radius=radius)
            pg.draw.rect(surface, st.RULE, rect, width=max(1, self.px(2)), border_radius=radius)
            color = st.INK
        x, y, w, h = rect
        self.text(surface, label, 22, color, (x + w // 2, y + h // 2), "center", bold=focused)

    def button_width(self, label: str) -> int:
        return self.fonts.get(self.px(22), True).size(label)[0] + self.px(48)

    def frame(self, surface: Any, title: str, progress: str, hint: str, message: str) -> None:
        """Background, header (title, progress), footer rule and hints, the message line."""
        pg = self._pg
        w = self.size[0]
        surface.fill(st.PAGE)
        self.text(surface, title, 30, st.INK, (self.margin, self.px(20)), bold=True)
        if progress:
            self.text(surface, progress, 22, st.MUTED, (w - self.margin, self.px(28)), "topright")
        pg.draw.line(surface, st.RULE, (self.margin, self.header_h), (w - self.margin, self.header_h), 2)
        pg.draw.line(surface, st.RULE, (self.margin, self.footer_top), (w - self.margin, self.footer_top), 2)
        self.text(surface, hint, 18, st.MUTED, (self.margin, self.footer_top + self.px(34)), "midleft")
        if message:
            at = (self.margin, self.footer_top - self.px(8))
            self.text(surface, message, 22, st.WARN, at, "bottomleft", bold=True)

    def footer_buttons(self, surface: Any, buttons: list[tuple[str, tuple, bool]], drawn: Drawn) -> None:
        """Buttons right-aligned in the footer, in the given order (label, target, focused)."""
        w, _ = self.size
        bh = self.px(50)
        y = self.footer_top + self.px(34) - bh // 2 + self.px(4)
        x = w - self.margin
        for label, target, focused in reversed(buttons):
            bw = self.button_width(label)
            x -= bw
            rect = (x, y, bw, bh)
            self.button(surface, rect, label, focused)
            drawn.hits.append(Hit(rect, target))
            x -= self.px(16)

    def markdown_body(self, surface: Any, body: str, rect: Rect, scroll: int, body_px: float) -> Drawn:
        """Markdown in ``rect``, scrolled by ``scroll`` px, with a scroll bar when it does not fit."""
        pg = self._pg
        x, y, w, h = rect
        bar_w = self.px(8)
        lines, total = layout_markdown(self.fonts, body, w - 3 * bar_w, self.px(body_px))
        max_scroll = max(0, total - h)
        scroll = min(max(0, scroll), max_scroll)
        clip = surface.get_clip()
        surface.set_clip(pg.Rect(rect))
        for line in lines:
            ly = y + line.y - scroll
            if ly + line.height < y or ly > y + h:
                continue
            for p in line.pieces:
                font = self.fonts.get(p.size, p.bold, p.italic)
                img = font.render(p.text, True, st.INK)
                surface.blit(img, (x + p.x, ly + (line.height - font.get_linesize())))
        surface.set_clip(clip)
        if max_scroll:
            track = (x + w - bar_w, y, bar_w, h)
            pg.draw.rect(surface, st.SCROLL_TRACK, track, border_radius=bar_w // 2)
            thumb_h = max(self.px(30), round(h * h / total))
            thumb_y = y + round((h - thumb_h) * scroll / max_scroll)
            pg.draw.rect(
                surface, st.SCROLL_THUMB, (x + w - bar_w, thumb_y, bar_w, thumb_h), border_radius=bar_w // 2
            )
        return Drawn(max_scroll=max_scroll, scroll_step=self.fonts.get(self.px(body_px)).get_linesize() * 3)

    # -- pages ------------------------------------------------------------------------------------------
    def draw(self, surface: Any, page: Page) -> Drawn:
        """Draw ``page`` over the whole ``surface``; returns its click targets and scroll range."""
        if isinstance(page, ConsentPage):
            return self._consent(surface, page)
        if isinstance(page, InfoPage):
            return self._info(surface, page)
        if isinstance(page, ItemPage):
            return self._item(surface, page)
        if isinstance(page, ReviewPage):
            return self._review(surface, page)
        raise TypeError(f"not a page: {page!r}")

    def _body_rect(self) -> Rect:
        return (self.margin, self.body_top, self.body_w, self.body_bottom - self.body_top)

    def _consent(self, surface: Any, page: ConsentPage) -> Drawn:
        self.frame(surface, page.title, f"Consent form version {page.version}", HINT_CONSENT, page.message)
        x, y, w, h = self._body_rect()
        drawn = self.markdown_body(surface, page.body, (x, y, w, h - self.px(10)), page.scroll, 21)
        if drawn.max_scroll:
            seen = min(1.0, (min(page.scroll, drawn.max_scroll) + h) / (drawn.max_scroll + h))
            self.text(
                surface,
                f"scroll to read on: {100 * seen:.0f} % shown",
                16,
                st.MUTED,
                (self.size[0] - self.margin, self.header_h + self.px(4)),
                "topright",
            )
        self.footer_buttons(
            surface,
            [(page.agree, ("agree",), page.focus == 0), (page.decline, ("decline",), page.focus == 1)],
            drawn,
        )
        return drawn

    def _info(self, surface: Any, page: InfoPage) -> Drawn:
        self.frame(surface, page.title, "", HINT_INFO, page.message)
        drawn = self.markdown_body(surface, page.body, self._body_rect(), page.scroll, 24)
        self.footer_buttons(surface, [(f"{page.button}  ✕", ("next",), True)], drawn)
        return drawn

    def _item(self, surface: Any, page: ItemPage) -> Drawn:
        hint = (
            HINT_ITEM_TEXT
            if page.is_free_text
            else (HINT_ITEM_LIKERT if page.kind == "likert" else HINT_ITEM_CHOICE)
        )
        self.frame(surface, page.title, f"Item {page.number} of {page.total}", hint, page.message)
        drawn = Drawn()
        x, y = self.margin, self.body_top
        if page.instructions:
            font = self.fonts.get(self.px(20), italic=True)
            for line in wrap(font, page.instructions, self.body_w):
                self.text(surface, line, 20, st.MUTED, (x, y), italic=True)
                y += font.get_linesize()
            y += self.px(18)
        font = self.fonts.get(self.px(32), bold=True)
        for line in wrap(font, page.item.text, self.body_w):
            self.text(surface, line, 32, st.INK, (x, y), bold=True)
            y += font.get_linesize()
        if page.item.optional:
            self.text(
                surface,
                "optional: you may leave it unanswered",
                19,
                st.MUTED,
                (x, y + self.px(4)),
                italic=True,
            )
            y += self.px(28)
        y += self.px(30)
        if page.kind == "likert":
            self._likert(surface, page, y, drawn)
        elif page.kind == "choice":
            self._choice(surface, page, y, drawn)
        else:
            self._free_text(surface, page, y)
        buttons = []
        if page.number > 1:
            buttons.append(("○  Back", ("back",), False))
        buttons.append(("Review  ✕" if page.last else "Next  ✕", ("next",), True))
        self.footer_buttons(surface, buttons, drawn)
        return drawn

    def _likert(self, surface: Any, page: ItemPage, y: int, drawn: Drawn) -> None:
        options = page.options
        n = len(options)
        gap = self.px(16)
        bw = (self.body_w - (n - 1) * gap) // n
        bh = self.px(128)
        label_font = self.fonts.get(self.px(20))
        for i, label in enumerate(options):
            bx = self.margin + i * (bw + gap)
            rect = (bx, y, bw, bh)
            chosen = page.selected == i
            color = self._option_box(surface, rect, chosen, self.px(10))
            self.text(surface, str(i + 1), 34, color, (bx + bw // 2, y + self.px(14)), "midtop", bold=True)
            ly = y + self.px(62)
            for line in wrap(label_font, label, bw - self.px(16)):
                self.text(surface, line, 20, color, (bx + bw // 2, ly), "midtop")
                ly += label_font.get_linesize()
            drawn.hits.append(Hit(rect, ("option", i)))

    def _option_box(
        self, surface: Any, rect: tuple[int, int, int, int], chosen: bool, radius: int
    ) -> st.Color:
        """An answer box: filled in the accent colour when chosen, else outlined; returns its text colour."""
        pg = self._pg
        if chosen:
            pg.draw.rect(surface, st.ACCENT, rect, border_radius=radius)
            return st.ACCENT_TEXT
        pg.draw.rect(surface, st.BOX, rect, border_radius=radius)
        pg.draw.rect(surface, st.RULE, rect, width=max(1, self.px(2)), border_radius=radius)
        return st.INK

    def _choice(self, surface: Any, page: ItemPage, y: int, drawn: Drawn) -> None:
        pg = self._pg
        rh = self.px(46)
        width = min(self.body_w, self.px(700))
        for i, option in enumerate(page.options):
            rect = (self.margin, y, width, rh - self.px(6))
            chosen = page.selected == i
            color = self._option_box(surface, rect, chosen, self.px(8))
            cx, cy, r = self.margin + self.px(22), y + (rh - self.px(6)) // 2, self.px(9)
            pg.draw.circle(surface, color, (cx, cy), r, width=max(1, self.px(2)))
            if chosen:
                pg.draw.circle(surface, color, (cx, cy), max(1, r - self.px(4)))
            self.text(surface, option, 23, color, (cx + self.px(22), cy), "midleft", bold=chosen)
            drawn.hits.append(Hit(rect, ("option", i)))
            y += rh

    def _free_text(self, surface: Any, page: ItemPage, y: int) -> None:
        pg = self._pg
        box_h = min(self.px(210), self.body_bottom - y - self.px(40))
        rect = (self.margin, y, self.body_w, box_h)
        pg.draw.rect(surface, st.BOX, rect, border_radius=self.px(8))
        pg.draw.rect(surface, st.ACCENT, rect, width=max(1, self.px(2)), border_radius=self.px(8))
        font = self.fonts.get(self.px(23))
        pad = self.px(14)
        lines = wrap(font, page.text + "|", self.body_w - 2 * pad) if page.text else ["|"]
        room = max(1, (box_h - 2 * pad) // font.get_linesize())
        ty = y + pad
        for line in lines[-room:]:
            self.text(surface, line, 23, st.INK, (self.margin + pad, ty))
            ty += font.get_linesize()
        limit = getattr(page.item, "max_length", 0)
        self.text(
            surface,
            f"{len(page.text)} / {limit} characters",
            17,
            st.MUTED,
            (self.margin + self.body_w, y + box_h + self.px(6)),
            "topright",
        )

    def _review(self, surface: Any, page: ReviewPage) -> Drawn:
        pg = self._pg
        self.frame(surface, page.title, "Review your answers", HINT_REVIEW, page.message)
        drawn = Drawn()
        rh = self.px(36)
        top = self.body_top
        room = max(1, (self.body_bottom - top) // rh)
        first = min(max(0, page.cursor - room + 1), max(0, len(page.rows) - room))
        text_font = self.fonts.get(self.px(20))
        answer_x = self.margin + round(0.66 * self.body_w)
        for index in range(first, min(len(page.rows), first + room)):
            row = page.rows[index]
            y = top + (index - first) * rh
            rect = (self.margin, y, self.body_w, rh - self.px(4))
            focused = page.cursor == index
            if focused:
                pg.draw.rect(surface, (218, 230, 249), rect, border_radius=self.px(6))
                pg.draw.rect(surface, st.ACCENT, (self.margin, y, self.px(5), rh - self.px(4)))
            cy = y + (rh - self.px(4)) // 2
            label = ellipsize(text_font, f"{row.number}.  {row.text}", answer_x - self.margin - self.px(28))
            self.text(surface, label, 20, st.INK, (self.margin + self.px(14), cy), "midleft")
            answer = ellipsize(
                self.fonts.get(self.px(20), True), row.answer, self.body_w - (answer_x - self.margin) - 8
            )
            self.text(
                surface,
                answer,
                20,
                st.ACCENT if row.answer != "(no answer)" else st.MUTED,
                (answer_x, cy),
                "midleft",
                bold=True,
            )
            drawn.hits.append(Hit(rect, ("row", index)))
        if first > 0 or first + room < len(page.rows):
            self.text(
                surface,
                f"rows {first + 1}-{min(len(page.rows), first + room)} of {len(page.rows)}",
                16,
                st.MUTED,
                (self.size[0] - self.margin, self.header_h + self.px(4)),
                "topright",
            )
        self.footer_buttons(surface, [(f"{page.submit}  ✕", ("submit",), page.on_submit)], drawn)
        return drawn
