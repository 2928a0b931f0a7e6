"""A sweep's size and cost, from its --vary items before anything is built, and every
bound of the limits at its boundary."""

import time

import pytest

from drake_grind.config import LineScenario
from drake_grind.sweep import SweepSpec, Vary, make_design, plan_sweep
from drake_grind.sweep.budget import (
    CHECK_SECONDS_PER_SET,
    ROW_JOURNAL_BYTES,
    ROW_MEMORY_BYTES,
    SweepBudget,
    SweepLimits,
    SweepTooLarge,
    check_budget,
    design_size,
    estimate_budget,
)


def _varies(*texts):
    return [Vary.parse(t) for t in texts]


def test_the_size_is_the_product_of_the_items_or_the_samples():
    v = _varies("environment.k_e=1e4:4e4:7", "robot.model=ideal,delay", "controller.f_d=3")
    assert design_size(v) == 7 * 2 * 1
    assert design_size(v, samples=5) == 5
    # a billion-value range is counted, not built (microseconds, no memory)
    t0 = time.perf_counter()
    assert design_size(_varies("environment.k_e=1e4:4e4:1000000000",
                               "controller.f_d=1:2:1000")) == 10**12
    assert time.perf_counter() - t0 < 0.1
    with pytest.raises(ValueError, match=r"a grid needs start:stop:num"):
        design_size(_varies("environment.k_e=1e4:4e4"))
    with pytest.raises(ValueError, match=r"--samples must be >= 1, got 0"):
        design_size(v, samples=0)


def test_a_design_above_the_limit_is_refused_before_any_value_is_made():
    with pytest.raises(ValueError, match=r"the design has 1,000,000,000 sets \(more than "
                                         r"10,000,000\)"):
        make_design(LineScenario, _varies("environment.k_e=1e4:4e4:1000000000"))
    # at the limit itself (a small one here) the grid is made, every combination
    d = make_design(LineScenario, _varies("environment.k_e=1:3:3", "controller.f_d=4,5"),
                    max_sets=6)
    assert d["environment.k_e"] == [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]
    assert d["controller.f_d"] == [4.0, 5.0] * 3
    with pytest.raises(ValueError, match=r"7 sets \(more than 6\)"):
        make_design(LineScenario, _varies("environment.k_e=1:7:7"), max_sets=6)


def test_the_estimates_by_hand():
    # batch, 1-D: 1000 sets of 0.5 s over 2 keys
    b = estimate_budget(1000, 2, kind="line", engine="batch", duration_s=0.5, workers=8)
    assert b.sets == 1000
    assert b.time_s == pytest.approx(1000 * CHECK_SECONDS_PER_SET + 1000 * 4e-4 * 0.5,
                                     rel=1e-12)  # the batch engine uses one process
    assert b.memory_bytes == pytest.approx(1000 * (2 * 32 + ROW_MEMORY_BYTES["line"]))
    assert b.storage_bytes == pytest.approx(1000 * ROW_JOURNAL_BYTES["line"])
    # Drake, arm: 10 sets of 2 s on 4 workers
    a = estimate_budget(10, 1, kind="arm", engine="drake", duration_s=2.0, workers=4)
    assert a.time_s == pytest.approx(10 * CHECK_SECONDS_PER_SET + 10 * 8.0 * 2.0 / 4)
    # a job has no duration: its per-set time
    j = estimate_budget(3, 1, kind="job", engine="drake", duration_s=None, workers=1)
    assert j.time_s == pytest.approx(3 * CHECK_SECONDS_PER_SET + 3 * 60.0)


LIMITS = SweepLimits(max_sets=100, confirm_sets=10, confirm_time_s=60.0,
                     confirm_storage_bytes=1000.0, memory_fraction=0.5)


def _b(sets=1, time_s=0.0, memory=0.0, storage=0.0):
    return SweepBudget(sets=sets, time_s=time_s, memory_bytes=memory, storage_bytes=storage)


@pytest.mark.parametrize("budget, yes, match", [
    (_b(sets=100), True, None),  # at the hard limit: runs (with --yes)
    (_b(sets=101), True, r"101 sets, more than the limit of 100"),  # --yes cannot pass it
    (_b(sets=10), False, None),  # at the confirmation threshold: no --yes needed
    (_b(sets=11), False, r"more than 10 sets\); give --yes"),
    (_b(sets=11), True, None),
    (_b(time_s=60.0), False, None),
    (_b(time_s=60.5), False, r"longer than 1 min\); give --yes"),
    (_b(storage=1000.0), False, None),
    (_b(storage=1001.0), False, r"more than 1.0 kB of rows\); give --yes"),
    (_b(memory=500.0), True, None),  # half the 1000 B available: at the bound
    (_b(memory=501.0), True, r"needs more than 50% of the 1.0 kB of memory available"),
])
def test_every_bound_at_its_boundary(budget, yes, match):
    if match is None:
        check_budget(budget, LIMITS, yes=yes, memory_available=1000.0)
    else:
        with pytest.raises(SweepTooLarge, match=match):
            check_budget(budget, LIMITS, yes=yes, memory_available=1000.0)


def test_plan_sweep_refuses_a_large_sweep_before_building_it(monkeypatch):
    import drake_grind.sweep.runner as runner

    def boom(*a, **k):
        raise AssertionError("the design was built")

    monkeypatch.setattr(runner, "make_design", boom)
    with pytest.raises(SweepTooLarge, match=r"1,000,000,000 sets, more than the limit"):
        plan_sweep(SweepSpec("position-step", [], ["environment.k_e=1e4:4e4:1000000000"]))
    with pytest.raises(SweepTooLarge, match=r"9,000,000 sets"):
        plan_sweep(SweepSpec("position-step", [], ["environment.k_e=1e4:4e4:3000",
                                                   "controller.impedance.b_d=1:9:3000"]),
                   limits=SweepLimits(memory_fraction=1e9))
    with pytest.raises(SweepTooLarge, match=r"longer than 4.0 h\); give --yes"):
        plan_sweep(SweepSpec("arm-position-step", [], ["controller.f_d=1:20:5000"]))
    monkeypatch.undo()
    plan = plan_sweep(SweepSpec("arm-position-step", [], ["controller.f_d=1:20:5000"]),
                      yes=True)
    assert plan.size == 5000 and plan.budget.sets == 5000


@pytest.mark.parametrize("kwargs, match", [
    ({"scheduler": "tcp://head:8786"}, r"--scheduler tcp://head:8786: the batch engine runs "
                                       r"every set in this process"),
    ({"executor": "processes"}, r"--executor processes: the batch engine"),
    ({"workers": 0}, r"--workers must be >= 1, got 0"),
])
def test_placement_the_batch_engine_would_ignore_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plan_sweep(SweepSpec("position-step", [], ["controller.f_d=4,8"]), **kwargs)
