"""Results as tables: the column layout shared by the CSV, the NPZ and pandas, and the rich
displays of a notebook (``_repr_html_``, ``_repr_latex_``).

Columns: ``t`` [s], every coordinate, ``u_<coordinate>`` for every speed, every input, and with
reactions the force ``F_<loop>_x|y|z`` [N] and moment ``M_<loop>_x|y|z`` [N m] of every loop closure.
"""
from __future__ import annotations

import html

import numpy as np

PREVIEW_ROWS = 6        # rows of the table a notebook shows (first and last three)


def columns(result, coordinate_units=None, input_units=None) -> tuple[list, list, np.ndarray]:
    """Names, units and the (N, columns) table of a result with ``t``, ``q``, ``u`` and maybe
    ``tau``; the units are the result's own unless given."""
    names_q = list(result.coordinate_names)
    q_units = list(coordinate_units if coordinate_units is not None else _units(result, "coordinate_units", names_q))
    names = ["t"] + names_q + [f"u_{n}" for n in names_q]
    unit_row = ["s"] + q_units + [f"{x}/s" if x else "" for x in q_units]
    blocks = [np.asarray(result.t)[:, None], result.q, result.u]
    tau = getattr(result, "tau", None)
    if tau is not None and np.size(tau):
        names_tau = list(result.input_names)
        names += names_tau
        unit_row += list(input_units if input_units is not None else _units(result, "input_units", names_tau))
        blocks.append(tau)
    reactions = getattr(result, "reactions", None)
    if reactions is not None:           # F_<loop>_x … [N], M_<loop>_x … [N m] on the loop's frame_a
        for loop in reactions.force:
            for kind, unit, value in (("F", "N", reactions.force[loop]), ("M", "N m", reactions.moment[loop])):
                names += [f"{kind}_{loop}_{c}" for c in "xyz"]
                unit_row += [unit] * 3
                blocks.append(value)
    return names, unit_row, np.hstack(blocks)


def _units(result, attr, names) -> list:
    units = tuple(getattr(result, attr, ()) or ())
    return list(units) if len(units) == len(names) else [""] * len(names)


def summary(result) -> list:
    """``[(what, value as text)]``: what a result is, in a few lines."""
    t = np.asarray(result.t)
    rows = [("samples", f"{len(t)} over {t[0]:.6g} … {t[-1]:.6g} s" if len(t) else "none"),
            ("coordinates", _named(result.coordinate_names, getattr(result, "coordinate_units", ())))]
    if getattr(result, "input_names", None):
        rows.append(("inputs", _named(result.input_names, getattr(result, "input_units", ()))))
    if hasattr(result, "status"):
        rows.append(("status", f"{result.status}: {result.message}; {result.nfev} evaluations, "
                               f"max |f(q)| = {result.max_residual:.2g}"))
    if hasattr(result, "residual") and len(t):
        rows.append(("prescribed", ", ".join(result.independent)))
        rows.append(("max |f(q)|", f"{np.max(result.residual):.2g}"))
    if hasattr(result, "extremes") and len(t):
        units = dict(zip(result.input_names, getattr(result, "input_units", ()) or ()))
        for name, (lo, tlo, hi, thi) in result.extremes().items():
            unit = f" {units[name]}" if units.get(name) else ""
            rows.append((name, f"min {lo:+.6g}{unit} at {tlo:.3f} s, max {hi:+.6g}{unit} at {thi:.3f} s"))
    flags = getattr(result, "singular", None)
    if flags is not None and np.any(flags):
        rows.append(("singular samples", f"{int(np.sum(flags))} (values not to be trusted)"))
    return rows


def _named(names, units) -> str:
    units = tuple(units or ())
    if len(units) != len(names):
        return ", ".join(names)
    return ", ".join(f"{n} [{u}]" if u else n for n, u in zip(names, units))


class Tabular:
    """Tables and notebook displays for the result dataclasses (``t``, ``q``, ``u``, maybe ``tau``)."""

    def to_dataframe(self):
        """A :class:`pandas.DataFrame` of the CSV's columns (``t``, ``q1`` …, ``u_q1`` …, ``tau1`` …),
        one row per sample; ``df.attrs['units']`` maps every column to its SI unit."""
        import pandas as pd
        names, units, table = columns(self)
        df = pd.DataFrame(table, columns=names)
        df.attrs["units"] = dict(zip(names, units))
        return df

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                       f"{html.escape(v)}</td></tr>" for k, v in summary(self))
        df = self.to_dataframe()
        df.columns = [f"{n} [{u}]" if u else n for n, u in df.attrs["units"].items()]
        preview = df.to_html(max_rows=PREVIEW_ROWS, max_cols=12, float_format=lambda x: f"{x:.6g}", border=0)
        return f"<div><b>{type(self).__name__}</b><table>{rows}</table>{preview}</div>"

    def _repr_latex_(self) -> str:
        from ..derive.latex import symbol_name
        t = np.asarray(self.t)
        parts = [rf"N = {len(t)}\ \text{{samples}},\ {t[0]:.6g} \le t \le {t[-1]:.6g}\ \mathrm{{s}}"] if len(t) else []
        if hasattr(self, "extremes") and len(t):
            units = dict(zip(self.input_names, getattr(self, "input_units", ()) or ()))
            for name, (lo, _, hi, _) in self.extremes().items():
                tex = units.get(name, "").replace(" ", r"\,")           # N m -> N\,m
                unit = rf"\ \mathrm{{{tex}}}" if tex else ""
                parts.append(rf"{symbol_name(name)} \in [{lo:.6g}, {hi:.6g}]{unit}")
        if hasattr(self, "residual") and len(t):
            parts.append(rf"\max |f(q)| = {_tex_number(np.max(self.residual))}")
        if hasattr(self, "status"):
            parts.append(rf"\text{{{self.status}}},\ \max |f(q)| = {_tex_number(self.max_residual)}")
        return "$" + r",\quad ".join(parts) + "$"


def _tex_number(x: float) -> str:
    mantissa, _, exponent = f"{x:.2e}".partition("e")
    return rf"{mantissa} \times 10^{{{int(exponent)}}}"
