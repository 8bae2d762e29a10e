"""Differentiation of expressions as shared graphs: each distinct sub-expression once.

Kinematics builds every frame's velocity from its parent's, so the expressions of a long chain
share their sub-expressions many times over (Cassie's leg: ``h`` is 3·10⁶ nodes as a tree, 5·10³
distinct ones).  SymPy's ``diff`` walks the tree; :class:`Differentiator` applies the same rules
node by node (the same constructors, so the same results) and remembers each distinct node's
derivative, so the cost follows the number of distinct nodes.  Nodes without a rule here
(``Piecewise``, ``Abs``, …) go to SymPy's ``diff``.
"""
from __future__ import annotations

import sympy as sp


class Differentiator:
    """``d(expr, x)``: ``∂expr/∂x`` for a symbol ``x``, remembered per (node, x)."""

    def __init__(self):
        self._memo: dict = {}
        self._free: dict = {}

    def free_symbols(self, expr) -> frozenset:
        """The free symbols of ``expr``, each distinct node visited once."""
        hit = self._free.get(expr)
        if hit is None:
            if expr.is_Symbol:
                hit = frozenset((expr,))
            elif not expr.args:
                hit = frozenset()
            else:
                hit = frozenset().union(*(self.free_symbols(a) for a in expr.args))
            self._free[expr] = hit
        return hit

    def d(self, expr, x):
        expr = sp.sympify(expr)
        if x not in self.free_symbols(expr):
            return sp.S.Zero
        key = (expr, x)
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = self._rule(expr, x)
        return hit

    def _rule(self, e, x):
        if e.is_Symbol:
            return sp.S.One                                  # e is x: other symbols returned 0 above
        if e.is_Add:                                         # Add._eval_derivative
            return e.func(*[self.d(a, x) for a in e.args])
        if e.is_Mul:                                         # Mul._eval_derivative_n_times (Leibniz, n = 1)
            args = e.args
            return sp.Add(*[sp.Mul(*(args[:i] + (da,) + args[i + 1:]))
                            for i, da in ((i, self.d(a, x)) for i, a in enumerate(args)) if da != 0])
        if e.is_Pow:                                         # Pow._eval_derivative
            base, exp = e.args
            return e * (self.d(exp, x) * sp.log(base) + self.d(base, x) * exp / base)
        if isinstance(e, (sp.sin, sp.cos)):                  # Function._eval_derivative
            return e.fdiff(1) * self.d(e.args[0], x)
        return sp.diff(e, x)

    def jacobian(self, vec: sp.Matrix, symbols) -> sp.Matrix:
        """``∂vec/∂symbols``: shape (len(vec), len(symbols)), like ``Matrix.jacobian``."""
        symbols = list(symbols)
        return sp.Matrix(len(vec), len(symbols), lambda i, j: self.d(vec[i], symbols[j]))


class Substitution:
    """``xreplace`` of a mapping {symbol: expression}, each distinct node rebuilt once."""

    def __init__(self, mapping: dict):
        self._memo: dict = dict(mapping)

    def __call__(self, expr):
        """``expr`` (an expression or a matrix) with the mapping applied."""
        if isinstance(expr, sp.MatrixBase):
            return expr.applyfunc(self)
        hit = self._memo.get(expr)
        if hit is None:
            args = [self(a) for a in expr.args]
            hit = expr.func(*args) if any(a is not b for a, b in zip(args, expr.args)) else expr
            self._memo[expr] = hit
        return hit


def product(A: sp.Matrix, B: sp.Matrix) -> sp.Matrix:
    """``A B`` entry by entry, the same sums as SymPy's product; without its test ``0·a == 0`` of
    every entry, which asks ``a.is_finite`` of the whole expression (minutes on a long chain)."""
    if A.shape[1] != B.shape[0]:
        raise ValueError(f"shapes {A.shape} and {B.shape} do not multiply")
    rows = [[(k, a) for k, a in enumerate(A.row(i)) if a != 0] for i in range(A.shape[0])]
    cols = [list(B.col(j)) for j in range(B.shape[1])]
    return sp.Matrix(A.shape[0], B.shape[1],
                     lambda i, j: sp.Add(*[a * cols[j][k] for k, a in rows[i] if cols[j][k] != 0]))


def shared(exprs):
    """``(replacements, reduced)`` as ``sympy.cse`` gives them, in one pass over the distinct nodes:
    each compound node used more than once becomes a symbol (no search for further sharing).
    ``exprs``: an expression, a list of them or a matrix (``reduced`` comes back the same way);
    what ``lambdify(…, cse=shared)`` evaluates stays proportional to the distinct nodes."""
    is_matrix, single = isinstance(exprs, sp.MatrixBase), isinstance(exprs, sp.Basic) and not \
        isinstance(exprs, sp.MatrixBase)
    roots = list(exprs) if is_matrix else [exprs] if single else [sp.sympify(e) for e in exprs]
    uses, order, stack = {}, [], [(r, False) for r in reversed(roots)]
    while stack:                                   # post-order: a node after its arguments
        node, done = stack.pop()
        if done:
            order.append(node)
            continue
        uses[node] = uses.get(node, 0) + 1
        if uses[node] == 1 and node.args:
            stack.append((node, True))
            stack.extend((a, False) for a in reversed(node.args))
    names = sp.numbered_symbols("_g", cls=sp.Dummy)
    rebuilt, replacements = {}, []
    for node in order:
        new = node.func(*[rebuilt.get(a, a) for a in node.args])
        if uses[node] > 1:
            sym = next(names)
            replacements.append((sym, new))
            new = sym
        rebuilt[node] = new
    reduced = [rebuilt.get(r, r) for r in roots]
    if is_matrix:
        return replacements, sp.Matrix(exprs.shape[0], exprs.shape[1], reduced)
    return replacements, reduced[0] if single else reduced
