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


@pytest.fixture
def replay_commands():
    """``commands(html)``: the Meshcat commands of a replay page, as the browser reads them
    (msgpack messages embedded as base64 ``data:`` URLs), decoded to dicts."""
    import base64
    import re

    msgpack = pytest.importorskip("msgpack")  # comes with dask[distributed] (the dev extra)

    def commands(html: str) -> list[dict]:
        blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
        assert blobs, "no Meshcat commands in the page"
        return [msgpack.unpackb(base64.b64decode(b), raw=False, strict_map_key=False)
                for b in blobs]

    return commands
