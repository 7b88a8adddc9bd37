"""The progress bar of a run (rich, on stderr): cases done, failures, elapsed time, ETA."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from typing import Any


class _NoBar:
    def update(self, failed: int) -> None:
        pass


@contextlib.contextmanager
def progress_bar(enabled: bool | None, total: int, skipped: int) -> Iterator[Any]:
    """A bar with ``update(failed)`` per ended case; ``enabled=None``: when stderr is a terminal."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or total == 0:
        yield _NoBar()
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(
        TextColumn("sweep" + (f" ({skipped} done before)" if skipped else "")),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("[red]{task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
    ) as prog:
        task = prog.add_task("cases", total=total, failed=0)

        class _Bar:
            def update(self, failed: int) -> None:
                prog.update(task, advance=1, failed=failed)

        yield _Bar()
