"""Administering a questionnaire: interactively in a terminal, or from a scripted answers file.

Every answer is handed to ``on_answer`` the moment it is given (the runner records it at once), so a crash
loses at most the question on screen; items already answered are skipped when resuming. A skipped
optional item is reported as ``None``.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping
from pathlib import Path
from typing import Any

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.files import MAX_ANSWERS_BYTES, load_yaml_file
from coadapt_study.protocol.study import (
    ChoiceItem,
    FreeTextItem,
    LikertItem,
    Questionnaire,
    QuestionnaireItem,
)

#: An answer: a Likert point (int), a choice option's text, free text, or None for a skipped optional item.
Answer = int | str | None


def ask_questionnaire(
    q: Questionnaire,
    ask: Callable[[str], str],
    say: Callable[[str], None],
    on_answer: Callable[[str, Answer], None],
    answered: Collection[str] = frozenset(),
) -> dict[str, Answer]:
    """Ask every item of ``q`` not in ``answered``, in order; returns the answers given in this call.

    ``ask(prompt)`` returns one line typed by the participant, ``say(text)`` shows text. Invalid input is
    re-asked with a short reason; an empty answer skips an optional item.
    """
    say(f"{q.title}\n{q.instructions}".rstrip())
    total = len(q.items)
    given: dict[str, Answer] = {}
    for number, item in enumerate(q.items, start=1):
        if item.id in answered:
            continue
        say(f"[{number}/{total}] {item.text}")
        options = _options_text(item)
        if options:
            say(options)
        value = _ask_item(item, ask, say)
        on_answer(item.id, value)
        given[item.id] = value
    return given


def _options_text(item: QuestionnaireItem) -> str:
    if isinstance(item, LikertItem):
        return "   ".join(f"{i} = {label}" for i, label in enumerate(item.anchors, start=1))
    if isinstance(item, ChoiceItem):
        return "   ".join(f"{i}) {option}" for i, option in enumerate(item.options, start=1))
    return ""


def _prompt(item: QuestionnaireItem) -> str:
    skip = ", Enter to skip" if item.optional else ""
    if isinstance(item, LikertItem):
        return f"Your answer (1-{item.scale}{skip}): "
    if isinstance(item, ChoiceItem):
        return f"Your choice (1-{len(item.options)}{skip}): "
    return f"Your answer{' (Enter to skip)' if item.optional else ''}: "


def _ask_item(item: QuestionnaireItem, ask: Callable[[str], str], say: Callable[[str], None]) -> Answer:
    prompt = _prompt(item)
    while True:
        raw = ask(prompt).strip()
        if not raw:
            if item.optional:
                return None
            say("An answer is required for this question.")
            continue
        value, reason = parse_answer(item, raw)
        if reason is None:
            return value
        say(reason)


def parse_answer(item: QuestionnaireItem, raw: str) -> tuple[Answer, str | None]:
    """Interpret typed text for ``item``: ``(value, None)`` if valid, else ``(None, reason)``."""
    if isinstance(item, LikertItem):
        if not (raw.isascii() and raw.isdigit()):
            return None, f"Please type a whole number from 1 to {item.scale} (got {raw!r})."
        point = int(raw)
        if not 1 <= point <= item.scale:
            return None, f"{point} is out of range: please type a number from 1 to {item.scale}."
        return point, None
    if isinstance(item, ChoiceItem):
        if raw.isascii() and raw.isdigit() and 1 <= int(raw) <= len(item.options):
            return item.options[int(raw) - 1], None
        for option in item.options:
            if option.casefold() == raw.casefold():
                return option, None
        return None, f"Please type a number from 1 to {len(item.options)} (got {raw!r})."
    if len(raw) > item.max_length:
        return None, f"Please keep your answer under {item.max_length} characters."
    return raw, None


def validate_scripted(item: QuestionnaireItem, questionnaire_id: str, value: Any) -> Answer:
    """Check a scripted answer for ``item``; ProtocolError naming the item and the value if it is invalid."""
    where = f"answers: {questionnaire_id}.{item.id}"
    if value is None or (isinstance(value, str) and not value.strip()):
        if item.optional:
            return None
        raise ProtocolError(f"{where}: an answer is required (got {value!r})")
    if isinstance(item, LikertItem):
        if isinstance(value, bool) or not isinstance(value, int | str):
            raise ProtocolError(f"{where}: {value!r} is not a point 1..{item.scale}")
        parsed, reason = parse_answer(item, str(value).strip())
    elif isinstance(item, ChoiceItem):
        if not isinstance(value, str) or value not in item.options:
            raise ProtocolError(f"{where}: {value!r} is not one of {item.options}")
        parsed, reason = value, None
    else:
        assert isinstance(item, FreeTextItem)
        if not isinstance(value, str):
            raise ProtocolError(f"{where}: {value!r} is not text")
        parsed, reason = parse_answer(item, value.strip())
    if reason is not None:
        raise ProtocolError(f"{where}: invalid value {value!r}: {reason}")
    return parsed


def answer_from_mapping(
    q: Questionnaire, answers: Mapping[str, Any], answered: Collection[str] = frozenset()
) -> list[tuple[str, Answer]]:
    """Scripted answers for ``q`` in item order, validated; items in ``answered`` are left out.

    ``answers`` maps item id to value. An unknown item id, a missing required item or an invalid value is
    a ProtocolError naming the item and the value; a missing optional item is skipped (``None``).
    """
    if not isinstance(answers, Mapping):
        raise ProtocolError(f"answers: {q.id} must map item ids to values, got {type(answers).__name__}")
    unknown = sorted(set(answers) - set(q.item_ids))
    if unknown:
        raise ProtocolError(f"answers: {q.id} has unknown items {unknown}")
    return [
        (item.id, validate_scripted(item, q.id, answers.get(item.id)))
        for item in q.items
        if item.id not in answered
    ]


def load_answers(
    path: str | Path, questionnaire_ids: Iterable[str] | None = None
) -> dict[str, dict[str, Any]]:
    """Read an answers file (YAML or JSON): questionnaire id → item id → value.

    With ``questionnaire_ids``, an unknown questionnaire id is a ProtocolError. Values are checked later,
    per questionnaire, by :func:`answer_from_mapping`.
    """
    p = Path(path)
    data = load_yaml_file(p, limit=MAX_ANSWERS_BYTES, what="answers file")
    if not isinstance(data, dict):
        raise ProtocolError(f"{p}: top level must map questionnaire ids to answers")
    for qid, items in data.items():
        if not isinstance(items, dict):
            raise ProtocolError(f"{p}: {qid} must map item ids to values, got {type(items).__name__}")
    if questionnaire_ids is not None:
        known = set(questionnaire_ids)
        unknown = sorted(str(k) for k in data if k not in known)
        if unknown:
            raise ProtocolError(f"{p}: unknown questionnaires {unknown}")
    return {str(k): dict(v) for k, v in data.items()}
