"""The display's error type."""

from __future__ import annotations

from coadapt_study.errors import CoadaptError


class DisplayError(CoadaptError):
    """The live display cannot start (no OpenGL / no video device), or was given invalid values."""
