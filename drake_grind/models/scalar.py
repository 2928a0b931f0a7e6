"""A branch that works for float, AutoDiffXd and symbolic.Expression alike.

Systems written with ``TemplateSystem`` must not branch with a Python ``if`` on
a value that may be symbolic; :func:`if_then_else` dispatches on the scalar type.
For the maximum and minimum use ``pydrake.math.max`` / ``min``, which serve every
scalar type.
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
