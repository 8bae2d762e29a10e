"""Tables of designs to files: a sweep's ``DataFrame`` as CSV, one header row of names with their
SI units (``tau1_peak [N m]``, as :mod:`loopdyn.io.results`; ``pandas.read_csv`` reads it as it
is), numbers written to the last bit (``repr``), and back."""
from __future__ import annotations

import csv
import math
from pathlib import Path

from .results import header, split_header


def _text(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_table(path, frame) -> Path:
    """Write ``frame`` (a sweep's table; units from ``frame.attrs['units']``) as CSV."""
    units = frame.attrs.get("units", {})
    path = Path(path)
    columns = [frame[c].tolist() for c in frame.columns]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([header(str(c), units.get(c, "")) for c in frame.columns])
        for row in zip(*columns):
            w.writerow([_text(v) for v in row])
    return path


def _column(values):
    """Floats when every non-empty entry is a number, else the strings."""
    try:
        return [float(v) if v != "" else math.nan for v in values]
    except ValueError:
        return list(values)


def read_table(path):
    """The ``DataFrame`` of a CSV written by :func:`write_table` (``attrs['units']`` restored);
    ``ValueError`` when the file has no header row or rows of unequal length."""
    import pandas as pd
    with Path(path).open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or any(len(r) != len(rows[0]) for r in rows[1:]):
        raise ValueError("expected a header row and rows of equal length")
    names, units = (list(x) for x in zip(*map(split_header, rows[0])))
    frame = pd.DataFrame({n: _column([r[j] for r in rows[1:]]) for j, n in enumerate(names)})
    if "message" in frame:
        frame["message"] = [str(v) if isinstance(v, str) else "" for v in frame["message"]]
    frame.attrs["units"] = dict(zip(names, units))
    return frame
