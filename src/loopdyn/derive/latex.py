"""LaTeX of the symbolic model as a paper sets it: multi-letter names upright (``\\mathrm{mp}``,
``m_{\\mathrm{crank}}``, not the italic product ``m p``), Greek names as letters, trailing digits
as subscripts, one ``bmatrix`` per matrix, and ``c sin² x + c cos² x`` folded to ``c`` (a cheap
pass over sums, not :func:`sympy.simplify`, so the 2RSS+PPaP prints in well under a second)."""
from __future__ import annotations

import re

import sympy as sp

GREEK = {"alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ", "eta": "η",
         "theta": "θ", "iota": "ι", "kappa": "κ", "lambda": "λ", "mu": "μ", "nu": "ν", "xi": "ξ", "pi": "π",
         "rho": "ρ", "sigma": "σ", "tau": "τ", "upsilon": "υ", "phi": "φ", "chi": "χ", "psi": "ψ", "omega": "ω",
         "Gamma": "Γ", "Delta": "Δ", "Theta": "Θ", "Lambda": "Λ", "Xi": "Ξ", "Pi": "Π", "Sigma": "Σ",
         "Upsilon": "Υ", "Phi": "Φ", "Psi": "Ψ", "Omega": "Ω"}      # names LaTeX sets as \name, figures as letters
MAX_COLUMNS = 30        # amsmath's bmatrix holds 10 columns unless MaxMatrixCols says more (n = 11 for 2RSS+PPaP)


def _part(text: str) -> str:
    """One part of a name: ``theta1`` -> ``\\theta_{1}``, ``a2`` -> ``a_{2}``, ``crank`` -> ``\\mathrm{crank}``."""
    m = re.fullmatch(r"([A-Za-z]+)(\d*)", text)
    if m is None:
        return rf"\mathrm{{{text}}}"
    word, digits = m.groups()
    head = rf"\{word}" if word in GREEK else word if len(word) == 1 else rf"\mathrm{{{word}}}"
    return head + (f"_{{{digits}}}" if digits else "")


def symbol_name(name: str) -> str:
    """The LaTeX of a symbol's name: its first part, the others as a subscript
    (``m_B`` -> ``m_{B}``, ``m_L1`` -> ``m_{L_{1}}``, ``u_theta1`` -> ``u_{\\theta_{1}}``, ``mp`` -> ``\\mathrm{mp}``)."""
    head, *subs = [p for p in name.split("_") if p] or [name]
    return _part(head) + (f"_{{{','.join(_part(s) for s in subs)}}}" if subs else "")


def _pythagoras(expr):
    """``c sin(x)² + c cos(x)²`` -> ``c`` in every sum of ``expr`` (terms matched exactly)."""
    def fold(add):
        terms = list(add.args)
        for i, term in enumerate(terms):
            if term is None:
                continue
            for f in term.atoms(sp.sin):
                square = f ** 2
                c = term / square
                if c.has(sp.sin(f.args[0])):
                    continue
                partner = c * sp.cos(f.args[0]) ** 2
                if partner in terms:
                    terms[terms.index(partner)] = None
                    terms[i] = c
                    break
        return sp.Add(*[x for x in terms if x is not None])
    return expr.replace(lambda e: e.is_Add, fold)


def simplify(expr):
    """The cheap simplification the printer applies to every entry: the shortest (by
    :func:`sympy.count_ops`) of the entry as it is, with ``sin² + cos²`` folded, and expanded
    (products of sums multiplied out, so that terms cancel), folded and common factors taken out."""
    expr = sp.sympify(expr)
    if not isinstance(expr, sp.Expr) or expr.is_number:
        return expr
    folded = _pythagoras(expr)
    expanded = sp.factor_terms(_pythagoras(sp.expand(expr)))
    return min((folded, expanded), key=sp.count_ops)


def latex(expr, simplified: bool = True) -> str:
    """LaTeX of a SymPy expression or matrix (a ``bmatrix``), names set as :func:`symbol_name` says."""
    expr = sp.sympify(expr)
    if simplified:
        expr = expr.applyfunc(simplify) if isinstance(expr, sp.MatrixBase) else simplify(expr)
    names = {s: symbol_name(s.name) for s in expr.free_symbols if isinstance(s, sp.Symbol)}
    return sp.latex(expr, symbol_names=names, mat_str="bmatrix", mat_delim="")


def equations(blocks, fit: bool = False) -> str:
    """``[(label, latex), ...]`` as display equations, one per block; with ``fit`` (in a
    :func:`document`), one wider than the line is scaled down to the line's width."""
    if not fit:
        return "\n".join(rf"\[ {label} = {body} \]" for label, body in blocks)
    return "\n".join(rf"\[ \resizebox{{\ifdim\width>\linewidth\linewidth\else\width\fi}}{{!}}"
                     rf"{{$\displaystyle {label} = {body}$}} \]" for label, body in blocks)


def _text(text: str) -> str:
    """Plain text with LaTeX's special characters escaped (model names hold underscores)."""
    return re.sub(r"([_&%$#{}])", r"\\\1", text)


def document(body: str, title: str = "") -> str:
    """A compilable LaTeX document around ``body`` (amsmath, graphicx for :func:`equations`' fit;
    bmatrix with up to MAX_COLUMNS columns; landscape)."""
    return "\n".join([
        r"\documentclass[10pt]{article}",
        r"\usepackage[landscape,margin=1.5cm]{geometry}",
        r"\usepackage{amsmath}",
        r"\usepackage{graphicx}",
        rf"\setcounter{{MaxMatrixCols}}{{{MAX_COLUMNS}}}",
        r"\begin{document}",
        *([rf"\section*{{{_text(title)}}}"] if title else []),
        body,
        r"\end{document}",
        ""])
