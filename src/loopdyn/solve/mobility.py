"""Mobility: degrees of freedom of the system and of the end-effector, redundant constraints."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import numerics
from .assembly import assemble
from .parameters import takes_params


@dataclass(frozen=True)
class MobilityReport:
    n: int                    # coordinates
    m: int                    # independent constraints kept
    p: int                    # system degrees of freedom, n - rank(J) at q (n - m away from singular positions)
    ee_dof: int | None        # end-effector degrees of freedom (None without an end-effector frame)
    ee_rotations: int | None
    ee_translations: int | None
    redundant: tuple          # constraint rows found dependent (labels)
    eliminated: tuple         # (coordinate, replacement) of trivial constraints
    vanishing: tuple          # rows identically zero
    q: np.ndarray             # configuration where the ranks were measured

    def summary(self) -> str:
        lines = [f"coordinates n = {self.n}, independent constraints m = {self.m}, degrees of freedom p = {self.p}"]
        if self.p != self.n - self.m:
            lines.append(f"singular configuration: J has rank {self.n - self.p} < m here, so p exceeds n - m = "
                         f"{self.n - self.m}")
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


def _null_space(J, rank) -> np.ndarray:
    """Orthonormal basis (n, n - rank) of the motions ``J u = 0``, with the same rank as ``p``."""
    if not rank:
        return np.eye(J.shape[1])
    return np.linalg.svd(J)[2][rank:].T


@takes_params
def mobility(model, q=None, t=0.0) -> MobilityReport:
    """Measure ``p = n - rank J`` and the end-effector's mobility at ``q`` (default: reference assembly)."""
    q = assemble(model, model.guess if q is None else q, t=t) if model.m_h else np.asarray(
        model.guess if q is None else q, dtype=float)
    J = model.velocity(q, t)[0]
    rank = numerics.rank(J)
    p = model.n - rank
    N = _null_space(J, rank)
    ee = rot = tr = None
    if model.has_end_effector:
        P = model.ee_partials(q, t)
        # judged against the partials themselves: an end-effector the constraints hold still
        # gives P N at rounding level, which must not count however small P N's own scale
        E = P @ N
        ee, rot = numerics.rank(E, of=numerics.scale(P)), numerics.rank(E[:3], of=numerics.scale(P[:3]))
        tr = ee - rot
    rep = model.symbolic.constraints
    return MobilityReport(model.n, model.m, p, ee, rot, tr, tuple(rep.redundant),
                          tuple((n, str(r)) for n, r, _ in rep.eliminated), tuple(rep.vanishing), q)
