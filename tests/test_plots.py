"""The kinetostatic figures: their drawn data are the result arrays they were given."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.errors import ModelError
from PIL import Image

from loopdyn.plot import (_stick_axes, animate, close, label, plot_closeness, plot_coordinates, plot_csv, plot_inputs,
                          plot_workspace_3d, real_time_every, stick_figure)


@pytest.fixture(scope="module")
def five_bar():
    return ld.compile(ld.derive(ld.examples.five_bar()))


def test_closeness_lines_are_the_report_and_crossings_are_shaded(five_bar, tmp_path):
    # down the symmetry axis from y = 0.3 to 0.1 m the end-effector crosses the type II position
    # y = 0.15612 m (distal links collinear; geometry as in tests/test_singular.py)
    mech = ld.examples.five_bar()
    traj = ld.Trajectory.from_expressions({"x": 0 * mech.t, "y": 0.3 - 0.2 * mech.t}, mech.t, 1.0)
    kin = ld.inverse_kinematics(five_bar, traj, np.linspace(0, 1, 101), allow_singular=True)
    sing = ld.singularities(five_bar, kin)
    assert len(sing.type2.crossings) == 1 and not sing.type1.crossings
    fig = plot_closeness(sing, path=tmp_path / "c.png")
    ax = fig.axes[0]
    for line, values in zip(ax.lines, (sing.report.type1, sing.report.type2, sing.report.constraint)):
        assert np.array_equal(line.get_xdata(), sing.t) and np.array_equal(line.get_ydata(), values)
    assert [line.get_label() for line in ax.lines] == ["type I", "type II", "constraint"]
    (t0, t1), = sing.type2.crossings
    assert t0 < (0.3 - 0.15612) / 0.2 < t1 and t1 - t0 == pytest.approx(0.01)
    span, = ax.patches                                       # the crossing, shaded over [t0, t1]
    assert np.allclose(sorted(set(span.get_path().transformed(span.get_patch_transform()).vertices[:, 0])), [t0, t1])
    assert (tmp_path / "c.png").stat().st_size > 10_000
    close(fig)


def test_point_cloud_is_the_reachable_grid(tmp_path):
    model = ld.compile(ld.derive(ld.examples.delta()))
    ws = ld.workspace(model, {"x": (-0.2, 0.2, 5), "y": (-0.2, 0.2, 5), "z": (-0.7, -0.35, 4)})
    fig = plot_workspace_3d(ws, "kappa", path=tmp_path / "w.png")
    ax = fig.axes[0]
    xs, ys, zs = ax.collections[0]._offsets3d
    X, Y, Z = np.meshgrid(*ws.axes.values(), indexing="ij")
    assert 0 < ws.reachable.sum() < ws.reachable.size
    for drawn, grid in zip((xs, ys, zs), (X, Y, Z)):
        assert np.array_equal(np.asarray(drawn), grid[ws.reachable])
    assert np.array_equal(ax.collections[0].get_array(), ws.kappa[ws.reachable])
    close(fig)
    with pytest.raises(ModelError, match="3-axis grid; this grid has 2 axes"):
        plot_workspace_3d(ld.workspace(model, {"x": (-0.1, 0.1, 3), "y": (-0.1, 0.1, 3)}, {"z": -0.5}))


@pytest.fixture(scope="module")
def rss_ppap():
    model = ld.compile(ld.derive(ld.examples.rss_ppap()))
    t = np.linspace(0, 1, 51)
    kin = ld.inverse_kinematics(model, ld.examples.rss_ppap_trajectory(), t)
    return model, kin, ld.inverse_dynamics(model, kin)


def test_labels_are_symbols():
    assert [label(n) for n in ("tau1", "tau", "theta12", "u_theta2", "zL1", "F_S1_x", "q3")] == \
        ["τ₁", "τ", "θ₁₂", "u_θ₂", "zL₁", "F_S₁_x", "q₃"]


def test_inputs_of_two_units_get_two_axes(rss_ppap, tmp_path):
    model, _, idr = rss_ppap
    assert idr.input_units == ("N m", "N m", "N") == tuple(model.input_units)
    fig = plot_inputs(idr, path=tmp_path / "tau.png")
    left, right = fig.axes
    assert left.get_ylabel() == "τ₁, τ₂ [N m]" and right.get_ylabel() == "τ₃ [N]" and left.get_xlabel() == "t [s]"
    for ax, cols in ((left, (0, 1)), (right, (2,))):
        drawn = [line for line in ax.lines if line.get_label() in ("τ₁", "τ₂", "τ₃")]
        assert [line.get_label() for line in drawn] == [f"τ{'₁₂₃'[c]}" for c in cols]
        for line, c in zip(drawn, cols):
            assert np.array_equal(line.get_ydata(), idr.tau[:, c]) and line.get_markevery() == [0]
        ends = [line for line in ax.lines if line.get_marker() == "s"]      # the end of each line, a square
        assert [(float(e.get_xdata()[0]), float(e.get_ydata()[0])) for e in ends] == \
            [(1.0, float(idr.tau[-1, c])) for c in cols]
    # the right axis spans τ₃ (N, ~15) while the left keeps τ₁, τ₂ (N m, ~2) readable
    assert np.ptp(left.get_ylim()) < 5 < 25 < np.ptp(right.get_ylim())
    close(fig)


def test_coordinates_are_labelled_by_their_own_units(rss_ppap, tmp_path):
    model, kin, _ = rss_ppap
    ld.io.write_csv(tmp_path / "ik.csv", model, kin)
    fig = plot_csv(tmp_path / "ik.csv", coordinates="q1,theta1,q2")
    assert [ax.get_ylabel() for ax in fig.axes] == ["q₁, q₂ [m]", "θ₁ [rad]"]
    close(fig)
    fig = plot_coordinates(kin, ["theta1", "q3"])
    assert [ax.get_ylabel() for ax in fig.axes] == ["θ₁ [rad]", "q₃ [m]"]
    close(fig)


def test_gif_plays_in_real_time_with_equal_scales(rss_ppap, tmp_path):
    model, _, _ = rss_ppap
    t = np.linspace(0, 1, 1001)
    kin = ld.inverse_kinematics(model, ld.examples.rss_ppap_trajectory(), t)
    assert real_time_every(t, 20) == 50 and real_time_every(t[::100], 20) == 1
    frames = animate(model, t, kin.q, tmp_path / "a.gif", fps=20)
    gif = Image.open(tmp_path / "a.gif")
    shown = sum(gif.seek(k) or gif.info["duration"] for k in range(gif.n_frames))
    assert frames == gif.n_frames == 21 and shown == pytest.approx(1050, abs=21)     # ms: 1 s and one frame
    fig, ax, planar = _stick_axes(stick_figure(model, kin.q).reshape(-1, 3))
    spans = np.ptp([ax.get_xlim(), ax.get_ylim(), ax.get_zlim()], axis=1)
    assert not planar and np.allclose(spans / ax.get_box_aspect(), spans[0] / ax.get_box_aspect()[0])
    close(fig)
