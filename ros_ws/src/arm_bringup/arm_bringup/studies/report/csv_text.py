"""The report's CSV text: :func:`arm_bringup.studies.results.columns_text`, faster.

The report's per-sample CSVs hold about 3 million floats for the 60 s sample. Each float is
written as its ``repr`` (the shortest text that reads back as the same float64), and the
``csv`` module then joins the cells row by row in Python. When every column is a float array,
:func:`columns_csv` takes the ``repr`` of the whole table as one nested list instead. CPython
writes each element with the same ``float.__repr__``, and two string replacements turn
``[[a, b], [c, d]]`` into rows. The text is the same byte for byte (tests/test_run_report.py
checks it against ``columns_text``). Any other column (strings, integers) takes
``columns_text`` itself.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..results import columns_text, rows_text

#: Whether :func:`columns_csv` takes its fast path (False: always ``columns_text``, as before
#: issue 22; bench/bench_report.py compares).
FAST = True


def _float_column(c) -> bool:
    # float16/32/64: ``tolist`` gives Python floats of the same value (longdouble does not)
    return isinstance(c, np.ndarray) and c.ndim == 1 and c.dtype.kind == "f" \
        and c.dtype.itemsize <= 8


def columns_csv(header: Sequence[str], columns: Sequence[Sequence]) -> str:
    """The text of :func:`~arm_bringup.studies.results.columns_text` ``(header, columns)``
    with the default float format (``repr``)."""
    if not FAST or not columns or not all(_float_column(c) for c in columns) \
            or len({len(c) for c in columns}) != 1 or not len(columns[0]):
        return columns_text(header, columns)
    table = np.column_stack([c.astype(np.float64, copy=False) for c in columns])
    body = repr(table.tolist())  # "[[a, b], [c, d]]": no float's repr holds "," or "["
    return rows_text(header, []) + body[2:-2].replace("], [", "\n").replace(", ", ",") + "\n"


__all__ = ["columns_csv"]
