"""Load a protocol YAML file into a validated, frozen :class:`~coadapt_study.protocol.schema.Protocol`.

Errors name the file, the field's location (``controller.stiffness.x``) and the bad value, one per line.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from coadapt_study.errors import ProtocolError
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


def format_validation_errors(source: str, exc: ValidationError) -> list[str]:
    """One line per error: ``file: field.location: message (got value)``."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "<root>"
        value = err.get("input")
        shown = repr(value)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        lines.append(f"{source}: {loc}: {err['msg']} (got {shown})")
    return lines


def protocol_from_mapping(data: Any, source: str = "<protocol>", base_dir: Path | None = None) -> Protocol:
    """Validate an already parsed mapping. ``base_dir`` resolves relative file references."""
    if not isinstance(data, dict):
        raise ProtocolError(f"{source}: the top level must be a mapping, got {type(data).__name__}")
    try:
        proto = Protocol.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        raise ProtocolError("\n".join(format_validation_errors(source, exc))) from None
    return proto


def load_protocol(path: str | Path | None = None) -> Protocol:
    """Read and validate a protocol file (the default protocol when ``path`` is None)."""
    p = Path(path) if path is not None else default_protocol_path()
    if not p.is_file():
        raise ProtocolError(f"{p}: protocol file not found")
    try:
        text = p.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ProtocolError(f"{p}:{where} invalid YAML: {getattr(exc, 'problem', exc)}") from None
    except UnicodeDecodeError as exc:
        raise ProtocolError(
            f"{p}: not UTF-8 text (byte {exc.start}: {exc.object[exc.start : exc.start + 1]!r})"
        ) from None
    except OSError as exc:
        raise ProtocolError(f"{p}: cannot read: {exc.strerror}") from None
    return protocol_from_mapping(data, source=str(p), base_dir=p.parent)


def protocol_hash(path: str | Path) -> str:
    """SHA-256 of the protocol file's bytes (stored in every manifest)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
