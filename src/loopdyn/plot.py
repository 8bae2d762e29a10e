"""Figures of results: time histories (paper Figs. 6-7), paths in 3-D (Fig. 5), sweeps.

Every function returns the matplotlib ``Figure`` and, given ``path``, saves it (the format
follows the suffix: .png, .svg, .pdf).  A headless backend is used, so nothing opens a window,
except in a notebook's kernel, whose own (inline) backend shows the figures in the notebook.
"""
from __future__ import annotations

import re
from pathlib import Path

import sys

import matplotlib

if "ipykernel" not in sys.modules:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .derive.latex import GREEK  # noqa: E402
from .errors import ModelError  # noqa: E402

ANIMATION_SUFFIXES = (".gif", ".mp4")
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")
CONSTRAINT_TOL = 1e-6      # |f(q)| of a result's configurations (written with 17 digits: ~1e-13)


class PlotError(ModelError):
    """A figure or animation that cannot be made from what was given (suffix, rate, results CSV)."""


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig


_SUBSCRIPT = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def label(name: str) -> str:
    """A column name as a figure shows it: Greek words as letters, trailing digits as
    subscripts (``tau1`` -> ``τ₁``, ``u_theta2`` -> ``u_θ₂``, ``zL1`` -> ``zL₁``)."""
    def one(part):
        m = re.fullmatch(r"([A-Za-z]*?)(\d*)", part)
        if m is None:
            return part
        word, digits = m.groups()
        return GREEK.get(word, word) + digits.translate(_SUBSCRIPT)
    return "_".join(one(p) for p in name.split("_"))


def plot_units(t, series: dict, units: dict, title: str = "", path=None):
    """Lines ``series[name]`` (N,) against ``t`` (N,) [s], one y axis per unit (``units[name]``,
    '' for none): the first unit on the left, the second on a twin axis on the right, more
    further right.  Each line starts at a dot and ends at a square of its colour."""
    groups = {}
    for name in series:
        groups.setdefault(units.get(name, ""), []).append(name)
    fig, ax = plt.subplots(figsize=(6.4 + 0.8 * max(0, len(groups) - 2), 3.6))
    axes = [ax] + [ax.twinx() for _ in range(len(groups) - 1)]
    for k, extra in enumerate(axes[2:], start=1):
        extra.spines["right"].set_position(("axes", 1 + 0.18 * k))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = []
    for a, (unit, names) in zip(axes, groups.items()):
        lines = [a.plot(t, series[name], color=colours[(len(handles) + k) % len(colours)], lw=1.6,
                        label=label(name), marker="o", ms=5, markevery=[0])[0] for k, name in enumerate(names)]
        for name, line in zip(names, lines):        # after the lines: ax.lines[:len(names)] are the data
            a.plot(t[-1:], series[name][-1:], color=line.get_color(), marker="s", ms=5, ls="none")
        handles += lines
        a.set_ylabel(", ".join(label(n) for n in names) + (f" [{unit}]" if unit else ""))
    ax.set_xlabel("t [s]")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, loc="best", title="● start  ■ end", title_fontsize=8)
    return _finish(fig, path)


def _units_of(result, names, unit, attr, all_names):
    """{name: unit}: ``unit`` for all when given, else the result's own units (``attr``) if it has them."""
    if unit:
        return {n: unit for n in names}
    own = dict(zip(all_names, getattr(result, attr, None) or ()))
    return {n: own.get(n, "") for n in names}


def plot_inputs(result, names=None, unit: str = "", path=None, title: str = ""):
    """Inputs ``result.tau`` against time; ``names`` chooses which (default all).  Each input's
    axis is labelled by its unit, ``unit`` when given or the result's ``input_units``: inputs of
    different units (N m and N) get their own axes."""
    names = list(names or result.input_names)
    cols = [result.input_names.index(n) for n in names]
    units = _units_of(result, names, unit, "input_units", result.input_names)
    return plot_units(result.t, {n: result.tau[:, c] for n, c in zip(names, cols)}, units, title, path)


def plot_coordinates(result, names=None, path=None, title: str = ""):
    """Coordinates ``result.q`` against time, an axis per unit (the result's ``coordinate_units``)."""
    names = list(names or result.coordinate_names)
    cols = [result.coordinate_names.index(n) for n in names]
    units = _units_of(result, names, "", "coordinate_units", result.coordinate_names)
    return plot_units(result.t, {n: result.q[:, c] for n, c in zip(names, cols)}, units, title, path)


def plot_path(result, names=("q1", "q2", "q3"), path=None, title: str = "end-effector path"):
    """The 3-D path of three coordinates of a result (e.g. the end-effector's position)."""
    cols = [result.coordinate_names.index(n) for n in names]
    return plot_xyz(result.q[:, cols], names, path, title)


def plot_xyz(xyz, names, path=None, title: str = "path"):
    """A 3-D path ``xyz`` (N, 3) [m] with axes labelled by ``names``, start and end marked."""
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


def stick_figure(model, q, t=0.0) -> np.ndarray:
    """Segment end points (…, S, 2, 3) [m]: each frame joined to its parent and to its bodies'
    centres of mass, at configurations ``q`` (…, n)."""
    P = model.points(q, t)
    idx = {n: i for i, n in enumerate(model.point_names)}
    a = [idx[s] for s, _ in model.segments]
    b = [idx[e] for _, e in model.segments]
    return np.stack([P[..., a, :], P[..., b, :]], axis=-2)


def real_time_every(t, fps: int) -> int:
    """The sample stride ``every`` that plays samples at times ``t`` (N,) [s] in real time at
    ``fps`` frames per second (at least 1: samples coarser than a frame are each shown once)."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return max(1, int(round(1.0 / (fps * dt)))) if dt > 0 else 1


def animate(model, t, q, path, fps: int = 20, every: int | None = None, progress=None) -> int:
    """Stick-figure animation of ``q`` (N, n) at times ``t`` (N,) to GIF (Pillow) or MP4 (ffmpeg).

    ``every``: use every N-th sample; default (None) the stride that plays in real time at
    ``fps`` (:func:`real_time_every`).  Planar motions are drawn in their plane, spatial ones in
    3-D, both with equal scales on every axis.  ``progress`` (a callable taking a line) hears of
    every tenth of the frames.  Returns the frame count.
    """
    from matplotlib import animation

    every = real_time_every(t, fps) if every is None else every
    path = check_animation(path, fps, every)
    seg = stick_figure(model, q[::every], t[::every])
    times = np.asarray(t)[::every]
    fig, ax, planar = _stick_axes(seg.reshape(-1, 3))
    style = dict(color="tab:blue", marker="o", lw=2, ms=3, mfc="k", mec="k")
    lines = [ax.plot([], [], **style)[0] if planar else ax.plot([], [], [], **style)[0]
             for _ in range(seg.shape[1])]
    label = ax.set_title("")
    say = progress or (lambda msg: None)
    tenth = max(1, len(seg) // 10)

    def draw(k):
        for line, s in zip(lines, seg[k]):
            line.set_data(s[:, 0], s[:, 1])
            if not planar:
                line.set_3d_properties(s[:, 2])
        label.set_text(f"{model.name}   t = {times[k]:.3f} s")
        if (k + 1) % tenth == 0 or k + 1 == len(seg):
            say(f"animation: frame {k + 1}/{len(seg)}")
        return lines

    anim = animation.FuncAnimation(fig, draw, frames=len(seg), blit=False, repeat=False)
    if path.suffix.lower() == ".mp4":
        writer = animation.FFMpegWriter(fps=fps)
    else:
        writer = animation.PillowWriter(fps=fps)
    anim.save(path, writer=writer)
    plt.close(fig)
    return len(seg)


def is_planar(pts) -> bool:
    """Whether points ``pts`` (P, 3) [m] lie in a plane z = constant (drawn then in that plane)."""
    return bool(np.ptp(pts[:, 2]) < 1e-9 * max(1.0, np.ptp(pts)))


def _stick_axes(pts):
    """Figure and axes for the points ``pts`` (P, 3) [m] of a whole motion, equal scales on every
    axis: planar motions (z constant) on 2-D axes, the others on 3-D axes."""
    planar = is_planar(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(np.ptp(pts, axis=0).max(), 1e-3)
    lo, hi = lo - pad, hi + pad
    fig = plt.figure(figsize=(5.6, 5.0))
    ax = fig.add_subplot() if planar else fig.add_subplot(projection="3d")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    if planar:
        ax.set_aspect("equal")
    else:
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(hi - lo)                   # box sides in proportion to the spans: equal scales
        ax.set_zlabel("z0 [m]")
    ax.set_xlabel("x0 [m]")
    ax.set_ylabel("y0 [m]")
    return fig, ax, planar


def check_animation(path, fps: int = 20, every: int = 1) -> Path:
    """``path`` as a Path once the animation can be written: a .gif or .mp4 name (MP4 with
    ffmpeg on the PATH), ``fps`` and ``every`` at least 1.  Cheap: call it before any work."""
    from matplotlib import animation

    path = Path(path)
    if path.suffix.lower() not in ANIMATION_SUFFIXES:
        raise PlotError(f"{path}: give a .gif or .mp4 name")
    for name, value in (("fps", fps), ("every", every)):
        if not (isinstance(value, (int, np.integer)) and value >= 1):
            raise PlotError(f"{name} = {value!r}: must be a whole number, at least 1")
    if path.suffix.lower() == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise PlotError(f"{path}: MP4 needs ffmpeg on the PATH; write a .gif instead")
    return path


def read_results(path) -> tuple[list, list, np.ndarray]:
    """Names, units and table (N, columns) of a results CSV, or :class:`PlotError` saying why not."""
    from .io import read_csv
    path = Path(path)
    if not path.is_file():
        raise PlotError(f"{path}: no such file")
    try:
        names, units, table = read_csv(path)
    except (OSError, ValueError, IndexError) as exc:       # text, not numbers; ragged rows; empty
        raise PlotError(f"{path}: not a loopdyn results CSV ({exc})") from None
    if "t" not in names or not len(table):
        raise PlotError(f"{path}: not a loopdyn results CSV (no 't' column or no samples)")
    return names, units, table


def _columns(text, names, what) -> list:
    chosen = [n.strip() for n in text.split(",") if n.strip()] if text else []
    bad = [n for n in chosen if n not in names]
    if bad:
        raise PlotError(f"{what}: {', '.join(bad)} not a column (columns: {', '.join(names)})")
    return chosen


def plot_csv(path, inputs=None, coordinates=None, path3d=None, title=""):
    """The figure ``loopdyn plot`` draws from a results CSV (lines are the CSV's columns):
    ``inputs`` or ``coordinates`` (comma-separated names) against time, default every ``tau*``
    column; or ``path3d``, three coordinates, as a 3-D path."""
    names, units, table = read_results(path)
    col = {n: i for i, n in enumerate(names)}
    t = table[:, col["t"]]
    if path3d:
        chosen = _columns(path3d, names, "--path")
        if len(chosen) != 3:
            raise PlotError("--path needs three coordinates")
        return plot_xyz(table[:, [col[n] for n in chosen]], chosen, title=title or "path")
    chosen = _columns(inputs or coordinates, names, "--inputs/--coordinates")
    if not chosen:
        chosen = [n for n in names if n.startswith("tau")] or [n for n in names[1:] if not n.startswith("u_")]
    return plot_units(t, {n: table[:, col[n]] for n in chosen}, {n: units[col[n]] for n in chosen}, title)


def configurations(model, path, tol: float = CONSTRAINT_TOL):
    """Times (N,) [s] and configurations (N, n) of ``model`` from a results CSV, refused unless
    the CSV's coordinate columns are exactly the model's (names and order) and every
    configuration satisfies its constraints, ``|f(q)| <= tol``: two models can share names."""
    names, _, table = read_results(path)
    coords = [n for n in names[1:] if f"u_{n}" in names]      # layout: t, q…, u_q…, inputs
    if coords != list(model.coordinate_names):
        raise PlotError(f"{path}: its coordinates ({', '.join(coords) or 'none'}) are not those of "
                        f"{model.name!r} ({', '.join(model.coordinate_names)})")
    t = table[:, names.index("t")]
    q = table[:, [names.index(n) for n in coords]]
    if model.m_h:
        f = np.abs(model.position(q, t)[0]).max(axis=-1)
        worst = int(np.argmax(np.where(np.isfinite(f), f, np.inf)))
        if not f[worst] <= tol:
            raise PlotError(f"{path}: the configuration at t = {t[worst]:.6g} s does not satisfy the constraints "
                            f"of {model.name!r} (|f(q)| = {f[worst]:.3g} > {tol:g}): a result of another model?")
    return t, q


def plot_workspace(ws, field: str = "type2", path=None, title: str = "", trajectory=None):
    """A 2-D workspace slice: ``field`` ('type1', 'type2' closeness or 'kappa') as filled
    contours over the reachable points, the singularity-free region outlined, the reference
    pose marked, and ``trajectory`` ((N, 2) end-effector coordinates) overlaid."""
    if len(ws.names) != 2:
        raise ModelError(f"plot_workspace draws a 2-D slice; this grid has {len(ws.names)} axes")
    x, y = ws.axes.values()
    values = np.where(ws.reachable, getattr(ws, field), np.nan)
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    filled = ax.contourf(x, y, values.T, levels=20, cmap="viridis")
    fig.colorbar(filled, ax=ax, label={"type1": "type I closeness", "type2": "type II closeness",
                                       "kappa": "κ of the inverse Jacobian"}.get(field, field))
    if ws.free.any():
        ax.contour(x, y, ws.free.T.astype(float), levels=[0.5], colors="w", linewidths=1.2)
    ax.plot(x[ws.start[0]], y[ws.start[1]], "r*", ms=12, label="reference pose")
    if trajectory is not None:
        ax.plot(*np.asarray(trajectory).T[:2], "r-", lw=1.5, label="trajectory")
    ax.set_xlabel(f"{ws.names[0]} [m]")
    ax.set_ylabel(f"{ws.names[1]} [m]")
    ax.set_aspect("equal")
    ax.set_title(title or f"workspace: {field}")
    ax.text(0.02, 0.98, "white line: singularity-free region's edge", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(loc="lower right")
    return _finish(fig, path)


def plot_closeness(sing, path=None, title: str = ""):
    """Closeness to type I, type II and constraint singularities along a motion (a
    :class:`~loopdyn.solve.kinetostatics.Singularities`) against time: one line per type (in that
    order, ``ax.lines[0:3]``), each type's crossings between samples shaded in its colour and its
    closest approach marked by a point."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rep = sing.report
    for (label, values), approach in zip((("type I", rep.type1), ("type II", rep.type2),
                                          ("constraint", rep.constraint)),
                                         (sing.type1, sing.type2, sing.constraint)):
        line, = ax.plot(sing.t, values, lw=1.6, label=label)
        for t0, t1 in approach.crossings:
            ax.axvspan(t0, t1, color=line.get_color(), alpha=0.3)
        ax.scatter([approach.t], [approach.closest], color=line.get_color(), zorder=3, s=18)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("closeness (0 = singular)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "singularity closeness; shaded: a crossing")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _finish(fig, path)


def plot_workspace_3d(ws, field: str = "type2", path=None, title: str = ""):
    """The reachable points of a 3-axis workspace grid as a point cloud coloured by ``field``
    ('type1', 'type2' closeness or 'kappa'); the reference pose marked.  The cloud is the first
    collection of the axes, its points in the order of ``ws.reachable``'s true entries."""
    if len(ws.names) != 3:
        raise ModelError(f"plot_workspace_3d draws a 3-axis grid; this grid has {len(ws.names)} axes")
    grids = np.meshgrid(*ws.axes.values(), indexing="ij")
    xyz = np.stack([g[ws.reachable] for g in grids], axis=-1)
    fig = plt.figure(figsize=(6.0, 5.2))
    ax = fig.add_subplot(projection="3d")
    cloud = ax.scatter(*xyz.T, c=getattr(ws, field)[ws.reachable], cmap="viridis", s=6, depthshade=False)
    fig.colorbar(cloud, ax=ax, shrink=0.7, label={"type1": "type I closeness", "type2": "type II closeness",
                                                  "kappa": "κ of the inverse Jacobian"}.get(field, field))
    ax.scatter(*[[g[ws.start]] for g in grids], color="r", marker="*", s=80, label="reference pose")
    for setter, n in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), ws.names):
        setter(f"{n} [m]")
    ax.set_title(title or f"reachable workspace: {field}")
    ax.legend(loc="upper left")
    return _finish(fig, path)


def _label(name, units) -> str:
    unit = units.get(name, "")
    return f"{label(name)} [{unit}]" if unit and unit != "1" else label(name)


def plot_sweep(table, x: str, z: str, y: str | None = None, path=None, title: str = ""):
    """A sweep's metric ``z`` over its designs (a table of :func:`~loopdyn.sweep` or
    :func:`~loopdyn.io.read_table`; failed designs left blank): against parameter ``x`` as a line
    (markers at the designs), or over ``x`` and ``y`` as a heatmap when the designs form a grid
    (each pair once), else as points coloured by ``z``.  Labels carry ``table.attrs['units']``."""
    missing = [c for c in (x, y, z) if c is not None and c not in table.columns]
    if missing:
        raise PlotError(f"{', '.join(missing)} not a column of the sweep (columns: {', '.join(map(str, table.columns))})")
    units = table.attrs.get("units", {})
    try:
        values = np.where(table["status"] == "ok", table[z].to_numpy(dtype=float), np.nan) \
            if "status" in table.columns else table[z].to_numpy(dtype=float)
        X = table[x].to_numpy(dtype=float)
        Y = table[y].to_numpy(dtype=float) if y is not None else None
    except (TypeError, ValueError):
        raise PlotError(f"{x}, {y}, {z}: plot numeric columns") from None
    fig, ax = plt.subplots(figsize=(6.0, 4.6 if y else 3.6))
    if y is None:
        order = np.argsort(X, kind="stable")
        ax.plot(X[order], values[order], "o-", lw=1.6, ms=4)
        ax.set_ylabel(_label(z, units))
        ax.grid(True, alpha=0.3)
    else:
        xs, ys = np.unique(X), np.unique(Y)
        if len(set(zip(X.tolist(), Y.tolist()))) == len(X) == len(xs) * len(ys):
            grid = np.full((len(ys), len(xs)), np.nan)
            grid[np.searchsorted(ys, Y), np.searchsorted(xs, X)] = values
            shown = ax.pcolormesh(xs, ys, np.ma.masked_invalid(grid), shading="nearest", cmap="viridis")
        else:
            shown = ax.scatter(X, Y, c=values, cmap="viridis", s=18)
        fig.colorbar(shown, ax=ax, label=_label(z, units))
        ax.set_ylabel(_label(y, units))
    ax.set_xlabel(_label(x, units))
    ax.set_title(title or (f"{label(z)} over {label(x)}" + (f" and {label(y)}" if y else "")))
    return _finish(fig, path)


def close(fig) -> None:
    plt.close(fig)
