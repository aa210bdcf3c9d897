"""Text for the panel: pygame's default font (works headless), cached renders, glyph fallbacks.

pygame's default font (freesansbold) has no glyph for some symbols the prompts use, e.g. the PS4 cross
``✕``; a missing glyph would be drawn as an empty box. :meth:`TextCache.displayable` replaces such
characters by the words in :data:`GLYPH_FALLBACKS` (``"Press ✕ to start"`` -> ``"Press X (cross) to
start"``), and drops any other missing character.
"""

from __future__ import annotations

from typing import Any

#: Replacements for symbols the font may not have.
GLYPH_FALLBACKS = {
    "✕": "X (cross)",
    "×": "X (cross)",
    "○": "O (circle)",
    "△": "triangle",
    "□": "square",
    "…": "...",
    "●": "*",
}

_NOT_A_GLYPH = "\ue000"  # a private-use code point: the font draws its "missing glyph" box for it
_MAX_CACHED = 512

Color = tuple[int, int, int]


class TextCache:
    """Fonts by pixel size and rendered text surfaces by (text, size, colour).

    Args:
        pygame: the pygame module (its font module is initialised here).
    """

    def __init__(self, pygame: Any) -> None:
        self._pg = pygame
        if not pygame.font.get_init():
            pygame.font.init()
        self._fonts: dict[int, Any] = {}
        self._surfaces: dict[tuple[str, int, Color], Any] = {}
        self._missing: dict[int, set[str]] = {}
        self._clean: dict[tuple[str, int], str] = {}

    def font(self, size_px: int) -> Any:
        """The default font at ``size_px`` (pygame's size argument, about the line height in px)."""
        f = self._fonts.get(size_px)
        if f is None:
            f = self._pg.font.Font(None, size_px)
            self._fonts[size_px] = f
        return f

    def _has_glyph(self, ch: str, size_px: int) -> bool:
        if ch.isascii():
            return True
        missing = self._missing.setdefault(size_px, set())
        if ch in missing:
            return False
        f = self.font(size_px)
        notdef = f.metrics(_NOT_A_GLYPH)[0]
        ok = f.metrics(ch)[0] != notdef
        if not ok:
            missing.add(ch)
        return ok

    def displayable(self, text: str, size_px: int) -> str:
        """``text`` with characters the font lacks replaced (:data:`GLYPH_FALLBACKS`) or dropped."""
        key = (text, size_px)
        out = self._clean.get(key)
        if out is None:
            parts = []
            for ch in text:
                if self._has_glyph(ch, size_px):
                    parts.append(ch)
                else:
                    parts.append(GLYPH_FALLBACKS.get(ch, ""))
            out = "".join(parts)
            if len(self._clean) > _MAX_CACHED:
                self._clean.clear()
            self._clean[key] = out
        return out

    def render(self, text: str, size_px: int, color: Color) -> Any:
        """An anti-aliased surface of ``text`` (after glyph fallbacks); cached."""
        key = (text, size_px, color)
        s = self._surfaces.get(key)
        if s is None:
            s = self.font(size_px).render(self.displayable(text, size_px), True, color)
            if len(self._surfaces) > _MAX_CACHED:
                self._surfaces.clear()
            self._surfaces[key] = s
        return s

    def wrap(self, text: str, size_px: int, max_width_px: int) -> list[str]:
        """Split ``text`` into lines no wider than ``max_width_px`` (a single long word stays whole)."""
        f = self.font(size_px)
        lines: list[str] = []
        line = ""
        for word in self.displayable(text, size_px).split():
            trial = f"{line} {word}" if line else word
            if line and f.size(trial)[0] > max_width_px:
                lines.append(line)
                line = word
            else:
                line = trial
        if line:
            lines.append(line)
        return lines
