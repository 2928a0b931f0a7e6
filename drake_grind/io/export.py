"""``drake-grind export``: a job (a scenario, or a run's folder) in one of
:data:`EXPORT_FORMATS`."""

from __future__ import annotations

from pathlib import Path

from drake_grind.config import JobScenario
from drake_grind.io.controller_params import write_fzi_force, write_ros2_admittance
from drake_grind.io.job_program import JobProgram, job_program
from drake_grind.io.robot_programs import (
    write_csv,
    write_json,
    write_krl,
    write_rapid,
    write_urscript,
)

__all__ = ["EXPORT_FORMATS", "export_job", "load_job_scenario"]

#: Format name -> writer of a :class:`JobProgram` into a folder.
EXPORT_FORMATS = {
    "csv": write_csv, "json": write_json, "krl": write_krl, "rapid": write_rapid,
    "urscript": write_urscript, "ros2-admittance": write_ros2_admittance,
    "fzi-force": write_fzi_force,
}


def load_job_scenario(source, overrides=()) -> JobScenario:
    """The job scenario of a run's folder (its ``scenario.yaml``) or of a scenario name or
    YAML file; ``overrides`` are ``key=value`` strings.

    Raises
    ------
    ValueError
        No such scenario, or not a job (export writes a path over a part).
    """
    from drake_grind.scenarios import load_scenario

    p = Path(source)
    if p.is_dir():
        if not (p / "scenario.yaml").is_file():
            raise ValueError(f"{p}: no scenario.yaml; not the folder of a drake_grind run")
        p = p / "scenario.yaml"
    scenario = load_scenario(str(p) if p.is_file() else str(source), list(overrides))
    if not isinstance(scenario, JobScenario):
        raise ValueError(f"{source}: a {type(scenario).__name__}; export needs a grinding job "
                         "(a path over a part, e.g. blade-patch)")
    return scenario


def export_job(scenario: JobScenario, fmt: str, out, *, blend_mm: float | None = None
               ) -> tuple[JobProgram, list[Path]]:
    """Write the job in format ``fmt`` into the folder ``out`` (created); returns the
    program and the files written (each atomically).

    Raises
    ------
    ValueError
        An unknown format (naming the allowed ones), a bad blend, an impossible plan.
    """
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"--format must be one of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
    program = job_program(scenario, blend_mm=blend_mm)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return program, EXPORT_FORMATS[fmt](program, out)
