"""The job's path as a robot program: KUKA KRL (``.src`` + ``.dat``), ABB RAPID (``.mod``),
Universal Robots URScript (``.script``), and as CSV / JSON tables.

What is emitted (README "To the robot and back" states the limits):

- motion: linear moves through every point of :class:`~drake_grind.io.job_program.JobProgram`
  at its speed, blended by its approximation distance (KRL ``C_DIS`` with ``$APO.CDIS``,
  RAPID ``zonedata``, URScript ``r=``), exact stops at the contact point, the pass
  reversals and the end; the dwell as a wait;
- frames: BASE = the robot base B (identity), TOOL = the TCP in the flange, with the
  tool's load data where the language has it (RAPID ``tooldata``, URScript
  ``set_payload``);
- force: URScript has a standard force command and gets ``force_mode(...)`` along the
  tool axis; KRL and RAPID have none in the base language (KUKA.ForceTorqueControl and
  ABB Force Control are options with their own instructions), so the set-point is
  written as a comment block naming the value, the frame and what to configure.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis, Quaternion

from drake_grind.io.job_program import JobProgram, program_name
from drake_grind.models.gravity import rotation_to_kuka_abc
from drake_grind.outputs import atomic_write_text as write_text_atomic

__all__ = ["write_csv", "write_json", "write_krl", "write_rapid", "write_urscript",
           "path_rows", "format_number", "FRAME_NOTE"]

FRAME_NOTE = ("frame: robot base B (x ahead of the robot, z up); pose = TCP T in B; "
              "tool axis = +z_T, into the part (the force direction); "
              "A, B, C: KUKA angles, R = Rz(A) Ry(B) Rx(C); quaternion w, x, y, z")

_HEAD = "drake_grind export of job '{name}': {n} points, {dur:.2f} s, F_d = {f:g} N"


def _head(program: JobProgram) -> str:
    return _HEAD.format(name=program.name, n=program.n_points, dur=program.t[-1],
                        f=program.controller.f_d)


def format_number(x: float, digits: int = 12) -> str:
    """A number as a robot language reads it (no exponent below 1e-4, shortest form)."""
    s = f"{float(x):.{digits}g}"
    if "e" in s:
        s = f"{float(x):.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def path_rows(program: JobProgram) -> list[dict]:
    """One dict a point: the CSV's and JSON's columns (units in the names)."""
    rows = []
    for i, X in enumerate(program.X_BT):
        p = 1e3 * X.translation()
        R = X.rotation()
        a, b, c = (math.degrees(v) for v in rotation_to_kuka_abc(R))
        q = R.ToQuaternion()
        z = R.matrix()[:, 2]
        rows.append({
            "i": i, "kind": program.kind[i], "t_s": float(program.t[i]),
            "x_mm": p[0], "y_mm": p[1], "z_mm": p[2],
            "A_deg": a, "B_deg": b, "C_deg": c,
            "qw": q.w(), "qx": q.x(), "qy": q.y(), "qz": q.z(),
            "tool_axis_x": z[0], "tool_axis_y": z[1], "tool_axis_z": z[2],
            "tilt_deg": math.degrees(float(program.tilt[i])),
            "f_d_N": float(program.f_d[i]),
            "speed_mm_per_s": 1e3 * float(program.speed[i]),
            "blend_mm": 1e3 * float(program.blend[i]),
        })
    return rows


def write_csv(program: JobProgram, out: Path) -> list[Path]:
    """``<name>_path.csv``: one row a point, ``#`` comment lines with the frame."""
    rows = path_rows(program)
    cols = list(rows[0])
    lines = [f"# {_head(program)}",
             f"# {FRAME_NOTE}", ",".join(cols)]
    for r in rows:
        lines.append(",".join(r[c] if isinstance(r[c], str) else repr(float(r[c]))
                              if c != "i" else str(r[c]) for c in cols))
    return [write_text_atomic(Path(out) / f"{program.name}_path.csv", "\n".join(lines) + "\n")]


def write_json(program: JobProgram, out: Path) -> list[Path]:
    """``<name>_path.json``: the frame note, the tool, the dwell and the points."""
    tool = program.tool
    data = {
        "job": program.name, "frame": FRAME_NOTE, "units": "mm, deg, s, N, kg",
        "tool": {"tcp_in_flange_mm": (1e3 * tool.X_FT.translation()).tolist(),
                 "mass_kg": tool.mass, "com_in_flange_mm": (1e3 * tool.com_F).tolist()},
        "dwell_s": program.dwell, "acceleration_mm_per_s2": 1e3 * program.acceleration,
        "points": path_rows(program),
    }
    return [write_text_atomic(Path(out) / f"{program.name}_path.json",
                              json.dumps(data, indent=1) + "\n")]


_n = format_number


def _force_comment(program: JobProgram, mark: str, how: list[str]) -> list[str]:
    c = program.controller
    i0 = program.kind.index("contact")
    lines = [
        "FORCE SET-POINT (not commanded by the motion below):",
        f"  F_d = {_n(c.f_d)} N along +Z of the TOOL frame (the tool axis, into the part),",
        f"  from point {i0} (contact, after the approach) to the last path point;",
        f"  tuned law '{c.resolved_kind}': m_d = {_n(c.impedance.m_d)} kg, "
        f"b_d = {_n(c.impedance.b_d)} N s/m, k_d = {_n(c.impedance.k_d)} N/m, "
        f"period {_n(c.period)} s.",
        *how,
    ]
    return [f"{mark} {s}" for s in lines]


def _frame(X) -> tuple[np.ndarray, tuple[float, float, float]]:
    p = 1e3 * X.translation()
    abc = tuple(math.degrees(v) for v in rotation_to_kuka_abc(X.rotation()))
    return p, abc


def _krl_frame(X) -> str:
    p, (a, b, c) = _frame(X)
    return (f"{{X {_n(p[0], 10)},Y {_n(p[1], 10)},Z {_n(p[2], 10)},"
            f"A {_n(a, 10)},B {_n(b, 10)},C {_n(c, 10)}}}")


def write_krl(program: JobProgram, out: Path) -> list[Path]:
    """``<NAME>.src`` and ``<NAME>.dat`` (KUKA KRL): ``$BASE``/``$TOOL`` from FRAMEs in
    the .dat, ``$VEL.CP`` (m/s) per motion, ``LIN ... C_DIS`` with ``$APO.CDIS`` (mm) the
    point's blend, exact ``LIN`` where the TCP stops, ``WAIT SEC`` for the dwell."""
    name = program_name(program.name)
    out = Path(out)
    dat = ["&ACCESS RVP", "&REL 1", f"DEFDAT {name} PUBLIC",
           f"; {_head(program)}",
           "; BASE_GRIND: the robot base B; TOOL_GRIND: the TCP in the flange (mm, deg)",
           "DECL FRAME BASE_GRIND={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}",
           f"DECL FRAME TOOL_GRIND={_krl_frame(program.tool.X_FT)}",
           f"; tool load: {_n(program.tool.mass)} kg, centre of mass in the flange "
           f"{[_n(v, 6) for v in 1e3 * program.tool.com_F]} mm (enter in the load data)"]
    for i, X in enumerate(program.X_BT):
        dat.append(f"DECL POS XP{i + 1}={_krl_frame(X)}")
    dat.append("ENDDAT")
    how = [";  KRL has no standard force command: configure KUKA.ForceTorqueControl (or an",
           ";  RSI correction) with this set-point in TOOL_GRIND and its sensor's frame,",
           ";  and check the option's own syntax and limits before running."]
    src = ["&ACCESS RVP", "&REL 1", f"DEF {name}( )",
           f"; {_head(program)}",
           *_force_comment(program, ";", [h.lstrip("; ") for h in how]),
           "$BASE = BASE_GRIND", "$TOOL = TOOL_GRIND", "$ADVANCE = 3",
           f"$ACC.CP = {_n(program.acceleration)}"]
    vel = apo = None
    for i, kind in enumerate(program.kind):
        v = float(program.speed[i])
        if i == 0:
            up = np.linalg.norm(program.X_BT[1].translation() - program.X_BT[0].translation())
            src.append(f"PTP XP1  ; approach point, {_n(1e3 * up, 6)} mm above the first "
                       "taught point")
            continue
        if v != vel:
            src.append(f"$VEL.CP = {_n(v)}  ; m/s")
            vel = v
        bl = 1e3 * float(program.blend[i])
        if bl > 0.0:
            if bl != apo:
                src.append(f"$APO.CDIS = {_n(bl, 8)}  ; mm")
                apo = bl
            src.append(f"LIN XP{i + 1} C_DIS")
        else:
            src.append(f"LIN XP{i + 1}  ; {kind}")
        if kind == "contact":
            src.append(f"WAIT SEC {_n(program.dwell)}  ; dwell: the contact settles")
    src.append("END")
    return [write_text_atomic(out / f"{name}.src", "\n".join(src) + "\n"),
            write_text_atomic(out / f"{name}.dat", "\n".join(dat) + "\n")]


def _quat(R) -> list[float]:
    q = R.ToQuaternion()
    return [q.w(), q.x(), q.y(), q.z()]


def write_rapid(program: JobProgram, out: Path) -> list[Path]:
    """``<name>.mod`` (ABB RAPID): ``tooldata`` (TCP and load), ``wobjdata`` (the base),
    ``speeddata`` (mm/s) and ``zonedata`` (mm) per distinct value, ``MoveL`` with
    ``fine`` where the TCP stops, ``WaitTime`` for the dwell, ``ConfL \\Off``."""
    name = program_name(program.name)
    tool = program.tool
    tp = 1e3 * tool.X_FT.translation()
    tq = _quat(tool.X_FT.rotation())
    cg = 1e3 * tool.com_F
    lines = [f"MODULE {name}",
             f"  ! {_head(program)}",
             *_force_comment(program, "  !", [
                 "  RAPID has no force command in the base language: with the ABB Force",
                 "  Control option use its press instructions (FCPress1LStart, FCPressL,",
                 "  FCPressEnd) with this set-point in tGrind, and check the option's manual."]),
             "  ! robtargets carry no arm configuration: ConfL \\Off below; check the reach.",
             f"  PERS tooldata tGrind := [TRUE, [[{_n(tp[0])}, {_n(tp[1])}, {_n(tp[2])}], "
             f"[{', '.join(_n(v) for v in tq)}]], [{_n(tool.mass)}, "
             f"[{_n(cg[0])}, {_n(cg[1])}, {_n(cg[2])}], [1, 0, 0, 0], 0, 0, 0]];",
             "  PERS wobjdata wGrind := [FALSE, TRUE, \"\", [[0, 0, 0], [1, 0, 0, 0]], "
             "[[0, 0, 0], [1, 0, 0, 0]]];"]
    speeds, zones = {}, {}
    for v in program.speed[1:]:
        speeds.setdefault(float(v), f"vGrind{len(speeds) + 1}")
    for b in program.blend:
        if b > 0.0:
            zones.setdefault(float(b), f"zGrind{len(zones) + 1}")
    for v, nm in speeds.items():
        lines.append(f"  CONST speeddata {nm} := [{_n(1e3 * v)}, 500, 5000, 1000];")
    for b, nm in zones.items():
        z = _n(1e3 * b)
        lines.append(f"  CONST zonedata {nm} := [FALSE, {z}, {z}, {z}, 0.1, {z}, 0.1];")
    for i, X in enumerate(program.X_BT):
        p = 1e3 * X.translation()
        q = _quat(X.rotation())
        lines.append(f"  CONST robtarget p{i + 1} := "
                     f"[[{_n(p[0])}, {_n(p[1])}, {_n(p[2])}], "
                     f"[{', '.join(_n(v) for v in q)}], [0, 0, 0, 0], "
                     "[9E9, 9E9, 9E9, 9E9, 9E9, 9E9]];")
    lines += ["", "  PROC main()", "    ConfL \\Off;",
              "    MoveJ p1, v100, fine, tGrind \\WObj:=wGrind;  ! approach point"]
    for i in range(1, program.n_points):
        b = float(program.blend[i])
        zone = zones[b] if b > 0.0 else "fine"
        lines.append(f"    MoveL p{i + 1}, {speeds[float(program.speed[i])]}, {zone}, tGrind "
                     f"\\WObj:=wGrind;  ! {program.kind[i]}")
        if program.kind[i] == "contact":
            lines.append(f"    WaitTime {_n(program.dwell)};  ! dwell: the contact settles")
    lines += ["  ENDPROC", "ENDMODULE"]
    return [write_text_atomic(Path(out) / f"{name}.mod", "\n".join(lines) + "\n")]


def _rotvec(R) -> np.ndarray:
    aa = AngleAxis(Quaternion(R.ToQuaternion().wxyz()))
    return aa.angle() * aa.axis()


def _ur_pose(X) -> str:
    p = X.translation()
    r = _rotvec(X.rotation())
    return "p[" + ", ".join(_n(v) for v in (*p, *r)) + "]"


def write_urscript(program: JobProgram, out: Path) -> list[Path]:
    """``<name>.script`` (URScript; m, rad, s): ``set_tcp``, ``set_payload``,
    ``movel(p[...], a=, v=, r=)`` with the blend radius, ``force_mode`` along the tool
    axis from the contact point (task frame: the TCP pose there), ``end_force_mode``."""
    name = program_name(program.name)
    c = program.controller
    tool = program.tool
    i0 = program.kind.index("contact")
    ap_speed = float(program.speed[i0])
    lines = [f"def {name}():",
             f"  # {_head(program)}",
             *_force_comment(program, "  #", [
                 "  URScript's force_mode() below presses F_d along the tool axis; the",
                 "  impedance gains above have no URScript counterpart (UR's own force",
                 "  loop acts); its compliant-axis speed limit is the approach speed.",
                 "  Check the task frame, the sign and the limits on the real cell."]),
             f"  set_tcp({_ur_pose(tool.X_FT)})",
             f"  set_payload({_n(tool.mass)}, [{', '.join(_n(v) for v in tool.com_F)}])",
             f"  movej(get_inverse_kin({_ur_pose(program.X_BT[0])}), a=1.0, v=0.5)"
             "  # approach point",
             "  zero_ftsensor()"]
    a = _n(program.acceleration)
    for i in range(1, program.n_points):
        kind = program.kind[i]
        if kind == "retract":
            lines.append("  end_force_mode()")
        if kind == "contact":  # compliant along z from here: a guarded approach
            lines.append(
                f"  force_mode(get_actual_tcp_pose(), [0, 0, 1, 0, 0, 0], "
                f"[0, 0, {_n(c.f_d)}, 0, 0, 0], 2, "
                f"[0.1, 0.1, {_n(ap_speed)}, 0.17, 0.17, 0.17])")
        lines.append(f"  movel({_ur_pose(program.X_BT[i])}, a={a}, v={_n(program.speed[i])}, "
                     f"r={_n(program.blend[i])})  # {kind}")
        if kind == "contact":
            lines.append(f"  sleep({_n(program.dwell)})  # dwell: the contact settles")
    if "retract" not in program.kind:
        lines.append("  end_force_mode()")
    lines.append("end")
    lines.append(f"{name}()")
    return [write_text_atomic(Path(out) / f"{name}.script", "\n".join(lines) + "\n")]
