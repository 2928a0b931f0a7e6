"""Parameter sweeps: a grid (or Latin hypercube / random samples) over any scenario keys,
run by the batched 1-D engine or through Drake on Dask or local processes, into one table
row per set, with heat maps and a failure map (``drake-grind sweep``)."""

from drake_grind.sweep.design import Vary, make_design, validate_sets
from drake_grind.sweep.plots import (
    plot_failure_map,
    plot_metric_map,
    plot_sweep_heatmaps,
    write_sweep_plots,
)
from drake_grind.sweep.runner import (
    SweepOutcome,
    SweepPlan,
    SweepSpec,
    batch_rows,
    dask_available,
    plan_sweep,
    prepare_sweep_dir,
    run_sweep,
)
from drake_grind.sweep.stability import (
    jury_limit,
    limit_along,
    measured_boundary,
    steady_contact_sweep,
)
from drake_grind.sweep.table import OUTCOMES, classify_outcome, read_table

__all__ = ["Vary", "make_design", "validate_sets", "SweepSpec", "SweepPlan", "SweepOutcome",
           "plan_sweep", "prepare_sweep_dir", "run_sweep", "batch_rows", "dask_available",
           "read_table", "classify_outcome", "OUTCOMES", "plot_metric_map",
           "plot_failure_map", "plot_sweep_heatmaps", "write_sweep_plots", "jury_limit",
           "limit_along", "measured_boundary", "steady_contact_sweep"]
