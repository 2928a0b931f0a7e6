"""The one place :mod:`drake_grind.io` and :mod:`drake_grind.replay` write a file: atomically
(a temporary file beside the target, then ``os.replace``), so an interrupted export never
leaves a half-written program. The integrator may swap it for the shared run-folder writer."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_text_atomic", "write_run_folder"]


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


def write_run_folder(out, write, *, overwrite: bool = False) -> list[Path]:
    """Fill a run's folder so that it never looks complete before it is.

    ``out`` is checked first (:func:`drake_grind.results.prepare_output_dir`: a previous
    run is refused unless ``overwrite``); ``write(tmp)`` writes every file into a temporary
    folder beside it; then each file is moved in with ``os.replace`` (atomic), and
    ``metrics.json`` or ``calibration.json`` (what says a run is there) last. On an error
    nothing is moved.

    Returns
    -------
    list of Path
        The files in ``out``.
    """
    import shutil

    from drake_grind.results import prepare_output_dir

    out = prepare_output_dir(out, overwrite=overwrite)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        write(tmp)
        names = sorted((p.name for p in tmp.iterdir()),
                       key=lambda n: n in ("metrics.json", "calibration.json"))
        for name in names:
            os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out / n for n in names]
