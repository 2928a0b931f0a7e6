"""A sampled ``TemplateSystem`` law compiled to Drake's C++ ``SymbolicVectorSystem``.

:class:`CompiledLaw` evaluates a scalar-convertible LeafSystem's periodic update and its
outputs ONCE on a symbolic Context (its state and its inputs Drake ``Variable`` s) and
builds a small Diagram of C++ primitives that evaluates the same expressions at every
sample: no Python callback runs while it simulates. The law is thus written once, in the
LeafSystem (kept as the plain-Python reference), and the tests compare the two.

The Diagram keeps the LeafSystem's port names and sizes::

    inputs ──▶ law_inputs ──▶ law (SymbolicVectorSystem, period T) ──▶ outputs_split ──▶ outputs
               (Multiplexer)   [x; started]                            (Demultiplexer)

- A ``SymbolicVectorSystem`` starts at zero, the LeafSystem at its default state ``x0``:
  the law holds one more state, ``started`` (0 by default, 1 after the first event), and
  evaluates ``f(x0, u)``, ``g(x0, u)`` until it is set (``x[n+1] = if started then
  f(x[n], u) else f(x0, u)``; the outputs alike). The state is thus the LeafSystem's
  itself, not a deviation from it, and after the first event the expressions evaluate the
  same numbers as the LeafSystem: the results agree to the bit where Drake's symbolic
  canonical form keeps the order of the operations (to an ulp elsewhere).
- The update fires at ``t = 0, T, 2T ...`` like the LeafSystem's (which must have one
  periodic discrete update with offset 0 and one discrete-state group).
- An input that the caller will not connect (an optional input) is held at the value the
  LeafSystem assumes while it is unconnected (``held_inputs``): a Diagram's exported port
  that is left unconnected cannot be evaluated. An exported input that no expression reads
  is exported from a ``PassThrough`` whose output nobody evaluates, so it may stay unconnected.
- A ``SymbolicVectorSystem`` has one input port, whose direct feedthrough is all or
  nothing: if an output depends directly on an input, the outputs come from a second,
  stateless ``SymbolicVectorSystem`` (``outputs``) fed with the law's state and those
  inputs only, so that the Diagram's feedthrough is exactly the expressions'.

What the expressions cannot do is raise: a LeafSystem's checks of its inputs (a NaN
measurement) do not carry over; the compiled law propagates the NaN to its outputs.

Scalar conversion: the Diagram converts to AutoDiffXd (``Linearize``), not to
symbolic.Expression (use the LeafSystem for symbolic work).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable, Variables, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    Multiplexer,
    PassThrough,
    SymbolicVectorSystem,
)

__all__ = ["OPTIONAL_INPUTS", "CompiledForceController", "CompiledLaw", "law_expressions"]

#: The force-controller contract's optional inputs and the value a law assumes while
#: each is unconnected (:mod:`drake_grind.systems.force_controller`).
OPTIONAL_INPUTS = {"reference_offset": 0.0, "engaged": 1.0}


def law_expressions(system, held_inputs: Mapping[str, np.ndarray] | None = None):
    """The update and the outputs of ``system`` as expressions.

    Parameters
    ----------
    system : LeafSystem (double), scalar-convertible to symbolic.Expression
        A law with one discrete-state group updated by one periodic event.
    held_inputs : mapping of str to array, optional
        Inputs held at these values instead of variables.

    Returns
    -------
    dict
        ``x0`` (the default state), ``x`` (state variables), ``u`` (port name -> input
        variables, for the inputs not held), ``update`` (``x[n+1]`` in terms of ``x``, ``u``),
        ``outputs`` (port name -> expressions), ``period`` (s).
    """
    held = dict(held_inputs or {})
    unknown = set(held) - {system.get_input_port(i).get_name()
                           for i in range(system.num_input_ports())}
    if unknown:
        raise ValueError(f"{type(system).__name__} has no input port {sorted(unknown)}")
    default = system.CreateDefaultContext()
    if default.num_discrete_state_groups() != 1 or default.num_continuous_states() or \
            default.num_abstract_states():
        raise ValueError(f"{type(system).__name__}: a compiled law needs one discrete-state "
                         "group and no other state")
    attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
    if attribute is None or attribute.offset_sec() != 0.0:
        raise ValueError(f"{type(system).__name__}: a compiled law needs one periodic "
                         "discrete update with offset 0")
    x0 = default.get_discrete_state_vector().CopyToVector()
    sym = system.ToSymbolic()
    context = sym.CreateDefaultContext()
    x = MakeVectorVariable(x0.size, "x")
    context.SetDiscreteState(x)
    u = {}
    for i in range(sym.num_input_ports()):
        port = sym.get_input_port(i)
        if port.get_name() in held:
            port.FixValue(context, np.asarray(held[port.get_name()], dtype=float))
        else:
            u[port.get_name()] = MakeVectorVariable(port.size(), port.get_name())
            port.FixValue(context, u[port.get_name()].astype(Expression))
    update = sym.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    outputs = {sym.get_output_port(j).get_name(): sym.get_output_port(j).Eval(context)
               for j in range(sym.num_output_ports())}
    return dict(x0=x0, x=x, u=u, update=update, outputs=outputs,
                period=attribute.period_sec())


def _free(expressions) -> Variables:
    out = Variables()
    for e in expressions:
        out.insert(e.GetVariables())
    return out


class CompiledLaw(Diagram):
    """``system``'s sampled law as a Diagram of C++ primitives (see the module docstring).

    Parameters
    ----------
    system : LeafSystem (double), scalar-convertible to symbolic.Expression
        The law (it stays the reference: this Diagram evaluates its expressions).
    held_inputs : mapping of str to array, optional
        Input ports not exported, held at these values (those the law assumes while the
        port is unconnected).
    name : str, optional
        The Diagram's name (default: the system's class name).
    """

    def __init__(self, system, held_inputs: Mapping[str, np.ndarray] | None = None,
                 name: str | None = None):
        Diagram.__init__(self)
        law = law_expressions(system, held_inputs)
        x0, x = law["x0"], law["x"]
        started = Variable("started")
        at_x0 = {xi: Expression(float(c)) for xi, c in zip(x, x0, strict=True)}

        def until_started(expressions):
            return [if_then_else(started > 0.5, e, e.Substitute(at_x0)) for e in expressions]

        # started: 0 -> 1 at the first event, then held (dx/dx = 1: a linearisation sees
        # a constant state, which drake_grind.analysis drops, not a pole at 0).
        update = until_started(law["update"]) + [
            if_then_else(started > 0.5, Expression(started), Expression(1.0))]
        outputs = {k: until_started(v) for k, v in law["outputs"].items()}
        y = [e for v in outputs.values() for e in v]
        state = np.append(x, started)
        step_vars, out_vars = _free(update), _free(y)
        law_u = [k for k, v in law["u"].items() if any(step_vars.include(vi) for vi in v)]
        out_u = [k for k, v in law["u"].items() if any(out_vars.include(vi) for vi in v)]

        builder = DiagramBuilder()
        slots = {k: [] for k in law["u"]}  # each exported input's inputs inside

        def vector_system(name, used, prefix=(), **kwargs):
            """A SymbolicVectorSystem of ``[prefix; the inputs used]``, its inputs muxed."""
            blocks = [law["u"][k] for k in used]
            u = np.concatenate([np.asarray(prefix, dtype=object)] + blocks) if \
                len(prefix) or blocks else np.array([], dtype=object)
            svs = builder.AddNamedSystem(name, SymbolicVectorSystem(input=u, **kwargs))
            if u.size:
                mux = builder.AddNamedSystem(f"{name}_inputs", Multiplexer(
                    ([len(prefix)] if len(prefix) else []) + [b.size for b in blocks]))
                builder.Connect(mux.get_output_port(), svs.get_input_port())
                first = 1 if len(prefix) else 0
                for i, k in enumerate(used, start=first):
                    slots[k].append(mux.get_input_port(i))
                return svs, mux
            return svs, None

        period = law["period"]
        if out_u:  # an output with direct feedthrough: the outputs apart
            core, _ = vector_system("law", law_u, state=state, dynamics=update,
                                    output=state, time_period=period)
            out, mux = vector_system("outputs", out_u, prefix=state, output=y)
            builder.Connect(core.get_output_port(), mux.get_input_port(0))
        else:
            core, _ = vector_system("law", law_u, state=state, dynamics=update, output=y,
                                    time_period=period)
            out = core
        for k, inside in slots.items():  # exported in the LeafSystem's port order
            if not inside:  # read by no expression: it may stay unconnected
                inside = [builder.AddNamedSystem(f"{k}_unused", PassThrough(
                    law["u"][k].size)).get_input_port()]
            builder.ExportInput(inside[0], k)
            for port in inside[1:]:
                builder.ConnectInput(k, port)
        split = builder.AddNamedSystem("outputs_split", Demultiplexer(
            [len(v) for v in outputs.values()]))
        builder.Connect(out.get_output_port(), split.get_input_port())
        for j, k in enumerate(outputs):
            builder.ExportOutput(split.get_output_port(j), k)
        builder.BuildInto(self)
        self.set_name(name or type(system).__name__)
        self._law = core
        self._x0 = x0

    def discrete_state_value(self, root_context) -> np.ndarray:
        """The law's state (the LeafSystem's; its default before the first event), from
        the root Context of the diagram this one is part of (or of this Diagram alone)."""
        z = self._law.GetMyContextFromRoot(root_context).get_discrete_state_vector()
        z = z.CopyToVector()
        return z[:-1] if z[-1] > 0.5 else self._x0.copy()


class CompiledForceController(CompiledLaw):
    """A force controller's LeafSystem law compiled (:class:`CompiledLaw`), with the
    contract's port getters (:mod:`drake_grind.systems.force_controller`).

    Parameters
    ----------
    reference : LeafSystem
        The law, a ``TemplateSystem`` instance with the contract's ports.
    connected_inputs : collection of str
        The optional inputs (``reference_offset``, ``engaged``) the caller WILL connect:
        a Diagram's exported input cannot stay unconnected, so the others are not
        exported and are held at their unconnected values (offset 0, engaged 1). An
        exported input the law does not read may stay unconnected.
    name : str
        The Diagram's name (the LeafSystem's class name).
    """

    def __init__(self, reference, connected_inputs, name: str):
        unknown = set(connected_inputs) - set(OPTIONAL_INPUTS)
        if unknown:
            raise ValueError(f"connected_inputs: {sorted(unknown)} is not an optional "
                             f"input of the controller (allowed: {sorted(OPTIONAL_INPUTS)})")
        CompiledLaw.__init__(self, reference, held_inputs={
            k: [v] for k, v in OPTIONAL_INPUTS.items() if k not in connected_inputs},
            name=name)
        self._config = reference.config
        self._names = reference.discrete_state_names()

    @property
    def config(self):
        """The ``ControllerConfig`` the law was built from."""
        return self._config

    def discrete_state_names(self) -> list[str]:
        """Names of the Context's state: the law's, then ``started`` (0 until the first
        event, while the law's default state stands in)."""
        return list(self._names) + ["started"]

    def get_force_measured_input_port(self):
        return self.GetInputPort("force_measured")

    def get_position_measured_input_port(self):
        return self.GetInputPort("position_measured")

    def get_reference_offset_input_port(self):
        return self.GetInputPort("reference_offset")

    def get_engaged_input_port(self):
        return self.GetInputPort("engaged")

    def get_position_command_output_port(self):
        return self.GetOutputPort("position_command")

    def get_reference_output_port(self):
        return self.GetOutputPort("reference")
