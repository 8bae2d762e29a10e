"""Results to files: CSV and NPZ.

CSV layout: line 1 the column names with their SI units, ``q1 [m]`` (``t``, every coordinate,
``u_<coordinate>`` for every speed, every input, with reactions the force ``F_<loop>_x|y|z`` [N]
and moment ``M_<loop>_x|y|z`` [N m] of every loop closure; a column without a unit has its bare
name), then one row per sample: ``pandas.read_csv`` reads it as it is.  Files of the earlier
layout, a names row and then a units row, are still read.
"""
from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from ..solve import tables
from .columns import numeric


def columns(model, result) -> tuple[list, list, np.ndarray]:
    """Names, units and the (N, columns) table of a result with ``t``, ``q``, ``u`` and maybe ``tau``."""
    return tables.columns(result, model.coordinate_units, model.input_units)


def write_csv(path, model, result) -> Path:
    """Write ``result`` (inverse kinematics, inverse dynamics or simulation) as CSV."""
    names, unit_row, table = columns(model, result)
    path = Path(path)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([header(n, u) for n, u in zip(names, unit_row)])
        for row in table:
            w.writerow([repr(float(x)) for x in row])
    return path


def header(name: str, unit: str) -> str:
    """A column's header: ``q1 [m]``, or the bare name without a unit."""
    return f"{name} [{unit}]" if unit else name


def split_header(text: str) -> tuple[str, str]:
    """``'q1 [m]'`` -> ``('q1', 'm')``; ``'q1'`` -> ``('q1', '')``."""
    m = re.fullmatch(r"\s*(.*?)\s*\[(.*)\]\s*", text)
    return (m.group(1), m.group(2)) if m else (text.strip(), "")


def read_csv(path) -> tuple[list, list, np.ndarray]:
    """Names, units and the numeric table of a CSV written by :func:`write_csv`."""
    with Path(path).open(newline="") as fh:
        rows = list(csv.reader(fh))
    names, units = (list(x) for x in zip(*map(split_header, rows[0]))) if rows and rows[0] else ([], [])
    if len(rows) > 1 and not numeric(rows[1]):          # the earlier layout's units row
        units, rows = rows[1], rows[1:]
    return names, units, np.array(rows[1:], dtype=float).reshape(-1, len(names))


def write_npz(path, model, result) -> Path:
    names, unit_row, table = columns(model, result)
    path = Path(path)
    np.savez(path, names=np.array(names), units=np.array(unit_row), data=table)
    return path
