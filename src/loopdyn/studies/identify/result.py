"""``Identification``: estimates with their uncertainty, and a report."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEVEL = 0.95


@dataclass(frozen=True)
class Identification:
    """Estimates ``estimates`` (n_θ,) of ``names``, their covariance ``cov`` (n_θ, n_θ).

    ``outputs`` names what was fitted (the inputs, or the measured coordinates for an output-error
    fit), ``measured`` and ``predicted`` (N, len(outputs)) at ``t`` (N,); ``condition`` the condition
    number of the (weighted, column-scaled) regressor or Jacobian; ``dof`` the residual degrees of
    freedom; ``nominal`` the model's values the fit started from."""

    method: str
    names: list
    estimates: np.ndarray
    cov: np.ndarray
    nominal: np.ndarray
    outputs: list
    units: list
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    condition: float
    dof: int
    window: int | None = None

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    @property
    def interval(self) -> np.ndarray:
        """(n_θ, 2) 95 % confidence intervals (Student's t with :attr:`dof`)."""
        from scipy.stats import t as student          # scipy.stats: not at import loopdyn
        k = student.ppf(0.5 + LEVEL / 2, max(self.dof, 1))
        return np.stack([self.estimates - k * self.std, self.estimates + k * self.std], axis=-1)

    @property
    def correlation(self) -> np.ndarray:
        s = self.std
        with np.errstate(all="ignore"):
            return self.cov / np.outer(s, s)

    @property
    def residuals(self) -> np.ndarray:
        return self.measured - self.predicted

    @property
    def residual_rms(self) -> dict:
        """{output: RMS of measured - predicted}."""
        return dict(zip(self.outputs, np.sqrt(np.mean(self.residuals**2, axis=0)).tolist()))

    def __getitem__(self, name: str) -> float:
        return float(self.estimates[self.names.index(name)])

    def rows(self) -> list:
        """(name, nominal, estimate, std, lower, upper) per parameter."""
        return [(n, float(a), float(e), float(s), float(lo), float(hi)) for n, a, e, s, (lo, hi)
                in zip(self.names, self.nominal, self.estimates, self.std, self.interval)]

    def summary(self) -> str:
        lines = [f"identification ({self.method}), {len(self.t)} samples, {self.dof} residual degrees of freedom, "
                 f"regressor condition number {self.condition:.3g}",
                 f"  {'parameter':<14} {'nominal':>12} {'estimate':>12} {'std':>10}   95 % interval"]
        for n, a, e, s, lo, hi in self.rows():
            lines.append(f"  {n:<14} {a:>12.6g} {e:>12.6g} {s:>10.3g}   [{lo:.6g}, {hi:.6g}]")
        lines.append("residual RMS: " + ", ".join(f"{k} {v:.4g} {u}".rstrip()
                                                 for (k, v), u in zip(self.residual_rms.items(), self.units)))
        C = self.correlation
        off = [(abs(C[i, j]), self.names[i], self.names[j]) for i in range(len(C)) for j in range(i)]
        if off:
            c, a, b = max(off)
            lines.append(f"largest correlation: {a} / {b} {C[self.names.index(a), self.names.index(b)]:+.3f}")
        return "\n".join(lines)
