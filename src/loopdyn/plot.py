"""Figures of results: time histories (paper Figs. 6-7) and paths in 3-D (Fig. 5).

Every function returns the matplotlib ``Figure`` and, given ``path``, saves it (the format
follows the suffix: .png, .svg, .pdf).  A headless backend is used; nothing opens a window.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig


def plot_series(t, series: dict, ylabel: str, title: str = "", path=None):
    """Lines ``series[name]`` (N,) against ``t`` (N,) [s] on one axis."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for name, y in series.items():
        ax.plot(t, y, label=name, lw=1.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _finish(fig, path)


def plot_inputs(result, names=None, unit: str = "", path=None, title: str = ""):
    """Inputs ``result.tau`` against time; ``names`` chooses which (default all), ``unit`` labels the axis."""
    names = list(names or result.input_names)
    cols = [result.input_names.index(n) for n in names]
    return plot_series(result.t, {n: result.tau[:, c] for n, c in zip(names, cols)},
                       f"input [{unit}]" if unit else "input", title, path)


def plot_coordinates(result, names=None, path=None, title: str = ""):
    """Coordinates ``result.q`` against time."""
    names = list(names or result.coordinate_names)
    cols = [result.coordinate_names.index(n) for n in names]
    return plot_series(result.t, {n: result.q[:, c] for n, c in zip(names, cols)}, "coordinate", title, path)


def plot_path(result, names=("q1", "q2", "q3"), path=None, title: str = "end-effector path"):
    """The 3-D path of three coordinates (e.g. the end-effector's position), start and end marked."""
    cols = [result.coordinate_names.index(n) for n in names]
    xyz = result.q[:, cols]
    fig = plt.figure(figsize=(5.6, 5.0))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*xyz.T, lw=1.8)
    ax.scatter(*xyz[0], color="tab:green", label="start")
    ax.scatter(*xyz[-1], color="tab:red", marker="x", label="end")
    for setter, n in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), names):
        setter(f"{n} [m]")
    span = np.ptp(xyz, axis=0).max() / 2 or 1.0
    mid = xyz.min(axis=0) + np.ptp(xyz, axis=0) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_title(title)
    ax.legend()
    return _finish(fig, path)


def close(fig) -> None:
    plt.close(fig)
