"""``params=`` on every algorithm: the same model evaluated with other parameter values."""
from __future__ import annotations

import functools

_NOTE = """
    ``params``: {name: value} to run with other parameter values than the model's (the compiled
    code is shared; the reference assembly is carried to them, see
    :meth:`~loopdyn.NumericModel.with_params`)."""


def takes_params(algorithm):
    """``algorithm(model, ...)`` also taking ``params=``: it then runs on
    ``model.with_params(params)``."""

    @functools.wraps(algorithm)
    def run(model, *args, params=None, **kw):
        return algorithm(model if params is None else model.with_params(params), *args, **kw)

    run.__doc__ = (algorithm.__doc__ or "").rstrip() + "\n" + _NOTE
    return run
