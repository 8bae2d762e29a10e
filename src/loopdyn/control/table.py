"""Inputs from a table: ``τ(t)`` interpolated through samples, on the compiled path as a piecewise
polynomial (:mod:`loopdyn.control.piecewise`)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError
from .piecewise import Piecewise, interpolate


@dataclass(frozen=True, eq=False)
class Tabulated:
    """An input law ``τ(t)`` (k,) [the inputs' units] from a table; ``input_names`` (k,)."""

    input_names: tuple
    table: Piecewise

    def __call__(self, t, q=None, u=None) -> np.ndarray:
        return self.table(t)

    def native_law(self, model) -> dict | None:
        """The compiled form for :func:`~loopdyn.simulate` with ``model`` (inputs checked)."""
        _same_inputs(model, self.input_names)
        return {"kind": "table", **self.table.native()}


def tabulated(model, times, values, kind: str = "cubic_spline") -> Tabulated:
    """Inputs of ``model`` through samples: ``times`` (N,) [s], ``values`` (N, k) in the order of
    ``model.input_names`` or a dict {input name: (N,)} (inputs not named are zero), each in its
    SI unit; ``kind`` 'linear' or 'cubic_spline'.  Outside the times the end values are held."""
    names = tuple(model.input_names)
    if isinstance(values, dict):
        unknown = [n for n in values if n not in names]
        if unknown:
            raise ModelError(f"{unknown[0]!r} is not an input of {model.name!r} (inputs: {', '.join(names) or 'none'})")
        N = len(np.atleast_1d(times))
        values = np.column_stack([np.broadcast_to(np.asarray(values.get(n, 0.0), dtype=float), (N,)) for n in names])
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[1] != len(names):
        raise ModelError(f"input table of {model.name!r}: expected values (N, {len(names)}) for "
                         f"{', '.join(names) or 'no inputs'}, got {values.shape}")
    return Tabulated(names, interpolate(times, values, kind))


def inputs_from_csv(model, path, kind: str = "cubic_spline") -> Tabulated:
    """Inputs of ``model`` from a CSV: a header with ``t`` and every input, each optionally with its
    unit as loopdyn writes them (``t [s]``, ``tau1 [N m]``; or a second row of units); columns
    named after coordinates or speeds are ignored (a loopdyn inverse-dynamics CSV serves as is),
    any other column, a missing input or a unit other than the input's SI unit is a
    :class:`ModelError` naming it."""
    from ..trajectory import _read_table
    path = Path(path)
    header, rows = _read_table(path)
    names, units = zip(*(_name_unit(h) for h in header))
    expected = {"t": "s", **dict(zip(model.input_names, model.input_units))}
    ignored = set(model.coordinate_names) | {f"u_{c}" for c in model.coordinate_names}
    for name, unit in zip(names, units):
        if name not in expected and name not in ignored:
            raise ModelError(f"{path}: column {name!r} is not t, an input, a coordinate or a speed of {model.name!r} "
                             f"(inputs: {', '.join(model.input_names) or 'none'})")
        if name in expected and unit is not None and unit != expected[name]:
            raise ModelError(f"{path}: column {name!r} is in [{unit}]; {name} is in [{expected[name]}]")
    missing = [n for n in expected if n not in names]
    if missing:
        raise ModelError(f"{path}: no column {missing[0]!r} (columns: {', '.join(names)}; "
                         f"inputs of {model.name!r}: {', '.join(model.input_names)})")
    col = {n: i for i, n in enumerate(names)}
    try:
        return tabulated(model, rows[:, col["t"]], rows[:, [col[n] for n in model.input_names]], kind)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None


def _name_unit(header: str) -> tuple:
    """``'tau1 [N m]'`` -> ``('tau1', 'N m')``; no brackets -> ``(header, None)``."""
    if header.endswith("]") and " [" in header:
        name, unit = header[:-1].split(" [", 1)
        return name.strip(), unit.strip()
    return header.strip(), None


def _same_inputs(model, names):
    if tuple(model.input_names) != tuple(names):
        raise ModelError(f"the input law is for the inputs {', '.join(names) or 'none'}; {model.name!r} has "
                         f"{', '.join(model.input_names) or 'none'}")
