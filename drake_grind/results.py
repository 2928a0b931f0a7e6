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

__all__ = ["SIGNAL_UNITS", "VECTOR_LABELS", "OUTPUT_NAMES", "signal_columns", "detail_columns",
           "write_signals", "provenance", "write_result", "write_json", "load_result",
           "LoadedResult", "prepare_output_dir", "OutputDirError"]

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
#: Every file or folder name a run may write into its folder.
OUTPUT_NAMES = ("signals.npz", "signals.csv", "signals_detail.csv", "metrics.json",
                "scenario.yaml", "response.png",
                "force.png", "removal.png", "residual_marks.png", "path.png",
                "taught_points.csv", "removal_map.npz", "replay.html", "diagram.dot",
                "diagram.svg", "diagram_ports.txt", "faults.json", "faults.md", "faults.png",
                "experiment.json", "experiment.txt", "summary.json", "pressure_table.md",
                "pressure_table.json", "sweep.parquet", "sweep.csv", "sweep_rows.jsonl",
                "sweep.json", "heatmap.png", "failure_map.png", "compare.json", "compare.md",
                "compare_force.png", "compare_bode.png", "calibration.json", "tool.yaml")


class OutputDirError(ValueError):
    """A destination that cannot or must not be written to."""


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
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for k in range(0, n, rows_per_block):
            block = np.column_stack([a[k:k + rows_per_block] for a in arrays])
            np.savetxt(f, block, delimiter=",", fmt="%.10g")


def write_signals(result, out: Path, fmt: str = "npz") -> list[Path]:
    """``signals.npz`` (compressed, binary; with the detail columns) or ``signals.csv``
    (and ``signals_detail.csv`` when the result has detail) with :func:`signal_columns`
    and :func:`detail_columns`. Returns the files written."""
    if fmt not in ("npz", "csv"):
        raise ValueError(f"format must be 'npz' or 'csv', got {fmt!r}")
    cols, detail = signal_columns(result), detail_columns(result)
    if fmt == "npz":
        path = out / "signals.npz"
        np.savez_compressed(path, **cols, **detail)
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
        "command_line": " ".join(sys.argv),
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
    path = Path(path)
    path.write_text(json.dumps(_json_ready(data), indent=2, allow_nan=False) + "\n")
    return path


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
    (out / "metrics.json").write_text(json.dumps(_json_ready(metrics), indent=2,
                                                 allow_nan=False) + "\n")
    (out / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    written += [out / "metrics.json", out / "scenario.yaml"]
    if kind == "job":
        (out / "taught_points.csv").write_text(
            "x_m,y_m,z_m\n" + "\n".join(",".join(f"{v:.6f}" for v in row)
                                        for row in result.taught_W) + "\n")
        written.append(out / "taught_points.csv")
        rm = result.removal_map
        if rm is not None:
            np.savez_compressed(out / "removal_map.npz", x_m=rm.x, y_m=rm.y,
                                height_m=np.asarray(rm.heights),
                                removal_depth_m=np.asarray(rm.removal_depth),
                                residual_history_um=np.asarray(result.residual_history_um))
            written.append(out / "removal_map.npz")
    if plots:
        written += _write_plots(result, out, kind)
    return written


def _write_plots(result, out: Path, kind: str) -> list[Path]:
    from drake_grind import plotting

    written = []

    def save(fig, name):
        fig.savefig(out / name, dpi=110)
        written.append(out / name)

    if kind == "line":
        save(plotting.plot_line_result(result), "response.png")
    elif kind == "arm":
        save(plotting.plot_cell_result(result), "response.png")
    else:
        from drake_grind.models.workpiece import plot_zones
        from drake_grind.plotting import plot_removal, plot_residual_marks

        save(plotting.plot_job_force(result), "force.png")
        if result.removal_map is not None:
            passes = max(len(result.residual_history_um) - 1, 0)
            save(plot_removal(result.removal_map,
                              title=f"Removal depth after {passes} pass(es)"), "removal.png")
            if result.residual_history_um:
                save(plot_residual_marks(result.residual_history_um), "residual_marks.png")
        save(plot_zones(result.plan.surface, patch=result.plan.patch,
                        path_xy=result.plan.path.xy), "path.png")
    return written


@dc.dataclass
class LoadedResult:
    """A run read back from its folder: ``signals`` by base name (vectors as (N, k)
    arrays), the ``metrics``, the ``scenario`` and its ``kind`` (line, arm, job);
    each signal is also an attribute (``r.t``, ``r.force``, ...)."""

    folder: Path
    kind: str
    scenario: object
    metrics: dict
    signals: dict

    def __getattr__(self, name):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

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


def load_result(folder) -> LoadedResult:
    """Read a run's folder written by :func:`write_result` (npz or csv signals).

    Raises
    ------
    ValueError
        If the folder holds no run (no metrics.json / scenario.yaml / signals), naming it.
    """
    from drake_grind.scenarios import load_scenario, scenario_kind

    folder = Path(folder)
    for name in ("metrics.json", "scenario.yaml"):
        if not (folder / name).is_file():
            raise ValueError(f"{folder}: no {name}; not the folder of a drake_grind run")
    metrics = json.loads((folder / "metrics.json").read_text())
    scenario = load_scenario(str(folder / "scenario.yaml"))
    if (folder / "signals.npz").is_file():
        with np.load(folder / "signals.npz") as z:
            columns = {k: z[k] for k in z.files}
    elif (folder / "signals.csv").is_file():
        columns = {}
        for name in ("signals.csv", "signals_detail.csv"):
            if (folder / name).is_file():
                data = np.genfromtxt(folder / name, delimiter=",", names=True)
                columns.update({k: np.atleast_1d(data[k]) for k in data.dtype.names})
    else:
        raise ValueError(f"{folder}: no signals.npz or signals.csv")
    signals = {}
    for base, cols in _base_names(list(columns)).items():
        arrays = [columns[c] for c in cols]
        signals[base] = arrays[0] if len(arrays) == 1 and base in SIGNAL_UNITS else \
            np.column_stack(arrays)
    return LoadedResult(folder=folder, kind=scenario_kind(scenario), scenario=scenario,
                        metrics=metrics, signals=signals)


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
