"""Load a protocol YAML file into a validated, frozen :class:`~coadapt_study.protocol.schema.Protocol`.

Errors name the file, the field's location (``controller.stiffness.x``) and the bad value, one per line.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from coadapt_study.errors import ProtocolError, shown
from coadapt_study.protocol.files import MAX_PROTOCOL_BYTES, load_yaml_file
from coadapt_study.protocol.overrides import (
    Override,
    apply_overrides,
    field_paths,
    override_of,
    unknown_key_message,
)
from coadapt_study.protocol.schema import Protocol

#: The protocol shipped with the repository (``protocols/coadaptation.yaml``).
DEFAULT_PROTOCOL_NAME = "coadaptation.yaml"


def repo_protocols_dir() -> Path:
    """The ``protocols/`` folder: beside the package in a checkout, else inside the installed package."""
    here = Path(__file__).resolve().parent.parent  # coadapt_study/
    checkout = here.parent / "protocols"
    if (checkout / DEFAULT_PROTOCOL_NAME).is_file():
        return checkout
    return here / "data" / "protocols"


def default_protocol_path() -> Path:
    """Path of the default protocol file."""
    return repo_protocols_dir() / DEFAULT_PROTOCOL_NAME


def format_validation_errors(
    source: str,
    exc: ValidationError,
    overrides: Sequence[Override] = (),
    candidates: Sequence[str] = (),
) -> list[str]:
    """One line per error: ``file: field.location: message (got value)``; a check across a whole
    section (a model validator) names the section and not the section's contents. An error that an
    override caused names the override instead of the file (an unknown key with the nearest of
    ``candidates`` suggested), in one line per override: its first error, with how many more it caused."""
    lines = []
    per_override: dict[str, int] = {}  # errors per override label
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "<root>"
        culprit = override_of(tuple(err["loc"]), overrides)
        where = source if culprit is None else culprit.label
        if culprit is not None:
            per_override[where] = per_override.get(where, 0) + 1
            if per_override[where] > 1:
                continue  # one line per override; the count is added below
        if err["type"] == "extra_forbidden" and culprit is not None:
            lines.append(unknown_key_message(culprit, candidates))
            continue
        if err["type"] == "missing":  # the input is the enclosing mapping: nothing to show
            lines.append(f"{where}: {loc}: required field missing (no default: the protocol must give it)")
            continue
        message = " ".join(str(err["msg"]).removeprefix("Value error, ").split())
        value = err.get("input")
        if err["type"] == "value_error" and isinstance(value, dict | list | tuple):
            # a check of a whole section; at the top level its message names the fields itself
            lines.append(f"{where}: {message}" if not err["loc"] else f"{where}: {loc}: {message}")
            continue
        lines.append(f"{where}: {loc}: {message} (got {shown(value)})")
    for label, count in per_override.items():
        if count > 1:
            at = next(i for i, line in enumerate(lines) if line.startswith(f"{label}:"))
            lines[at] += f" (and {count - 1} more error{'s' if count > 2 else ''} from it)"
    return lines


def protocol_from_mapping(
    data: Any,
    source: str = "<protocol>",
    base_dir: Path | None = None,
    overrides: Sequence[Override] = (),
) -> Protocol:
    """Validate an already parsed mapping, with ``overrides`` written in first. ``base_dir`` resolves
    relative file references (and bounds them: they must stay inside it)."""
    if not isinstance(data, dict):
        raise ProtocolError(f"{source}: the top level must be a mapping, got {type(data).__name__}")
    merged = apply_overrides(data, overrides)
    try:
        proto = Protocol.model_validate(merged, context={"base_dir": base_dir})
    except ValidationError as exc:
        candidates = field_paths(Protocol, data) if overrides else ()
        lines = format_validation_errors(source, exc, overrides, candidates)
        raise ProtocolError("\n".join(dict.fromkeys(lines))) from None
    return proto


def load_protocol(path: str | Path | None = None, overrides: Sequence[Override] = ()) -> Protocol:
    """Read and validate a protocol file (the default protocol when ``path`` is None), with
    ``overrides`` (``--set``, :mod:`.overrides`) applied.

    The file is read within :data:`~coadapt_study.protocol.files.MAX_PROTOCOL_BYTES` and parsed by the
    strict YAML loader (duplicate keys, deep nesting and alias bombs refused; see :mod:`.files`).
    """
    p = Path(path) if path is not None else default_protocol_path()
    data = load_yaml_file(p, limit=MAX_PROTOCOL_BYTES, what="protocol file")
    return protocol_from_mapping(data, source=str(p), base_dir=p.parent, overrides=overrides)


@functools.cache
def shipped_protocol() -> Protocol:
    """The shipped protocol (``protocols/coadaptation.yaml``), loaded once per process: what library
    functions use when no protocol is passed (a study always passes its own)."""
    return load_protocol(default_protocol_path())


def protocol_hash(path: str | Path) -> str:
    """SHA-256 of the protocol file's bytes (stored in every manifest)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
