"""Designs as models: a parameter vector per design, assembled and turned into a model.

With run-time parameters (``NumericModel.with_params``, ``loopdyn.assemble_designs``) every
design shares the nominal model's compiled code.  Where those are not there yet, each design is
compiled with its values baked in (``compile(model.symbolic, values)``: slow, a C build per
design, but the same numbers), kept in a small per-process cache.
"""
from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..errors import LoopdynError

_COMPILED: OrderedDict = OrderedDict()      # (model id, parameter vector) -> compiled model (fallback only)
_KEEP = 16


def parameter_names(model) -> list:
    """The model's parameter names in declared order."""
    return list(getattr(model, "parameter_names", None) or [str(s) for s in model.params])


def parameter_vectors(model, names, values) -> np.ndarray:
    """(D, npar) parameter vectors: the model's values with the columns ``names`` of ``values``
    (D, len(names)) put in."""
    all_names = parameter_names(model)
    P = np.tile(np.array([float(v) for v in model.params.values()]), (len(values), 1))
    for j, name in enumerate(names):
        P[:, all_names.index(name)] = values[:, j]
    return P


def _compiled(model, vector):
    from ..compile import compile as compile_model
    key = (id(model), tuple(vector.tolist()))
    if key not in _COMPILED:
        _COMPILED[key] = compile_model(model.symbolic, dict(zip(parameter_names(model), vector.tolist())))
        while len(_COMPILED) > _KEEP:
            _COMPILED.popitem(last=False)
    return _COMPILED[key]


def _run_time(model) -> bool:
    return hasattr(model, "with_params")


def assemble_designs(model, P) -> tuple:
    """``(guesses (D, n), ok (D,), messages)``: the reference assembly of every design of ``P``
    (D, npar), carried from the nominal one (same branch); ``messages[i]`` says why ``ok[i]``
    is False."""
    if _run_time(model):
        from .. import assemble_designs as batched
        return batched(model, P)
    from ..solve import assemble
    guesses, ok, messages = np.full((len(P), model.n), np.nan), np.zeros(len(P), bool), []
    for i, vector in enumerate(P):
        try:
            guesses[i], ok[i] = assemble(_compiled(model, vector), model.guess), True
            messages.append("")
        except LoopdynError as exc:
            messages.append(str(exc))
    return guesses, ok, messages


def design_model(model, vector, guess):
    """The model of one design (parameter vector (npar,)) with reference assembly ``guess`` (n,)."""
    if _run_time(model):
        return model.with_params(vector, guess=guess)
    out = _compiled(model, vector)
    out.guess = np.array(guess, dtype=float)
    return out
