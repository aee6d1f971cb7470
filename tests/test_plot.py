"""Figures: what is drawn matches the record (E2 via the model, modes shaded), files by extension."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from matplotlib.figure import Figure

import dipc
import dipc.plot as P
from dipc.model import link2_energy
from dipc.scenario import default_scenario


@pytest.fixture(scope="module")
def traj():
    return default_scenario().replace(duration=2.0).run()


def _shading(ax) -> dict:
    return {c.get_gid()[5:]: c for c in ax.collections if (c.get_gid() or "").startswith("mode:")}


def test_fig5_panels_and_energy_line(traj):
    fig = P.fig5(traj)
    assert isinstance(fig, Figure)
    axes = fig.dipc_axes
    assert set(axes) == {"modes", "x", "xd", "th1", "th1d", "th2", "th2d", "u1", "u2", "E2"}
    for j, name in enumerate(("x", "xd", "th1", "th1d", "th2", "th2d")):
        line = axes[name].get_lines()[0]
        np.testing.assert_array_equal(line.get_xdata(), traj.t)
        np.testing.assert_array_equal(line.get_ydata(), traj.states[:, j])
    for j, name in enumerate(("u1", "u2")):
        np.testing.assert_array_equal(axes[name].get_lines()[0].get_ydata(), traj.inputs[:, j])
    e_lines = {ln.get_label(): ln for ln in axes["E2"].get_lines()}
    e2 = e_lines["E2 (link 2)"].get_ydata()
    np.testing.assert_allclose(e2, link2_energy(dipc.PAPER, traj.states), rtol=0, atol=0)
    e2t = [ln for lab, ln in e_lines.items() if lab.startswith("E2T")][0]
    assert e2t.get_ydata()[0] == pytest.approx(dipc.PAPER.E2T)


def test_fig5_modes_shaded_and_labelled(traj):
    fig = P.fig5(traj)
    names_in_run = {traj.mode_at(i) for i in range(len(traj))}
    for key in ("x", "u2", "E2", "modes"):
        shaded = _shading(fig.dipc_axes[key])
        assert set(shaded) == names_in_run
    # the shaded intervals start exactly at the recorded mode switches
    coll = _shading(fig.dipc_axes["x"])
    starts = sorted(float(p.vertices[0, 0]) for c in coll.values() for p in c.get_paths())
    assert starts == pytest.approx([e.time for e in traj.mode_switches()])
    legend_labels = {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    assert names_in_run <= legend_labels
    strip_text = {t.get_text() for t in fig.dipc_axes["modes"].texts}
    assert "balance" in strip_text


def test_mode_intervals_follow_the_modes(traj):
    iv = P.mode_intervals(traj)
    assert iv[0][0] == traj.t[0] and iv[-1][1] == traj.t[-1]
    assert [a for a, _, _ in iv] == pytest.approx([e.time for e in traj.mode_switches()])
    assert [n for _, _, n in iv] == [e.data["mode"] for e in traj.mode_switches()]
    for (_, b, _), (a, _, _) in zip(iv[:-1], iv[1:], strict=True):
        assert a == b


@pytest.mark.parametrize("ext, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"),
                                        (".pdf", b"%PDF")])
def test_saving_by_extension(traj, tmp_path, ext, magic):
    path = tmp_path / f"sub/fig{ext}"
    P.fig5(traj, path)
    assert path.read_bytes()[:len(magic)] == magic
    if ext == ".svg":
        assert b"<svg" in path.read_bytes()[:2000]


def test_bad_extension_is_refused(traj, tmp_path):
    with pytest.raises(dipc.ConfigError, match=r"figure = .*\.jpg.*\.png, \.svg, \.pdf"):
        P.fig5(traj, tmp_path / "fig.jpg")
    assert not (tmp_path / "fig.jpg").exists()


def test_other_figures(traj, tmp_path):
    fig = P.overview(traj, tmp_path / "o.png")
    assert {"phase", "metrics"} <= set(fig.dipc_axes)
    assert "t_balance" in fig.dipc_axes["metrics"].texts[0].get_text()
    ph = P.phase_portrait(traj, tmp_path / "p.svg")
    ax = ph.axes[0]
    seg = ax.collections[0].get_segments()
    phi = np.remainder(traj.states[:, 2] + traj.states[:, 4] - math.pi / 2 + math.pi,
                       2 * math.pi) - math.pi
    # every drawn segment joins consecutive samples of (link-2 angle, link-2 rate)
    assert len(seg) <= len(traj) - 1
    assert seg[0][0] == pytest.approx([phi[0], traj.states[0, 3] + traj.states[0, 5]])
    en = P.energy(traj, tmp_path / "e.pdf")
    assert _shading(en.axes[0])
    for name in ("o.png", "p.svg", "e.pdf"):
        assert (tmp_path / name).stat().st_size > 1000


def test_plots_take_params_and_an_axes(traj):
    other = dipc.PAPER.replace(m2=0.2)
    fig = P.energy(traj, params=other)
    e2 = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "E2"][0].get_ydata()
    np.testing.assert_allclose(e2, link2_energy(other, traj.states))
    host = Figure()
    ax = host.add_subplot(1, 1, 1)
    assert P.phase_portrait(traj, ax=ax) is host


def test_a_stopped_run_with_nan_rows_still_plots(traj):
    t = copy.deepcopy(traj)
    t.states = np.vstack([t.states, np.full((1, 6), np.nan)])
    t.inputs = np.vstack([t.inputs, np.full((1, 2), np.nan)])
    t.t = np.append(t.t, t.t[-1] + 1e-3)
    t.modes = np.append(t.modes, t.modes[-1])
    t.stop_reason = "non_finite"
    fig = P.overview(t)
    e2 = [ln for ln in fig.dipc_axes["E2"].get_lines() if ln.get_label() == "E2 (link 2)"][0]
    assert math.isnan(e2.get_ydata()[-1]) and np.isfinite(e2.get_ydata()[:-1]).all()
    assert "non_finite" in fig._suptitle.get_text()


def test_custom_mode_names_get_colours():
    t = dipc.Trajectory(t=np.linspace(0, 1, 11), states=np.tile(dipc.model.UPRIGHT, (11, 1)),
                        inputs=np.zeros((11, 2)), modes=np.array([0] * 5 + [1] * 6),
                        mode_names=("my_hold", "my_catch"))
    fig = P.fig5(t)
    assert set(_shading(fig.dipc_axes["x"])) == {"my_hold", "my_catch"}
    from matplotlib.colors import is_color_like

    assert is_color_like(P.mode_color("my_hold")) and is_color_like(P.mode_color("my_catch"))


def test_plotting_never_simulates(traj, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("plot called the simulator")
    monkeypatch.setattr(dipc.sim, "simulate", boom)
    monkeypatch.setattr(dipc, "simulate", boom)
    P.overview(traj)


def test_a_notebook_shows_the_figure(traj):
    formatters = pytest.importorskip("IPython.core.formatters")
    data, _ = formatters.DisplayFormatter().format(P.energy(traj))
    assert data["image/png"][:4] == b"\x89PNG"
