"""Scalar helpers that work for float, AutoDiffXd and symbolic.Expression alike.

Systems written with ``TemplateSystem`` must not branch with a Python ``if`` on
a value that may be symbolic; these helpers dispatch on the scalar type.
"""

from __future__ import annotations

from pydrake.symbolic import Expression, Formula, Variable
from pydrake.symbolic import if_then_else as _sym_if_then_else


def _is_symbolic(*xs) -> bool:
    return any(isinstance(x, (Expression, Variable, Formula)) for x in xs)


def if_then_else(cond, a, b):
    """``a`` if ``cond`` else ``b``; ``cond`` may be a bool or a symbolic Formula."""
    if isinstance(cond, Formula) or _is_symbolic(a, b):
        if isinstance(cond, bool):
            return a if cond else b
        return _sym_if_then_else(cond, Expression(a) if not isinstance(a, Expression) else a,
                                 Expression(b) if not isinstance(b, Expression) else b)
    return a if cond else b


def smax(a, b):
    """Maximum of two scalars of any Drake scalar type."""
    return if_then_else(a >= b, a, b)


def smin(a, b):
    """Minimum of two scalars of any Drake scalar type."""
    return if_then_else(a <= b, a, b)
