"""``--set KEY=VALUE``: change one protocol field for one run, validated like the file itself.

``KEY`` is the dotted path of a protocol field (``tasks.task1.reference_force_n``,
``learning.ppo.log_std_init``, ``study.blocks.0.max_episodes``: list entries by index, ``baseline.episodes``
by task number). ``VALUE`` is parsed as YAML by the same strict loader as a protocol file (``60`` is a
number, ``"60"`` a string, ``[32, 32]`` a list), written into the parsed file at ``KEY``, and the result is
validated by the same schema: an override is exactly the protocol file with that field edited.

Errors are one line each and name the override: a value that fails validation gives the schema's message
at the field (``--set learning.ppo.log_std_init=5: learning.ppo.log_std_init: Input should be less than
or equal to 2 (got 5)``); a key that is not a protocol field is refused with the nearest valid key
(difflib) suggested.
"""

from __future__ import annotations

import copy
import difflib
import re
import types
import typing
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel

from coadapt_study.errors import ProtocolError, shown
from coadapt_study.protocol.files import parse_yaml

_KEY = re.compile(r"\A[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*\Z")
#: Longest ``--set`` item accepted, characters.
MAX_OVERRIDE_CHARS = 10_000


@dataclass(frozen=True, slots=True)
class Override:
    """One ``--set KEY=VALUE``: the dotted key, the value's text as given and the value it parses to.
    ``option`` is the command-line option that gave it (a sweep's cell values are overrides given by
    ``--grid``), named by every message about it; it is not part of the override's identity."""

    key: str
    text: str
    value: Any
    option: str = field(default="--set", compare=False)

    def __str__(self) -> str:
        return f"{self.key}={self.text}"

    @property
    def label(self) -> str:
        """``--set KEY=VALUE`` (with the option that gave it), as messages name the override."""
        return f"{self.option} {self}"

    @property
    def parts(self) -> tuple[str, ...]:
        """The key's segments."""
        return tuple(self.key.split("."))


def parse_override(item: str, option: str = "--set") -> Override:
    """``"KEY=VALUE"``, given by ``option``, as an :class:`Override`; ProtocolError naming the item when it
    is malformed."""
    if len(item) > MAX_OVERRIDE_CHARS:
        raise ProtocolError(f"{option} {shown(item, 40)}: longer than {MAX_OVERRIDE_CHARS} characters")
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ProtocolError(
            f"{option} {shown(item)}: expected KEY=VALUE, e.g. tasks.task1.reference_force_n=60"
        )
    if not _KEY.match(key):
        raise ProtocolError(
            f"{option} {shown(item)}: {shown(key)} is not a dotted field path (letters, digits, '_', '.')"
        )
    key = canonical_key(key)
    try:
        value = parse_yaml(text, f"{option} {key}={shown(text)}")
    except ProtocolError as exc:
        if not _quoting_helps(str(exc)):
            raise
        raise ProtocolError(f"{exc}; {QUOTE_HINT.format(option=option, key=key)}") from None
    return Override(key, text, value, option)


#: How a message tells the user to give a text value that YAML reads as something else.
QUOTE_HINT = "a text value with YAML's special characters must be quoted: {option} '{key}=\"...\"'"


#: Parse errors that quoting the value does not cure (the value is no text YAML misread).
_NOT_CURED_BY_QUOTES = ("invalid YAML value", "the number ", "special characters are not allowed")


def _quoting_helps(message: str) -> bool:
    """Whether a YAML parse error is one a quoted value avoids (YAML syntax in a text value)."""
    return not any(part in message for part in _NOT_CURED_BY_QUOTES)


def canonical_key(key: str) -> str:
    """``key`` with each index written as a plain number (``study.blocks.00`` -> ``study.blocks.0``), so
    two spellings of one field are one key (and the same key twice is refused)."""
    return ".".join(str(int(p)) if p.isdigit() else p for p in key.split("."))


def parse_overrides(items: Iterable[str | Override]) -> tuple[Override, ...]:
    """Every ``--set`` item parsed (an :class:`Override` is taken as it is), sorted by key (the order they
    are given in does not matter); the same key given twice is refused."""
    parsed = [item if isinstance(item, Override) else parse_override(item) for item in items]
    keys = [o.key for o in parsed]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        first = next(o for o in parsed if o.key == twice[0])
        raise ProtocolError(f"{first.option} {twice[0]}: given more than once")
    return tuple(sorted(parsed, key=lambda o: o.key))


def apply_overrides(data: Any, overrides: Sequence[Override]) -> Any:
    """A deep copy of the parsed protocol ``data`` with each override written in at its key (missing
    sections are created, so an absent optional field can be set); ProtocolError naming the override
    when its path runs through a value or past a list's end."""
    if not overrides:
        return data
    out = copy.deepcopy(data) if isinstance(data, dict) else {}
    for o in overrides:
        node: Any = out
        parts = o.parts
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ProtocolError(
                        f"{o.label}: {'.'.join(parts[:depth])} is a list of {len(node)}; "
                        f"{part!r} is not an index in it (0..{len(node) - 1})"
                    )
                index: Any = int(part)
            elif isinstance(node, dict):
                index = _dict_key(node, part)
            else:
                raise ProtocolError(f"{o.label}: {'.'.join(parts[:depth])} is a value, not a section")
            if last:
                node[index] = o.value
            else:
                if isinstance(node, dict) and index not in node:
                    node[index] = {}
                node = node[index]
                if not isinstance(node, dict | list):
                    raise ProtocolError(f"{o.label}: {where} is a value, not a section")
    return out


def _dict_key(node: dict, part: str) -> Any:
    """The key of ``node`` that ``part`` names: the integer key for a mapping keyed by numbers
    (``baseline.episodes.1``), else the text."""
    if part in node:
        return part
    if part.isdigit() and (int(part) in node or any(isinstance(k, int) for k in node)):
        return int(part)
    return part


def override_of(loc: tuple[Any, ...], overrides: Sequence[Override]) -> Override | None:
    """The override an error at pydantic location ``loc`` comes from: the one whose key is the location
    (tags of tagged unions, such as an item's ``likert``, ignored) or holds it (an error inside the
    value the override gave, such as a list entry it left out), or, for an error of a whole section, the
    first override inside that section."""
    names = [str(p) for p in loc if p != "[key]"]  # a mapping key's error sits under "[key]"
    for o in overrides:
        if _follows(list(o.parts), names):
            return o
    for o in overrides:
        if len(names) > len(o.parts) and any(_follows(list(o.parts), names[:n]) for n in range(len(names))):
            return o
    for o in overrides:
        if len(names) < len(o.parts) and list(o.parts[: len(names)]) == names:
            return o
    return None


def _follows(key: list[str], loc: list[str]) -> bool:
    """``loc`` is ``key`` with extra segments (union tags) interleaved, ending at the same field."""
    if not key or not loc or key[-1] != loc[-1]:
        return False
    it = iter(loc)
    return all(part in it for part in key)


def field_paths(model: type[BaseModel], data: Any, prefix: str = "") -> list[str]:
    """Every dotted path of ``model``'s fields (nested models expanded) and of ``data`` (the parsed file,
    for list entries and mapping keys): the candidates for "did you mean"."""
    out: list[str] = []
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        out.append(path)
        sub = _model_of(info.annotation)
        if sub is not None:
            out += field_paths(sub, data.get(name) if isinstance(data, dict) else None, f"{path}.")
    out += [p for p in _data_paths(data, prefix) if p not in out]
    return out


def _data_paths(data: Any, prefix: str) -> list[str]:
    out: list[str] = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for k, v in items:
        path = f"{prefix}{k}"
        out.append(path)
        out += _data_paths(v, f"{path}.")
    return out


def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model an annotation holds (through ``Annotated`` and ``X | None``), or None."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _model_of(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        models = [m for m in map(_model_of, typing.get_args(annotation)) if m is not None]
        return models[0] if len(models) == 1 else None
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def unknown_key_message(o: Override, candidates: Sequence[str]) -> str:
    """``--set KEY=VALUE: KEY is not a protocol field; did you mean ...?``: difflib's nearest field in the
    same section when the section exists (``learning.ppo.lr`` -> ``learning.ppo.learning_rate``), else
    the nearest field anywhere."""
    parent = o.key.rpartition(".")[0]
    siblings = [c for c in candidates if c.rpartition(".")[0] == parent] if parent else []
    near = difflib.get_close_matches(o.key, siblings, n=1, cutoff=0.0) if siblings else []
    near = near or difflib.get_close_matches(o.key, candidates, n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]}?" if near else " (`coadapt protocol check --show` lists the fields)"
    return f"{o.label}: {o.key} is not a protocol field{hint}"
