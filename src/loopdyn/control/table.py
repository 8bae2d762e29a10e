"""Inputs from a table: ``τ(t)`` interpolated through samples, on the compiled path as a piecewise
polynomial (:mod:`loopdyn.control.piecewise`)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError
from .law import InputLaw, same_inputs
from .piecewise import Piecewise, interpolate


@dataclass(frozen=True, eq=False)
class Tabulated(InputLaw):
    """An input law ``τ(t)`` (k,) from a table: ``input_names`` (k,) in ``input_units`` (k,),
    ``table`` a :class:`Piecewise` of k columns; outside its breakpoints the end values hold, and
    :func:`~loopdyn.simulate` runs past them only when ``hold``."""

    input_names: tuple
    input_units: tuple
    table: Piecewise
    hold: bool = False
    WHAT = "input table"

    def __post_init__(self):
        object.__setattr__(self, "input_names", tuple(self.input_names))
        object.__setattr__(self, "input_units", tuple(self.input_units))
        if not isinstance(self.table, Piecewise) or self.table.c.shape[2] != len(self.input_names) \
                or len(self.input_units) != len(self.input_names):
            raise ModelError(f"Tabulated: a Piecewise of {len(self.input_names)} columns and one unit per input "
                             f"expected for {', '.join(self.input_names) or 'no inputs'}")

    @property
    def span(self) -> tuple:
        """The table's first and last time [s]."""
        return float(self.table.x[0]), float(self.table.x[-1])

    def __call__(self, t, q=None, u=None) -> np.ndarray:
        """τ (k,) at ``t`` [s] (scalar; (M, k) for times (M,)); ``q``, ``u`` are not read."""
        return self.table(t)

    def check_model(self, model) -> None:
        """Refuse a ``model`` with other inputs or input units (:class:`ModelError`)."""
        same_inputs(model, self.input_names, self.input_units, self.WHAT)

    def native_law(self, model) -> dict:
        """The compiled form for :func:`~loopdyn.simulate` (after :meth:`check`)."""
        return {"kind": "table", **self.table.native()}


def tabulated(model, times, values, kind: str = "cubic_spline", hold: bool = False) -> Tabulated:
    """Inputs of ``model`` through samples: ``times`` (N,) [s], ``values`` (N, k) in the order of
    ``model.input_names`` or a dict {input name: (N,)} (inputs not named are zero), each in its
    SI unit; ``kind`` 'linear' or 'cubic_spline'.  A run outside the times is refused unless
    ``hold`` (then the end values are held)."""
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
    return Tabulated(names, tuple(model.input_units), interpolate(times, values, kind), bool(hold))


def inputs_from_csv(model, path, kind: str = "cubic_spline", hold: bool = False) -> Tabulated:
    """Inputs of ``model`` from a CSV: a header with ``t`` and every input, each optionally with its
    unit as loopdyn writes them (``t [s]``, ``tau1 [N m]``; or a second row of units); columns
    named after coordinates or speeds are ignored (a loopdyn inverse-dynamics CSV serves as is),
    any other column, a column named twice, a missing input or a unit other than the input's SI
    unit is a :class:`ModelError` naming it.  ``kind``, ``hold``: as :func:`tabulated`."""
    from ..io.columns import read_columns
    path = Path(path)
    header, row_units, rows = read_columns(path)
    names, units = zip(*(_name_unit(h, r, path) for h, r in zip(header, row_units or [""] * len(header))))
    expected = {"t": "s", **dict(zip(model.input_names, model.input_units))}
    ignored = set(model.coordinate_names) | {f"u_{c}" for c in model.coordinate_names}
    for k, (name, unit) in enumerate(zip(names, units)):
        if name in names[:k]:
            raise ModelError(f"{path}: column {name!r} appears twice")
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
        return tabulated(model, rows[:, col["t"]], rows[:, [col[n] for n in model.input_names]], kind, hold)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None


def _name_unit(header: str, row_unit: str, path) -> tuple:
    """``('tau1 [N m]', '')`` -> ``('tau1', 'N m')``; the unit from the row of units when the header
    has no brackets; ``(name, None)`` without either; a :class:`ModelError` when the two disagree."""
    from ..io.results import split_header
    name, unit = split_header(header)
    unit = unit.strip() or None
    row_unit = row_unit.strip().strip("[]").strip() or None
    if unit is not None and row_unit is not None and unit != row_unit:
        raise ModelError(f"{path}: column {name!r} is in [{unit}] in the header and [{row_unit}] in the row of units")
    return name, unit if unit is not None else row_unit
