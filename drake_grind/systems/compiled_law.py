"""A sampled ``TemplateSystem`` law compiled to Drake's C++ ``SymbolicVectorSystem``.

:class:`CompiledLaw` evaluates a scalar-convertible LeafSystem's periodic update and its
outputs ONCE on a symbolic Context (its state and its inputs Drake ``Variable`` s) and
builds a small Diagram of C++ primitives that evaluates the same expressions at every
sample: no Python callback runs while it simulates. The law is thus written once, in the
LeafSystem (kept as the plain-Python reference), and the tests compare the two.

The Diagram keeps the LeafSystem's port names and sizes::

    exported inputs ──▶ Multiplexer ──▶ law (SymbolicVectorSystem, period T) ──┐
                                   │                                          │ state
                                   └──────▶ outputs (stateless, if needed) ◀──┘
                                                 └──▶ Demultiplexer ──▶ outputs

- The state is held as its deviation ``z = x - x0`` from the LeafSystem's default state
  ``x0`` (a ``SymbolicVectorSystem`` starts at zero): ``z[n+1] = f(x0 + z[n], u) - x0``;
  ``discrete_state_value`` gives ``x``.
- An input that the caller will not connect (an optional input) is held at the value the
  LeafSystem assumes while it is unconnected (``held_inputs``): a Diagram's exported port
  that is left unconnected cannot be evaluated. An exported input that no expression reads
  is exported from a ``PassThrough`` whose output nobody evaluates, so it may stay unconnected.
- Outputs that depend only on the state come from the law itself (no direct feedthrough);
  if some output depends directly on an input, all outputs come from a second, stateless
  ``SymbolicVectorSystem`` fed with the law's state and those inputs only, so that the
  Diagram's direct feedthrough is exactly the expressions' (a ``SymbolicVectorSystem`` has
  one input port, whose feedthrough is all or nothing).
- The periodic update fires at ``t = 0, T, 2T ...`` like the LeafSystem's (which must have
  a single periodic discrete update with offset 0 and one discrete-state group).

What the expressions cannot do is raise: a LeafSystem's checks of its inputs (a NaN
measurement) do not carry over; the compiled law propagates the NaN to its outputs.

Scalar conversion: the Diagram converts to AutoDiffXd (``Linearize``), not to
symbolic.Expression (use the LeafSystem for symbolic work).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from pydrake.symbolic import Expression, Variables, MakeVectorVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, PassThrough, \
    SymbolicVectorSystem

__all__ = ["CompiledLaw", "law_expressions"]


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
        z = MakeVectorVariable(x0.size, "z")
        shift = {xi: zi + float(c) for xi, zi, c in zip(x, z, x0)}
        update = [e.Substitute(shift) - float(c) for e, c in zip(law["update"], x0)]
        outputs = {k: [e.Substitute(shift) for e in v] for k, v in law["outputs"].items()}
        y = [e for v in outputs.values() for e in v]
        read = _free(list(update) + y)
        used = {k: v for k, v in law["u"].items() if any(read.include(vi) for vi in v)}
        feedthrough = [k for k, v in used.items() if any(_free(y).include(vi) for vi in v)]
        u = np.concatenate([used[k] for k in used]) if used else np.array([], dtype=object)

        builder = DiagramBuilder()
        if feedthrough:
            core = builder.AddNamedSystem("law", SymbolicVectorSystem(
                state=z, input=u, dynamics=update, output=z, time_period=law["period"]))
            u_out = np.concatenate([z] + [used[k] for k in feedthrough])
            out = builder.AddNamedSystem("outputs", SymbolicVectorSystem(
                input=u_out, output=y))
            mux_out = builder.AddNamedSystem("output_inputs", Multiplexer(
                [x0.size] + [used[k].size for k in feedthrough]))
            builder.Connect(core.get_output_port(), mux_out.get_input_port(0))
            builder.Connect(mux_out.get_output_port(), out.get_input_port())
        else:
            core = out = builder.AddNamedSystem("law", SymbolicVectorSystem(
                state=z, input=u, dynamics=update, output=y, time_period=law["period"]))
        if used:
            mux = builder.AddNamedSystem("inputs", Multiplexer([v.size for v in used.values()]))
            builder.Connect(mux.get_output_port(), core.get_input_port())
        for k in law["u"]:  # exported in the LeafSystem's port order
            if k not in used:
                sink = builder.AddNamedSystem(f"{k}_unused", PassThrough(law["u"][k].size))
                builder.ExportInput(sink.get_input_port(), k)
                continue
            i = list(used).index(k)
            if k in feedthrough:
                # One exported port feeding two inputs: a PassThrough fans it out.
                fan = builder.AddNamedSystem(f"{k}_fan", PassThrough(used[k].size))
                builder.Connect(fan.get_output_port(), mux.get_input_port(i))
                builder.Connect(fan.get_output_port(),
                                mux_out.get_input_port(1 + feedthrough.index(k)))
                builder.ExportInput(fan.get_input_port(), k)
            else:
                builder.ExportInput(mux.get_input_port(i), k)
        demux = builder.AddNamedSystem("outputs_split", Demultiplexer(
            [len(v) for v in outputs.values()]))
        builder.Connect(out.get_output_port(), demux.get_input_port())
        for j, k in enumerate(outputs):
            builder.ExportOutput(demux.get_output_port(j), k)
        builder.BuildInto(self)
        self.set_name(name or type(system).__name__)
        self._x0 = x0
        self._law = core

    def discrete_state_value(self, root_context) -> np.ndarray:
        """The law's state ``x = x0 + z`` (the LeafSystem's state), from the root Context
        of the diagram this one is part of (or of this Diagram alone)."""
        sub = self._law.GetMyContextFromRoot(root_context)
        return self._x0 + sub.get_discrete_state_vector().CopyToVector()
