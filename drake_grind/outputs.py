"""Outputs that never look complete when they are not: atomic files, a locked run folder.

- :func:`atomic_write`: a file is written under a hidden temporary name beside it and
  renamed into place (``os.replace``) only once whole, so a reader, a crash or a full disk
  never leaves a truncated file under the real name; ``fsync=True`` also flushes it to the
  disk (journals).
- :func:`run_folder`: a run writes into a hidden temporary folder beside its destination
  (``.<name>.partial-<pid>``) that is renamed into place once the run says how it ended:

  ===========================  ===================================================
  the run ends                 its folder
  ===========================  ===================================================
  ``completed``, ``stopped:``  ``<out>`` (with ``overwrite``, the old run at ``<out>``
                               is renamed aside, the new one renamed in, the old one
                               deleted: the old run is kept until the new one exists)
  anything else (failed,       ``<out>.incomplete``, its ``metrics.json`` status
  interrupted, an error)       ``incomplete: <why>``; a run at ``<out>`` is untouched
  before it wrote a file       no folder
  ===========================  ===================================================

  A lock file ``.<name>.lock`` beside ``<out>`` (created with ``O_CREAT | O_EXCL``, holding
  the writer's PID) refuses a second writer of the same destination; the lock of a
  process that no longer runs is recognised as stale and taken over.

An ``OSError`` while writing becomes :class:`OutputWriteError`, one line naming the file
and the free space on its disk.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import logging
import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["OutputDirError", "OutputWriteError", "atomic_write", "atomic_write_text",
           "free_space", "folder_lock", "run_folder", "RunFolder", "INCOMPLETE_SUFFIX",
           "OUTPUT_NAMES", "write_error"]

log = logging.getLogger("drake_grind")

#: The suffix of the folder of a run that did not end (failed, interrupted, an error).
INCOMPLETE_SUFFIX = ".incomplete"


class OutputDirError(ValueError):
    """A destination that cannot or must not be written to (checked before a run)."""


class OutputWriteError(OSError):
    """Writing an output failed (a full disk, a permission): one line naming the file."""


def free_space(path) -> str:
    """The free space on the disk holding ``path`` (its nearest existing parent), as text:
    ``"12.3 MB free"``, or ``"free space unknown"``."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        free = shutil.disk_usage(p).free
    except OSError:
        return "free space unknown"
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if free < 1000 or unit == "TB":
            return f"{free:.3g} {unit} free" if unit != "B" else f"{free} B free"
        free /= 1000
    return "free space unknown"  # pragma: no cover


def write_error(path, e: OSError) -> OutputWriteError:
    """One line for a failed write of ``path``: the file, the reason, the free space."""
    reason = e.strerror or str(e) or type(e).__name__
    return OutputWriteError(e.errno, f"{path}: cannot be written ({reason}; "
                                     f"{free_space(path)})")


def atomic_write(path, write: Callable, *, mode: str = "wb", fsync: bool = False) -> Path:
    """Write ``path`` whole or not at all: ``write(f)`` fills an open temporary file beside
    it (``.<name>.tmp-<pid>``), which is then renamed onto ``path``.

    Parameters
    ----------
    path : path-like
        The file to write.
    write : callable
        ``write(f)`` with ``f`` the temporary file open in ``mode``.
    mode : {"wb", "w"}
        Binary (default) or text (UTF-8).
    fsync : bool
        Flush the file to the disk before the rename (journals, the run's metrics).

    Raises
    ------
    OutputWriteError
        On any ``OSError``, naming ``path`` and the free space; the temporary file is gone.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as f:
            write(f)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, OutputWriteError):
            raise
        raise write_error(path, e) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path


def atomic_write_text(path, text: str, *, fsync: bool = False) -> Path:
    """:func:`atomic_write` of a text (UTF-8)."""
    return atomic_write(path, lambda f: f.write(text), mode="w", fsync=fsync)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


@contextlib.contextmanager
def folder_lock(out) -> Iterator[Path]:
    """Hold the lock of the destination ``out``: the file ``.<name>.lock`` beside it,
    created atomically (``O_CREAT | O_EXCL``) with this process's PID, removed on exit.

    Raises
    ------
    OutputDirError
        Another live process holds the lock (its PID named). A lock left by a process that
        no longer runs is stale: it is replaced.
    """
    out = Path(out)
    lock = out.parent / f".{out.name}.lock"
    for _attempt in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or "0")
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and _pid_alive(pid):
                raise OutputDirError(
                    f"--out {out}: another drake-grind (PID {pid}) is writing there ({lock}); "
                    "wait for it to end or choose another --out") from None
            log.info("%s: a stale lock of PID %s (no longer running) replaced", out, pid or "?")
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()
            continue
        except OSError as e:
            raise OutputDirError(f"--out {out}: cannot be written ({e.strerror})") from None
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        break
    else:  # pragma: no cover - another process took it between our unlink and open
        raise OutputDirError(f"--out {out}: another drake-grind is writing there ({lock})")
    try:
        yield lock
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()


class RunFolder:
    """The temporary folder of a run (see :func:`run_folder`): write into ``path``, then
    say how the run ended with :meth:`finish`.

    Attributes
    ----------
    path : Path
        Where to write now (``.<name>.partial-<pid>`` beside ``out``).
    out : Path
        The destination of a finished run.
    status : str or None
        What :meth:`finish` was told; None: the run has not said it ended.
    """

    def __init__(self, out: Path, path: Path):
        self.out, self.path = out, path
        self.status: str | None = None

    @property
    def incomplete_path(self) -> Path:
        """Where an unfinished run's folder goes: ``<out>.incomplete``."""
        return self.out.with_name(self.out.name + INCOMPLETE_SUFFIX)

    @property
    def finished(self) -> bool:
        """True if the run ended (completed, or stopped by the supervisor)."""
        return self.status is not None and (self.status == "completed"
                                            or self.status.startswith("stopped"))

    def finish(self, status: str) -> None:
        """Say how the run ended: ``"completed"`` or ``"stopped: ..."`` moves the folder to
        ``out``; anything else (``"failed ..."``, ``"interrupted ..."``,
        ``"incomplete: ..."``) to ``<out>.incomplete``."""
        self.status = str(status)

    @property
    def destination(self) -> Path:
        """Where the folder goes on exit, as the run stands now."""
        return self.out if self.finished else self.incomplete_path

    def final(self, p) -> Path:
        """The path ``p`` (inside :attr:`path`) will have once the folder is in place."""
        return self.destination / Path(p).relative_to(self.path)


#: Every file or folder name a run may write into its folder: a folder holding one holds a
#: run, and an old run's entries of these names never survive an overwrite (any other entry
#: of the folder, a user's notes, is carried over).
OUTPUT_NAMES = ("signals.npz", "signals.csv", "signals_detail.csv", "metrics.json",
                "scenario.yaml", "response.png",
                "force.png", "removal.png", "residual_marks.png", "path.png", "speed.png",
                "taught_points.csv", "removal_map.npz", "replay.html", "diagram.dot",
                "diagram.svg", "diagram_ports.txt", "faults.json", "faults.md", "faults.png",
                "experiment.json", "experiment.txt", "summary.json", "pressure_table.md",
                "pressure_table.json", "sweep.parquet", "sweep.csv", "sweep_rows.jsonl",
                "sweep.json", "heatmap.png", "failure_map.png", "compare.json", "compare.md",
                "compare_force.png", "compare_bode.png", "position-step", "stiffness-step",
                "calibration.json", "tool.yaml")


#: Patterns of the outputs named after their content (``drake-grind pressure``'s plots).
OUTPUT_PATTERNS = ("fig7b_*.png",)


def _is_output(name: str, output_names) -> bool:
    return name in output_names or any(fnmatch.fnmatch(name, p) for p in OUTPUT_PATTERNS)


def _check_destination(out: Path, overwrite: bool, output_names) -> None:
    if out.exists() and not out.is_dir():
        raise OutputDirError(f"--out {out}: is a file, not a folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputDirError(f"--out {out}: cannot be written ({e.strerror})") from None
    if not os.access(out.parent, os.W_OK | os.X_OK) or \
            (out.is_dir() and not os.access(out, os.W_OK | os.X_OK)):
        raise OutputDirError(f"--out {out}: cannot be written (permission denied)")
    if out.is_dir() and not overwrite:
        previous = sorted(p.name for p in out.iterdir() if _is_output(p.name, output_names))
        if previous:
            shown = ", ".join(previous[:4]) + (", ..." if len(previous) > 4 else "")
            raise OutputDirError(f"--out {out}: already holds a run ({shown}); pass "
                                 "--overwrite to replace it, or choose another --out")


def _mark_incomplete(folder: Path, why: str) -> None:
    """Set ``metrics.json``'s status of an unfinished run's folder to ``incomplete: why``
    (written if the run wrote none)."""
    metrics_file = folder / "metrics.json"
    try:
        metrics = json.loads(metrics_file.read_text())
        if not isinstance(metrics, dict):
            metrics = {}
    except (OSError, ValueError):
        metrics = {}
    if not str(metrics.get("status", "")).startswith(("failed", "interrupted",
                                                      "incomplete")):
        metrics["status"] = f"incomplete: {why}"
    metrics["completed"] = False
    atomic_write_text(metrics_file, json.dumps(metrics, indent=2) + "\n", fsync=True)


def replace_folder(src, dest, output_names=OUTPUT_NAMES) -> None:
    """Rename the folder ``src`` onto ``dest``; an existing ``dest`` is renamed aside
    first, its entries that are no run output (``output_names``: a user's own files)
    carried into ``src``, then deleted. ``dest`` is the old folder or the new one at
    every instant, never a mix."""
    src, dest = Path(src), Path(dest)
    if not dest.exists():
        os.replace(src, dest)
        return
    old = dest.with_name(f".{dest.name}.old-{os.getpid()}")
    if old.exists():
        shutil.rmtree(old)
    os.replace(dest, old)
    for entry in old.iterdir():
        if not _is_output(entry.name, output_names) and not (src / entry.name).exists():
            os.replace(entry, src / entry.name)
    os.replace(src, dest)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def run_folder(out, *, overwrite: bool = False, output_names=OUTPUT_NAMES) -> Iterator[RunFolder]:
    """Write a run atomically: lock ``out``, check it, and yield a :class:`RunFolder`
    whose ``path`` is a fresh hidden folder beside ``out``; on exit it becomes ``out``
    (the run called ``finish("completed")`` or ``finish("stopped: ...")``) or
    ``<out>.incomplete`` (anything else, an exception included: its ``metrics.json`` then
    says ``incomplete: <why>``).

    Parameters
    ----------
    out : path-like
        The run's destination folder.
    overwrite : bool
        Replace a run already at ``out``, once the new one has finished. Without it such
        a folder is refused before the run starts.
    output_names : iterable of str
        The names a run writes (default :data:`OUTPUT_NAMES`): a folder holding one of
        them holds a run.

    Raises
    ------
    OutputDirError
        Before the run: ``out`` is a file, cannot be written, holds a run (without
        ``overwrite``) or another process is writing it.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with run_folder(Path(d) / "run1") as folder:
    ...         _ = atomic_write_text(folder.path / "metrics.json", "{}")
    ...         folder.finish("completed")
    ...     sorted(p.name for p in Path(d).iterdir())
    ['run1']
    """
    out = Path(out)
    output_names = frozenset(output_names)
    _check_destination(out, overwrite, output_names)
    with folder_lock(out):
        _check_destination(out, overwrite, output_names)  # as it is now we hold the lock
        _remove_dead_partials(out)
        tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
        try:
            tmp.mkdir()
        except OSError as e:
            raise OutputDirError(f"--out {out}: cannot be written ({e.strerror})") from None
        folder = RunFolder(out, tmp)
        try:
            yield folder
        except BaseException as e:
            folder.status = None
            if isinstance(e, KeyboardInterrupt):
                why = "interrupted (Ctrl-C)"
            else:
                text = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
                why = (text.strip().splitlines() or [type(e).__name__])[0]
                # name the file where the user will find the folder, not the temporary one
                why = why.replace(str(tmp), str(folder.incomplete_path))
            _settle(folder, why, output_names)
            if isinstance(e, OutputWriteError):
                raise OutputWriteError(e.errno, why) from None
            raise
        _settle(folder, folder.status or "the run did not say it ended", output_names)


def _remove_dead_partials(out: Path) -> None:
    """Remove the temporary folders of ``out`` left by writers that no longer run (a
    SIGKILL): hidden, never mistaken for a run, but space."""
    for p in out.parent.glob(f".{out.name}.partial-*"):
        pid = p.name.rsplit("-", 1)[-1]
        if pid.isdigit() and (int(pid) == os.getpid() or not _pid_alive(int(pid))):
            shutil.rmtree(p, ignore_errors=True)


def _settle(folder: RunFolder, why: str, output_names) -> None:
    """Move the temporary folder where the run's end says (see :func:`run_folder`)."""
    tmp = folder.path
    if not any(tmp.iterdir()):  # nothing written: no folder
        tmp.rmdir()
        return
    if folder.finished:
        replace_folder(tmp, folder.out, output_names)
        return
    _mark_incomplete(tmp, why)
    dest = folder.incomplete_path
    if dest.exists():
        shutil.rmtree(dest)
    os.replace(tmp, dest)
    log.warning("drake-grind: the run did not end (%s); its outputs are in %s", why, dest)
