"""Tables of designs to files: a sweep's ``DataFrame`` as CSV with a names row and an SI units
row (as :mod:`loopdyn.io.results`), numbers written to the last bit (``repr``), and back."""
from __future__ import annotations

import csv
import math
from pathlib import Path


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
        w.writerow([str(c) for c in frame.columns])
        w.writerow([units.get(c, "") for c in frame.columns])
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
    ``ValueError`` when the file has no names and units rows."""
    import pandas as pd
    with Path(path).open(newline="") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2 or len(rows[1]) != len(rows[0]) or any(len(r) != len(rows[0]) for r in rows[2:]):
        raise ValueError("expected a names row, a units row and rows of equal length")
    names, units = rows[0], rows[1]
    frame = pd.DataFrame({n: _column([r[j] for r in rows[2:]]) for j, n in enumerate(names)})
    if "message" in frame:
        frame["message"] = [str(v) if isinstance(v, str) else "" for v in frame["message"]]
    frame.attrs["units"] = dict(zip(names, units))
    return frame
