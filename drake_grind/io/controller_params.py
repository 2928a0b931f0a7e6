"""The tuned force controller as ROS 2 controller parameters.

- ros2_controllers ``admittance_controller`` (its parameter schema,
  ``admittance_controller_parameters.yaml``): ``admittance.mass``, ``damping_ratio``
  (``zeta = D / (2 sqrt(M S))``) and ``stiffness`` per axis, ``ft_sensor`` frame,
  ``gravity_compensation`` CoG and force. Only the tool axis is admittance-controlled
  (``selected_axes``); the law ``M a + D v + S (x - x_d) = F`` is the fixed impedance here
  with the reference moved by ``x_d + f_d / k_d`` along the tool axis (no force set-point
  parameter exists);
- FZI ``cartesian_force_controller``: ``solver`` and ``pd_gains`` where they map.

What cannot be mapped is written in the file as comments (and in the README).
"""

from __future__ import annotations

from pathlib import Path

from drake_grind.io.job_program import (
    JobProgram,
    damping_ratio,
    reference_offset,
)
from drake_grind.io.robot_programs import format_number as _num
from drake_grind.outputs import atomic_write_text as write_text_atomic

__all__ = ["write_ros2_admittance", "write_fzi_force", "UNMAPPED"]

#: What no ROS 2 controller parameter holds, by controller kind.
UNMAPPED = {
    "paper-adaptive": "the online estimator of k_e and x_e (the adaptive reference "
                      "x^_e + f_d / k^_e): the admittance's reference is fixed",
    "rls": "the RLS estimator of k_e and x_e: the admittance's reference is fixed",
    "variable-impedance": "the adapted damping term Phi: the admittance's damping is fixed",
    "pi-force": "the PI force law (no admittance form; FZI's force controller is closer)",
    "fixed": "nothing of the law; the reference offset must be added to the trajectory",
}

def _list(values) -> str:
    return "[" + ", ".join(_num(float(v)) if not isinstance(v, bool) else str(v).lower()
                           for v in values) + "]"


def write_ros2_admittance(program: JobProgram, out: Path, *,
                          node: str = "admittance_controller") -> list[Path]:
    """``<name>_admittance_controller.yaml``: the tool-axis impedance as admittance."""
    c = program.controller
    m, b, k = c.impedance.m_d, c.impedance.b_d, c.impedance.k_d
    zeta = damping_ratio(m, b, k)
    tool = program.tool
    kind = program.controller.resolved_kind
    offset = reference_offset(program)
    lines = [
        f"# drake_grind export of job '{program.name}': controller '{kind}' as a",
        "# ros2_controllers admittance_controller (F = M a + D v + S (x - x_d), per axis).",
        f"# Only z (the tool axis, into the part) is admittance-controlled: m_d = {_num(m)} kg,",
        f"# b_d = {_num(b)} N s/m as damping_ratio = b_d / (2 sqrt(m_d k_d)), k_d = {_num(k)} N/m.",
        "# NOT MAPPED (no parameter for it):",
        f"#   - the force set-point F_d = {_num(c.f_d)} N: move the reference trajectory",
        f"#     {_num(1e3 * offset)} mm (x_d + F_d / k_d) along +z of the tool into the part;",
        f"#   - {UNMAPPED[kind]};",
        "#   - the safety supervisor (guarded approach, limits, sensor checks);",
        f"#   - the controller period {_num(c.period)} s: set the controller_manager's",
        f"#     update_rate to {_num(1.0 / c.period)} Hz.",
        "# gravity_compensation: the tool's model (urdf/tool/grinder.urdf); replace it by",
        "# the tool.yaml of `drake-grind calibrate` on the real cell. Check the link names.",
        f"{node}:",
        "  ros__parameters:",
        "    joints: [" + ", ".join(program.tool.joint_names) + "]",
        "    command_interfaces: [position]",
        "    state_interfaces: [position, velocity]",
        "    chainable_command_interfaces: [position, velocity]",
        "    kinematics:",
        "      plugin_name: kinematics_interface_kdl/KinematicsInterfaceKDL",
        "      plugin_package: kinematics_interface",
        "      base: base_link",
        "      tip: tcp",
        "      alpha: 0.0005",
        "    ft_sensor:",
        "      name: ft_sensor",
        "      frame:",
        "        id: tool  # the sensor's measuring frame S (wrench measured in it)",
        "      filter_coefficient: 0.05",
        "    control:",
        "      frame:",
        "        id: tcp  # the TCP: +z along the tool axis into the part",
        "    fixed_world_frame:",
        "      frame:",
        "        id: base_link  # gravity along -z",
        "    gravity_compensation:",
        "      frame:",
        "        id: tool",
        "      CoG:",
        f"        pos: {_list(tool.com_S)}  # m, in the sensor frame",
        f"        force: {_num(tool.weight)}  # N, mass * 9.81",
        "    admittance:",
        "      selected_axes: [false, false, true, false, false, false]",
        f"      mass: {_list([m] * 6)}",
        f"      damping_ratio: {_list([zeta] * 6)}",
        f"      stiffness: {_list([k] * 6)}",
    ]
    return [write_text_atomic(Path(out) / f"{program.name}_admittance_controller.yaml",
                              "\n".join(lines) + "\n")]


def write_fzi_force(program: JobProgram, out: Path, *,
                    node: str = "cartesian_force_controller") -> list[Path]:
    """``<name>_cartesian_force_controller.yaml``: FZI's force controller gains.

    Mapped: ``solver.mass`` = ``m_d`` (the virtual mass the force error accelerates);
    ``pd_gains.trans_z.p`` = 1 (the error enters unscaled, as in the impedance law's
    ``m_d x'' + ... = f_d - f``); the other axes 0 (no force control there). The force
    set-point is the controller's ``target_wrench`` topic, not a parameter."""
    c = program.controller
    kind = program.controller.resolved_kind
    lines = [
        f"# drake_grind export of job '{program.name}': controller '{kind}' for FZI's",
        "# cartesian_force_controller (forward-dynamics force control).",
        f"# Mapped: solver.mass = m_d = {_num(c.impedance.m_d)} kg; pd_gains.trans_z.p = 1",
        "#   (the force error drives the virtual mass unscaled); other axes 0.",
        "# NOT MAPPED:",
        f"#   - F_d = {_num(c.f_d)} N: publish it on target_wrench (force.z, in the",
        "#     end-effector frame, +z into the part);",
        f"#   - b_d = {_num(c.impedance.b_d)} N s/m and k_d = {_num(c.impedance.k_d)} N/m: the",
        "#     solver's damping is internal, there is no target stiffness;",
        f"#   - {UNMAPPED[kind]};",
        "#   - the safety supervisor and the controller period.",
        f"{node}:",
        "  ros__parameters:",
        "    end_effector_link: tcp",
        "    robot_base_link: base_link",
        "    ft_sensor_ref_link: tool",
        "    joints: [" + ", ".join(program.tool.joint_names) + "]",
        "    command_interfaces: [position]",
        "    solver:",
        "      error_scale: 1.0",
        "      iterations: 1",
        f"      mass: {_num(c.impedance.m_d)}",
        "    pd_gains:",
        "      trans_x: {p: 0.0}",
        "      trans_y: {p: 0.0}",
        "      trans_z: {p: 1.0}",
        "      rot_x: {p: 0.0}",
        "      rot_y: {p: 0.0}",
        "      rot_z: {p: 0.0}",
    ]
    return [write_text_atomic(Path(out) / f"{program.name}_cartesian_force_controller.yaml",
                              "\n".join(lines) + "\n")]
