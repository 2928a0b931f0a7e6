"""The grinding job (paper Section 5): a scan path over a patch of the workpiece, run
through the grinding cell with dynamic trajectory planning and material removal.

- :mod:`~drake_grind.job.paths`: zigzag, spiral and Hilbert scan paths;
- :mod:`~drake_grind.job.taught_path`: the TCP poses on the surface, the reach check;
- :mod:`~drake_grind.job.planning`: ``plan_job`` (surface, patch, placement, path, the
  real part);
- :mod:`~drake_grind.job.grinding_job`: ``MakeGrindingJob``, the cell for the job;
- :mod:`~drake_grind.job.run`: ``run_job`` pass by pass, ``JobResult``;
- :mod:`~drake_grind.job.metrics`: ``job_metrics`` and what is read off a result;
  (:mod:`drake_grind.results` writes and reads every result type);
- :mod:`~drake_grind.job.experiment`: the paper's constant-force experiment.
"""
