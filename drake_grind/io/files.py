"""The one place :mod:`drake_grind.io` and :mod:`drake_grind.replay` write a file: atomically
(a temporary file beside the target, then ``os.replace``), so an interrupted export never
leaves a half-written program. The integrator may swap it for the shared run-folder writer."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_text_atomic"]


def write_text_atomic(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns the path.

    Parameters
    ----------
    path : str or Path
        The destination; its folder must exist.
    text : str
        The whole content (written as UTF-8, ``\\n`` line ends).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
