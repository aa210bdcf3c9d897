"""The experimenter's terminal: how the session asks and tells (replaceable in tests)."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field

import typer

from coadapt_study.errors import InputClosedError


@dataclass
class Terminal:
    """Reads answers with ``input`` and prints with ``typer.echo``; ``log`` keeps what was said."""

    echo: bool = True
    log: list[str] = field(default_factory=list)

    def ask(self, prompt: str) -> str:
        """One line of input; InputClosedError when the input has ended (no one is there to answer)."""
        try:
            return input(prompt)
        except EOFError:
            raise InputClosedError(
                f"input ended while asking {prompt.strip()[:60]!r}; "
                "answer at the terminal or pass --answers FILE"
            ) from None

    def can_answer(self) -> bool:
        """Whether anyone can type answers: False when standard input is closed or ``/dev/null`` (a
        job or CI run without input), True otherwise (a terminal, a pipe, a test's replaced stdin)."""
        stdin = sys.stdin
        if stdin is None or stdin.closed:
            return False
        try:
            fd = stdin.fileno()
        except (OSError, ValueError):  # not a file (a test's replaced stdin): its lines are the answers
            return True
        try:
            return not os.path.samestat(os.fstat(fd), os.stat(os.devnull))
        except OSError:
            return False

    def say(self, text: str) -> None:
        """Print a line for the experimenter and the participant."""
        self.log.append(text)
        if self.echo:
            typer.echo(text)
