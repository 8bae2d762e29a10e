"""Designs as models: a parameter vector per design, assembled in one batch, each a model that
shares the nominal one's compiled code (:meth:`~loopdyn.NumericModel.with_params`)."""
from __future__ import annotations

import numpy as np

from ..solve import assemble_designs


def parameter_vectors(model, names, values) -> np.ndarray:
    """(D, npar) parameter vectors: the model's values with the columns ``names`` of ``values``
    (D, len(names)) put in (:meth:`~loopdyn.NumericModel.parameter_vector` per design)."""
    P = model.parameter_vector(dict(zip(names, np.asarray(values, dtype=float).T)))
    return np.broadcast_to(P, (len(values), P.shape[-1])).copy()


def design_models(model, P):
    """``(models, messages)`` for the designs ``P`` (D, npar): the nominal assembly carried to
    every design by one batched continuation (:func:`~loopdyn.assemble_designs`, same branch),
    ``models[i]`` None and ``messages[i]`` the reason where it cannot be."""
    guesses, ok, messages = assemble_designs(model, P)
    return [model.with_params(P[i], guess=guesses[i]) if ok[i] else None for i in range(len(P))], messages
