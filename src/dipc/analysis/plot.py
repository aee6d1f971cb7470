"""Figures read off a :class:`~dipc.Trajectory` (matplotlib; nothing here simulates).

* :func:`fig5` — the panels of the paper's Fig. 5: cart x and ẋ, θ1 and θ̇1, θ2 and θ̇2, u1 and
  u2, and E2 against E2T; the supervisor's modes shaded and labelled on every panel.
* :func:`phase_portrait` — link 2's absolute angle from the upright against its rate.
* :func:`energy` — E2 with E2T and the "E2 ≈ E2T" band.
* :func:`overview` — Fig. 5, the phase portrait and the run's metrics on one page.

Every function returns a :class:`matplotlib.figure.Figure` made without pyplot (no global
state, any backend: a notebook shows it, a script saves it) and saves it when given ``path``;
the format follows the extension (``.png``, ``.svg``, ``.pdf``). An existing file is refused
unless ``overwrite=True`` (like every dipc function that saves), and the file appears only when
complete.
E2 comes from :func:`dipc.model.link2_energy`; the parameters from ``params`` or, by default,
from the trajectory's recorded scenario.

The angles θ1 and θ2 are plotted wrapped to (−π, π] (:func:`wrap_angle`; the line is broken
where it wraps): a run that spins link 2 round twice and balances ends at θ2 = 4π in the record,
which the plot shows as 0, upright. The stored trajectory is never changed. The inputs' panels
draw the run's actuator limits ±u1_max, ±u2_max when they are finite.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .._util.outdir import as_path, atomic_write, check_file
from ..errors import ConfigError, field_error
from ..model import STATE_NAMES, link2_energy
from ..params import PAPER, Params
from ..trajectory import Trajectory, mode_label
from . import metrics as _metrics

FORMATS = (".png", ".svg", ".pdf")

#: Shading colour of each supervisor mode (light, for a background band).
MODE_COLORS = {
    "init": "#ffffff", "approach": "#c7c7c7", "hold": "#aec7e8", "drive_ccw": "#98df8a",
    "drive_cw": "#ffbb78", "brake": "#ff9896", "coast": "#c5b0d5", "balance": "#ecebb5",
    "drain_ccw": "#9edae5", "drain_cw": "#f7b6d2", "open_loop": "#e5e5e5",
}
#: Line colour of each mode (darker, for the phase portrait).
MODE_LINE_COLORS = {
    "init": "#000000", "approach": "#7f7f7f", "hold": "#1f77b4", "drive_ccw": "#2ca02c",
    "drive_cw": "#ff7f0e", "brake": "#d62728", "coast": "#9467bd", "balance": "#bcbd22",
    "drain_ccw": "#17becf", "drain_cw": "#e377c2", "open_loop": "#555555",
}
_EXTRA = ("#fdd0a2", "#c6dbef", "#c7e9c0", "#dadaeb", "#fcbba1", "#d9d9d9")


def wrap_angle(a) -> np.ndarray:
    """Angles wrapped to (−π, π] (array form of the simulator's ``wrap_angle``)."""
    w = math.pi - np.mod(math.pi - np.asarray(a, dtype=float), 2 * math.pi)
    return np.where(w <= -math.pi, math.pi, w)  # np.mod may round up to 2π itself


def _scenario_limit(traj: Trajectory, key: str, tables=("sim", "controller")) -> float:
    """A limit the run's recorded scenario sets, from the first of ``tables`` that holds
    ``key``: a number > 0, else inf (none)."""
    sc = traj.scenario or {}
    v = next((t[key] for t in ((sc.get(n) or {}) for n in tables) if key in t), math.inf)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.inf
    return v if v > 0 else math.inf


def input_limits(traj: Trajectory) -> tuple[float, float]:
    """The run's actuator limits (u1_max [N], u2_max [N·m]) from its scenario (inf: none)."""
    return _scenario_limit(traj, "u1_max"), _scenario_limit(traj, "u2_max")


def mode_color(name: str, line: bool = False) -> str:
    """The colour used for a mode (a stable made-up one for a custom controller's modes)."""
    table = MODE_LINE_COLORS if line else MODE_COLORS
    return table[name] if name in table else _EXTRA[sum(map(ord, name)) % len(_EXTRA)]


# --------------------------------------------------------------------------- reading the record

def params_of(traj: Trajectory, params: Params | None = None) -> Params:
    """``params`` if given, else those recorded in ``traj.scenario``, else :data:`dipc.PAPER`."""
    if params is not None:
        if not isinstance(params, Params):
            raise field_error(ConfigError, "params", type(params).__name__, "a dipc.Params")
        return params
    rec = (traj.scenario or {}).get("params")
    return Params(**rec) if rec else PAPER


def link2_energy_series(traj: Trajectory, params: Params | None = None) -> np.ndarray:
    """E2 at every sample (NaN where the state is not finite, e.g. after a divergence)."""
    p = params_of(traj, params)
    s = np.asarray(traj.states, dtype=float)
    e = np.full(len(s), np.nan)
    ok = np.all(np.isfinite(s), axis=1)
    if ok.any():
        e[ok] = link2_energy(p, s[ok])
    return e


def mode_intervals(traj: Trajectory) -> list[tuple[float, float, str]]:
    """Contiguous runs of one mode as (t_start, t_end, name); t_end is the next run's start."""
    t = np.asarray(traj.t, dtype=float)
    return [(float(t[a]), float(t[min(b, len(t) - 1)]), name)
            for name, a, b in _metrics.mode_segments(traj)]


def _e2t(traj: Trajectory, params: Params) -> float:
    return float((traj.scenario or {}).get("E2T", params.E2T))


# --------------------------------------------------------------------------- drawing helpers

def shade_modes(ax, traj: Trajectory, intervals=None, alpha: float = 0.45) -> dict:
    """Shade each mode's time intervals behind the data of ``ax``; one collection per mode."""
    intervals = mode_intervals(traj) if intervals is None else intervals
    out = {}
    for name in _modes_in(intervals):
        verts = [[(t0, 0), (t1, 0), (t1, 1), (t0, 1)] for t0, t1, n in intervals if n == name]
        coll = PolyCollection(verts, facecolors=mode_color(name), edgecolors="none", alpha=alpha,
                              transform=ax.get_xaxis_transform(), zorder=0)
        coll.set_gid(f"mode:{name}")
        ax.add_collection(coll, autolim=False)
        out[name] = coll
    return out


def _draw_energy(ax, traj: Trajectory, params: Params, intervals, label: str,
                 band_label=None, zorder: int = 3) -> np.ndarray:
    """E2 against time (at ``zorder``: 3 over the axes' frame), the E2T line and (with the
    controller's ``energy_tol``) the E2 ≈ E2T band, the modes shaded and the events marked;
    returns every E2 value drawn."""
    e2, e2t = link2_energy_series(traj, params), _e2t(traj, params)
    tol = ((traj.scenario or {}).get("controller") or {}).get("energy_tol")
    tol = float(tol) if isinstance(tol, (int, float)) else None
    band = [e2t] if tol is None else [e2t * (1 - tol), e2t * (1 + tol)]   # (its edges)
    if tol is not None:
        ax.axhspan(*band, color="C2", alpha=0.15, lw=0, zorder=1,
                   label=None if band_label is None else band_label.format(tol=tol))
    ax.axhline(e2t, color="C2", ls="--", lw=1.0, label=f"E2T = {e2t:.6g} J", zorder=2)
    ax.plot(np.asarray(traj.t, dtype=float), e2, color="k", lw=1.1, label=label, zorder=zorder)
    shade_modes(ax, traj, intervals)
    _event_lines(ax, traj)
    return np.concatenate([e2, band])   # the curve, E2T and the band's edges


def _mode_strip(ax, traj: Trajectory, intervals, label: bool = True) -> None:
    """A thin band of the modes with their names written in every band wide enough."""
    shade_modes(ax, traj, intervals, alpha=0.9)
    span = max(traj.t[-1] - traj.t[0], 1e-12) if len(traj.t) else 1.0
    for t0, t1, name in intervals:
        if (t1 - t0) / span > 0.045:
            ax.text((t0 + t1) / 2, 0.5, name.replace("_", " "), ha="center", va="center",
                    fontsize=7, clip_on=True)
    ax.set_yticks([])
    if label:
        ax.set_ylabel("mode", rotation=0, ha="right", va="center", fontsize=8)
    ax.tick_params(labelbottom=False)
    ax.spines[["top", "right", "left"]].set_visible(False)


def _modes_in(intervals) -> list[str]:
    return list(dict.fromkeys(name for _, _, name in intervals))


def _mode_handles(names, line: bool = False) -> list:
    from matplotlib.lines import Line2D

    if line:
        return [Line2D([], [], color=mode_color(n, line=True), lw=2, label=n) for n in names]
    return [Patch(facecolor=mode_color(n), edgecolor="0.6", label=n) for n in names]


def _mode_legend(owner, intervals, ncol: int = 9, **kw) -> None:
    """The shading's colours: a legend of ``owner`` (a figure or an axes), if any mode shows."""
    handles = _mode_handles(_modes_in(intervals))
    if handles:
        owner.legend(handles=handles, ncol=min(len(handles), ncol), fontsize=7, frameon=False,
                     title="supervisor mode", title_fontsize=7, **kw)


def _legends_above_data(items, fontsize=7):
    """A legend along the top of each axes of ``items`` ((ax, data) pairs), with the y range
    raised so that none of ``data`` (every y value drawn) reaches it; returns the legends."""
    legs = [ax.legend(loc="upper left", ncol=3, frameon=False, fontsize=fontsize)
            for ax, _ in items]
    if items and items[0][0].figure.get_layout_engine() is not None:
        items[0][0].figure.draw_without_rendering()  # the layout: the axes' sizes
    for (ax, data), leg in zip(items, legs, strict=True):
        data = np.asarray(data, dtype=float)
        data = data[np.isfinite(data)]
        if not data.size:
            continue
        lo, hi = float(data.min()), float(data.max())
        pad = 0.05 * max(hi - lo, 1e-9)
        lo, hi = lo - pad, hi + pad
        frac = leg.get_window_extent().height / max(ax.get_window_extent().height, 1.0)
        top = min(frac + 0.04, 0.6)  # the part of the axes the legend needs
        ax.set_ylim(lo, lo + (hi - lo) / (1.0 - top))
    return legs


def _event_lines(ax, traj: Trajectory) -> None:
    tp, tb = _metrics.t_pump_end(traj), _metrics.t_balance(traj)
    for tv, style in ((tp, ":"), (tb, "--")):
        if math.isfinite(tv):
            ax.axvline(tv, color="0.25", lw=0.8, ls=style, zorder=1)


_PANELS = (  # (row, col, label, kind, column index)
    (0, 0, "x [m]", "s", 0), (0, 1, "ẋ [m/s]", "s", 1),
    (1, 0, "θ1 [rad]", "s", 2), (1, 1, "θ̇1 [rad/s]", "s", 3),
    (2, 0, "θ2 [rad]", "s", 4), (2, 1, "θ̇2 [rad/s]", "s", 5),
    (3, 0, "u1 [N]", "u", 0), (3, 1, "u2 [N·m]", "u", 1),
)


def _draw_fig5(fig, gs, traj: Trajectory, params: Params | None) -> dict:
    """Draw the Fig. 5 panels into the gridspec cell ``gs`` and the paper's figures' title (the
    run's outcome and times) and legend of the modes; returns the axes by name."""
    params = params_of(traj, params)
    sub = gs.subgridspec(6, 2, height_ratios=[0.28, 1, 1, 1, 1, 1.15], hspace=0.35, wspace=0.28)
    intervals = mode_intervals(traj)
    limits = input_limits(traj)
    limited = []  # input panels with limit lines: their legend goes above the data
    t = np.asarray(traj.t, dtype=float)
    strips = [fig.add_subplot(sub[0, 0]), fig.add_subplot(sub[0, 1])]  # one above each column
    axes = {"modes": strips[0], "modes_right": strips[1]}
    first = None
    for row, col, label, kind, j in _PANELS:
        ax = fig.add_subplot(sub[row + 1, col], sharex=first)
        first = first or ax
        y = traj.states[:, j] if kind == "s" else traj.inputs[:, j]
        tx = t
        if j in (2, 4) and kind == "s":  # θ1, θ2: wrapped (a spin reads as one, not as drift)
            y = wrap_angle(y)   # a NaN where it jumps by more than π: the line is broken there
            jump = np.nonzero(np.abs(np.diff(y)) > math.pi)[0] + 1
            tx, y = np.insert(t, jump, np.nan), np.insert(y, jump, np.nan)
            ax.set_ylim(-math.pi - 0.25, math.pi + 0.25)
            ax.set_yticks([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi],
                          ["−π", "−π/2", "0", "π/2", "π"])
            label = label.replace(" [rad]", " [rad]\nwrapped")
        ax.plot(tx, y, lw=1.0, color="C0" if kind == "s" else "C3", zorder=3)
        if kind == "u" and math.isfinite(limits[j]):
            for sign in (1, -1):
                ax.axhline(sign * limits[j], color="k", ls="-.", lw=0.8, zorder=2,
                           label=f"±u{j + 1}_max = {limits[j]:g}" if sign > 0 else None)
            limited.append((ax, np.append(y, [limits[j], -limits[j]])))
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7, labelbottom=(row == 3))
        ax.grid(alpha=0.3, lw=0.5)
        shade_modes(ax, traj, intervals)
        _event_lines(ax, traj)
        axes[STATE_NAMES[j] if kind == "s" else ("u1", "u2")[j]] = ax
    eax = fig.add_subplot(sub[5, :], sharex=first)
    drawn = _draw_energy(eax, traj, params, intervals, "E2 (link 2)")
    eax.set_ylabel("E2 [J]", fontsize=8)
    eax.set_xlabel("t [s]", fontsize=8)
    eax.tick_params(labelsize=7)
    eax.grid(alpha=0.3, lw=0.5)
    axes["E2"] = eax
    if len(t):
        first.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1e-3)
    for k, strip in enumerate(strips):   # above each column, on its time axis
        strip.sharex(first)
        _mode_strip(strip, traj, intervals, label=k == 0)
    _legends_above_data([(eax, drawn), *limited])
    m = _metrics.summary(traj)
    bits = [f"stop: {m['stop_reason']}", "balanced" if m["success"] else "not balanced"]
    bits += [f"{what} {m[k]:.3f} s ({line})" for k, what, line in
             (("t_pump_end", "pump end", ":"), ("t_balance", "LQR", "--")) if math.isfinite(m[k])]
    fig.suptitle("DIPC swing-up — " + ", ".join(bits), fontsize=10, y=0.985)
    _mode_legend(fig, intervals, loc="upper center", bbox_to_anchor=(0.5, 0.965))
    return axes


class DipcFigure(Figure):
    """A matplotlib Figure that a notebook shows as a PNG even when pyplot was never imported
    (the inline backend registers its display hook only with pyplot)."""

    def _repr_png_(self) -> bytes:
        import io

        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=100)
        return buf.getvalue()


def _new_figure(size, layout=None) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = DipcFigure(figsize=size, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _figure_and_axes(ax, size) -> tuple:
    """(figure, axes): those of ``ax``, or a new figure of ``size`` with one axes."""
    if ax is not None:
        return ax.figure, ax
    fig = _new_figure(size, layout="constrained")
    return fig, fig.add_subplot(1, 1, 1)


def save_figure(fig: Figure, path, dpi: int = 150, overwrite: bool = False) -> Path:
    """Save ``fig`` in the format of the extension of ``path`` (.png, .svg or .pdf); an
    existing file is refused unless ``overwrite=True``."""
    path = check_figure_path(path)
    with atomic_write(path, overwrite, field="figure") as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix[1:].lower())
    return path


def _free(path, overwrite: bool) -> None:
    """Refuse ``path`` (when given) before anything is drawn: a format not supported, a file
    that exists (unless ``overwrite``), a folder that cannot be written."""
    if path is not None:
        check_file(check_figure_path(path), overwrite, field="figure")


def _saved(fig: Figure, path, overwrite: bool) -> Figure:
    """``fig``, saved to ``path`` first when a path is given."""
    if path is not None:
        save_figure(fig, path, overwrite=overwrite)
    return fig


def check_figure_path(path) -> Path:
    """Refuse a figure file name whose extension is not a supported format."""
    path = as_path(path, "figure")
    if path.suffix.lower() not in FORMATS:
        raise field_error(ConfigError, "figure", str(path),
                          "a file name ending in " + ", ".join(FORMATS))
    return path


# --------------------------------------------------------------------------- public figures

def fig5(traj: Trajectory, path=None, params: Params | None = None,
         overwrite: bool = False) -> Figure:
    """The paper's Fig. 5 for ``traj``: states, inputs and E2 vs E2T, modes shaded.

    Saved to ``path`` when given (format by extension). Returns the figure; its axes are
    ``fig.dipc_axes`` by name (``"x"``, ``"xd"``, … ``"u2"``, ``"E2"``, ``"modes"``).
    """
    _free(path, overwrite)
    fig = _new_figure((10, 10.5))
    gs = fig.add_gridspec(1, 1, left=0.08, right=0.98, top=0.9, bottom=0.05)
    fig.dipc_axes = _draw_fig5(fig, gs[0, 0], traj, params)
    return _saved(fig, path, overwrite)


def _draw_phase(ax, traj: Trajectory, legend_ax=None) -> LineCollection:
    s = np.asarray(traj.states, dtype=float)   # link 2's absolute angle from the upright, rate
    phi, rate = wrap_angle(s[:, 2] + s[:, 4] - math.pi / 2), s[:, 3] + s[:, 5]
    pts = np.stack([phi, rate], axis=1)
    seg = np.stack([pts[:-1], pts[1:]], axis=1)
    keep = np.all(np.isfinite(seg), axis=(1, 2)) & (np.abs(np.diff(phi)) < math.pi)
    colors = [mode_color(mode_label(traj.mode_names, c), line=True) for c in traj.modes[:-1]]
    lc = LineCollection(seg[keep], colors=np.array(colors, dtype=object)[keep].tolist()
                        if keep.any() else "k", linewidths=1.0)
    ax.add_collection(lc)
    ok = np.isfinite(phi) & np.isfinite(rate)
    if ok.any():
        ax.plot(phi[ok][0], rate[ok][0], "o", color="k", ms=5, label="start")
        ax.plot(phi[ok][-1], rate[ok][-1], "*", color="C3", ms=9, label="end")
        ax.set_xlim(-math.pi, math.pi)
        lo, hi = float(np.min(rate[ok])), float(np.max(rate[ok]))
        pad = 0.05 * max(hi - lo, 1.0)
        ax.set_ylim(lo - pad, hi + pad)
    ax.plot([0], [0], "+", color="k", ms=12, mew=1.5, label="upright")
    ax.set_xlabel("link 2 from upright, θ1 + θ2 − π/2 (wrapped) [rad]", fontsize=8)
    ax.set_ylabel("θ̇1 + θ̇2 [rad/s]", fontsize=8)
    ax.set_title("phase portrait of link 2 (colour = mode)", fontsize=9)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3, lw=0.5)
    # the markers and the mode colours, beside the portrait (never over the trajectory)
    handles = ax.get_legend_handles_labels()[0] + _mode_handles(_modes_in(mode_intervals(traj)),
                                                                 line=True)
    where = (dict(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  alignment="left", title="mode (line colour)") if legend_ax is None
             else dict(loc="lower right", ncol=2,
                       title="phase portrait: marks and mode (line colour)"))
    (legend_ax or ax).legend(handles=handles, fontsize=7, frameon=False, title_fontsize=7, **where)
    return lc


def phase_portrait(traj: Trajectory, path=None, params: Params | None = None, ax=None,
                   overwrite: bool = False) -> Figure:
    """Link 2's absolute angle from the upright (wrapped) against θ̇1 + θ̇2, coloured by mode."""
    _free(path, overwrite)
    fig, ax = _figure_and_axes(ax, (7.5, 5))
    _draw_phase(ax, traj)
    return _saved(fig, path, overwrite)


def energy(traj: Trajectory, path=None, params: Params | None = None, ax=None,
           overwrite: bool = False) -> Figure:
    """E2 against time with the E2T line and the E2 ≈ E2T band; modes shaded."""
    _free(path, overwrite)
    fig, ax = _figure_and_axes(ax, (9, 3.8))  # room for the axis labels
    t = np.asarray(traj.t, dtype=float)
    intervals = mode_intervals(traj)
    drawn = _draw_energy(ax, traj, params_of(traj, params), intervals, "E2",
                         band_label="E2 ≈ E2T (±{tol:g}·E2T)", zorder=2)
    ax.set(xlabel="t [s]", ylabel="E2 [J]")
    ax.set_title("energy of link 2", fontsize=9)
    ax.grid(alpha=0.3, lw=0.5)
    if len(t) and t[-1] > t[0]:
        ax.set_xlim(t[0], t[-1])
    ax.add_artist(_legends_above_data([(ax, drawn)])[0])
    _mode_legend(ax, intervals, ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                 borderaxespad=0.0, alignment="left")   # beside the plot (the layout makes room)
    return _saved(fig, path, overwrite)


def plant_series(traj: Trajectory, path=None, overwrite: bool = False) -> Figure:
    """A record of any plant: one panel per coordinate (position and rate), one per input,
    the controller's modes shaded; what ``dipc plot`` draws for a plant other than the DIPC."""
    _free(path, overwrite)
    names, inputs = traj.state_names, traj.input_names
    coords = len(names) // 2
    units = traj.scenario.get("state_units") or [""] * len(names)
    fig = _new_figure((11, 1.9 * (coords + len(inputs)) + 0.8), layout="constrained")
    axes = fig.subplots(coords + len(inputs), 2 if coords else 1, sharex=True, squeeze=False)
    intervals = mode_intervals(traj)
    in_units = traj.scenario.get("input_units") or [""] * len(inputs)
    # the states (position and rate side by side), then the inputs held (steps) in column 0
    panels = [(axes[i // 2, i % 2], names[i], units[i], traj.states[:, i], {"color": "k"})
              for i in range(2 * coords)]
    panels += [(axes[coords + m, 0], u, in_units[m], traj.inputs[:, m],
                {"color": "tab:blue", "drawstyle": "steps-post"}) for m, u in enumerate(inputs)]
    for ax, name, unit, y, style in panels:
        shade_modes(ax, traj, intervals)
        ax.plot(traj.t, y, lw=1.0, **style)
        ax.set_ylabel(name + (f" [{unit}]" if unit else ""), fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[coords:, 1] if axes.shape[1] > 1 else ():
        ax.axis("off")
    axes[-1, 0].set_xlabel("t [s]")
    if axes.shape[1] > 1 and coords:   # the rates' column ends above the inputs' panels
        axes[coords - 1, 1].tick_params(labelbottom=True)
        axes[coords - 1, 1].set_xlabel("t [s]")
    res = traj.scenario.get("metrics", {})
    verdict = "balanced" if res.get("success") else "not balanced"
    fig.suptitle(f"{traj.plant} under {traj.scenario.get('controller', {}).get('kind', '?')} — "
                 f"stop: {traj.stop_reason}, {verdict}", fontsize=10)
    _mode_legend(fig, intervals, loc="outside lower center")
    return _saved(fig, path, overwrite)


def overview(traj: Trajectory, path=None, params: Params | None = None,
             overwrite: bool = False) -> Figure:
    """Fig. 5, the link-2 phase portrait and the metrics of the run on one page."""
    _free(path, overwrite)
    fig = _new_figure((15, 10.5))
    gs = fig.add_gridspec(2, 2, width_ratios=[2.1, 1], height_ratios=[1.1, 1], left=0.055,
                          right=0.985, top=0.9, bottom=0.05, wspace=0.18, hspace=0.2)
    axes = _draw_fig5(fig, gs[:, 0], traj, params)
    pax = fig.add_subplot(gs[0, 1])
    tax = fig.add_subplot(gs[1, 1])
    _draw_phase(pax, traj, legend_ax=tax)
    tax.axis("off")
    m = _metrics.summary(traj)

    def shown(v):
        return ("never" if math.isnan(v) else f"{v:.4g}") if isinstance(v, float) else v

    rows = [f"{k:<25} {shown(m[k])}" for k in (
        "success", "stop_reason", "t_pump_end", "t_balance", "maneuvers", "drains", "max_abs_u1",
        "max_abs_u2", "max_abs_x", "max_abs_x_before_balance", "E2T", "settling_time", "duration")]
    s0 = (traj.scenario or {}).get("initial_state")
    if s0:
        rows += ["initial_state", "  (" + ", ".join(f"{v:.4g}" for v in s0) + ")"]
    tax.text(0.0, 1.0, "\n".join(rows), family="monospace", fontsize=8, va="top",
             transform=tax.transAxes)
    tax.set_title("metrics (dipc.metrics.summary)", fontsize=9, loc="left")
    fig.dipc_axes = {**axes, "phase": pax, "metrics": tax}
    return _saved(fig, path, overwrite)


__all__ = ["fig5", "phase_portrait", "energy", "overview", "save_figure", "check_figure_path",
           "mode_intervals", "link2_energy_series", "params_of", "shade_modes", "mode_color",
           "wrap_angle", "input_limits",
           "MODE_COLORS", "FORMATS"]


def replay_figure(rep, path=None, title: str = "", overwrite: bool = False) -> Figure:
    """A replay (:class:`dipc.replay.Replay`): each angle logged and predicted, and the angle
    errors over time with the tolerance band and the time the prediction stayed within it."""
    _free(path, overwrite)
    fig = _new_figure((8.0, 6.0), layout="constrained")
    axes = fig.subplots(len(rep.angles) + 1, 1, sharex=True)
    t = rep.t - rep.t[0]
    for ax, j in zip(axes, rep.angles, strict=False):
        ax.plot(t, rep.logged[:, j], color="0.2", lw=1.2, label="logged")
        ax.plot(t, rep.predicted[:, j], color="tab:red", lw=1.0, ls="--", label="replayed")
        ax.set_ylabel(f"{rep.state_names[j]} [rad]")
        ax.legend(loc="upper left", fontsize=7)
    ax = axes[-1]
    for j in rep.angles:
        ax.plot(t, rep.error[:, j], lw=1.0, label=f"{rep.state_names[j]} error")
    ax.axhspan(-rep.tol, rep.tol, color="tab:green", alpha=0.15, label=f"±{rep.tol:g} rad")
    ax.axvline(rep.within, color="tab:green", lw=1.0, ls=":")
    worst = np.abs(rep.error[:, list(rep.angles)]).max()
    ax.set_ylim(-min(worst, 20 * rep.tol) * 1.1, min(worst, 20 * rep.tol) * 1.1)
    ax.set(ylabel="predicted − logged [rad]", xlabel=f"time from {rep.t[0]:.3g} s [s]")
    ax.legend(loc="upper left", fontsize=7, ncol=3)
    fig.suptitle((title + "\n" if title else "")
                 + f"open-loop replay: within {rep.tol:g} rad for {rep.within:.3f} s", fontsize=9)
    return _saved(fig, path, overwrite)
