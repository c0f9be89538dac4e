"""Output conventions: ``--json`` prints exactly one JSON object on stdout; humans get rich on stderr."""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager

from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)

from ..core.jsonable import plain

console = Console(stderr=True)


def emit_json(payload) -> None:
    sys.stdout.write(json.dumps(plain(payload)) + "\n")
    sys.stdout.flush()


@contextmanager
def progress(enabled: bool = True, eta: bool = False):
    """A rich progress display on stderr (quiet when not a terminal or disabled); ``eta``
    adds the time remaining."""
    p = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        *([TextColumn("ETA"), TimeRemainingColumn()] if eta else []),
        console=console,
        disable=not enabled,
        transient=False,
    )
    with p:
        yield p
