"""The sweep's table: one row per scene, written as CSV (and Parquet when pyarrow is installed)."""
from __future__ import annotations

import csv
import math
import numbers

import numpy as np

from ...io import atomic_path


class Table:
    """Columns of equal length (a dict of name -> list), with row access; no pandas needed.

    ``table["natural_hz"]`` is a numpy array (float when the column is numeric, None -> NaN;
    object otherwise); ``table.rows`` a list of dicts; ``len(table)`` the number of rows;
    ``table.meta`` the sweep's metadata.
    """

    def __init__(self, columns, meta=None):
        self.columns = {name: list(values) for name, values in columns.items()}
        lengths = {len(v) for v in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"columns of unequal length: {sorted(lengths)}")
        self.meta = dict(meta or {})

    @property
    def names(self):
        return list(self.columns)

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __contains__(self, name):
        return name in self.columns

    def __getitem__(self, name):
        values = self.columns[name]
        if _is_numeric(values):
            return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
        return np.array(values, dtype=object)

    @property
    def rows(self):
        return [dict(zip(self.columns, row)) for row in zip(*self.columns.values())]

    def numeric(self, name):
        """True when every value of the column is a number or None."""
        return _is_numeric(self.columns[name])

    def write_csv(self, path):
        """CSV with a header row; None and NaN as empty cells, floats in full precision; atomic."""
        with atomic_path(path) as tmp:
            with open(tmp, "w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(self.names)
                for row in zip(*self.columns.values()):
                    writer.writerow([_cell(v) for v in row])

    def write_parquet(self, path):
        """Parquet via pyarrow; returns False (and writes nothing) when pyarrow is not installed."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return False
        data = {}
        for name, values in self.columns.items():
            if _is_numeric(values) and any(isinstance(v, float) for v in values):
                data[name] = [None if v is None else float(v) for v in values]
            else:
                data[name] = values
        with atomic_path(path) as tmp:
            pq.write_table(pa.table(data), tmp)
        return True


def _is_numeric(values):
    return all(v is None or (isinstance(v, numbers.Real) and not isinstance(v, bool)) for v in values)


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return v
