"""Writing a file so that readers see the old one or the new one, never a part (DESIGN.md §7)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable


def atomic_write(path: Path, write: Callable[[Path], None]) -> Path:
    """``write(tmp)`` into a temporary file of this process beside ``path`` (two concurrent
    writers never share one), then ``os.replace`` it onto ``path``; if ``write`` raises, the
    temporary file goes and ``path`` is untouched. Makes the parent folder. -> ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
