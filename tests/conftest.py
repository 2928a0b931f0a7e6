"""Shared test fixtures."""

import pytest


@pytest.fixture
def interrupt_third_advance(monkeypatch):
    """Make the third ``Simulator.AdvanceTo`` call raise KeyboardInterrupt (a user's Ctrl-C)."""
    from pydrake.systems.analysis import Simulator

    calls = {"n": 0}
    original = Simulator.AdvanceTo

    def flaky(self, t):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, t)

    monkeypatch.setattr(Simulator, "AdvanceTo", flaky)
    return calls
