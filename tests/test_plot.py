"""Figures: what is drawn matches the record (E2 via the model, modes shaded), files by extension."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.legend import Legend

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
    assert set(axes) == {"modes", "modes_right", "x", "xd", "th1", "th1d", "th2", "th2d", "u1",
                         "u2", "E2"}
    for j, name in enumerate(("x", "xd", "th1", "th1d", "th2", "th2d")):
        line = axes[name].get_lines()[0]
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        if name in ("th1", "th2"):  # wrapped, broken by NaN where it wraps
            x, y = x[np.isfinite(x)], y[np.isfinite(y)]
            np.testing.assert_allclose(np.cos(y), np.cos(traj.states[:, j]), atol=1e-9)
            np.testing.assert_allclose(np.sin(y), np.sin(traj.states[:, j]), atol=1e-9)
        else:
            np.testing.assert_array_equal(y, traj.states[:, j])
        np.testing.assert_array_equal(x, traj.t)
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
    for key in ("x", "u2", "E2", "modes", "modes_right"):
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


def _spinning(n=401, scenario=None, turns=2.0):
    """A made-up record: link 2 turns twice (θ2 from 0 to 4π) and ends upright (or, with
    ``turns=0.5``, falls and ends hanging: E2 lowest at the end)."""
    t = np.linspace(0.0, 4.0, n)
    s = np.tile(dipc.model.UPRIGHT, (n, 1)).astype(float)
    s[:, 4] = np.linspace(0.0, turns * 2 * math.pi, n)
    s[:, 2] = math.pi / 2 + 0.3 * np.sin(t)
    u = np.column_stack([5 * np.sin(3 * t), np.cos(2 * t)])
    modes = np.array([0] * (n // 2) + [1] * (n - n // 2))
    return dipc.Trajectory(t=t, states=s, inputs=u, modes=modes,
                           mode_names=("hold", "balance"), scenario=scenario or {})


def test_wrap_angle_is_the_simulators():
    from dipc._physics import wrap_angle

    a = np.concatenate([np.linspace(-20, 20, 2001), [math.pi, -math.pi, 3 * math.pi, 0.0]])
    w = P.wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    np.testing.assert_allclose(w, [wrap_angle(v) for v in a], atol=1e-12)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)  # the same angle
    assert P.wrap_angle(-math.pi) == math.pi


def test_angles_are_plotted_wrapped_and_the_record_is_untouched():
    tr = _spinning()
    before = tr.states.copy()
    fig = P.fig5(tr)
    np.testing.assert_array_equal(tr.states, before)
    for name in ("th1", "th2"):
        y = np.asarray(fig.dipc_axes[name].get_lines()[0].get_ydata(), float)
        ok = np.isfinite(y)
        assert np.all((y[ok] > -math.pi) & (y[ok] <= math.pi))
        # where the angle passes ±π the line is broken, never drawn across the panel
        both = ok[1:] & ok[:-1]
        assert np.all(np.abs(np.diff(y)[both]) < math.pi)
        lo, hi = fig.dipc_axes[name].get_ylim()
        assert lo >= -math.pi - 0.5 and hi <= math.pi + 0.5
    y = np.asarray(fig.dipc_axes["th2"].get_lines()[0].get_ydata(), float)
    assert y[np.isfinite(y)][-1] == pytest.approx(0.0, abs=1e-9)  # 4π: upright
    assert np.isnan(y).sum() == 2  # two turns, two breaks


def test_mode_strips_line_up_with_the_panel_columns(traj):
    for fig in (P.fig5(traj), P.overview(traj)):
        ax = fig.dipc_axes
        for strip, col in (("modes", ("x", "th1", "th2", "u1")),
                           ("modes_right", ("xd", "th1d", "th2d", "u2"))):
            sp = ax[strip].get_position()
            for name in col:
                pp = ax[name].get_position()
                assert (sp.x0, sp.x1) == pytest.approx((pp.x0, pp.x1), abs=1e-9)
            assert ax[strip].get_xlim() == ax[col[0]].get_xlim()


def test_no_label_cut_off(traj):
    for fig in (P.energy(traj), P.phase_portrait(traj), P.fig5(traj), P.overview(traj)):
        fig.draw_without_rendering()
        box = fig.bbox
        for ax in fig.axes:
            for text in (ax.xaxis.label, ax.yaxis.label, ax.title):
                if not text.get_text():
                    continue
                e = text.get_window_extent()
                assert box.x0 - 0.5 <= e.x0 and e.x1 <= box.x1 + 0.5, text.get_text()
                assert box.y0 - 0.5 <= e.y0 and e.y1 <= box.y1 + 0.5, text.get_text()
        for leg in [*fig.legends, *(a.get_legend() for a in fig.axes if a.get_legend())]:
            e = leg.get_window_extent()
            assert box.x0 - 0.5 <= e.x0 and e.x1 <= box.x1 + 0.5
            assert box.y0 - 0.5 <= e.y0 and e.y1 <= box.y1 + 0.5


def _legend_labels(fig) -> dict:
    out = {}
    legs = [*fig.legends]
    for ax in fig.axes:
        legs += [c for c in ax.get_children() if isinstance(c, Legend)]
    for leg in legs:
        for text, handle in zip(leg.get_texts(), leg.legend_handles, strict=True):
            out[text.get_text()] = handle
    return out


def test_phase_and_energy_plots_explain_the_mode_colours(traj):
    from matplotlib.colors import to_hex

    names = {traj.mode_at(i) for i in range(len(traj))}
    ph = _legend_labels(P.phase_portrait(traj))
    assert names <= set(ph)
    seg_colours = {to_hex(c) for c in P.phase_portrait(traj).axes[0].collections[0].get_colors()}
    for n in names:  # the legend's colour is the one the trajectory is drawn in
        assert to_hex(ph[n].get_color()) == P.mode_color(n, line=True)
    assert {to_hex(ph[n].get_color()) for n in names} >= seg_colours - {"#000000"}
    en = _legend_labels(P.energy(traj))
    assert names <= set(en)
    for n in names:
        assert to_hex(en[n].get_facecolor()) == P.mode_color(n)
    ov = _legend_labels(P.overview(traj))  # the overview's phase portrait too
    assert all(to_hex(ov[n].get_color()) == P.mode_color(n, line=True) for n in names
               if hasattr(ov[n], "get_color") and not hasattr(ov[n], "get_facecolor"))


def _inside(bbox, pts) -> int:
    return int(np.sum((pts[:, 0] > bbox.x0) & (pts[:, 0] < bbox.x1) & (pts[:, 1] > bbox.y0)
                      & (pts[:, 1] < bbox.y1)))


@pytest.mark.parametrize("make", ["fig5", "energy", "spinning_fig5", "falling_fig5",
                                  "falling_energy"])
def test_legends_never_cover_the_curves(traj, make):
    tr = {"spinning": _spinning(scenario={"sim": {"u1_max": 5.0, "u2_max": 1.0}}),
          "falling": _spinning(turns=0.5)}.get(make.split("_")[0], traj)
    fig = P.fig5(tr) if "fig5" in make else P.energy(tr)
    fig.draw_without_rendering()
    checked = 0
    for ax in fig.axes:
        legs = [c for c in ax.get_children() if isinstance(c, Legend)]
        for leg in legs:
            box = leg.get_window_extent()
            for ln in ax.get_lines():
                xy = np.column_stack([ln.get_xdata(), ln.get_ydata()]).astype(float)
                xy = xy[np.all(np.isfinite(xy), axis=1)]
                assert _inside(box, ax.transData.transform(xy)) == 0, ln.get_label()
                checked += 1
    assert checked >= 2


def test_input_panels_draw_the_limits():
    tr = _spinning(scenario={"sim": {"u1_max": 5.0, "u2_max": 1.0}})
    fig = P.fig5(tr)
    for name, lim in (("u1", 5.0), ("u2", 1.0)):
        levels = sorted(ln.get_ydata()[0] for ln in fig.dipc_axes[name].get_lines()[1:])
        assert levels == [-lim, lim]
        assert any(f"{lim:g}" in t.get_text() for t in fig.dipc_axes[name].get_legend().texts)
    free = P.fig5(_spinning())  # no limits (inf): no lines
    assert len(free.dipc_axes["u1"].get_lines()) == 1
    assert P.input_limits(_spinning()) == (math.inf, math.inf)
