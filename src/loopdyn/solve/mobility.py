"""Mobility: degrees of freedom of the system and of the end-effector, redundant constraints."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .assembly import assemble


@dataclass(frozen=True)
class MobilityReport:
    n: int                    # coordinates
    m: int                    # independent constraints kept
    p: int                    # system degrees of freedom, n - rank(J)
    ee_dof: int | None        # end-effector degrees of freedom (None without an end-effector frame)
    ee_rotations: int | None
    ee_translations: int | None
    redundant: tuple          # constraint rows found dependent (labels)
    eliminated: tuple         # (coordinate, replacement) of trivial constraints
    vanishing: tuple          # rows identically zero
    q: np.ndarray             # configuration where the ranks were measured

    def summary(self) -> str:
        lines = [f"coordinates n = {self.n}, independent constraints m = {self.m}, degrees of freedom p = {self.p}"]
        if self.ee_dof is not None:
            lines.append(f"end-effector: {self.ee_dof} dof ({self.ee_translations} translations, "
                         f"{self.ee_rotations} rotations)")
        for name, repl in self.eliminated:
            lines.append(f"trivial constraint eliminated: {name} = {repl}")
        if self.redundant:
            lines.append("redundant constraints (dependent, dropped): " + ", ".join(self.redundant))
        if self.vanishing:
            lines.append(f"identically satisfied rows dropped: {len(self.vanishing)}")
        return "\n".join(lines)


def _rank(A, tol=1e-9) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def mobility(model, q=None, t=0.0) -> MobilityReport:
    """Measure ``p = n - rank J`` and the end-effector's mobility at ``q`` (default: reference assembly)."""
    q = assemble(model, model.guess if q is None else q, t=t) if model.m_h else np.asarray(
        model.guess if q is None else q, dtype=float)
    J = model.velocity(q, t)[0]
    rank = _rank(J)
    p = model.n - rank
    N = scipy.linalg.null_space(J) if rank else np.eye(model.n)
    ee = rot = tr = None
    if model.has_end_effector:
        E = model.ee_partials(q, t) @ N
        ee, rot = _rank(E), _rank(E[:3])
        tr = ee - rot
    rep = model.symbolic.constraints
    return MobilityReport(model.n, model.m, p, ee, rot, tr, tuple(rep.redundant),
                          tuple((n, str(r)) for n, r, _ in rep.eliminated), tuple(rep.vanishing), q)
