"""The 1-D environment: a unilateral spring along the contact normal.

A ``TemplateSystem`` (converts to AutoDiffXd and symbolic.Expression). Sign convention
(EQUATIONS.md): ``x`` positive INTO the workpiece; ``f = k_e max(x - x_e, 0)``.
"""

from __future__ import annotations

from pydrake.math import max as drake_max
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import EnvironmentConfig
from drake_grind.models.faults import environment_faults, stiffness_factor, surface_offset
from drake_grind.models.scalar import if_then_else
from drake_grind.systems._common import schedule_value

__all__ = ["EnvironmentSpring", "EnvironmentSpring_"]


@TemplateSystem.define("EnvironmentSpring_")
def EnvironmentSpring_(T):
    class Impl(LeafSystem_[T]):
        """1-D unilateral environment spring with scheduled stiffness and position.

        .. pydrake_system::

            name: EnvironmentSpring
            input_ports:
            - position
            - velocity (optional; used only when b_e > 0)
            - surface_offset (optional; added to x_e)
            output_ports:
            - force
            - surface

        ::

            d = x - (x_e(t) + surface_offset)
            f = max(k_e(t) d + b_e v, 0)   if d > 0
              = 0                           otherwise

        ``k_e(t)`` and ``x_e(t)`` are piecewise constant (``EnvironmentConfig``
        steps take effect at ``t >= time``); injected faults (``faults``) move the
        surface away (``contact_loss``) or multiply its stiffness (``stiffness_step``)
        while they are active. The ``max(., 0)`` keeps damping
        from pulling the tool in (no sticky contact). Output ``surface`` is
        ``[k_e(t), x_e(t) + surface_offset]`` for logging. No state;
        the force is a direct feedthrough of the position.
        """

        def _construct(self, config: EnvironmentConfig, faults=(), converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            config.validate()
            self._config = config
            self._faults = environment_faults(faults)
            self._position_port = self.DeclareVectorInputPort("position", 1)
            self._velocity_port = self.DeclareVectorInputPort("velocity", 1)
            self._offset_port = self.DeclareVectorInputPort("surface_offset", 1)
            self._force_port = self.DeclareVectorOutputPort("force", 1, self._calc_force)
            self._surface_port = self.DeclareVectorOutputPort(
                "surface", 2, self._calc_surface)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._faults, converter=converter)

        def get_position_input_port(self):
            return self._position_port

        def get_velocity_input_port(self):
            return self._velocity_port

        def get_surface_offset_input_port(self):
            return self._offset_port

        def get_force_output_port(self):
            return self._force_port

        def get_surface_output_port(self):
            return self._surface_port

        @property
        def config(self) -> EnvironmentConfig:
            return self._config

        def _surface(self, context):
            t = context.get_time()
            cfg = self._config
            k_e = schedule_value(t, cfg.k_e, cfg.k_e_steps)
            x_e = schedule_value(t, cfg.x_e, cfg.x_e_steps)
            if self._faults:
                x_e = x_e + surface_offset(self._faults, t)
                k_e = k_e * stiffness_factor(self._faults, t)
            if self._offset_port.HasValue(context):
                x_e = x_e + self._offset_port.Eval(context)[0]
            return k_e, x_e

        def _calc_force(self, context, output):
            k_e, x_e = self._surface(context)
            d = self._position_port.Eval(context)[0] - x_e
            f = k_e * d
            if self._config.b_e > 0.0:
                f = f + self._config.b_e * self._velocity_port.Eval(context)[0]
            # Zero of the scalar type of d; "+ 0.0" turns IEEE -0.0 into 0.0 in logs.
            zero = 0.0 * d + 0.0
            output.SetAtIndex(0, if_then_else(d > 0.0, drake_max(f, 0.0), zero))

        def _calc_surface(self, context, output):
            k_e, x_e = self._surface(context)
            output.SetAtIndex(0, k_e)
            output.SetAtIndex(1, x_e)

    return Impl


EnvironmentSpring = EnvironmentSpring_[None]
