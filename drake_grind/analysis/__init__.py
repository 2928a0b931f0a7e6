"""Analysis: symbolic (sympy) and linearisation (Drake -> python-control)."""
