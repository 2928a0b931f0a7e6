"""What the sweep tests share: a row checked against the metrics of a direct run."""

import math

import numpy as np
import pytest


def assert_row_holds_metrics(row: dict, metrics: dict, not_compared, *, rtol: float) -> int:
    """Every metric of a direct run (``metrics``) in the sweep's ``row``: floats within
    ``rtol`` (0: bit for bit), the event log's messages, the rest equal (None in a table's
    float column reads back as NaN). Returns how many floats were compared."""
    compared = 0
    for key, value in metrics.items():
        if key in not_compared:
            continue
        got = row[key]
        if isinstance(value, float) and math.isfinite(value):
            np.testing.assert_allclose(got, value, rtol=rtol, atol=0, err_msg=key)
            compared += 1
        elif key == "safety_event_log":
            assert [e["message"] for e in got] == [e["message"] for e in value]
        elif value is None:
            assert got is None or (isinstance(got, float) and math.isnan(got)), key
        else:
            assert got == value, key
    return compared


@pytest.fixture
def row_holds_metrics():
    """:func:`assert_row_holds_metrics`."""
    return assert_row_holds_metrics
