"""Atomic file writes: write to a temporary file beside the target, then rename over it, so a
crash never leaves a half-written checkpoint or output."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable


def atomic_write(path: str | os.PathLike, write: Callable[[str], None], suffix: str = ".tmp") -> Path:
    """Call ``write(tmp_path)`` and move the result to ``path``; the temp file never survives.

    ``suffix`` ends the temporary name (``np.savez`` needs ``.npz``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the user's usual mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def atomic_write_json(path: str | os.PathLike, doc, **dumps_options) -> Path:
    """:func:`atomic_write` of ``json.dumps(doc, **dumps_options)``."""
    import json

    text = json.dumps(doc, **dumps_options)
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text), suffix=".json")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
