"""Plain-text tables of metrics, for the command line and the notebooks."""

from __future__ import annotations

__all__ = ["format_table"]


def format_table(rows: dict, columns, *, fmt: str = "{:.4g}", first: int = 28,
                 min_width: int = 12) -> str:
    """Rows ``{label: {column: value}}`` as a fixed-width text table.

    Parameters
    ----------
    rows : dict of str to dict
        One row per label; a missing or ``None`` value prints as ``-``.
    columns : sequence of str
        The column keys, in order (also the header).
    fmt : str
        Format of each value.
    first : int
        Width of the label column.
    min_width : int
        Smallest width of a value column (else the header's length + 2).

    Examples
    --------
    >>> print(format_table({"a": {"x": 1.0, "y": None}}, ["x", "y"], first=4, min_width=6))
             x     y
    a        1     -
    """
    widths = [max(len(c) + 2, min_width) for c in columns]
    pairs = list(zip(columns, widths, strict=True))
    lines = [f"{'':<{first}}" + "".join(f"{c:>{w}}" for c, w in pairs)]
    for label, row in rows.items():
        cells = [f"{'-' if row.get(c) is None else fmt.format(row[c]):>{w}}"
                 for c, w in pairs]
        lines.append(f"{label:<{first}}" + "".join(cells))
    return "\n".join(lines)
