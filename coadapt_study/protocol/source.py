"""Where a run's protocol comes from: a file plus its ``--set`` overrides, carried as one small value.

A :class:`ProtocolSource` is frozen and picklable, so it travels to worker processes and Ray tasks in
place of a bare path, and every worker loads the same protocol. Its :meth:`~ProtocolSource.sha256`
is what a manifest records and a resumed session compares: the SHA-256 of the file's bytes when there
are no overrides (unchanged from a plain file), else of the file's bytes followed by one line
``# --set KEY=VALUE`` per override in key order, so the same file with the same overrides (in any order)
has the same hash, and any other override does not.

An override whose key starts with ``personas.`` edits the synthetic participant's persona file instead
(:mod:`~coadapt_study.protocol.persona_overrides`): :meth:`~ProtocolSource.load` applies the others and
checks these, and :meth:`~ProtocolSource.personas` gives the persona set they make. Both kinds are in the
hash and the manifest.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from coadapt_study.protocol.files import MAX_PROTOCOL_BYTES, read_bounded_bytes
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.protocol.overrides import Override, parse_overrides
from coadapt_study.protocol.persona_overrides import is_persona_override
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.synthetic import PersonaSet, load_personas


@dataclass(frozen=True, slots=True)
class ProtocolSource:
    """A protocol file and the overrides applied to it (sorted by key)."""

    path: Path
    overrides: tuple[Override, ...] = ()

    @classmethod
    def of(cls, path: str | Path | None, sets: Iterable[str | Override] = ()) -> ProtocolSource:
        """The source for ``--protocol`` (the shipped protocol when None) and ``--set`` items (parsed
        here: a malformed item is a one-line ProtocolError; an :class:`Override` is taken as it is)."""
        p = Path(path) if path is not None else default_protocol_path()
        return cls(p, parse_overrides(sets))

    def load(self) -> Protocol:
        """Read, override and validate the protocol (one line per error, naming the file or override);
        persona overrides are checked too (:meth:`personas`), so every command that loads its protocol
        refuses a bad one before it runs anything."""
        protocol = load_protocol(self.path, self.protocol_overrides)
        if self.persona_overrides:
            self.personas()
        return protocol

    def personas(self) -> PersonaSet:
        """The shipped persona file with this source's persona overrides written in, validated."""
        return load_personas(None, self.persona_overrides)

    @property
    def protocol_overrides(self) -> tuple[Override, ...]:
        """The overrides of protocol fields."""
        return tuple(o for o in self.overrides if not is_persona_override(o))

    @property
    def persona_overrides(self) -> tuple[Override, ...]:
        """The overrides of the persona file (``personas.NAME.SECTION.FIELD``)."""
        return tuple(o for o in self.overrides if is_persona_override(o))

    def sha256(self) -> str:
        """The SHA-256 of the resulting protocol (see the module docstring)."""
        digest = hashlib.sha256(read_bounded_bytes(self.path, limit=MAX_PROTOCOL_BYTES, what="protocol file"))
        for o in self.overrides:
            digest.update(f"\n# --set {o}".encode())
        return digest.hexdigest()

    @property
    def override_texts(self) -> list[str]:
        """The overrides as ``KEY=VALUE`` texts, in key order (as the manifest records them)."""
        return [str(o) for o in self.overrides]

    def describe(self) -> str:
        """``path`` followed by its overrides, for messages."""
        return " ".join([str(self.path), *(o.label for o in self.overrides)])
