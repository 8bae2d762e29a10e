"""A report of an :class:`~loopdyn.studies.identify.Identification` in a folder: the estimates (CSV), a
Markdown summary and figures of the measured against the predicted outputs and of the residuals."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ...plot import _finish, close, plt


def plot_fit(fit, path=None, title: str = ""):
    """Measured (points) and predicted (lines) outputs against time, one axis per output."""
    k = len(fit.outputs)
    fig, axes = plt.subplots(k, 1, figsize=(6.4, 2.2 + 1.4 * k), sharex=True, squeeze=False)
    every = max(1, len(fit.t) // 400)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(fit.t[::every], fit.measured[::every, j], ".", ms=2.5, color="0.5", label="measured")
        ax.plot(fit.t, fit.predicted[:, j], lw=1.3, label="predicted")
        ax.set_ylabel(f"{fit.outputs[j]} [{fit.units[j]}]" if fit.units[j] else fit.outputs[j])
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="upper right")
    axes[0, 0].set_title(title or f"identification ({fit.method})")
    axes[-1, 0].set_xlabel("t [s]")
    return _finish(fig, path)


def plot_residuals(fit, path=None, title: str = ""):
    """Measured minus predicted outputs against time."""
    k = len(fit.outputs)
    fig, axes = plt.subplots(k, 1, figsize=(6.4, 2.2 + 1.4 * k), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(fit.t, fit.residuals[:, j], lw=0.6)
        rms = fit.residual_rms[fit.outputs[j]]
        ax.set_ylabel(f"{fit.outputs[j]} [{fit.units[j]}]" if fit.units[j] else fit.outputs[j])
        ax.text(0.01, 0.9, f"RMS {rms:.3g}", transform=ax.transAxes, va="top", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_title(title or "residuals (measured - predicted)")
    axes[-1, 0].set_xlabel("t [s]")
    return _finish(fig, path)


def write_report(fit, folder, model_name: str = "") -> list:
    """``estimates.csv`` (parameter, nominal, estimate, std, 95 % bounds), ``summary.md``, ``fit.png``
    and ``residuals.png`` in ``folder`` (created); returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    est = folder / "estimates.csv"
    with est.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["parameter", "nominal", "estimate", "std", "lower95", "upper95"])
        for row in fit.rows():
            w.writerow([row[0]] + [repr(x) for x in row[1:]])
    files = [est]
    for name, plot in (("fit.png", plot_fit), ("residuals.png", plot_residuals)):
        close(plot(fit, folder / name))
        files.append(folder / name)
    md = folder / "summary.md"
    lines = [f"# Identification of {model_name or 'the model'} ({fit.method})", "",
             f"{len(fit.t)} samples, {fit.dof} residual degrees of freedom, condition number {fit.condition:.3g}"
             + (f", Savitzky–Golay window {fit.window} samples" if fit.window else "") + ".", "",
             "| parameter | nominal | estimate | std | 95 % interval |", "|---|---|---|---|---|"]
    lines += [f"| {n} | {a:.6g} | {e:.6g} | {s:.3g} | [{lo:.6g}, {hi:.6g}] |" for n, a, e, s, lo, hi in fit.rows()]
    lines += ["", "| output | residual RMS |", "|---|---|"]
    lines += [f"| {k} | {v:.4g} {u} |" for (k, v), u in zip(fit.residual_rms.items(), fit.units)]
    C = np.round(fit.correlation, 3)
    lines += ["", "Correlation of the estimates:", "", "| | " + " | ".join(fit.names) + " |",
              "|---" * (len(fit.names) + 1) + "|"]
    lines += [f"| {n} | " + " | ".join(f"{c:+.3f}" for c in row) + " |" for n, row in zip(fit.names, C)]
    lines += ["", "![measured and predicted](fit.png)", "", "![residuals](residuals.png)", ""]
    md.write_text("\n".join(lines))
    return [md] + files
