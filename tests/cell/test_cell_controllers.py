"""A controller of the user's through the grinding cell: given to MakeGrindingCell, or
wired into the open cell; and the open job's exported ports."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_grind.cell.grinding_cell import MakeGrindingCell
from drake_grind.cell.simulation import simulate_cell
from drake_grind.config import ControllerConfig
from drake_grind.scenarios import load_scenario
from drake_grind.systems.force_controller import ConnectController, MakeForceController

# The guarded approach touches at 1.4 s and hands over at about 1.76 s; 0.6 s of force
# control after it.
OVERRIDES = ["compensation.mode=model", "duration=2.4", "surface.x_e_steps=[]"]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("arm-position-step", OVERRIDES)


def _pi(scenario):
    cfg = ControllerConfig(**{**scenario.controller.__dict__, "kind": "pi-force"})
    return MakeForceController(cfg, 0.0)


@pytest.fixture(scope="module")
def given(scenario):
    cell = MakeGrindingCell(scenario, controller=_pi(scenario))
    return simulate_cell(scenario, cell=cell)


def test_a_given_controller_holds_f_d_through_the_arm(given, scenario):
    m = given.metrics
    assert m["status"] == "completed"
    # 0.5 s after the hand-over the true force is within 2 % of F_d
    late = given.t >= m["t_handover_s"] + 0.5
    np.testing.assert_allclose(given.force[late], scenario.controller.f_d, rtol=0.02)
    assert np.isnan(given.k_e_hat).all()  # pi-force estimates nothing


def test_the_open_cell_with_the_controller_wired_in_is_the_same_cell(given, scenario):
    cell = MakeGrindingCell(scenario, open_loop=True, logging=False)
    names = {cell.diagram.get_output_port(i).get_name()
             for i in range(cell.diagram.num_output_ports())}
    assert {"controller.force_measured", "controller.position_measured",
            "controller.engaged"} <= names
    assert "controller.reference_offset" not in names  # the cell's target has none
    builder = DiagramBuilder()
    station = builder.AddSystem(cell.diagram)
    ConnectController(builder, station, builder.AddSystem(_pi(scenario)))
    log = LogVectorOutput(station.GetOutputPort("normal_force"), builder,
                          scenario.controller.period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    cell.set_initial_state(sim.get_mutable_context())
    sim.AdvanceTo(scenario.duration)
    f = log.FindLog(sim.get_context()).data()[0]
    n = min(f.size, given.force.size)
    np.testing.assert_allclose(f[:n], given.force[:n], rtol=0, atol=1e-9)


def test_an_open_job_exports_the_reference_offset_too():
    from drake_grind.job.grinding_job import MakeGrindingJob

    sc = load_scenario("blade-patch", ["workpiece.patch_mm=[800, 300, 60, 40]",
                                       "compensation.mode=model"])
    cell, _ = MakeGrindingJob(sc, open_loop=True, logging=False)
    d = cell.diagram
    assert d.HasOutputPort("controller.reference_offset")
    assert d.HasInputPort("controller.position_command")
    assert not d.HasSubsystemNamed("controller")


def test_the_cells_own_controller_is_the_compiled_law_and_runs_the_same(given, scenario):
    """Without a controller given, the cell builds the compiled law (C++), exporting the
    optional inputs it connects; through the arm it gives the LeafSystem's forces."""
    from drake_grind.systems.pi_force import CompiledPiForceController

    own_sc = load_scenario("arm-position-step", OVERRIDES + ["controller.kind=pi-force"])
    cell = MakeGrindingCell(own_sc)
    ctrl = cell.diagram.GetSubsystemByName("controller")
    assert isinstance(ctrl, CompiledPiForceController)
    assert ctrl.HasInputPort("engaged")  # the supervisor's
    assert not ctrl.HasInputPort("reference_offset")  # the cell's target has none
    own = simulate_cell(own_sc, cell=cell)
    assert own.metrics["status"] == "completed"
    np.testing.assert_allclose(own.force, given.force, rtol=0, atol=1e-9)
    unsupervised = MakeGrindingCell(load_scenario(
        "arm-position-step", OVERRIDES + ["safety.enabled=false", "approach.mode=controller"]),
        logging=False)
    assert not unsupervised.diagram.GetSubsystemByName("controller").HasInputPort("engaged")
