"""One root for every error the toolkit raises on purpose.

Library code raises these; only :mod:`coadapt_study.cli` turns them into exit codes. Messages are one
line and name the file, field or value that is wrong; a value from the user is shown through
:func:`shown` (escaped, truncated), so a long or control-character input cannot flood or garble a message.
"""

from __future__ import annotations

#: Longest rendering of a value inside a message, characters (the value's start, then "...").
SHOWN_CHARS = 60


def shown(value: object, limit: int = SHOWN_CHARS) -> str:
    """``value`` for a one-line message: ``repr`` for a string (quotes, control characters and line
    breaks escaped), ``str`` otherwise with its control characters escaped, cut to ``limit`` characters
    with ``...`` when longer (the length given)."""
    text = repr(value) if isinstance(value, str) else str(value)
    text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
    if len(text) > limit:
        return f"{text[: limit - 3]}... ({len(text)} characters)"
    return text


def one_line(message: object) -> str:
    """A message as one line: line breaks and runs of spaces become single spaces."""
    return " ".join(str(message).split())


class CoadaptError(Exception):
    """Root of all coadapt-study errors."""


class ProtocolError(CoadaptError):
    """A protocol file is missing, unreadable or fails validation."""


class DescriptionError(CoadaptError):
    """The robot description (URDF from example-robot-data) cannot be found or read."""


class SimulationDivergedError(CoadaptError):
    """The physics or the controller produced a non-finite or runaway state."""


class DeviceError(CoadaptError):
    """An input device is missing, unplugged or misconfigured."""


class RecordingError(CoadaptError):
    """Recorded data cannot be written safely (it would overwrite, or the folder is unusable)."""


class ParticipantError(CoadaptError):
    """A participant id is invalid, unknown, or its data is in a state that forbids the request."""


class ConsentError(CoadaptError):
    """Consent for the protocol version was not given; nothing may be recorded."""


class AnalysisError(CoadaptError):
    """Recorded data cannot be analysed (missing columns, unreadable files)."""


class InputClosedError(CoadaptError):
    """The terminal's input ended (EOF) while the session was waiting for an answer."""


class SimulationInterruptedError(CoadaptError):
    """``coadapt simulate`` was stopped (Ctrl-C); what finished is kept and a rerun resumes."""


class LearningError(CoadaptError):
    """PPO cannot run as configured: an untested stable-baselines3, or a policy or setting it lacks."""


class ExportError(CoadaptError):
    """Recorded data cannot be exported as asked (nothing is written)."""


class OnlineError(CoadaptError):
    """An online session cannot be served as asked (an unknown participant link, a bad serve setting)."""
