"""CSV tables of numbers with named columns: a header, optionally a row of units (as loopdyn
writes them), then rows of numbers.  Read by trajectories (:meth:`~loopdyn.Trajectory.from_csv`)
and input tables (:func:`~loopdyn.control.inputs_from_csv`)."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..errors import ModelError


def read_columns(path) -> tuple:
    """``(header, units, rows)`` of a CSV file: the column names (C,), the second row when it is
    not numbers (C,) (its units, ``''`` where blank; ``None`` when there is no such row) and the
    numbers (R, C) float, R >= 2.  A :class:`ModelError` names the file and the row at fault."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = [r for r in csv.reader(handle) if r]
    except OSError as exc:
        raise ModelError(f"{path}: cannot read: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ModelError(f"{path}: not a CSV text file ({exc})") from None
    if len(rows) < 2:
        raise ModelError(f"{path}: expected a header and at least two rows of numbers")
    header = [h.strip() for h in rows[0]]
    body, units = rows[1:], None
    if body and not numeric(body[0]):
        units, body = [v.strip() for v in body[0]], body[1:]
        if len(units) != len(header):
            raise ModelError(f"{path}: the row of units has {len(units)} entries for {len(header)} columns")
    out = []
    for k, row in enumerate(body):
        if len(row) != len(header) or not numeric(row):
            raise ModelError(f"{path}: row {k + 1} is not {len(header)} numbers: {row[:6]}")
        out.append([float(v) for v in row])
    if len(out) < 2:
        raise ModelError(f"{path}: expected at least two rows of numbers")
    return header, units, np.array(out)


def numeric(row) -> bool:
    """Whether every entry of ``row`` reads as a float."""
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True
