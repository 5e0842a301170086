"""A progress bar on stderr (rich) for long runs: rendering a comparison, an animation, a sweep, compiling.

Silent when stderr is not a terminal (pipes, CI logs), unless asked for; always transient, so it leaves
no trace in a terminal's scrollback either.
"""
from __future__ import annotations

import sys


class Progress:
    """`with Progress(total, "rendering") as bar: bar.step("phong"); ...; bar.advance()`."""

    def __init__(self, total: int | None, title: str, enabled: bool | None = None, rate_unit: str | None = None):
        self._p = None
        if enabled is None:
            enabled = sys.stderr.isatty()
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress as RichProgress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)

        cols = [TextColumn(f"[bold]{title}[/] {{task.description}}"), BarColumn(), MofNCompleteColumn(),
                TimeElapsedColumn()]
        if rate_unit:
            cols.append(TextColumn(f"{{task.fields[rate]}} {rate_unit}"))
            cols.append(TimeRemainingColumn())
        self._p = RichProgress(*cols, console=Console(stderr=True), transient=True)
        self._task = self._p.add_task("", total=total, rate="")

    def __enter__(self) -> Progress:
        if self._p is not None:
            self._p.start()
        return self

    def step(self, label: str | None = None, advance: int = 0, **fields) -> None:
        if self._p is not None:
            kw = dict(fields)
            if label is not None:
                kw["description"] = label
            self._p.update(self._task, advance=advance, **kw)

    def advance(self, n: int = 1) -> None:
        self.step(advance=n)

    def set_total(self, total: int) -> None:
        if self._p is not None:
            self._p.update(self._task, total=total)

    def __exit__(self, *exc) -> None:
        if self._p is not None:
            self._p.stop()
