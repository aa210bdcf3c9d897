"""The experimenter's terminal: how the session asks and tells (replaceable in tests)."""

from __future__ import annotations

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

    def say(self, text: str) -> None:
        """Print a line for the experimenter and the participant."""
        self.log.append(text)
        if self.echo:
            typer.echo(text)
