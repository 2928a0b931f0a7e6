"""One writer and one reader for every result type (1-D run, cell run, grinding job).

A run's folder holds:

- ``signals.npz`` (default) or ``signals.csv``: every logged signal, one column each, the
  SI unit in every column name (``t_s``, ``force_N``, ``wrench_raw_Fx_N``, ...); a job's
  sensor-chain detail, sampled at its own period (``t_detail_s``), is in the same
  ``signals.npz`` or in ``signals_detail.csv``;
- ``metrics.json``: the metrics, with ``provenance`` (package and Drake versions, the git
  revision when run from a clone, the seed, the command line, the time, the scenario's
  hash);
- ``scenario.yaml``: the resolved scenario that was run;
- the plots (``response.png``; a job: ``force.png``, ``removal.png``,
  ``residual_marks.png``, ``path.png``) and, for a job, ``taught_points.csv`` and the
  removal height map as data (``removal_map.npz``).

:func:`load_result` reads any such folder back (signals by their base name, in SI, the
metrics and the scenario) for plotting and comparison. :func:`prepare_output_dir` checks a
destination before a run starts and refuses a folder that already holds a run unless it
may be overwritten.
"""

from __future__ import annotations

import dataclasses as dc
import datetime
import hashlib
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from drake_grind.outputs import (
    OUTPUT_NAMES,
    OutputDirError,
    OutputWriteError,
    RunFolder,
    atomic_write,
    atomic_write_text,
    run_folder,
)

__all__ = ["SIGNAL_UNITS", "VECTOR_LABELS", "OUTPUT_NAMES", "signal_columns", "detail_columns",
           "write_signals", "provenance", "write_result", "write_json", "load_result",
           "LoadedResult", "prepare_output_dir", "OutputDirError", "OutputWriteError",
           "run_folder", "RunFolder", "ResultFolderError"]

#: Unit suffix of each scalar signal (``""``: dimensionless).
SIGNAL_UNITS = {
    "t": "s", "t_detail": "s", "force": "N", "force_measured": "N", "force_filtered": "N",
    "position": "m",
    "command": "m", "reference": "m", "k_e_hat": "N_per_m", "x_e_hat": "m", "k_e": "N_per_m",
    "x_e": "m", "saturated": "flag", "limited_cycles": "count", "index": "segment",
    "progress": "fraction",
}
#: Column labels (with units) of each vector signal.
VECTOR_LABELS = {
    "wrench_raw": ("Fx_N", "Fy_N", "Fz_N", "Tx_Nm", "Ty_Nm", "Tz_Nm"),
    "wrench_compensated": ("Fx_N", "Fy_N", "Fz_N", "Tx_Nm", "Ty_Nm", "Tz_Nm"),
    "contact_force_S": ("x_N", "y_N", "z_N"),
    "sensor_abc": ("A_rad", "B_rad", "C_rad"),
    "compensation": ("current_m", "next_m"),
    "tcp_position": ("x_m", "y_m", "z_m"),
    "status": ("mode", "events", "event_code", "event_value", "stop_code", "in_contact"),
}
def _arrays(result) -> dict[str, np.ndarray]:
    """The result's logged signals by name (every ndarray field, time first)."""
    out = {}
    for f in dc.fields(result):
        v = getattr(result, f.name)
        if isinstance(v, np.ndarray) and f.name not in ("taught_W", "t_detail"):
            out[f.name] = v
    return dict(sorted(out.items(), key=lambda kv: kv[0] != "t"))


def _columns(arrays: dict, n: int) -> dict[str, np.ndarray]:
    cols = {}
    for name, a in arrays.items():
        if a.ndim == 1 or a.shape == (n, 1):
            unit = SIGNAL_UNITS.get(name, "")
            cols[f"{name}_{unit}" if unit else name] = a.reshape(n)
            continue
        a2 = a.reshape(n, -1)
        labels = VECTOR_LABELS.get(name) or tuple(str(j) for j in range(a2.shape[1]))
        for j in range(a2.shape[1]):
            cols[f"{name}_{labels[j]}"] = a2[:, j]
    return cols


def signal_columns(result) -> dict[str, np.ndarray]:
    """The result's signals as named 1-D columns, SI units in every name."""
    return _columns(_arrays(result), result.t.size)


def detail_columns(result) -> dict[str, np.ndarray]:
    """A job's detail signals (``t_detail`` and ``detail``) as named columns; ``{}`` if
    the result has none."""
    detail = getattr(result, "detail", None)
    t = getattr(result, "t_detail", None)
    if not detail or t is None:
        return {}
    return _columns({"t_detail": t, **detail}, t.size)


def _write_csv(path: Path, cols: dict, rows_per_block: int = 50_000) -> None:
    """CSV with a header of the column names, written in blocks (bounded memory)."""
    arrays = list(cols.values())
    n = arrays[0].shape[0] if arrays else 0

    def write(f):
        f.write(",".join(cols) + "\n")
        for k in range(0, n, rows_per_block):
            block = np.column_stack([a[k:k + rows_per_block] for a in arrays])
            np.savetxt(f, block, delimiter=",", fmt="%.10g")

    atomic_write(path, write, mode="w")


def write_signals(result, out: Path, fmt: str = "npz") -> list[Path]:
    """``signals.npz`` (compressed, binary; with the detail columns) or ``signals.csv``
    (and ``signals_detail.csv`` when the result has detail) with :func:`signal_columns`
    and :func:`detail_columns`. Returns the files written."""
    if fmt not in ("npz", "csv"):
        raise ValueError(f"format must be 'npz' or 'csv', got {fmt!r}")
    cols, detail = signal_columns(result), detail_columns(result)
    if fmt == "npz":
        path = out / "signals.npz"
        atomic_write(path, lambda f: np.savez_compressed(f, **cols, **detail))
        return [path]
    written = [out / "signals.csv"]
    _write_csv(written[0], cols)
    if detail:
        written.append(out / "signals_detail.csv")
        _write_csv(written[1], detail)
    return written


def _git_revision() -> str | None:
    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists() or shutil.which("git") is None:
        return None
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], check=True,
                             capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "-uno"],
                               check=True, capture_output=True, text=True,
                               timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return rev + ("-dirty" if dirty else "")


def _version(dist: str) -> str | None:
    import importlib.metadata

    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _command_line() -> str:
    """The command as typed, quoted so that ``shlex.split`` gives the arguments back;
    ``python -m drake_grind`` (argv[0] the package's ``__main__.py``) as ``drake-grind``."""
    import shlex

    argv = list(sys.argv)
    if argv and Path(argv[0]).name == "__main__.py" and \
            Path(argv[0]).parent.name == "drake_grind":
        argv[0] = "drake-grind"
    return shlex.join(argv)


def provenance(scenario) -> dict:
    """Where a result came from: versions, git revision, seed, command line, time, hash."""
    from drake_grind.scenarios import scenario_to_yaml

    text = scenario_to_yaml(scenario)
    sensor = getattr(scenario, "sensor", None)
    return {
        "drake_grind_version": _version("drake_grind"),
        "drake_version": _version("drake"),
        "python_version": sys.version.split()[0],
        "git_revision": _git_revision(),
        "seed": getattr(sensor, "seed", None),
        "command_line": _command_line(),
        "time_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
    }


def _json_ready(x):
    """Metrics as strict JSON: a non-finite float becomes None (JSON has no Infinity)."""
    if isinstance(x, dict):
        return {k: _json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_ready(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_json(path, data) -> Path:
    """``data`` as strict JSON (a non-finite float is ``null``) into ``path``."""
    return atomic_write_text(Path(path), json.dumps(_json_ready(data), indent=2,
                                                     allow_nan=False) + "\n", fsync=True)


def _kind(result) -> str:
    if hasattr(result, "removal_map"):
        return "job"
    if hasattr(result, "wrench_raw"):
        return "arm"
    return "line"


def write_result(result, out, *, fmt: str = "npz", plots: bool = True) -> list[Path]:
    """Write a result (1-D, cell or job) into the folder ``out``; returns the files.

    The folder is created (see :func:`prepare_output_dir` to check it first).
    """
    from drake_grind.scenarios import scenario_to_yaml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    kind = _kind(result)
    written = write_signals(result, out, fmt)
    metrics = dict(result.metrics)
    metrics["provenance"] = provenance(result.scenario)
    write_json(out / "metrics.json", metrics)
    atomic_write_text(out / "scenario.yaml", scenario_to_yaml(result.scenario))
    written += [out / "metrics.json", out / "scenario.yaml"]
    if kind == "job":
        atomic_write_text(
            out / "taught_points.csv", "x_m,y_m,z_m\n" + "\n".join(",".join(f"{v:.6f}" for v in row)
                                        for row in result.taught_W) + "\n")
        written.append(out / "taught_points.csv")
        rm = result.removal_map
        if rm is not None:
            atomic_write(out / "removal_map.npz", lambda f: np.savez_compressed(
                f, x_m=rm.x, y_m=rm.y, height_m=np.asarray(rm.heights),
                removal_depth_m=np.asarray(rm.removal_depth),
                residual_history_um=np.asarray(result.residual_history_um),
                patch_m=np.asarray(rm.patch, dtype=float),
                removed_volume_m3=np.asarray(rm.removed_volume),
                pass_lengths_m=np.asarray(result.plan.pass_lengths, dtype=float),
                motion_start_s=np.asarray(result.motion_start_s),
                path_xy_m=np.asarray(result.plan.path.xy, dtype=float)))
            written.append(out / "removal_map.npz")
    if plots:
        written += _write_plots(result, out, kind)
    return written


def save_figure(fig, path, *, dpi: int = 110) -> Path:
    """Save a Matplotlib figure as PNG, atomically (:func:`~drake_grind.outputs.atomic_write`)."""
    return atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=dpi))


def _write_plots(result, out: Path, kind: str) -> list[Path]:
    from drake_grind import plotting

    written = []

    def save(fig, name):
        written.append(save_figure(fig, out / name))

    if kind == "line":
        save(plotting.plot_line_result(result), "response.png")
    elif kind == "arm":
        save(plotting.plot_cell_result(result), "response.png")
    else:
        from drake_grind.plotting import plot_removal, plot_residual_marks

        save(plotting.plot_job_force(result), "force.png")
        if result.removal_map is not None:
            passes = max(len(result.residual_history_um) - 1, 0)
            save(plot_removal(result.removal_map,
                              title=f"Removal depth after {passes} pass(es)"), "removal.png")
            if result.residual_history_um:
                save(plot_residual_marks(result.residual_history_um), "residual_marks.png")
        save(plotting.plot_job_path(result.plan.surface, patch=result.plan.patch,
                                    path_xy=result.plan.path.xy), "path.png")
    return written


class ResultFolderError(ValueError):
    """A result's folder that cannot be read back: one line naming the file and why."""


@dc.dataclass
class LoadedResult:
    """A run read back from its folder.

    Attributes
    ----------
    folder : Path
    kind : {"line", "arm", "job"}
    scenario : the scenario that was run
    metrics : dict
    signals : dict of ndarray
        Every column under the files' own name, the unit in the name (``t_s``,
        ``force_N``, ``status_mode``, ``wrench_raw_Fx_N``, ...), each (N,).

    Each signal is also an attribute under its base name in the shape a run's result
    has (``r.t``, ``r.force``; vectors as (N, k) arrays, ``r.status`` (N, 6) with the
    columns :data:`VECTOR_LABELS` ``["status"]``), so the plot functions redraw a
    loaded result as they draw a fresh one. A job's also has ``removal_map`` (a
    :class:`~drake_grind.models.removal_map.RemovalMap`), ``residual_history_um``,
    ``motion_start_s`` and ``plan`` (``pass_lengths``, ``patch``, ``path.xy``).
    """

    folder: Path
    kind: str
    scenario: object
    metrics: dict
    signals: dict
    arrays: dict = dc.field(default_factory=dict, repr=False)
    extra: dict = dc.field(default_factory=dict, repr=False)

    def __getattr__(self, name):
        for where in ("arrays", "extra"):
            d = self.__dict__.get(where, {})
            if name in d:
                return d[name]
        raise AttributeError(f"{name!r}: no such signal in {self.__dict__.get('folder')} "
                             f"(signals: {', '.join(self.__dict__.get('signals', {}))})")

    @property
    def completed(self) -> bool:
        return self.metrics.get("status", "completed") == "completed"


def _base_names(columns) -> dict[str, list[str]]:
    """Group column names back into signals (the inverse of :func:`signal_columns`)."""
    groups: dict[str, list[str]] = {}
    scalar = {f"{k}_{u}" if u else k: k for k, u in SIGNAL_UNITS.items()}
    for col in columns:
        if col in scalar:
            groups.setdefault(scalar[col], []).append(col)
            continue
        for base, labels in VECTOR_LABELS.items():
            if col.startswith(base + "_") and col[len(base) + 1:] in labels:
                groups.setdefault(base, []).append(col)
                break
        else:
            groups.setdefault(col, []).append(col)
    return groups


def _read(path: Path, what: str, read):
    """``read(path)``, a damaged or missing file as one :class:`ResultFolderError` line."""
    import zipfile

    if not path.is_file():
        raise ResultFolderError(f"{path}: missing; not the folder of a complete drake_grind "
                                "run") from None
    try:
        return read(path)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        why = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ResultFolderError(f"{path}: cannot be read as {what} ({why})") from None


def _read_npz(path: Path) -> dict:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def _read_csv(path: Path) -> dict:
    data = np.genfromtxt(path, delimiter=",", names=True, invalid_raise=True)
    if data.dtype.names is None:
        raise ValueError("no header of column names")
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}


def load_result(folder) -> LoadedResult:
    """Read a run's folder written by :func:`write_result` (npz or csv signals).

    Raises
    ------
    ResultFolderError
        A file is missing or damaged (a torn zip, invalid JSON, a bad scenario), naming it.
    """
    from drake_grind.scenarios import load_scenario, scenario_kind

    folder = Path(folder)
    if not folder.is_dir():
        raise ResultFolderError(f"{folder}: no such folder")
    metrics = _read(folder / "metrics.json", "JSON", lambda p: json.loads(p.read_text()))
    scenario = _read(folder / "scenario.yaml", "a scenario", lambda p: load_scenario(str(p)))
    if (folder / "signals.npz").is_file():
        columns = _read(folder / "signals.npz", "NumPy arrays (.npz)", _read_npz)
    elif (folder / "signals.csv").is_file():
        columns = _read(folder / "signals.csv", "CSV", _read_csv)
        if (folder / "signals_detail.csv").is_file():
            columns.update(_read(folder / "signals_detail.csv", "CSV", _read_csv))
    else:
        raise ResultFolderError(f"{folder / 'signals.npz'}: missing (nor signals.csv); not "
                                "the folder of a complete drake_grind run")
    arrays = {}
    for base, cols in _base_names(list(columns)).items():
        a = [columns[c] for c in cols]
        arrays[base] = a[0] if len(a) == 1 and base in SIGNAL_UNITS else np.column_stack(a)
    kind = scenario_kind(scenario)
    extra = _load_job_extra(folder) if kind == "job" else {}
    return LoadedResult(folder=folder, kind=kind, scenario=scenario, metrics=metrics,
                        signals=columns, arrays=arrays, extra=extra)


def _load_job_extra(folder: Path) -> dict:
    """A job's removal map, residual history and what its plots need of the plan."""
    from types import SimpleNamespace

    from drake_grind.models.removal_map import RemovalMap, RemovalSnapshot

    path = folder / "removal_map.npz"
    if not path.is_file():  # a job without a removal map
        return {"removal_map": None, "residual_history_um": []}
    z = _read(path, "NumPy arrays (.npz)", _read_npz)
    try:
        x = z["x_m"]
        rm = RemovalMap(tuple(z["patch_m"]), float(x[1] - x[0]))
        rm.restore(RemovalSnapshot(z["height_m"], z["removal_depth_m"],
                                   float(z["removed_volume_m3"]), 0.0, 0.0))
        plan = SimpleNamespace(pass_lengths=list(z["pass_lengths_m"]),
                               patch=tuple(z["patch_m"]),
                               path=SimpleNamespace(xy=z["path_xy_m"]))
        return {"removal_map": rm, "residual_history_um": list(z["residual_history_um"]),
                "motion_start_s": float(z["motion_start_s"]), "plan": plan}
    except (KeyError, IndexError, ValueError) as e:
        raise ResultFolderError(f"{path}: not a job's removal map ({e})") from None


def prepare_output_dir(out, *, overwrite: bool = False) -> Path:
    """Check a run's destination before the run starts; returns it as a Path.

    The folder is created if needed (its parents too) and must be writable. A folder that
    already holds a run's outputs is refused unless ``overwrite``: then those outputs
    (:data:`OUTPUT_NAMES`, and nothing else) are removed first, so the folder never mixes
    two runs.

    Raises
    ------
    OutputDirError
        The path is a file, cannot be created or written, or holds a previous run.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputDirError(f"--out {out}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".drake_grind_write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise OutputDirError(f"--out {out}: cannot be written ({e.strerror})") from None
    previous = sorted(p.name for p in out.iterdir() if p.name in OUTPUT_NAMES)
    if previous and not overwrite:
        shown = ", ".join(previous[:4]) + (", ..." if len(previous) > 4 else "")
        raise OutputDirError(f"--out {out}: already holds a run ({shown}); pass --overwrite "
                             "to replace it, or choose another --out")
    for name in previous:
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()
    return out
