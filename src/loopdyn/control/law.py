"""What every input law of :mod:`loopdyn.control` promises :func:`~loopdyn.simulate`: it is for
one model's inputs (names and units) and covers an interval of time, outside of which it is held
only when asked (``hold=True``)."""
from __future__ import annotations

from ..errors import ModelError


class Validated:
    """Mixin of the frozen dataclasses whose ``__post_init__`` validates and makes the arrays
    read-only: unpickling runs it again (pickle restores arrays writable)."""

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        self.__post_init__()


class InputLaw(Validated):
    """Mixin of the laws: ``span`` (t0, t1) [s] and ``hold`` are the subclass's; ``check_model``
    raises a :class:`ModelError` when the law is not for ``model``."""

    def check(self, model, t_span=None) -> None:
        """Refuse (:class:`ModelError`) a law for other inputs or coordinates than ``model``'s, or
        one that does not cover ``t_span`` [s] unless it holds its ends (``hold``)."""
        self.check_model(model)
        if t_span is not None and not self.hold:
            covers(self.span, t_span, self.WHAT)


def same_inputs(model, names, units, what: str) -> None:
    """Refuse ``model`` unless its inputs are ``names`` (k,) in ``units`` (k,)."""
    if tuple(model.input_names) != tuple(names):
        raise ModelError(f"the {what} is for the inputs {', '.join(names) or 'none'}; {model.name!r} has "
                         f"{', '.join(model.input_names) or 'none'}")
    for name, mine, theirs in zip(names, units, model.input_units):
        if mine != theirs:
            raise ModelError(f"the {what} gives {name} in [{mine}]; {name} of {model.name!r} is in [{theirs}]")


def covers(span, t_span, what: str) -> None:
    """Refuse a run over ``t_span`` [s] that leaves the law's ``span`` [s]."""
    (a, b), (t0, t1) = map(float, span), map(float, t_span)
    slack = 1e-9 * max(1.0, abs(a), abs(b))
    if t0 < a - slack or t1 > b + slack:
        raise ModelError(f"the {what} covers {a:.6g} … {b:.6g} s, the run {t0:.6g} … {t1:.6g} s: give one that "
                         f"covers the run, or hold=True to hold its end values outside")
