"""drake_grind.running.ProgressBar: one run's fraction, or a set of runs' parts and steps."""

from drake_grind.running import ProgressBar


def test_parts_add_up_to_the_set():
    with ProgressBar("set", parts=4, disable=True) as bar:
        bar.part("a", 0.5)
        bar.part("b", 1.0)
        assert bar.fraction == 0.375  # (0.5 + 1) / 4
        bar.part("a", 1.0)  # a later report of the same run replaces the earlier one
        assert bar.fraction == 0.5
        bar.step("c")
        bar.step("d")
        assert bar.fraction == 1.0


def test_one_run_is_clipped_to_0_1():
    bar = ProgressBar("run", disable=True)
    bar(1.7)
    assert bar.fraction == 1.0
    bar(-0.2)
    assert bar.fraction == 0.0
    bar.close()
