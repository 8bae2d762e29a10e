"""Constraint equations: loop closures (eq. 5), trivial-constraint elimination, independent subset.

The paper leaves the choice of an independent subset of the constraint equations to
the person modelling (§4).  Here it is automated: rows that vanish identically are
dropped, trivial rows ``q_i = ±q_j + c`` eliminate an auxiliary coordinate (as the
paper advises, §2.2), and the remaining rows are selected greedily, simplest first,
by their numerical rank at random *consistent* configurations near the reference
assembly.  Every rank is judged against the scale of the whole candidate Jacobian at that
configuration (:mod:`loopdyn.numerics`), never row by row: an overconstrained closure (a
Bricard or Bennett linkage closed in full pose) has rows whose gradient is rounding noise
on the motion, and they must not count.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..mechanism import ROLES, Mechanism
from .. import numerics
from .graphs import Differentiator, Substitution, shared

_COMPONENT_INDEX = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Row:
    """One scalar constraint with a label saying where it came from."""

    label: str
    expr: sp.Expr


def raw_rows(mech: Mechanism) -> list[Row]:
    """All holonomic rows: every requested component of every loop closure, then the user's."""
    rows = []
    for loop in mech.loops:
        Ta, Tb = mech.pose(loop.frame_a), mech.pose(loop.frame_b)
        Ra = Rb = Tab = Rab = None
        for comp in loop.components:
            if comp.startswith("a."):           # an entry of the relative pose a_T_b (loopdyn.joints)
                if Tab is None:
                    Tab = mech.relative_pose(loop.frame_a, loop.frame_b)   # the shared chain cancels
                if comp[2:] in _COMPONENT_INDEX:
                    expr = Tab.p[_COMPONENT_INDEX[comp[2:]]]
                else:
                    Rab = Tab.R if Rab is None else Rab
                    expr = Rab[int(comp[3]), int(comp[4])]
            elif comp in _COMPONENT_INDEX:
                i = _COMPONENT_INDEX[comp]
                expr = Ta.p[i] - Tb.p[i]
            else:
                if Ra is None:
                    Ra, Rb = Ta.R, Tb.R
                i, j = int(comp[1]), int(comp[2])
                expr = Ra[i, j] - Rb[i, j]
            rows.append(Row(f"{loop.name}:{comp}", sp.expand(expr) if expr.is_polynomial() else expr))
    rows += [Row(c.name, c.expr) for c in mech.constraints]
    return rows


def _is_zero_numerically(expr, symbols, rng, trials: int = 4) -> bool:
    if expr == 0:
        return True
    fn = sp.lambdify(symbols, expr, "numpy", cse=shared)
    for _ in range(trials):
        if abs(complex(fn(*rng.uniform(-2.0, 2.0, len(symbols))))) > 1e-11:
            return False
    return True


def _trivial_pair(expr, coords: list, priority: dict):
    """For ``a q_i + b q_j + c`` with ``|a| = |b|`` constant, return ``(eliminated, replacement)``."""
    present = [q for q in coords if q in expr.free_symbols]
    if len(present) != 2 or not expr.is_polynomial(*present):
        return None
    poly = sp.Poly(sp.expand(expr), *present)
    if poly.total_degree() != 1:
        return None
    a, b = (poly.coeff_monomial(q) for q in present)
    c = sp.expand(expr - a * present[0] - b * present[1])
    if a.free_symbols or b.free_symbols or any(s in coords for s in c.free_symbols) or abs(a) != abs(b):
        return None
    # the coordinate eliminated is the least important: auxiliary first, then the later declared
    (elim, ce), (keep, ck) = sorted(zip(present, (a, b)), key=lambda pair: priority[pair[0]])
    return elim, sp.expand(-(ck * keep + c) / ce)


def eliminate_trivial(rows: list[Row], mech: Mechanism, rng):
    """Drop identically-zero rows and eliminate trivial ones; returns (rows, substitutions, report)."""
    coords = [c.symbol for c in mech.coordinates]
    # sort key: auxiliary before actuator before end-effector, later-declared first
    priority = {c.symbol: (ROLES[::-1].index(c.role), -i) for i, c in enumerate(mech.coordinates)}
    everything = coords + [p.symbol for p in mech.parameters] + [mech.t]
    subs, eliminated, zero = {}, [], []
    pending = list(rows)
    changed = True
    while changed:
        changed = False
        kept = []
        for row in pending:
            expr = row.expr.xreplace(subs) if subs else row.expr
            if _is_zero_numerically(expr, everything, rng):
                zero.append(row.label)
                continue
            pair = _trivial_pair(expr, [q for q in coords if q not in subs], priority)
            if pair is not None:
                elim, repl = pair
                subs = {k: v.xreplace({elim: repl}) for k, v in subs.items()}
                subs[elim] = repl
                eliminated.append((str(elim), repl, row.label))
                changed = True
                continue
            kept.append(Row(row.label, expr))
        pending = kept
    return pending, subs, eliminated, zero


class _Lambdified:
    """``f`` and ``∂f/∂q`` lambdified from SymPy, shaped as Newton wants them."""

    def __init__(self, f, Phi_q):
        self.f, self.Phi_q = f, Phi_q

    def position(self, q, t=0.0):
        return (np.atleast_1d(np.asarray(self.f(q), dtype=float)),
                np.atleast_2d(np.asarray(self.Phi_q(q), dtype=float)))


def consistent_configurations(f, Phi_q, q_guess, rng, count: int = 5, spread: float = 0.05):
    """Random configurations satisfying ``f(q) = 0`` near ``q_guess`` (Newton with every
    coordinate free: minimum-norm steps)."""
    system, every = _Lambdified(f, Phi_q), list(range(len(q_guess)))
    found = []
    for attempt in range(8 * count):
        q = q_guess + rng.normal(0.0, spread if attempt % 2 == 0 else spread / 5, q_guess.shape)
        with np.errstate(all="ignore"):
            q, r, _ = numerics.newton(system, q, every, max_iter=60)
        if r < 1e-12:
            found.append(q)
        if len(found) == count:
            break
    return found


def select_independent(jacobians: list[np.ndarray], complexity: list[int], name: str = "the mechanism"):
    """Greedy choice of independent rows, simplest first, rank measured at every sample.

    ``jacobians``: one ``(r, n)`` array per consistent configuration (all candidate rows).
    A row is kept when it raises the rank at most samples, the rank of any subset being judged
    against the scale of that sample's whole Jacobian (:func:`loopdyn.numerics.rank`), so a
    row whose gradient is rounding noise never counts.  The result is checked: at most samples
    the kept rows have full rank ``m`` and the whole Jacobian has rank ``m`` too, so
    ``p = n - m`` and every dropped row depends on the kept ones.
    Returns the indices kept (in original order) and those found dependent.
    """
    scales = [numerics.scale(Jk) for Jk in jacobians]
    order = sorted(range(len(complexity)), key=lambda i: (complexity[i], i))
    kept: list[int] = []
    ranks = [0] * len(jacobians)
    for i in order:
        trial = [numerics.rank(Jk[kept + [i]], of=s) for Jk, s in zip(jacobians, scales)]
        if _most(t > r for t, r in zip(trial, ranks)):
            kept.append(i)
            ranks = trial
    whole = [numerics.rank(Jk, of=s) for Jk, s in zip(jacobians, scales)]
    if not _most(r == w == len(kept) for r, w in zip(ranks, whole)):
        raise ModelError(
            f"{name}: the rank of the constraint Jacobian is not the same at the configurations sampled near "
            f"the reference assembly (whole: {whole}, selected {len(kept)} rows: {ranks}); the coordinates' "
            "guesses may be at or near a singular configuration: move them away from it")
    dropped = [i for i in range(len(complexity)) if i not in kept]
    return sorted(kept), dropped


def _most(votes) -> bool:
    """True for more than half of the samples."""
    votes = list(votes)
    return sum(votes) * 2 > len(votes)


def select_constraints(rows: list[Row], nonholonomic_rows, coords, mech: Mechanism, subs: dict, rng):
    """Indices of the independent rows kept and of those found dependent (holonomic rows first)."""
    values = mech.parameter_values()
    t0 = 0.0
    q_guess = np.array([c.guess for c in mech.coordinates if c.symbol not in subs], dtype=float)
    if not rows and not nonholonomic_rows:
        return [], []
    at = Substitution({**values, mech.t: sp.Float(t0)})      # each distinct node once: rows share a chain
    f_exprs = at(sp.Matrix([r.expr for r in rows])) if rows else sp.zeros(0, 1)
    if rows:
        Phi = Differentiator().jacobian(f_exprs, coords)
        f = sp.lambdify([coords], list(f_exprs), "numpy", cse=shared)
        Phi_q = sp.lambdify([coords], Phi, "numpy", cse=shared)
        configs = consistent_configurations(f, Phi_q, q_guess, rng)
        if not configs:
            raise ModelError(
                f"mechanism {mech.name!r}: no configuration satisfying the constraints was found near the "
                "coordinates' guesses; give guesses close to an assembled configuration")
    else:
        configs = [q_guess + rng.normal(0, 0.05, q_guess.shape) for _ in range(5)]
    nh = sp.Matrix([[r[1].get(q, 0) for q in coords] for r in nonholonomic_rows]).xreplace(values).subs(mech.t, t0) \
        if nonholonomic_rows else sp.zeros(0, len(coords))
    nh_fn = sp.lambdify([coords], nh, "numpy") if nonholonomic_rows else None
    jacs = []
    for q in configs:
        parts = [np.atleast_2d(np.asarray(Phi_q(q), dtype=float))] if rows else []
        if nonholonomic_rows:
            parts.append(np.atleast_2d(np.asarray(nh_fn(q), dtype=float)))
        jacs.append(np.vstack(parts))
    complexity = [sp.count_ops(r.expr) for r in rows] + [10**6 + i for i in range(len(nonholonomic_rows))]
    return select_independent(jacs, complexity, f"mechanism {mech.name!r}")
