"""Participant pages: Markdown parsed into headings, emphasis and lists; pages drawn with click targets."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from coadapt_study.display.pages import ConsentPage, InfoPage, ItemPage, PageRenderer, ReviewPage, ReviewRow
from coadapt_study.display.pages import style as st
from coadapt_study.display.pages.markdown import layout_markdown, parse_markdown, plain_text
from coadapt_study.protocol.loader import default_protocol_path, load_protocol

STUDY = load_protocol(default_protocol_path()).study


@pytest.fixture(scope="module")
def renderer() -> PageRenderer:
    pygame.font.init()
    return PageRenderer(pygame, (1280, 720))


def _pixels(surface) -> np.ndarray:
    return pygame.surfarray.array3d(surface).transpose(1, 0, 2)


def _share(img: np.ndarray, rect, color) -> float:
    x, y, w, h = rect
    region = img[y : y + h, x : x + w].reshape(-1, 3)
    return float(np.all(np.abs(region.astype(int) - color) <= 8, axis=1).mean())


def test_markdown_gives_headings_emphasis_and_numbered_lists() -> None:
    blocks = parse_markdown("# Title\n\nSome **bold** and *soft* text.\n\n1. one\n2. two\n\n- dot\n")
    assert [b.kind for b in blocks] == ["h1", "p", "li", "li", "li"]
    runs = blocks[1].runs
    assert [(r.text, r.bold, r.italic) for r in runs] == [
        ("Some ", False, False), ("bold", True, False), (" and ", False, False), ("soft", False, True),
        (" text.", False, False),
    ]  # fmt: skip
    assert [b.marker for b in blocks[2:]] == ["1.", "2.", "•"]


def test_consent_text_is_shown_without_markup() -> None:
    text = plain_text(STUDY.consent.text)
    assert "**" not in text and "## " not in text
    assert "Purpose of the study" in text and "Consent form version 1" in text


def test_markdown_wraps_to_the_width(renderer) -> None:
    narrow, h_narrow = layout_markdown(renderer.fonts, STUDY.consent.text, 400, 20)
    wide, h_wide = layout_markdown(renderer.fonts, STUDY.consent.text, 1100, 20)
    assert len(narrow) > len(wide) and h_narrow > h_wide
    for line in narrow:
        for piece in (p for p in line.pieces if p.text.strip()):
            width = renderer.fonts.get(piece.size, piece.bold, piece.italic).size(piece.text)[0]
            assert piece.x + width <= 400, piece.text


def test_long_consent_scrolls_and_offers_agree_and_decline(renderer) -> None:
    surface = pygame.Surface((1280, 720))
    page = ConsentPage("Informed consent", STUDY.consent.text, STUDY.consent.version)
    drawn = renderer.draw(surface, page)
    assert drawn.max_scroll > 0
    assert {h.target for h in drawn.hits} == {("agree",), ("decline",)}
    top = _pixels(surface).copy()
    page.scroll = drawn.max_scroll
    renderer.draw(surface, page)
    assert not np.array_equal(top, _pixels(surface))


def test_likert_page_highlights_only_the_selected_anchor(renderer) -> None:
    surface = pygame.Surface((1280, 720))
    item = STUDY.post_questionnaire.items[0]
    page = ItemPage("post_01", "After Task 2", "", item, 1, 18, selected=3)
    drawn = renderer.draw(surface, page)
    options = {h.target[1]: h.rect for h in drawn.hits if h.target[0] == "option"}
    assert sorted(options) == [0, 1, 2, 3, 4]
    img = _pixels(surface)
    assert _share(img, options[3], st.ACCENT) > 0.5
    assert all(_share(img, options[i], st.ACCENT) < 0.05 for i in (0, 1, 2, 4))


def test_review_page_lists_every_answer_and_a_submit_button(renderer) -> None:
    surface = pygame.Surface((1280, 720))
    rows = [ReviewRow(i, f"Question {i}", "Agree (4)") for i in range(1, 19)]
    drawn = renderer.draw(surface, ReviewPage("post_review", "After Task 2", rows, cursor=18))
    targets = [h.target for h in drawn.hits]
    assert ("submit",) in targets
    assert len([t for t in targets if t[0] == "row"]) >= 12  # the rest scroll into view with the cursor


def test_info_page_has_one_button(renderer) -> None:
    surface = pygame.Surface((1280, 720))
    drawn = renderer.draw(surface, InfoPage("training", "Training", STUDY.training.explanation))
    assert [h.target for h in drawn.hits] == [("next",)]
    assert _pixels(surface).std() > 10.0
