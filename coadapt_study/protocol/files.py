"""Reading the files a study is given, in bounded time and memory, and YAML parsed strictly.

Every file a user hands the toolkit (protocol, personas, answers, consent text, force script) comes
through :func:`read_bounded_text`: it must be a regular file (a FIFO or ``/dev/zero`` would block or never
end), no larger than its kind's cap in bytes (checked before any parsing), and UTF-8 text.

YAML goes through :class:`StrictSafeLoader`, PyYAML's ``SafeLoader`` (plain data only, no Python
objects) extended at its composer and constructor hooks:

- numbers in exponent form without a dot or an exponent sign (``3e-4``, ``1e3``) are floats, as in
  YAML 1.2 and the editors that validate against the protocol's JSON Schema (PyYAML's YAML 1.1 rules
  would read them as strings);
- a mapping key given twice is refused, naming its line and the line of the first (``SafeLoader`` keeps
  the last one silently); merge keys (``<<: *base``) may still be overridden;
- nesting is at most :data:`MAX_YAML_DEPTH` levels;
- a document expands to at most :data:`MAX_YAML_NODES` nodes, counting an alias every time it is used,
  so an "alias bomb" (``a: &a [x, x]``, ``b: &b [*a, *a]``, ...) is refused before anything walks it;
  recursive aliases are refused.

Errors are one line naming the file (and the line, where YAML knows it); the caller's error class is
raised (:class:`~coadapt_study.errors.ProtocolError` by default).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import ComposerError
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode, Node, SequenceNode

from coadapt_study.errors import CoadaptError, ProtocolError

#: Size caps, bytes. The shipped protocol is ~20 kB and its personas ~10 kB; a force script holds one
#: short row per change of force (8 MiB is hours of 50 Hz rows).
MAX_PROTOCOL_BYTES = 1 << 20
MAX_PERSONAS_BYTES = 1 << 20
MAX_ANSWERS_BYTES = 1 << 20
MAX_CONSENT_BYTES = 256 << 10
MAX_SCRIPT_BYTES = 8 << 20

#: Deepest nesting of YAML collections (the shipped protocol nests 5 deep).
MAX_YAML_DEPTH = 32
#: Most nodes a YAML document may expand to, aliases counted at every use (the shipped protocol: ~1500).
MAX_YAML_NODES = 100_000

_MERGE_TAG = "tag:yaml.org,2002:merge"


class StrictSafeLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses duplicate keys, deep nesting and documents that expand too far."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        """Compose as ``SafeLoader`` does, refusing nesting deeper than :data:`MAX_YAML_DEPTH`."""
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                mark = self.peek_event().start_mark
                raise ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> Node | None:
        """Compose a document and refuse it when it expands to more than :data:`MAX_YAML_NODES` nodes."""
        node = super().compose_document()
        if node is not None:
            _expanded_size(node, {}, set())
        return node

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Any, Any]:
        """Construct a mapping as ``SafeLoader`` does, refusing a key given twice in it."""
        if isinstance(node, MappingNode):
            first: dict[Any, Node] = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    earlier = first.get(key)
                except TypeError:  # unhashable: SafeLoader's own check names it
                    continue
                if earlier is not None:
                    raise ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"duplicate key {key!r} (first given on line {earlier.start_mark.line + 1})",
                        key_node.start_mark,
                    )  # fmt: skip
                first[key] = key_node
        return super().construct_mapping(node, deep=deep)


StrictSafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _expanded_size(node: Node, sizes: dict[int, int], open_nodes: set[int]) -> int:
    """Nodes under ``node`` with every alias expanded (memoised on node identity, so this is linear in
    the file); raises ComposerError past :data:`MAX_YAML_NODES` or on a recursive alias."""
    key = id(node)
    if key in sizes:
        return sizes[key]
    if key in open_nodes:
        raise ComposerError(None, None, "recursive alias (a node that contains itself)", node.start_mark)
    open_nodes.add(key)
    total = 1
    if isinstance(node, SequenceNode):
        children: list[Node] = list(node.value)
    elif isinstance(node, MappingNode):
        children = [n for pair in node.value for n in pair]
    else:
        children = []
    for child in children:
        total += _expanded_size(child, sizes, open_nodes)
        if total > MAX_YAML_NODES:
            raise ComposerError(
                None, None, f"expands to more than {MAX_YAML_NODES} nodes (aliases counted at each use)",
                node.start_mark,
            )  # fmt: skip
    open_nodes.discard(key)
    sizes[key] = total
    return total


def read_bounded_bytes(
    path: str | Path, *, limit: int, what: str, error: type[CoadaptError] = ProtocolError
) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; ``error`` naming ``path`` and ``what`` (e.g.
    "protocol file") otherwise: not found, a directory, not a regular file, too large, unreadable."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{p}: {what} not found") from None
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{p}: not a regular file ({what}s are read from regular files only)")
    if st.st_size > limit:
        raise error(f"{p}: {st.st_size} bytes, over the {what} limit of {limit} bytes")
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror}") from None
    if len(data) > limit:  # it grew after the stat
        raise error(f"{p}: over the {what} limit of {limit} bytes")
    return data


def read_bounded_text(
    path: str | Path, *, limit: int, what: str, error: type[CoadaptError] = ProtocolError
) -> str:
    """:func:`read_bounded_bytes` decoded as UTF-8 (``error`` naming the first bad byte otherwise)."""
    data = read_bounded_bytes(path, limit=limit, what=what, error=error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = data[exc.start : exc.start + 1]
        raise error(f"{path}: {what} is not UTF-8 text (byte {exc.start}: {bad!r})") from None


def parse_yaml(text: str, source: str, *, error: type[CoadaptError] = ProtocolError) -> Any:
    """Parse one YAML document with :class:`StrictSafeLoader`; ``error`` as ``source: line N: ...``."""
    try:
        return yaml.load(text, Loader=StrictSafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" line {mark.line + 1}:" if mark is not None else ""
        problem = " ".join(str(exc.problem or exc.context or "").split())
        raise error(f"{source}:{where} invalid YAML: {problem}") from None
    except yaml.YAMLError as exc:
        raise error(f"{source}: invalid YAML: {' '.join(str(exc).split())}") from None
    except ValueError as exc:  # a scalar YAML resolves but Python cannot build (a 5000-digit int, 2024-13-40)
        raise error(f"{source}: invalid YAML value: {' '.join(str(exc).split())}") from None


def load_yaml_file(
    path: str | Path, *, limit: int, what: str, error: type[CoadaptError] = ProtocolError
) -> Any:
    """Read a YAML file within ``limit`` bytes and parse it strictly (see the module docstring)."""
    return parse_yaml(read_bounded_text(path, limit=limit, what=what, error=error), str(path), error=error)


def resolve_inside(base_dir: str | Path, name: str | Path, field: str) -> Path:
    """``name`` (relative to ``base_dir``) resolved, symlinks followed; ValueError naming ``field`` when it
    lands outside ``base_dir`` (a protocol may only name files in its own folder)."""
    base = Path(base_dir).resolve()
    target = (base / Path(name)).resolve()
    if not target.is_relative_to(base):
        raise ValueError(f"{field} {str(name)!r} resolves to {target}, outside the protocol's folder {base}")
    return target
