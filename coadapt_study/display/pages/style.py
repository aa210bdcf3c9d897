"""Colours and fonts of the participant pages.

Pages use a light theme (dark text on an off-white page, as on paper: the screenshots go into ethics
applications and methods sections). Text is set in DejaVu Sans, which matplotlib (a dependency) ships in
``mpl-data/fonts/ttf`` and which has the PS4 symbols ✕ ○ △ □; the font files are located without
importing matplotlib. Without them, pygame's default font is used with synthetic bold / italic.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

Color = tuple[int, int, int]

PAGE: Color = (246, 247, 249)
INK: Color = (24, 28, 36)
MUTED: Color = (96, 104, 116)
RULE: Color = (206, 211, 219)
ACCENT: Color = (32, 102, 196)  # selection and focus
ACCENT_TEXT: Color = (255, 255, 255)
BOX: Color = (255, 255, 255)
WARN: Color = (176, 32, 32)
SCROLL_TRACK: Color = (226, 229, 234)
SCROLL_THUMB: Color = (150, 158, 170)

#: (bold, italic) -> DejaVu file name.
_FILES = {
    (False, False): "DejaVuSans.ttf",
    (True, False): "DejaVuSans-Bold.ttf",
    (False, True): "DejaVuSans-Oblique.ttf",
    (True, True): "DejaVuSans-BoldOblique.ttf",
}


def dejavu_dir() -> Path | None:
    """matplotlib's folder of DejaVu fonts, or None when matplotlib (or the fonts) are missing."""
    spec = importlib.util.find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        return None
    folder = Path(next(iter(spec.submodule_search_locations))) / "mpl-data" / "fonts" / "ttf"
    return folder if (folder / _FILES[(False, False)]).is_file() else None


class PageFonts:
    """Fonts by (size px, bold, italic), cached.

    Args:
        pygame: the pygame module (its font module is initialised here).
    """

    def __init__(self, pygame: Any) -> None:
        self._pg = pygame
        if not pygame.font.get_init():
            pygame.font.init()
        self._dir = dejavu_dir()
        self._fonts: dict[tuple[int, bool, bool], Any] = {}

    @property
    def family(self) -> str:
        """``DejaVu Sans`` or ``pygame default``."""
        return "DejaVu Sans" if self._dir is not None else "pygame default"

    def get(self, size: int, bold: bool = False, italic: bool = False) -> Any:
        """The font at ``size`` px (pygame's size: about the line height)."""
        key = (size, bold, italic)
        font = self._fonts.get(key)
        if font is None:
            if self._dir is not None:
                font = self._pg.font.Font(str(self._dir / _FILES[(bold, italic)]), size)
            else:
                font = self._pg.font.Font(None, round(size * 1.3))
                font.set_bold(bold)
                font.set_italic(italic)
            self._fonts[key] = font
        return font


class ScaledCanvas:
    """What a page-like view draws with: the layout is written for a 720 px tall window and scaled to
    ``size``; text is drawn in :class:`PageFonts` at the scaled size.

    Args:
        pygame: the pygame module.
        size: the window size, px.
    """

    def __init__(self, pygame: Any, size: tuple[int, int]) -> None:
        self._pg = pygame
        self.size = size
        self.fonts = PageFonts(pygame)
        self.u = size[1] / 720.0

    def px(self, value: float) -> int:
        """``value`` (px at 720 px height) at this window's size, at least 1 px."""
        return max(1, round(value * self.u))

    def text(
        self,
        surface: Any,
        text: str,
        size: float,
        color: Color,
        pos: tuple[int, int],
        anchor: str = "topleft",
        bold: bool = False,
        italic: bool = False,
    ) -> Any:
        """Draw ``text`` at ``size`` (px at 720 px height) with its ``anchor`` point (a pygame ``Rect``
        attribute name) at ``pos``; returns the drawn rect."""
        img = self.fonts.get(self.px(size), bold, italic).render(text, True, color)
        rect = img.get_rect(**{anchor: pos})
        surface.blit(img, rect)
        return rect
