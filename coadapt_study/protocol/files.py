"""Reading the files a study is given, in bounded time and memory, and YAML parsed strictly.

Every file a user hands the toolkit (protocol, personas, answers, consent text, force script) comes
through :func:`read_bounded_text`: it must be a regular file (a FIFO or ``/dev/zero`` would block or never
end), no larger than its kind's cap in bytes (checked before any parsing), and UTF-8 text.

YAML goes through :class:`StrictSafeLoader`, PyYAML's ``SafeLoader`` (plain data only, no Python
objects) extended at its resolver, composer and constructor hooks:

- plain scalars are typed by YAML 1.2's core schema (:data:`CORE_RESOLVERS`), as the editors that
  validate against the protocol's JSON Schema type them, not by PyYAML's YAML 1.1 rules: ``3e-4`` and
  ``1e3`` are floats, ``010`` is ten (not octal 8), ``1:30`` is text (not 90), ``yes``/``no``/``on`` and
  dates are text; ``!!binary``, ``!!timestamp``, ``!!set``, ``!!omap`` and ``!!pairs`` are refused; a float
  that overflows, underflows or is subnormal (``5e-324``) is refused;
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

import math
import os
import re
import stat
import sys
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
                        "while constructing a mapping",
                        node.start_mark,
                        f"duplicate key {key!r} (first given on line {earlier.start_mark.line + 1})",
                        key_node.start_mark,
                    )
                first[key] = key_node
        return super().construct_mapping(node, deep=deep)


#: The plain scalars that are not strings, as in YAML 1.2's core schema (checked in this order).
CORE_RESOLVERS: tuple[tuple[str, str, str], ...] = (
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", "~nN"),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    (
        "tag:yaml.org,2002:float",
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        "-+0123456789.",
    ),
    (_MERGE_TAG, r"^(?:<<)$", "<"),
)
#: Tags PyYAML's SafeLoader builds that YAML 1.2's core schema has not: refused when written explicitly.
REFUSED_TAGS = ("binary", "timestamp", "set", "omap", "pairs")


def _core_schema(loader: type[yaml.SafeLoader]) -> None:
    """Replace ``loader``'s YAML 1.1 implicit typing with YAML 1.2's core schema: ``010`` is ten (not
    octal 8), ``1:30`` is text (not sexagesimal 90), ``yes``/``on`` are text (not booleans), a date is
    text; and drop the constructors of :data:`REFUSED_TAGS` (``!!binary`` is refused, not decoded)."""
    loader.yaml_implicit_resolvers = {}
    for tag, pattern, first in CORE_RESOLVERS:
        loader.add_implicit_resolver(tag, re.compile(pattern), list(first) or [""])
    loader.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^$"), [""])
    loader.yaml_constructors = {
        tag: ctor
        for tag, ctor in yaml.SafeLoader.yaml_constructors.items()
        if tag not in {f"tag:yaml.org,2002:{t}" for t in REFUSED_TAGS}
    }
    loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
    loader.add_constructor("tag:yaml.org,2002:float", _construct_float)


def _construct_int(loader: yaml.SafeLoader, node: Node) -> int:
    """A core-schema integer: decimal (leading zeros allowed, read as written), ``0o`` octal, ``0x`` hex."""
    text = str(loader.construct_scalar(node))
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


def _construct_float(loader: yaml.SafeLoader, node: Node) -> float:
    """A core-schema float; refused when the text names a number a float cannot hold as written: one that
    overflows to infinity (``1e400``), underflows to 0 (``1e-400``) or is subnormal (``5e-324``, below
    ``sys.float_info.min``: precision lost, and no physical quantity of a study is that small)."""
    text = str(loader.construct_scalar(node))
    lowered = text.lower()
    if lowered.lstrip("+-") == ".inf":
        return -math.inf if lowered.startswith("-") else math.inf
    if lowered == ".nan":
        return math.nan
    value = float(text)
    mantissa = lowered.split("e")[0]
    if math.isinf(value):
        problem = "overflows to infinity (write .inf for infinity)"
    elif value == 0.0 and any(c in "123456789" for c in mantissa):
        problem = "underflows to 0"
    elif 0.0 < abs(value) < sys.float_info.min:
        problem = f"is subnormal (below {sys.float_info.min:.1e}: digits lost)"
    else:
        return value
    raise ConstructorError(None, None, f"the number {text} {problem}", node.start_mark)


_core_schema(StrictSafeLoader)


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
                None,
                None,
                f"expands to more than {MAX_YAML_NODES} nodes (aliases counted at each use)",
                node.start_mark,
            )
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
