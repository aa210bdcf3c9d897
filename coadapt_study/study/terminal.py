"""The experimenter's terminal: how the session asks and tells (replaceable in tests)."""

from __future__ import annotations

from dataclasses import dataclass, field

import typer


@dataclass
class Terminal:
    """Reads answers with ``input`` and prints with ``typer.echo``; ``log`` keeps what was said."""

    echo: bool = True
    log: list[str] = field(default_factory=list)

    def ask(self, prompt: str) -> str:
        """One line of input (EOF counts as an empty answer)."""
        try:
            return input(prompt)
        except EOFError:
            return ""

    def say(self, text: str) -> None:
        """Print a line for the experimenter and the participant."""
        self.log.append(text)
        if self.echo:
            typer.echo(text)
