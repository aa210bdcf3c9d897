"""A local Typer app holding one command group, for CLI tests that need no other command."""

from __future__ import annotations

from collections.abc import Callable

import typer


def app_with(register: Callable[[typer.Typer], None]) -> typer.Typer:
    """A Typer app with a root callback (so commands keep their names) and what ``register`` adds."""
    app = typer.Typer()

    @app.callback()
    def main() -> None:
        """Test app."""

    register(app)
    return app
