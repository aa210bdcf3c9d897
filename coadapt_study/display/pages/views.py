"""What each participant page shows: plain dataclasses (no pygame), changed by the study's page flow.

Every page has a ``page_id`` (``consent``, ``pre_03_age_band``, ``pre_review``, ``break_task2`` ...), which
names its screenshot, and a ``message`` line (e.g. "Please choose an answer").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from coadapt_study.protocol.study import ChoiceItem, FreeTextItem, LikertItem, QuestionnaireItem


@dataclass
class InfoPage:
    """Text and one button: instructions, the training's explanation, a break, "press ✕ to start"."""

    page_id: str
    title: str
    body: str  # Markdown
    button: str = "Continue"
    scroll: int = 0  # px the body is scrolled down
    message: str = ""


@dataclass
class ConsentPage:
    """The consent form (Markdown, scrollable) with explicit agree and decline buttons.

    ``focus``: None (no button chosen yet: ✕ alone does nothing), 0 = agree, 1 = decline.
    """

    title: str
    body: str
    version: str
    page_id: str = "consent"
    agree: str = "I agree to take part"
    decline: str = "I do not agree"
    focus: int | None = None
    scroll: int = 0
    message: str = ""


@dataclass
class ItemPage:
    """One questionnaire item, with the progress line ("Item 3 of 12").

    ``selected``: the chosen option (0-based: Likert point - 1, or the choice option); ``text``: free text.
    """

    page_id: str
    title: str
    instructions: str
    item: QuestionnaireItem
    number: int
    total: int
    selected: int | None = None
    text: str = ""
    message: str = ""
    last: bool = False  # the next page is the review

    @property
    def options(self) -> list[str]:
        """Likert anchors or choice options (empty for free text)."""
        if isinstance(self.item, LikertItem):
            return list(self.item.anchors)
        if isinstance(self.item, ChoiceItem):
            return list(self.item.options)
        return []

    @property
    def kind(self) -> str:
        """``likert``, ``choice`` or ``free_text``."""
        return self.item.type

    @property
    def is_free_text(self) -> bool:
        """True for a free-text item (typed on the keyboard)."""
        return isinstance(self.item, FreeTextItem)


@dataclass(frozen=True)
class ReviewRow:
    """One answered item on the review page."""

    number: int
    text: str
    answer: str


@dataclass
class ReviewPage:
    """All answers of a questionnaire; choose one to change it, or submit (the last entry)."""

    page_id: str
    title: str
    rows: list[ReviewRow] = field(default_factory=list)
    cursor: int = 0  # 0..len(rows); len(rows) is the submit button
    submit: str = "Submit answers"
    message: str = ""

    @property
    def on_submit(self) -> bool:
        """The cursor is on the submit button."""
        return self.cursor >= len(self.rows)


Page = InfoPage | ConsentPage | ItemPage | ReviewPage
