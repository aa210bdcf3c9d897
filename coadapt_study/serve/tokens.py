"""Participant links and the admin token: the only credentials an online study has.

A participant's link is ``BASE/s/<token>``; the token comes from :func:`secrets.token_urlsafe` with
:data:`TOKEN_BYTES` bytes (256 bits, above the 128 the issue asks for). Only its SHA-256 is stored, in
``DATA/_online/tokens.jsonl`` (one JSON line per invitation, appended and fsynced; the ``_`` keeps the
folder out of the participant folders analysis reads). A link that leaks from the folder cannot be
rebuilt from it. Looking a token up compares hashes, so its time does not depend on how much of a
guessed token is right.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import re
import secrets
from dataclasses import dataclass
from pathlib import Path

from coadapt_study.errors import OnlineError
from coadapt_study.recording.atomic import append_line
from coadapt_study.recording.recorder import utc_now_iso

#: Random bytes in a token (256 bits; ``token_urlsafe`` writes them as 43 URL-safe characters).
TOKEN_BYTES = 32
#: What a token looks like in a URL: 43 URL-safe base64 characters (anything else is refused unread).
TOKEN_PATTERN = re.compile(r"^[A-Za-z0-9_-]{43}$")
#: The online study's own folder inside the data folder (analysis skips names starting with ``_``).
ONLINE_DIR = "_online"
TOKENS_FILE = "tokens.jsonl"


def token_hash(token: str) -> str:
    """The SHA-256 of ``token`` in hex: what is stored and compared."""
    return hashlib.sha256(token.encode("ascii", "replace")).hexdigest()


def new_token() -> str:
    """A fresh token: :data:`TOKEN_BYTES` random bytes from :mod:`secrets`, URL-safe."""
    return secrets.token_urlsafe(TOKEN_BYTES)


@dataclass(frozen=True, slots=True)
class Invitation:
    """One participant's link as stored: the participant, the token's hash, when it was made."""

    participant: str
    sha256: str
    created_at: str


class TokenStore:
    """The invitations of one data folder (``DATA/_online/tokens.jsonl``).

    A participant may be invited again (a lost link): the newest invitation replaces the older ones, whose
    links then open nothing.
    """

    def __init__(self, data: str | Path) -> None:
        self.path = Path(data) / ONLINE_DIR / TOKENS_FILE

    def invite(self, participant: str) -> str:
        """A new token for ``participant`` (its hash is stored; the token itself only returned)."""
        token = new_token()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        row = {"participant": participant, "sha256": token_hash(token), "created_at": utc_now_iso()}
        append_line(self.path, json.dumps(row, sort_keys=True))
        return token

    def invitations(self) -> dict[str, Invitation]:
        """The current invitation per participant (the newest line wins)."""
        if not self.path.exists():
            return {}
        current: dict[str, Invitation] = {}
        for number, line in enumerate(self.path.read_text(encoding="utf-8").splitlines(), start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
                inv = Invitation(str(row["participant"]), str(row["sha256"]), str(row["created_at"]))
            except (ValueError, KeyError, TypeError) as exc:
                raise OnlineError(f"{self.path}: line {number} is not an invitation ({exc})") from None
            current[inv.participant] = inv
        return current

    def participant_of(self, token: str) -> str | None:
        """The participant whose current link holds ``token``, or None (malformed or unknown)."""
        if not TOKEN_PATTERN.match(token):
            return None
        digest = token_hash(token)
        found = None
        for inv in self.invitations().values():
            if hmac.compare_digest(inv.sha256, digest):
                found = inv.participant
        return found


class AdminToken:
    """The experimenter's dashboard token: made at ``serve`` start and printed once; it lives only in the
    server's memory (never written to disk) and is compared by hash."""

    def __init__(self, token: str | None = None) -> None:
        self.token = token or new_token()
        self._digest = token_hash(self.token)

    def accepts(self, given: str | None) -> bool:
        """Whether ``given`` is the admin token."""
        return given is not None and hmac.compare_digest(token_hash(given), self._digest)
