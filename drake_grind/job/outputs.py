"""Writing a grinding job's plots, signals and metrics to a folder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_grind.job.run import JobResult

__all__ = ["write_job_outputs"]


def write_job_outputs(result: JobResult, out, *, fmt: str = "csv") -> list[Path]:
    """Write a job's plots, signals and ``metrics.json`` to the folder ``out``.

    Files: ``force.png`` (force along the path), ``removal.png`` (removal depth
    map), ``residual_marks.png`` (residual mark height per pass), ``path.png``
    (the path on the blade's curvature zones), ``signals.csv``/``.npz``,
    ``metrics.json``, ``scenario.yaml``.
    """
    import json

    from drake_grind.models.removal_map import plot_removal, plot_residual_marks
    from drake_grind.models.workpiece import plot_zones
    from drake_grind.plotting import plot_job_force
    from drake_grind.scenarios import scenario_to_yaml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, name):
        p = out / name
        fig.savefig(p, dpi=110)
        written.append(p)

    save(plot_job_force(result), "force.png")
    if result.removal_map is not None:
        save(plot_removal(result.removal_map,
                          title=f"Removal depth after {len(result.residual_history_um) - 1} "
                                f"pass(es)"), "removal.png")
        if result.residual_history_um:
            save(plot_residual_marks(result.residual_history_um), "residual_marks.png")
    save(plot_zones(result.plan.surface, patch=result.plan.patch,
                    path_xy=result.plan.path.xy), "path.png")
    arrays = result.arrays()
    if fmt == "npz":
        p = out / "signals.npz"
        np.savez(p, **arrays)
    else:
        p = out / "signals.csv"
        cols, names = [], []
        for k, a in arrays.items():
            if k == "taught_W":
                continue
            a2 = a.reshape(a.shape[0], -1)
            for j in range(a2.shape[1]):
                cols.append(a2[:, j])
                names.append(k if a2.shape[1] == 1 else f"{k}_{j}")
        np.savetxt(p, np.column_stack(cols), delimiter=",", header=",".join(names),
                   comments="", fmt="%.9g")
    written.append(p)
    (out / "taught_points.csv").write_text(
        "x_m,y_m,z_m\n" + "\n".join(",".join(f"{v:.6f}" for v in row)
                                    for row in result.taught_W) + "\n")
    written.append(out / "taught_points.csv")
    (out / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    written.append(out / "scenario.yaml")
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
    written.append(out / "metrics.json")
    return written
