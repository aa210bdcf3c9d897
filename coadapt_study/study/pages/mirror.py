"""The experimenter's copy of each participant page in the terminal, rendered with rich.

A page is printed once when it is first shown (title, progress, the item's text and options, or the
Markdown of an info / consent page rendered by rich, not as raw Markdown); confirmed answers are printed
as short notes. Everything is also appended, as plain text, to the session terminal's ``log``.
"""

from __future__ import annotations

from typing import Any

from rich.console import Console, Group
from rich.markdown import Markdown
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from coadapt_study.display.pages import ConsentPage, InfoPage, ItemPage, Page, ReviewPage
from coadapt_study.display.pages.markdown import plain_text


class PageMirror:
    """Prints participant pages for the experimenter.

    Args:
        terminal: the session's :class:`~coadapt_study.study.terminal.Terminal` (its ``echo`` decides whether
            anything is printed; its ``log`` receives the plain text).
        console: the rich console (default: one on stdout).
    """

    def __init__(self, terminal: Any, console: Console | None = None) -> None:
        self.terminal = terminal
        self.console = console or Console(highlight=False)

    def _log(self, text: str) -> None:
        self.terminal.log.append(text)

    def note(self, text: str) -> None:
        """A one-line note (an answer was confirmed, consent given ...)."""
        self._log(text)
        if self.terminal.echo:
            self.console.print(Text(text, style="bold green"))

    def show(self, page: Page) -> None:
        """Print ``page`` (see the module docstring)."""
        title, body, plain = self._render(page)
        self._log(f"[page {page.page_id}] {title}\n{plain}".rstrip())
        if self.terminal.echo:
            self.console.print(Panel(body, title=title, title_align="left", subtitle=page.page_id))

    def _render(self, page: Page) -> tuple[str, Any, str]:
        if isinstance(page, ConsentPage):
            return (
                f"{page.title} (version {page.version})",
                Group(Markdown(page.body), Text("Waiting for the participant: agree / decline", "italic")),
                plain_text(page.body),
            )
        if isinstance(page, InfoPage):
            return page.title, Markdown(page.body), plain_text(page.body)
        if isinstance(page, ItemPage):
            lines = [Text(page.item.text, style="bold")]
            options = page.options
            if options:
                table = Table.grid(padding=(0, 2))
                for i, label in enumerate(options, start=1):
                    table.add_row(Text(f"{i}", style="cyan"), label)
                lines.append(table)
            elif page.is_free_text:
                lines.append(Text("(free text, typed by the participant)", style="italic"))
            if page.item.optional:
                lines.append(Text("optional", style="dim"))
            plain = page.item.text + "".join(f"\n  {i} = {o}" for i, o in enumerate(options, start=1))
            return f"{page.title}: item {page.number} of {page.total}", Group(*lines), plain
        assert isinstance(page, ReviewPage)
        table = Table("#", "item", "answer", box=None)
        for row in page.rows:
            table.add_row(str(row.number), row.text, row.answer)
        plain = "\n".join(f"  {r.number}. {r.text}: {r.answer}" for r in page.rows)
        return f"{page.title}: review", table, plain
