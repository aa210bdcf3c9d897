"""Markdown for participant pages: parsed with markdown-it-py (CommonMark), laid out in lines.

Supported: headings (``#`` .. ``###``), paragraphs, **strong**, *emphasis*, ``code`` (shown plain), links
(their text), bullet and numbered lists (one level of nesting is indented further). Line breaks inside a
paragraph are spaces; blocks are separated by vertical space.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from markdown_it import MarkdownIt

from coadapt_study.display.pages.style import PageFonts


@dataclass(frozen=True, slots=True)
class Run:
    """Text in one style."""

    text: str
    bold: bool = False
    italic: bool = False


@dataclass(frozen=True, slots=True)
class Block:
    """A heading (``h1``..``h3``), a paragraph (``p``) or a list item (``li``, with its marker)."""

    kind: str
    runs: tuple[Run, ...]
    marker: str = ""  # "•" or "3." for list items
    depth: int = 0  # list nesting (0 = top level)


@lru_cache(maxsize=32)
def parse_markdown(text: str) -> tuple[Block, ...]:
    """The blocks of a Markdown text, in order (see the module docstring for what is supported)."""
    tokens = MarkdownIt("commonmark").parse(text)
    blocks: list[Block] = []
    lists: list[list[Any]] = []  # stack of [ordered, next number]
    kind, marker = "p", ""
    for tok in tokens:
        if tok.type == "heading_open":
            kind = tok.tag if tok.tag in ("h1", "h2", "h3") else "h3"
        elif tok.type in ("bullet_list_open", "ordered_list_open"):
            start = int(tok.attrs.get("start", 1) or 1) if tok.type == "ordered_list_open" else 0
            lists.append([tok.type == "ordered_list_open", start])
        elif tok.type in ("bullet_list_close", "ordered_list_close"):
            lists.pop()
        elif tok.type == "list_item_open":
            ordered, number = lists[-1]
            marker = f"{number}." if ordered else "•"
            lists[-1][1] += 1
        elif tok.type == "paragraph_open":
            kind = "li" if lists else "p"
        elif tok.type == "inline":
            runs = _inline_runs(tok.children or [])
            if runs:
                depth = max(0, len(lists) - 1)
                blocks.append(Block(kind, tuple(runs), marker if kind == "li" else "", depth))
            marker = ""
            kind = "p"
    return tuple(blocks)


def _inline_runs(children: list[Any]) -> list[Run]:
    runs: list[Run] = []
    bold = italic = False
    for child in children:
        if child.type == "strong_open":
            bold = True
        elif child.type == "strong_close":
            bold = False
        elif child.type == "em_open":
            italic = True
        elif child.type == "em_close":
            italic = False
        elif child.type in ("softbreak", "hardbreak"):
            runs.append(Run(" ", bold, italic))
        elif child.type in ("text", "code_inline"):
            runs.append(Run(child.content, bold, italic))
    return runs


def plain_text(text: str) -> str:
    """The Markdown text without markup (blocks on separate lines), e.g. for the experimenter's log."""
    lines = []
    for b in parse_markdown(text):
        body = "".join(r.text for r in b.runs)
        lines.append(f"{'  ' * b.depth}{b.marker} {body}".strip() if b.marker else body)
    return "\n".join(lines)


#: Font size (px) of each block kind, relative to the body size; bold headings.
_SCALE = {"h1": 1.45, "h2": 1.18, "h3": 1.05, "p": 1.0, "li": 1.0}
#: Space above each block kind, in body line heights.
_SPACE_ABOVE = {"h1": 0.2, "h2": 0.9, "h3": 0.7, "p": 0.55, "li": 0.2}


@dataclass(frozen=True, slots=True)
class Piece:
    """A word group in one style at ``x`` (px from the text's left edge) on a laid-out line."""

    x: int
    text: str
    size: int
    bold: bool
    italic: bool


@dataclass(slots=True)
class Line:
    """One laid-out line: its top ``y`` (px from the text's top), height and pieces."""

    y: int
    height: int
    pieces: list[Piece] = field(default_factory=list)


def layout_markdown(fonts: PageFonts, text: str, width: int, body_px: int) -> tuple[list[Line], int]:
    """Lines of ``text`` wrapped to ``width`` px at body size ``body_px``; returns (lines, height px)."""
    lines: list[Line] = []
    y = 0
    body_line = fonts.get(body_px).get_linesize()
    for index, block in enumerate(parse_markdown(text)):
        size = round(body_px * _SCALE[block.kind])
        heading = block.kind.startswith("h")
        if index:
            y += round(_SPACE_ABOVE[block.kind] * body_line)
        indent = 0
        if block.kind == "li":
            indent = round(body_px * (1.6 + 1.6 * block.depth))
        line_h = fonts.get(size, bold=heading).get_linesize()
        line = Line(y, line_h)
        if block.marker:
            marker_font = fonts.get(size)
            mx = indent - marker_font.size(block.marker + " ")[0]
            line.pieces.append(Piece(max(0, mx), block.marker, size, False, False))
        x = indent
        for run in block.runs:
            bold = run.bold or heading
            font = fonts.get(size, bold, run.italic)
            for word in _words(run.text):
                w = font.size(word)[0]
                if word.strip() and x + w > width and x > indent:
                    lines.append(line)
                    y += line_h
                    line = Line(y, line_h)
                    x = indent
                if not word.strip() and x == indent:
                    continue  # no leading space on a wrapped line
                line.pieces.append(Piece(x, word, size, bold, run.italic))
                x += w
        lines.append(line)
        y += line_h
    return lines, y


def _words(text: str) -> list[str]:
    """``"a bc  d"`` -> ``["a", " ", "bc", " ", "d"]`` (runs of spaces become one space)."""
    out: list[str] = []
    for i, word in enumerate(text.split(" ")):
        if i and (not out or out[-1] != " "):
            out.append(" ")
        if word:
            out.append(word)
    return out
