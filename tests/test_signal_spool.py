"""SignalSpool: loggers emptied into files chunk by chunk give back exactly what one
logger holding everything would have."""
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Sine

from drake_grind.signal_spool import SignalSpool


def _diagram():
    """A 3-vector sine logged twice at 1 ms (one to spool, one kept whole) and at 10 ms."""
    b = DiagramBuilder()
    sine = b.AddSystem(Sine(np.array([1.0, 2.0, 3.0]), np.array([5.0, 7.0, 11.0]),
                            np.zeros(3)))
    fast = LogVectorOutput(sine.get_output_port(0), b, 1e-3)
    whole = LogVectorOutput(sine.get_output_port(0), b, 1e-3)
    slow = LogVectorOutput(sine.get_output_port(0), b, 1e-2)
    return b.Build(), fast, whole, slow


def test_drained_chunks_equal_one_whole_log(tmp_path):
    diagram, fast, whole, slow = _diagram()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    spool = SignalSpool({"t": {"sine": fast}, "t_slow": {"sine_slow": slow}}, tmp_path,
                        derived={"twice_t": ("t", lambda t: 2.0 * t)})
    for t in (0.0123, 0.5, 0.5005, 1.0):
        sim.AdvanceTo(t)
        spool.drain(ctx)
        assert fast.FindLog(ctx).num_samples() == 0     # emptied: memory does not grow
    a = spool.arrays()
    ref = whole.FindLog(ctx)
    np.testing.assert_array_equal(a["t"], ref.sample_times())
    np.testing.assert_array_equal(a["sine"], ref.data().T)
    np.testing.assert_array_equal(a["twice_t"], 2.0 * ref.sample_times())
    assert a["t"].size == 1001 and a["sine"].shape == (1001, 3)
    assert a["t_slow"].size == 101 and a["sine_slow"].shape == (101, 3)
    np.testing.assert_allclose(a["sine_slow"][:, 1], 2.0 * np.sin(7.0 * a["t_slow"]),
                               rtol=0, atol=1e-15)
    assert spool.samples("t") == 1001
    assert not a["sine"].flags.writeable                 # mapped read-only from the file
    assert (tmp_path / "sine.f64").stat().st_size == 1001 * 3 * 8


def test_a_spool_that_drained_nothing_gives_empty_arrays_of_the_right_width():
    diagram, fast, _, _ = _diagram()
    spool = SignalSpool({"t": {"sine": fast}})
    a = spool.arrays()
    assert a["t"].shape == (0,) and a["sine"].shape == (0, 3)


def test_the_temporary_folder_goes_with_the_spool():
    diagram, fast, _, _ = _diagram()
    spool = SignalSpool({"t": {"sine": fast}})
    folder = spool.directory
    assert folder.is_dir()
    del spool
    assert not folder.exists()


def test_names_must_be_unique_and_derived_signals_need_their_group():
    diagram, fast, _, slow = _diagram()
    with pytest.raises(ValueError, match="unique across groups"):
        SignalSpool({"t": {"a": fast}, "t2": {"a": slow}})
    with pytest.raises(ValueError, match="derived signal 'b': no group 'tx'"):
        SignalSpool({"t": {"a": fast}}, derived={"b": ("tx", lambda t: t)})
