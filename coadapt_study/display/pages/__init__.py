"""Participant pages in the task window: consent, instructions, questionnaire items, review, breaks.

- :mod:`.views`: what a page shows (plain dataclasses, no pygame); the study flow changes them.
- :mod:`.markdown`: Markdown (headings, emphasis, paragraphs, lists) parsed with markdown-it-py and laid out.
- :mod:`.style`: colours and the fonts (DejaVu Sans, shipped with matplotlib; pygame's font as fallback).
- :mod:`.render`: :class:`PageRenderer` draws a view into the window's frame and returns its click targets.
"""

from coadapt_study.display.pages.render import Hit, PageRenderer
from coadapt_study.display.pages.views import ConsentPage, InfoPage, ItemPage, Page, ReviewPage, ReviewRow

__all__ = ["ConsentPage", "Hit", "InfoPage", "ItemPage", "Page", "PageRenderer", "ReviewPage", "ReviewRow"]
