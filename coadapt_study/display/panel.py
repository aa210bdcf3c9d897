"""The panel beside the scene: episode, task, the participant's input, dominance, prompt, progress.

Everything is drawn with pygame primitives and the default font into the window's frame surface; the
colour scheme keeps red for the contact marker only (the contact dot in the panel uses the same red).
"""

from __future__ import annotations

import math
from typing import Any

from coadapt_study.display.layout import Layout
from coadapt_study.display.state import DisplayState
from coadapt_study.display.text import Color, TextCache

BACKGROUND: Color = (28, 32, 38)
TEXT: Color = (232, 234, 238)
MUTED: Color = (150, 156, 166)
TRACK: Color = (58, 64, 74)
HUMAN: Color = (70, 150, 235)  # the participant's colour: input bar, left end of the dominance gauge
ROBOT: Color = (245, 170, 55)  # the robot's colour: right end of the dominance gauge
POINTER: Color = (255, 255, 255)
PROGRESS: Color = (95, 195, 125)
CONTACT: Color = (230, 25, 25)
PROMPT: Color = (255, 226, 120)


def nice_tick_step(full_scale: float, max_ticks: int = 6) -> float:
    """The smallest 1-2-5 step giving at most ``max_ticks`` intervals over ``0 .. full_scale`` (100 -> 20)."""
    raw = full_scale / max_ticks
    base = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * base >= raw:
            return m * base
    return 10.0 * base


def _fmt_tick(value: float) -> str:
    return f"{value:.0f}" if float(value).is_integer() else f"{value:g}"


class Panel:
    """Draws a :class:`DisplayState` into the panel rectangle of a :class:`Layout`.

    Args:
        pygame: the pygame module.
        layout: the window layout.
        text: the shared text cache.
    """

    def __init__(self, pygame: Any, layout: Layout, text: TextCache) -> None:
        self._pg = pygame
        self.layout = layout
        self._text = text
        self._gauge_track = self._make_gauge_track()

    def _make_gauge_track(self) -> Any:
        """The dominance gauge's track: a horizontal gradient from the human to the robot colour."""
        pg = self._pg
        _, _, w, h = self.layout.dominance_gauge
        track = pg.Surface((w, h))
        for x in range(w):
            t = x / max(w - 1, 1)
            c = tuple(round(a + (b - a) * t) for a, b in zip(HUMAN, ROBOT, strict=True))
            pg.draw.line(track, c, (x, 0), (x, h - 1))
        return track

    def _blit(
        self, surface: Any, text: str, size: int, color: Color, pos: tuple[int, int], anchor: str = "topleft"
    ) -> Any:
        img = self._text.render(text, size, color)
        rect = img.get_rect(**{anchor: pos})
        surface.blit(img, rect)
        return rect

    def draw(self, surface: Any, state: DisplayState) -> None:
        """Draw the whole panel for ``state`` (fills its background first)."""
        L = self.layout
        surface.fill(BACKGROUND, self._pg.Rect(L.panel))
        self._draw_header(surface, state)
        self._draw_input(surface, state)
        self._draw_dominance(surface, state)
        self._draw_prompt(surface, state)
        if state.progress is not None:
            self._draw_progress(surface, state.progress)

    def _draw_header(self, surface: Any, state: DisplayState) -> None:
        L = self.layout
        x = L.panel[0] + L.pad
        episode = f"Episode {state.episode} / {state.episode_limit}" if state.episode else "Episode –"
        self._blit(surface, episode, L.font_episode, TEXT, (x, L.header_y))
        if state.task:
            self._blit(surface, state.task, L.font_task, MUTED, (x, L.task_y))

    def _draw_input(self, surface: Any, state: DisplayState) -> None:
        pg, L = self._pg, self.layout
        bx, by, bw, bh = L.input_bar
        self._blit(
            surface, "Your input (press force)", L.font_label, TEXT, (L.panel[0] + L.pad, L.input_label_y)
        )
        pg.draw.rect(surface, TRACK, L.input_bar)
        fill_h = round(state.force_fraction * bh)
        if fill_h > 0:
            pg.draw.rect(surface, HUMAN, (bx, by + bh - fill_h, bw, fill_h))
        step = nice_tick_step(state.force_max_n)
        n = int(state.force_max_n / step + 1e-9)
        for i in range(n + 1):
            value = i * step
            ty = by + bh - round(value / state.force_max_n * bh)
            pg.draw.line(surface, MUTED, (bx + bw, ty), (bx + bw + 6, ty), 2)
            label = _fmt_tick(value) + (" N" if i == n else "")
            self._blit(surface, label, L.font_tick, MUTED, (bx + bw + 10, ty), "midleft")
        vx = L.value_x
        self._blit(surface, f"{state.human_force_n:.0f} N", L.font_value, HUMAN, (vx, by + round(0.05 * bh)))
        cy = by + round(0.42 * bh)
        r = max(5, L.font_label // 3)
        if state.contact:
            pg.draw.circle(surface, CONTACT, (vx + r, cy), r)
            self._blit(surface, "Contact", L.font_label, TEXT, (vx + 2 * r + 8, cy), "midleft")
        else:
            pg.draw.circle(surface, MUTED, (vx + r, cy), r, 2)
            self._blit(surface, "No contact", L.font_label, MUTED, (vx + 2 * r + 8, cy), "midleft")
        if state.show_force_readout:
            ry = by + round(0.62 * bh)
            for label, value in (("Force", state.measured_force_n), ("Target", state.reference_force_n)):
                text = f"{label} {value:.0f} N" if value is not None else f"{label} –"
                rect = self._blit(surface, text, L.font_label, TEXT, (vx, ry))
                ry = rect.bottom + 4

    def _draw_dominance(self, surface: Any, state: DisplayState) -> None:
        pg, L = self._pg, self.layout
        gx, gy, gw, gh = L.dominance_gauge
        self._blit(surface, "Dominance", L.font_label, TEXT, (gx, L.dominance_label_y))
        value = "–" if state.dominance is None else f"{state.dominance:.2f}"
        self._blit(surface, value, L.font_label, TEXT, (gx + gw, L.dominance_label_y), "topright")
        surface.blit(self._gauge_track, (gx, gy))
        half = max(3, gh // 4)
        ly = gy + gh + half + 3
        self._blit(surface, "0 human", L.font_tick, HUMAN, (gx, ly))
        self._blit(surface, "robot 1", L.font_tick, ROBOT, (gx + gw, ly), "topright")
        if state.dominance is not None:
            px = gx + round(state.dominance * (gw - 1))
            pg.draw.rect(surface, POINTER, (px - 1, gy - half, 3, gh + 2 * half))
            pg.draw.polygon(
                surface,
                POINTER,
                [(px - half - 2, gy - 2 * half), (px + half + 2, gy - 2 * half), (px, gy - half)],
            )

    def _draw_prompt(self, surface: Any, state: DisplayState) -> None:
        """The prompt, wrapped; the font shrinks (down to 60 %) until it fits above the progress bar."""
        L = self.layout
        if not state.prompt:
            return
        x, y = L.panel[0] + L.pad, L.prompt_y
        width = L.panel[2] - 2 * L.pad
        room = L.progress_bar[1] - 6 - y
        size = L.font_prompt
        lines = self._text.wrap(state.prompt, size, width)
        while size > 0.6 * L.font_prompt and len(lines) * self._text.font(size).get_linesize() > room:
            size -= 2
            lines = self._text.wrap(state.prompt, size, width)
        max_lines = max(1, room // self._text.font(size).get_linesize())
        if len(lines) > max_lines:
            lines = [*lines[: max_lines - 1], lines[max_lines - 1] + " ..."]
        for line in lines:
            rect = self._blit(surface, line, size, PROMPT, (x, y))
            y = rect.bottom + 2

    def _draw_progress(self, surface: Any, progress: float) -> None:
        pg, L = self._pg, self.layout
        x, y, w, h = L.progress_bar
        pg.draw.rect(surface, TRACK, L.progress_bar)
        fill = round(progress * w)
        if fill > 0:
            pg.draw.rect(surface, PROGRESS, (x, y, fill, h))
        pg.draw.rect(surface, MUTED, L.progress_bar, 1)
        self._blit(surface, f"{100 * progress:.0f} %", L.font_tick, TEXT, (x + w // 2, y + h // 2), "center")
