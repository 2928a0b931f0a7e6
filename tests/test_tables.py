"""drake_grind.tables: the text tables of the CLI and the notebooks."""

from drake_grind.tables import format_table


def test_format_table_aligns_values_and_marks_missing_ones():
    text = format_table({"arm": {"peak": 15.123456, "t": None}, "1-D": {"peak": 18.4}},
                        ["peak", "t"], first=6, min_width=8)
    assert text.splitlines() == [
        "          peak       t",
        "arm      15.12       -",
        "1-D       18.4       -",
    ]


def test_format_table_widens_a_column_to_its_header():
    text = format_table({"r": {"settling_time_step_s": 0.236}}, ["settling_time_step_s"],
                        first=2, fmt="{:.3f}")
    header, row = text.splitlines()
    assert len(header) == len(row) == 2 + len("settling_time_step_s") + 2
    assert row.endswith("0.236")
