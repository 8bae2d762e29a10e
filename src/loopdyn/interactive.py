"""An interactive 3-D page of a motion: one self-contained HTML file (Plotly) to rotate, zoom,
play, pause and scrub with a time slider.  Bodies are drawn as segments (each frame joined to
its parent and to its bodies' centres of mass, as in the GIF), loop closures as diamonds.

Plotly is an optional dependency (``pip install "loopdyn[html]"``); it is imported only here.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .plot import PlotError, is_planar, stick_figure

HTML_SUFFIXES = (".html", ".htm")
SEGMENTS, CLOSURES, PATH = 0, 1, 2      # the page's traces, in this order (frames update the first two)
# pause interrupts the playing animation, whose promise Plotly then rejects with no reason; the
# page handles that rejection instead of leaving it to the console as an uncaught error
QUIET_PAUSE = "window.addEventListener('unhandledrejection', e => { if (e.reason === undefined) e.preventDefault(); });"


def check_html(path) -> Path:
    """``path`` as a Path once a page can be written there: an .html name and Plotly importable.
    Cheap: call it before any work."""
    path = Path(path)
    if path.suffix.lower() not in HTML_SUFFIXES:
        raise PlotError(f"{path}: give an .html name")
    try:
        import plotly  # noqa: F401
    except ImportError:
        raise PlotError(f"{path}: the interactive page needs Plotly (pip install \"loopdyn[html]\")") from None
    return path


def _xyz(pts, breaks: bool = False) -> dict:
    """Points (P, 3) [m] as Plotly's x, y, z lists rounded to 0.1 µm; with ``breaks``, pairs of
    points (segments) separated by None."""
    pts = np.round(np.asarray(pts, dtype=float), 7)
    if breaks:
        pts = np.concatenate([pts.reshape(-1, 2, 3), np.full((len(pts) // 2, 1, 3), np.nan)], axis=1).reshape(-1, 3)
    return {a: [None if np.isnan(v) else float(v) for v in pts[:, i]] for i, a in enumerate("xyz")}


def closure_points(model) -> list:
    """Indices into ``model.point_names`` of the two frames of every loop closure."""
    idx = {n: i for i, n in enumerate(model.point_names)}
    mech = model.symbolic.mechanism
    loops = mech.loops if mech is not None else []
    return [idx[name] for loop in loops for name in (loop.frame_a, loop.frame_b) if name in idx]


def _end_effector(model):
    mech = model.symbolic.mechanism
    name = getattr(mech, "end_effector", None) if mech is not None else None
    return model.point_names.index(name) if name in model.point_names else None


def figure(model, t, q, every: int = 1, title: str = "") -> dict:
    """The Plotly figure (a plain dict: built without Plotly's per-object validation, which
    takes seconds for a thousand frames) of ``q`` (N, n) at times ``t`` (N,) [s]: one animation
    frame per ``every``-th sample, played at most in real time."""
    t = np.asarray(t, dtype=float)[::every]
    q = np.asarray(q, dtype=float)[::every]
    seg = stick_figure(model, q, t)                    # (N, S, 2, 3)
    P = model.points(q, t)                             # (N, points, 3)
    loops, ee = closure_points(model), _end_effector(model)
    step_ms = float(np.median(np.diff(t)) * 1000) if len(t) > 1 else 100.0

    def traces(k):
        return [dict(type="scatter3d", mode="lines+markers", name="bodies", **_xyz(seg[k].reshape(-1, 3), True),
                     line=dict(color="#1f77b4", width=6), marker=dict(size=3, color="black")),
                dict(type="scatter3d", mode="markers", name="loop closures", **_xyz(P[k, loops]),
                     marker=dict(size=7, color="#d62728", symbol="diamond"))]

    path = P[:, ee] if ee is not None else np.zeros((0, 3))
    data = traces(0) + [dict(type="scatter3d", mode="lines", name="end-effector path", **_xyz(path),
                             line=dict(color="#7f7f7f", width=2, dash="dot"))]
    frames = [dict(data=traces(k), traces=[SEGMENTS, CLOSURES], name=f"{k}") for k in range(len(t))]
    play = dict(frame=dict(duration=step_ms, redraw=True), transition=dict(duration=0), fromcurrent=True,
                mode="immediate")
    pause = dict(frame=dict(duration=0, redraw=True), transition=dict(duration=0), mode="immediate")
    steps = [dict(method="animate", label=f"{tk:.3f}", args=[[f"{k}"], pause]) for k, tk in enumerate(t)]
    layout = dict(
        title=dict(text=title or f"{model.name}: {len(t)} frames over {t[-1] - t[0]:g} s"),
        scene=dict(aspectmode="data", **_ranges(seg.reshape(-1, 3)), camera=_camera(seg.reshape(-1, 3))),
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=0.0, xanchor="left", yanchor="top",
                          buttons=[dict(label="▶ play", method="animate", args=[None, play]),
                                   dict(label="❚❚ pause", method="animate", args=[[None], pause])])],
        sliders=[dict(active=0, x=0.2, len=0.8, y=0.0, yanchor="top", steps=steps, ticklen=0, minorticklen=0,
                      currentvalue=dict(prefix="t [s] = "))],
        margin=dict(l=0, r=0, t=40, b=60), legend=dict(x=0.0, y=1.0))
    return dict(data=data, layout=layout, frames=frames)


def _camera(pts) -> dict:
    """From above for a planar motion (z constant, x to the right, y up), else from the side."""
    if is_planar(pts):
        return dict(eye=dict(x=0.0, y=0.0, z=2.0), up=dict(x=0.0, y=1.0, z=0.0), projection=dict(type="orthographic"))
    return dict(eye=dict(x=1.4, y=-1.4, z=1.0))


def _ranges(pts) -> dict:
    """Fixed axis ranges around every point of the motion (the view does not jump while playing)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(np.ptp(pts, axis=0).max(), 1e-3)
    axes = {f"{a}axis": dict(range=[float(lo[i] - pad), float(hi[i] + pad)], autorange=False,
                             title=dict(text=f"{a}0 [m]")) for i, a in enumerate("xyz")}
    if is_planar(pts):                    # seen from above, the z axis is a point: its labels would overlap
        axes["zaxis"].update(showticklabels=False, title=dict(text=""))
    return axes


def write_html(model, t, q, path, every: int = 1, title: str = "") -> int:
    """Write the page of :func:`figure` to ``path``, Plotly's script inside it (no network
    needed to open it).  Returns the frame count."""
    import plotly.io as pio

    path = check_html(path)
    fig = figure(model, t, q, every, title)
    pio.write_html(fig, path, validate=False, include_plotlyjs=True, full_html=True, auto_play=False,
                   post_script=QUIET_PAUSE, config=dict(displaylogo=False, responsive=True))
    return len(fig["frames"])
