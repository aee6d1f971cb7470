"""Animations of a recorded run: the cart on its rail, both links, the inputs and E2 (the
DIPC); for a run of another shipped plant (the pendubot, the triple pendulum) its links, its
inputs and its mode (:class:`ChainAnimator`).

Reads only the :class:`~dipc.Trajectory` (and its recorded scenario, for the link lengths and
the rail); nothing here simulates. One frame shows the cart (a box centred at x, joint 1 at its
centre), link 1 and link 2 (from :func:`dipc.model.positions`), u1 as an arrow pushing the cart
and u2 as an arc arrow about joint 1 (counter-clockwise for u2 > 0), the rail and its limits
when finite, a bar of E2 against the E2T line, the supervisor's mode and the time; below, an
inset of u1 and u2 over the whole window (every sample, each divided by its peak) with a
cursor at the frame's time.

The braking impulses last one control period, far less than a frame: each frame therefore
draws, for each input, the sample of largest |u| since the previous frame. The arrows are to
a round scale shown in the corner (about the run's 95th percentile of |u|) and stop growing at
:data:`CAP` times it; a larger |u| is flagged in red with its value and ringed in the inset,
and the flag stays for :data:`HOLD` s of playback.

* :func:`save` — GIF (Pillow, no ffmpeg), MP4 (ffmpeg, from ``PATH`` or the ``imageio-ffmpeg``
  package) or a self-contained HTML page (frames and the 9 buttons' icons embedded: nothing is
  fetched, it plays offline); by the extension of the path. The still parts are drawn once
  and only the moving ones redrawn per frame.
* :func:`to_html` / :func:`show` — the same HTML player for a notebook (``show`` needs
  IPython: ``pip install 'dipc[notebook]'``).
* :class:`Animator`, :func:`render_frame`, :func:`frame_geometry` — one frame as pixels or as
  the coordinates of what is drawn (what the tests check against the state).

``fps`` frames per second of the output; ``speed`` the playback speed (1 = real time, 0.25 =
four times slower).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from matplotlib.patches import Rectangle

from .._util.outdir import as_path, atomic_write, check_file
from ..errors import ConfigError, DipcError, field_error
from ..model import positions
from ..params import Params
from ..trajectory import Trajectory, mode_label
from .plot import _e2t, _new_figure, _scenario_limit, link2_energy_series, mode_color, params_of

FORMATS = (".gif", ".mp4", ".html")
CART_WIDTH = 0.16
CART_HEIGHT = 0.08


def _finite_record(traj) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(states, times, finite-row mask, index of the last finite row at or before each sample)
    of a run to draw, with a one-line error for anything that cannot be drawn."""
    if not isinstance(traj, Trajectory):
        raise field_error(ConfigError, "traj", type(traj).__name__, "a dipc.Trajectory")
    if not len(traj):
        raise field_error(ConfigError, "traj", "empty", "a trajectory with samples")
    s = np.asarray(traj.states, dtype=float)
    ok = np.all(np.isfinite(s), axis=1)
    if not ok.any():
        raise field_error(ConfigError, "traj", "no finite state", "a trajectory with a finite state")
    last_ok = np.maximum.accumulate(np.where(ok, np.arange(len(s)), -1))
    last_ok[last_ok < 0] = int(np.argmax(ok))
    return s, np.asarray(traj.t, dtype=float), ok, last_ok


def _frame_index(i, n: int) -> int:
    """A sample index (negative counts from the end), or a one-line error."""
    i = int(i)
    if i < 0:
        i += n
    if not 0 <= i < n:
        raise field_error(ConfigError, "frame", i, f"a sample index in [0, {n - 1}]")
    return i


def _u_scale(u: np.ndarray) -> float:
    """The arrows' scale: the smallest 1, 2 or 5 × 10^k at or above the 95th percentile of the
    nonzero |u| (a round scale for a legend; 1 for none)."""
    a = np.abs(u[np.isfinite(u)])
    v = float(np.percentile(a[a > 0], 95)) if np.any(a > 0) else math.nan
    if not (math.isfinite(v) and v > 0):
        return 1.0
    k = math.floor(math.log10(v))
    return next((m * 10.0**k for m in (1.0, 2.0, 5.0, 10.0) if m * 10.0**k >= v * (1 - 1e-12)),
                10.0 ** (k + 1))


#: An input arrow grows linearly up to CAP times its scale; a larger |u| (an impulse) is drawn
#: at that length and flagged: red, with its value, held for HOLD seconds of playback.
CAP = 2.0
HOLD = 0.5
#: The torque arc: radius [m] about joint 1 and the angle it sweeps per scale unit [rad].
ARC_RADIUS = 0.11
ARC_PER_SCALE = math.pi / 2
FLASH_COLOR = "#e41a1c"
U1_COLOR, U2_COLOR = "#ff7f0e", "#9467bd"
_U1_ARROW = dict(arrowstyle="-|>", lw=2.0, mutation_scale=14, shrinkA=0, shrinkB=0, color=U1_COLOR)


def _arc(center, radius, a0, a1, n: int = 25) -> np.ndarray:
    ang = np.linspace(a0, a1, n)
    return np.column_stack([center[0] + radius * np.cos(ang), center[1] + radius * np.sin(ang)])


def _scene_view(ax, xlim, ylim) -> tuple:
    """Set up a scene's axes (metres, equal aspect) showing ``ylim`` and at least ``xlim``,
    widened to fill the axes box (more rail, no empty margins); returns the x limits set."""
    fw, fh = ax.figure.get_size_inches()
    box = ax.get_position()
    width = (ylim[1] - ylim[0]) * (box.width * fw) / (box.height * fh)
    if width > xlim[1] - xlim[0]:
        mid = 0.5 * (xlim[0] + xlim[1])
        xlim = (mid - width / 2, mid + width / 2)
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", adjustable="box")
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]", fontsize=8, labelpad=1)
    ax.grid(alpha=0.25, lw=0.5)
    return xlim


def _head_angle(end_angle: float, sweep: float) -> float:
    """Rotation [deg] of a triangle marker (tip up at 0) pointing along an arc at its end."""
    return math.degrees(end_angle) if sweep > 0 else math.degrees(end_angle) - 180.0


class Animator:
    """The drawing of one run: a figure whose artists :meth:`update` moves to sample ``i``.

    ``fig`` the matplotlib figure, ``ax`` the scene (metres, equal aspect), ``uax`` the inset of
    u1 and u2 over time (each divided by its peak, a cursor at the frame's time), ``eax`` the E2
    bar. :meth:`geometry` reads back what is drawn; :meth:`render` gives the RGB pixels;
    :meth:`frames` renders a sequence fast (only the moving artists are redrawn).
    """

    def __init__(self, traj: Trajectory, params: Params | None = None, figsize=(8.0, 5.4),
                 dpi: int = 100, arrow_length: float = 0.2, speed: float = 1.0,
                 window: tuple[float, float] | None = None):
        s = _open(self, traj, figsize, dpi, speed, window, (0.06, 0.80, 0.67))
        self.params = params_of(traj, params)
        self.arrow_length = float(arrow_length)
        pos = positions(self.params, s[self._ok])
        self._pos = {k: np.full((len(s), 2), np.nan) for k in pos}
        for k, v in pos.items():
            self._pos[k][self._ok] = v
        self._e2 = link2_energy_series(traj, self.params)
        self.e2t = _e2t(traj, self.params)
        #: the arrows' scale (N, N·m): an arrow of ``arrow_length`` m / a quarter turn
        self.u_scale = (_u_scale(self._u[:, 0]), _u_scale(self._u[:, 1]))
        # the impulses: samples beyond the arrows' cap, flagged (and held) when drawn
        self._impulses = [np.nonzero(np.abs(self._u[:, j]) > CAP * self.u_scale[j])[0]
                          for j in range(2)]
        self.rail = _scenario_limit(traj, "rail", ("sim",))
        self.reach = self.params.l1 + self.params.l2
        self.eax = self.fig.add_axes((0.91, 0.36, 0.03, 0.55))
        self._setup_scene(s)
        self._setup_inputs()
        self._setup_energy()
        self._moving = [self.cart, self.link1, self.link2, self.joints, self.u1_arrow,
                        self.u2_arc, self.u2_head, self.u1_flash, self.u2_flash, self.e2_bar,
                        self.time_text, self.mode_text, self.u_text, self.cursor, self.peak_marks]
        self.update(0)

    # -- static parts
    def _setup_scene(self, s: np.ndarray) -> None:
        ax, r = self.ax, self.reach
        xs = s[self._ok, 0]
        lo, hi = float(xs.min()), float(xs.max())
        if math.isfinite(self.rail):
            lo, hi = min(lo, -self.rail), max(hi, self.rail)
        self.follow = (hi - lo) > 6 * r
        self._half_width = r + 0.35
        if self.follow:
            xlim = (-self._half_width, self._half_width)
        else:
            xlim = (lo - r - 0.1, hi + r + 0.1)
            if xlim[1] - xlim[0] < 2 * self._half_width:
                mid = 0.5 * (lo + hi)
                xlim = (mid - self._half_width, mid + self._half_width)
        ylim = (-r - 0.15, r + 0.12)
        xlim = _scene_view(ax, xlim, ylim)
        self._half_width = max(self._half_width, 0.5 * (xlim[1] - xlim[0]))
        rail_y = -CART_HEIGHT / 2 - 0.012
        end = self.rail if math.isfinite(self.rail) else 1e3   # no limit: far beyond any view
        self.rail_line, = ax.plot([-end, end], [rail_y, rail_y], color="0.35", lw=2.5,
                                  zorder=1, solid_capstyle="butt")
        self.rail_limits = [ax.plot([xr, xr], [rail_y - 0.05, rail_y + 0.12], color="C3", lw=3,
                                    zorder=1)[0]
                            for xr in ((-end, end) if math.isfinite(self.rail) else ())]
        self.cart = Rectangle((0, 0), CART_WIDTH, CART_HEIGHT, facecolor="#1f77b4",
                              edgecolor="#0b3d66", lw=1.2, zorder=3)
        ax.add_patch(self.cart)
        self.link1, = ax.plot([], [], color="#2ca02c", lw=5, solid_capstyle="round", zorder=4)
        self.link2, = ax.plot([], [], color="#d62728", lw=4, solid_capstyle="round", zorder=5)
        self.joints, = ax.plot([], [], "o", color="k", ms=4, zorder=6)
        self.u1_arrow = ax.annotate("", xy=(0, 0), xytext=(0, 0), zorder=7, arrowprops=_U1_ARROW)
        self.u2_arc, = ax.plot([], [], color=U2_COLOR, lw=2.0, zorder=7, solid_capstyle="butt")
        self.u2_head, = ax.plot([], [], ls="none", color=U2_COLOR, ms=7, zorder=7)
        flash = dict(fontsize=8, color="w", fontweight="bold", zorder=8, va="center",
                     bbox=dict(boxstyle="round,pad=0.2", fc=FLASH_COLOR, ec="none"))
        self.u1_flash, self.u2_flash = (ax.text(0, 0, "", ha="center", **flash) for _ in range(2))
        self.time_text, self.mode_text, self.u_text = _scene_texts(ax)
        self._arrow_legend(xlim, ylim)

    def _arrow_legend(self, xlim, ylim) -> None:
        """The arrows' scale, drawn at the scene's scale in its upper left corner."""
        ax = self.ax
        fx, fy = 1.0 / (xlim[1] - xlim[0]), 1.0 / (ylim[1] - ylim[0])  # axes fraction per metre
        x0, y1, y2 = 0.012, 0.86, 0.73
        L = self.arrow_length * fx
        self.legend_u1 = ax.annotate("", xy=(x0 + L, y1), xytext=(x0, y1), xycoords="axes fraction",
                                     textcoords="axes fraction", zorder=7, arrowprops=_U1_ARROW)
        ax.text(x0 + L + 0.01, y1, f"u1: {self.u_scale[0]:g} N", transform=ax.transAxes,
                va="center", fontsize=7)
        end = ARC_PER_SCALE / 2   # the scale's arc about (x0, y2), in axes fractions
        pts = _arc((0.0, 0.0), ARC_RADIUS, -end, end) * (fx, fy) + (x0, y2)
        ax.plot(pts[:, 0], pts[:, 1], color=U2_COLOR, lw=2.0, transform=ax.transAxes)
        ax.plot(pts[-1:, 0], pts[-1:, 1], ls="none", marker=(3, 0, _head_angle(end, 1.0)), ms=7,
                color=U2_COLOR, transform=ax.transAxes)
        ax.text(x0 + L + 0.01, y2, f"u2: {self.u_scale[1]:g} N·m", transform=ax.transAxes,
                va="center", fontsize=7)
        ax.text(x0, y2 - 0.075, f"arrows: largest |u| since the last frame;\n"
                f"beyond {CAP:g}× the scale: red, with its value", transform=ax.transAxes,
                va="top", fontsize=6, color="0.3")

    def _setup_inputs(self) -> None:
        uax, t = self.uax, self._t
        t0, t1 = self.window
        a, b = np.searchsorted(t, t0, "left"), np.searchsorted(t, t1, "right")
        a, b = max(a - 1, 0), min(b + 1, len(t))
        self.u_peak = []
        for j, (color, unit) in enumerate(((U1_COLOR, "N"), (U2_COLOR, "N·m"))):
            seg = self._u[a:b, j]
            peak = float(np.max(np.abs(seg))) if seg.size else 0.0
            self.u_peak.append(peak)
            uax.plot(t[a:b], seg / (peak if peak > 0 else 1.0), color=color, lw=0.9,
                     label=f"u{j + 1} ÷ {peak:.4g} {unit}")
        uax.set(xlim=(t0, t1), ylim=(-1.2, 1.2), yticks=[-1, 0, 1])
        uax.tick_params(labelsize=7, pad=1)
        uax.set_xlabel("t [s]", fontsize=8, labelpad=1)
        uax.grid(alpha=0.25, lw=0.5)
        uax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.05), frameon=False,
                   borderaxespad=0.0, handlelength=1.2, title="every sample,\neach ÷ its peak;\n"
                   "black line: now", title_fontsize=6.5, alignment="left")
        self.cursor = uax.axvline(t0, color="k", lw=1.0)
        self.peak_marks, = uax.plot([], [], "o", ms=6, mfc="none", mec=FLASH_COLOR, mew=1.5)

    def _setup_energy(self) -> None:
        eax, e2t = self.eax, self.e2t
        e = self._e2[np.isfinite(self._e2)]
        lo = min(0.0, float(e.min()) if e.size else 0.0, -0.05 * e2t)
        hi = max(1.15 * e2t, float(e.max()) * 1.05 if e.size else e2t)
        eax.set(xlim=(0, 1), ylim=(lo, hi), xticks=[])
        eax.tick_params(labelsize=7)
        eax.set_title("E2 [J]", fontsize=8)
        eax.axhline(0.0, color="0.5", lw=0.6)
        self.e2t_line = eax.axhline(e2t, color="C2", ls="--", lw=1.5)
        eax.text(1.05, e2t, "E2T", transform=eax.get_yaxis_transform(), va="center",
                 fontsize=7, color="C2")
        self.e2_bar = Rectangle((0.15, 0), 0.7, 0, facecolor="k", alpha=0.75)
        eax.add_patch(self.e2_bar)

    # -- the moving parts
    def _held(self, j: int, lo: int, i: int) -> int | None:
        """The largest impulse of u_j drawn by this frame or by the last HOLD s of playback."""
        imp = self._impulses[j]
        if not imp.size:
            return None
        first = min(lo, int(np.searchsorted(self._t, self._t[i] - HOLD * self.speed - 1e-12)))
        sel = imp[(imp >= first) & (imp <= i)]
        if not sel.size:
            return None
        return int(sel[np.argmax(np.abs(self._u[sel, j]))])

    def update(self, i: int, since: int | None = None):
        """Move every artist to sample ``i`` (the last finite state if that one is not).

        The input arrows and values show, for each input, the sample of largest |u| among
        ``since`` … ``i`` (the samples since the previous frame; default: ``i`` alone), so that a
        one-sample impulse between two frames is still drawn.
        """
        i = _frame_index(i, len(self.traj))
        lo = i if since is None else min(max(int(since), 0), i)
        self.index = i
        j = int(self._last_ok[i])
        cart, j2, tip = (self._pos[k][j] for k in ("cart", "joint2", "tip"))
        x = float(cart[0])
        if self.follow:
            self.ax.set_xlim(x - self._half_width, x + self._half_width)
        self.cart.set_xy((x - CART_WIDTH / 2, cart[1] - CART_HEIGHT / 2))
        self.link1.set_data([cart[0], j2[0]], [cart[1], j2[1]])
        self.link2.set_data([j2[0], tip[0]], [j2[1], tip[1]])
        self.joints.set_data([cart[0], j2[0]], [cart[1], j2[1]])
        self._draw_inputs(x, cart, j, lo, i)
        self._draw_flashes(x, cart, lo, i)
        self.cursor.set_xdata([self._t[i], self._t[i]])
        self._draw_texts(i, j)
        return tuple(self._moving)

    def _draw_inputs(self, x: float, cart, j: int, lo: int, i: int) -> None:
        """The input arrows: u1's pushing the cart, u2's arc about joint 1 (of the largest
        |u| among samples ``lo`` … ``i``; the links at the finite sample ``j``)."""
        seg = np.abs(self._u[lo:i + 1])   # each input's sample of largest |u| (the latest on a tie)
        k1, k2 = lo + len(seg) - 1 - np.argmax(seg[::-1], axis=0)
        self._u1, self._u2 = float(self._u[k1, 0]), float(self._u[k2, 1])
        # u1: a horizontal arrow pushing the cart
        l1 = self.arrow_length * float(np.clip(self._u1 / self.u_scale[0], -CAP, CAP))
        base1 = (x + math.copysign(CART_WIDTH / 2, l1), float(cart[1]))
        self.u1_arrow.xy = (base1[0] + l1, base1[1])
        self.u1_arrow.set_position(base1)
        self.u1_arrow.set_visible(abs(l1) > 1e-4)
        # u2: an arc about joint 1, centred on link 1, counter-clockwise for u2 > 0
        th1 = float(self.traj.states[j, 2])
        sweep = ARC_PER_SCALE * float(np.clip(self._u2 / self.u_scale[1], -CAP, CAP))
        drawn = abs(sweep) > math.radians(2)
        a1 = th1 + sweep / 2
        pts = _arc(cart, ARC_RADIUS, th1 - sweep / 2, a1) if drawn else np.empty((0, 2))
        self.u2_arc.set_data(pts[:, 0], pts[:, 1])
        self.u2_head.set_data(pts[-1:, 0], pts[-1:, 1])   # the head at the arc's end
        if drawn:
            self.u2_head.set_marker((3, 0, _head_angle(a1, sweep)))
        for artist in (self.u2_arc, self.u2_head):
            artist.set_visible(drawn)

    def _draw_flashes(self, x: float, cart, lo: int, i: int) -> None:
        """Impulses beyond the cap: their value, held for HOLD s of playback."""
        held = [self._held(j, lo, i) for j in range(2)]
        self._flash = tuple(None if h is None else float(self._u[h, j]) for j, h in enumerate(held))
        # (x offset on the side the input pushes, y): u1's beside its arrow's cap, u2's below
        # the cart
        y = float(cart[1])
        spots = ((CART_WIDTH / 2 + CAP * self.arrow_length, y + 0.07),
                 (0.0, y - CART_HEIGHT / 2 - 0.1))
        for j, (text, unit) in enumerate(((self.u1_flash, "N"), (self.u2_flash, "N·m"))):
            v = self._flash[j]
            text.set_visible(v is not None)
            if v is not None:
                text.set_position((x + math.copysign(spots[j][0], v), spots[j][1]))
                text.set_text(f"u{j + 1} {v:+.4g} {unit}")
        marks = [(self._t[h], self._flash[j] / (self.u_peak[j] or 1.0))
                 for j, h in enumerate(held) if h is not None]
        self.peak_marks.set_data([m[0] for m in marks], [m[1] for m in marks])

    def _draw_texts(self, i: int, j: int) -> None:
        """The energy bar, the time, the mode and the input values at sample ``i``."""
        e2 = float(self._e2[j])
        self.e2_bar.set_height(e2 if math.isfinite(e2) else 0.0)
        self.e2_bar.set_facecolor("C2" if abs(e2 - self.e2t) <= 0.02 * abs(self.e2t) else "k")
        _show_time_and_mode(self, i)

        def show(v, w):
            return f"{v:{w}.2f}" if math.isfinite(v) else "—".rjust(w)

        u1, u2 = (v if math.isfinite(r) else math.nan   # a recorded input not finite: —
                  for v, r in zip((self._u1, self._u2), self.traj.inputs[i], strict=True))
        self.u_text.set_text(f"u1 = {show(u1, 8)} N    u2 = {show(u2, 7)} N·m    "
                             f"E2 = {e2:.4f} J")

    def mode_name(self, i: int) -> str:
        return mode_label(self.traj.mode_names, self.traj.modes[i])

    def geometry(self) -> dict:
        """What is drawn now, read back from the artists (scene coordinates, metres).

        ``u1``/``u2`` the input values the frame draws (the largest |u| since the previous
        frame), ``u1_flash``/``u2_flash`` the impulse flagged in red (None when none),
        ``u2_arc`` the torque arc's points (from its tail to its head; None when not drawn).
        """
        cx, cy = self.cart.get_xy()
        w, h = self.cart.get_width(), self.cart.get_height()
        return {"index": self.index, "t": float(self.traj.t[self.index]),
                "cart_center": np.array([cx + w / 2, cy + h / 2]), "cart_size": (w, h),
                "link1": np.column_stack(self.link1.get_data()),
                "link2": np.column_stack(self.link2.get_data()),
                "u1": self._u1, "u2": self._u2,
                "u1_arrow": np.array([self.u1_arrow.xyann, self.u1_arrow.xy], dtype=float)
                if self.u1_arrow.get_visible() else None,
                "u2_arc": np.column_stack(self.u2_arc.get_data()) if self.u2_arc.get_visible()
                else None,
                "u1_flash": self._flash[0], "u2_flash": self._flash[1],
                "u_scale": self.u_scale, "cursor_t": float(self.cursor.get_xdata()[0]),
                "E2_bar": float(self.e2_bar.get_height()), "E2T": float(self.e2t_line.get_ydata()[0]),
                "rail_limits": [float(ln.get_xdata()[0]) for ln in self.rail_limits],
                "mode_text": self.mode_text.get_text(), "time_text": self.time_text.get_text(),
                "u_text": self.u_text.get_text(), "xlim": self.ax.get_xlim()}

    def render(self) -> np.ndarray:
        """The current frame as an (H, W, 3) uint8 RGB array."""
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def frames(self, indices, progress=None):
        """Render samples ``indices`` in turn as (H, W, 3) uint8 arrays (a generator).

        Each frame draws the largest inputs since the previous one (:meth:`update`'s ``since``);
        the still parts are drawn once (unless the view follows the cart).
        ``progress(done, total)`` is called after each frame.
        """
        indices = [int(k) for k in indices]
        canvas = self.fig.canvas
        moving = sorted(self._moving, key=lambda a: a.get_zorder())
        for a in moving:
            a.set_animated(True)
        try:
            background = prev = None
            for k, i in enumerate(indices):
                self.update(i, since=i if prev is None or prev >= i else prev + 1)
                prev = i
                if self.follow or background is None:
                    canvas.draw()
                    if not self.follow:
                        background = canvas.copy_from_bbox(self.fig.bbox)
                else:
                    canvas.restore_region(background)
                for a in moving:
                    if a.get_visible():
                        a.axes.draw_artist(a)
                yield np.asarray(canvas.buffer_rgba())[..., :3].copy()
                if progress is not None:
                    progress(k + 1, len(indices))
        finally:
            for a in moving:
                a.set_animated(False)

    def to_pixels(self, x: float, y: float) -> tuple[float, float]:
        """Scene point (metres) → (column, row) in :meth:`render`'s array (row 0 at the top)."""
        self.fig.canvas.draw()
        px, py = self.ax.transData.transform((x, y))
        height = self.fig.canvas.get_width_height()[1]
        return float(px), float(height - py)


def render_frame(traj: Trajectory, i: int, params: Params | None = None, **kw) -> np.ndarray:
    """Sample ``i`` of ``traj`` drawn as an (H, W, 3) uint8 RGB array."""
    a = Animator(traj, params, **kw)
    a.update(i)
    return a.render()


def frame_geometry(traj: Trajectory, i: int, params: Params | None = None,
                   since: int | None = None) -> dict:
    """What frame ``i`` draws: cart centre, link end points, inputs, E2 bar, texts."""
    a = Animator(traj, params)
    a.update(i, since)
    return a.geometry()


# --------------------------------------------------------------------------- whole animations

def _check_playback(fps, speed) -> tuple[float, float]:
    try:
        fps, speed = float(fps), float(speed)
    except (TypeError, ValueError):
        raise field_error(ConfigError, "fps/speed", (fps, speed), "numbers") from None
    if not (math.isfinite(fps) and 1 <= fps <= 120):
        raise field_error(ConfigError, "fps", fps, "between 1 and 120 frames per second")
    if not (math.isfinite(speed) and 1e-3 <= speed <= 1e3):
        raise field_error(ConfigError, "speed", speed,
                          "between 0.001 and 1000 (1 = real time, 0.25 = four times slower)")
    return fps, speed


def frame_indices(traj: Trajectory, fps: float = 25, speed: float = 1.0,
                  start: float | None = None, end: float | None = None) -> np.ndarray:
    """Sample indices shown by an animation: one frame every ``speed / fps`` seconds of run."""
    fps, speed = _check_playback(fps, speed)
    t = np.asarray(traj.t, dtype=float)
    t0 = t[0] if start is None else max(float(start), t[0])
    t1 = t[-1] if end is None else min(float(end), t[-1])
    if not t1 >= t0:
        raise field_error(ConfigError, "start/end", (start, end),
                          f"a window inside the run [{t[0]:g}, {t[-1]:g}] s with start < end")
    step = speed / fps
    times = t0 + step * np.arange(int(math.floor((t1 - t0) / step + 1e-9)) + 1)
    return np.clip(np.searchsorted(t, times - 1e-12), 0, len(t) - 1)


def _animator(traj, fps, speed, params, start, end, dpi):
    """The DIPC's :class:`Animator` (its arrows and E2 bar), or :class:`ChainAnimator` for a
    run of another plant."""
    chain = getattr(traj, "plant", "dipc") != "dipc"
    if chain:   # what cannot be drawn at all before what is asked of the drawing
        _shipped_chain(traj)
    idx = frame_indices(traj, fps, speed, start, end)
    window = (float(traj.t[idx[0]]), float(traj.t[idx[-1]]))
    if chain:
        return ChainAnimator(traj, dpi=_check_dpi(dpi), speed=speed, window=window), idx
    return Animator(traj, params, dpi=_check_dpi(dpi), speed=speed, window=window), idx


def animation(traj: Trajectory, fps: float = 25, speed: float = 1.0, params: Params | None = None,
              start: float | None = None, end: float | None = None, dpi: int = 100):
    """A :class:`matplotlib.animation.FuncAnimation` of the run (``.animator`` is attached)."""
    from matplotlib.animation import FuncAnimation

    anim_obj, idx = _animator(traj, fps, speed, params, start, end, dpi)

    def step(k):
        i, prev = int(idx[k]), int(idx[k - 1]) if k else None
        return anim_obj.update(i, since=i if prev is None or prev >= i else prev + 1)

    anim = FuncAnimation(anim_obj.fig, step, frames=len(idx), interval=1000.0 / fps,
                         blit=False, repeat=True, cache_frame_data=False)
    anim.animator = anim_obj
    anim.n_frames = len(idx)
    return anim


def find_ffmpeg() -> str | None:
    """An ffmpeg executable: on ``PATH``, else the one the ``imageio-ffmpeg`` package ships."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - no package, or one with no binary for this platform
        return None


MP4_HELP = ("MP4 needs ffmpeg, which was not found: install it with 'pip install imageio-ffmpeg' "
            "or 'apt-get install ffmpeg' (or write a .gif or .html instead, which need nothing)")


def check_output(path, overwrite: bool = False) -> Path:
    """Refuse an unsupported extension, an MP4 without ffmpeg, or an existing file (unless
    ``overwrite=True``), before any frame is drawn."""
    path = as_path(path, "output")
    ext = path.suffix.lower()
    if ext not in FORMATS:
        raise field_error(ConfigError, "output", str(path),
                          "a file name ending in .gif, .mp4 or .html")
    if ext == ".mp4" and find_ffmpeg() is None:
        raise DipcError(MP4_HELP)
    return check_file(path, overwrite, field="output")


#: Default resolution by format: GIF and HTML hold every frame as an image, so less.
DEFAULT_DPI = {".gif": 80, ".html": 80, ".mp4": 100}


def _check_dpi(dpi) -> int:
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or not 20 <= dpi <= 400:
        raise field_error(ConfigError, "dpi", dpi, "a whole number from 20 to 400")
    return int(dpi)


def _palette(first: np.ndarray):
    """One 256-colour palette for every frame: the first frame's colours and every mode's and
    highlight's (which may appear only later)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    from .plot import MODE_COLORS

    colours = [*MODE_COLORS.values(), FLASH_COLOR, "C2", "k", "w", U1_COLOR, U2_COLOR]
    swatch = np.repeat(np.repeat(np.array([[to_rgb(c) for c in colours]]) * 255, 24, 0), 24, 1)
    sheet = np.zeros((first.shape[0] + 24, max(first.shape[1], swatch.shape[1]), 3), np.uint8)
    sheet[:first.shape[0], :first.shape[1]] = first
    sheet[first.shape[0]:, :swatch.shape[1]] = swatch.round().astype(np.uint8)
    return Image.fromarray(sheet).quantize(256, method=Image.Quantize.FASTOCTREE)


def _indexed(frames):
    """The frames as palette images (one shared palette, no dithering: flat colours stay flat)."""
    from PIL import Image

    pal = None
    for rgb in frames:
        if pal is None:
            pal = _palette(rgb)
        yield Image.fromarray(rgb).quantize(palette=pal, dither=Image.Dither.NONE)


def _write_mp4(path: Path, frames, fps: float) -> None:
    import subprocess

    proc = None
    try:
        for rgb in frames:
            if proc is None:
                h, w = rgb.shape[:2]
                cmd = [find_ffmpeg(), "-y", "-loglevel", "error", "-f", "rawvideo",
                       "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-",
                       "-vcodec", "h264", "-pix_fmt", "yuv420p",
                       "-vf", "scale=trunc(iw/2)*2:trunc(ih/2)*2", "-f", "mp4", str(path)]
                proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
            try:
                proc.stdin.write(rgb.tobytes())
            except BrokenPipeError:
                break
        err = proc.communicate()[1] if proc is not None else b""
        if proc is None or proc.returncode != 0:
            msg = err.decode(errors="replace").strip().splitlines()
            raise DipcError("ffmpeg could not write the MP4: "
                            + (msg[-1] if msg else f"exit status {proc and proc.returncode}"))
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()


_ICONS = {  # 9 buttons, drawn as inline SVG (no icon font, nothing fetched)
    "first": ("first frame", "M2 3h2v14H2zM11 3v14L4 10zM18 3v14l-7-7z"),
    "prev": ("previous frame", "M4 3h2v14H4zM16 3v14L7 10z"),
    "reverse": ("play backwards", "M16 3v14L4 10z"),
    "pause": ("pause", "M5 3h4v14H5zM11 3h4v14h-4z"),
    "play": ("play", "M4 3v14l12-7z"),
    "next": ("next frame", "M14 3h2v14h-2zM4 3v14l9-7z"),
    "last": ("last frame", "M16 3h2v14h-2zM9 3v14l7-7zM2 3v14l7-7z"),
    "slower": ("slower", "M3 9h14v2H3z"),
    "faster": ("faster", "M9 3h2v6h6v2h-6v6H9v-6H3V9h6z"),
}

_PLAYER_CSS = """
.dipc-player{font:13px sans-serif;color:#1a1a1a;display:inline-block;margin:0}
.dipc-player img{display:block;margin:0}
.dipc-player .controls{height:36px;display:flex;align-items:center;gap:4px;padding:0 4px}
.dipc-player button{width:30px;height:28px;padding:0;border:1px solid #bbb;border-radius:4px;
 background:#f4f4f4;color:#1a1a1a;cursor:pointer;display:inline-flex;align-items:center;
 justify-content:center}
.dipc-player button:hover{background:#e2e2e2}
.dipc-player button svg{width:18px;height:18px;fill:currentColor}
.dipc-player .row{display:flex;align-items:center;gap:8px;padding:2px 4px}
.dipc-player input[type=range]{flex:1}
"""

_PLAYER_JS = """
(function(){
const root=document.getElementById(%(id)s), frames=%(frames)s, times=%(times)s, n=frames.length;
const img=root.querySelector('img'), slider=root.querySelector('input[type=range]');
const label=root.querySelector('.label'), loop=root.querySelector('input[type=checkbox]');
let i=0, dir=0, delay=%(delay)s, timer=null;
function show(k){i=Math.max(0,Math.min(n-1,k)); img.src=frames[i]; slider.value=i;
 root.dataset.frame=i; label.textContent='frame '+(i+1)+'/'+n+'  t = '+times[i].toFixed(3)+' s';}
function tick(){let k=i+dir; if(k<0||k>=n){if(loop.checked){k=(k+n)%%n;}else{stop();return;}}
 show(k);}
function start(){clearInterval(timer); timer=setInterval(tick,delay);}
function play(d){dir=d; root.dataset.playing=d; start();}
function stop(){clearInterval(timer); timer=null; dir=0; root.dataset.playing=0;}
function speed(f){delay=Math.min(2000,Math.max(5,delay*f)); root.dataset.delay=delay;
 if(timer)start();}
const act={first:()=>{stop();show(0);}, prev:()=>{stop();show(i-1);}, reverse:()=>play(-1),
 pause:stop, play:()=>play(1), next:()=>{stop();show(i+1);}, last:()=>{stop();show(n-1);},
 slower:()=>speed(1.5), faster:()=>speed(1/1.5)};
root.querySelectorAll('button').forEach(b=>b.addEventListener('click',act[b.dataset.act]));
slider.addEventListener('input',()=>{stop();show(parseInt(slider.value));});
show(0);
if(location.hash==='#play')play(1);
})();
"""


def _player(images_b64: list[str], times: list[float], fps: float, uid: str) -> str:
    """An HTML player of PNG frames: 9 buttons (inline SVG), a slider, a loop switch.

    The page needs nothing from the network; opened with ``#play`` at the end of its address
    it starts playing by itself."""
    import html
    import json

    buttons = "".join(
        f'<button type="button" data-act="{k}" title="{t}" aria-label="{t}">'
        f'<svg viewBox="0 0 20 20" aria-hidden="true"><path d="{d}"/></svg></button>'
        for k, (t, d) in _ICONS.items())
    js = _PLAYER_JS % {"id": json.dumps(uid),
                       "frames": "[" + ",".join(f'"data:image/png;base64,{b}"'
                                                for b in images_b64) + "]",
                       "times": json.dumps([round(t, 6) for t in times]),
                       "delay": f"{1000.0 / fps:.6g}"}
    return (f"<style>{_PLAYER_CSS}</style>\n"
            f'<div class="animation dipc-player" id="{html.escape(uid)}" data-frame="0" '
            f'data-playing="0" data-frames="{len(images_b64)}">\n<img alt="animation frame">\n'
            f'<div class="controls">{buttons}'
            f'<label><input type="checkbox" checked> loop</label></div>\n'
            f'<div class="row"><input type="range" min="0" max="{len(images_b64) - 1}" '
            f'value="0" aria-label="frame"><span class="label"></span></div>\n</div>\n'
            f"<script>{js}</script>\n")


def _html(traj, fps, speed, params, start, end, dpi, progress=None, page=True) -> str:
    import base64
    import io
    import secrets

    a, idx = _animator(traj, fps, speed, params, start, end, dpi)
    encoded = []
    for im in _indexed(a.frames(idx, progress)):
        buf = io.BytesIO()
        im.save(buf, format="PNG")
        encoded.append(base64.b64encode(buf.getvalue()).decode("ascii"))
    body = _player(encoded, [float(traj.t[i]) for i in idx], fps,
                   "dipc-anim-" + secrets.token_hex(4))
    if not page:
        return body
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>dipc animation</title><style>body{margin:0}</style></head>\n<body>\n"
            + body + "</body></html>\n")


def to_html(traj: Trajectory, fps: float = 25, speed: float = 1.0, params: Params | None = None,
            start: float | None = None, end: float | None = None, dpi: int = 80,
            page: bool = True) -> str:
    """The animation as one self-contained HTML page with player controls.

    Frames are embedded PNGs and the 9 buttons inline SVG: nothing is fetched, it plays
    offline. ``page=False`` gives the player alone (for a notebook cell)."""
    fps, speed = _check_playback(fps, speed)
    return _html(traj, fps, speed, params, start, end, dpi, page=page)


NOTEBOOK_HELP = ("dipc.animate.show needs IPython, which is not installed: "
                 "pip install 'dipc[notebook]' (or write an .html file with dipc.animate.save)")


def show(traj: Trajectory, **kw):
    """In a notebook: ``dipc.animate.show(traj)`` displays the animation (IPython HTML)."""
    try:
        from IPython.display import HTML
    except ImportError:
        raise DipcError(NOTEBOOK_HELP) from None
    return HTML(to_html(traj, page=False, **kw))


def save(traj: Trajectory, path, fps: float = 25, speed: float = 1.0,
         params: Params | None = None, start: float | None = None, end: float | None = None,
         dpi: int | None = None, overwrite: bool = False, progress=None) -> Path:
    """Write the animation to ``path``: ``.gif`` (Pillow), ``.mp4`` (ffmpeg) or ``.html``.

    Refuses an existing file unless ``overwrite``; everything is checked before any frame is
    drawn, and the file appears only when complete. ``dpi`` defaults to :data:`DEFAULT_DPI` of
    the format. ``progress(done, total)`` is called per frame.
    """
    path = check_output(path, overwrite)
    fps, speed = _check_playback(fps, speed)
    ext = path.suffix.lower()
    dpi = _check_dpi(DEFAULT_DPI[ext] if dpi is None else dpi)
    frame_indices(traj, fps, speed, start, end)  # the window, before any file is touched
    # the writers choose the format by the extension: the temporary name keeps it
    with atomic_write(path, overwrite, keep_suffix=True, field="output") as tmp:
        if ext == ".html":
            tmp.write_text(_html(traj, fps, speed, params, start, end, dpi, progress),
                           encoding="utf-8")
        else:
            a, idx = _animator(traj, fps, speed, params, start, end, dpi)
            if ext == ".mp4":
                _write_mp4(tmp, a.frames(idx, progress), fps)
            else:   # the first frame, and the others appended
                images = _indexed(a.frames(idx, progress))
                next(images).save(tmp, format="GIF", save_all=True, append_images=images, loop=0,
                                  duration=1000.0 / fps)
    return path


# --------------------------------------------------------------------------- any planar chain

#: the links' colours of :class:`ChainAnimator` (link 1, 2, 3, …; repeated beyond)
LINK_COLORS = ("#2ca02c", "#9467bd", "#d62728", "#8c564b", "#e377c2")


def chain_positions(plant_name: str, params: dict, states) -> np.ndarray:
    """(samples, n + 1, 2) joint positions of a shipped chain (``dipc.plants.chain``): the base
    (the cart's point (x, 0), or the fixed pivot (0, 0)), then each link's tip, by the chains'
    conventions (θ1 from +X, every later θi relative to the link below): the plant's own
    ``positions`` kernel (:meth:`dipc.core.plant.Plant.positions`), sample by sample."""
    from ..core.registry import plant as registered_plant

    pl = registered_plant(plant_name)
    p = pl.params.replace(**{f: float(params[f]) for f in pl.param_fields})
    s = np.atleast_2d(np.asarray(states, dtype=float))
    return np.array([pl.positions(row, p) for row in s]).reshape(len(s), -1, 2)


def _scene_texts(ax) -> tuple:
    """The scene's texts: the time (upper left), the mode (upper right), the inputs (lower
    left)."""
    return (ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9,
                    family="monospace"),
            ax.text(0.99, 0.98, "", transform=ax.transAxes, va="top", ha="right", fontsize=9,
                    bbox=dict(boxstyle="round", fc="w", ec="0.6")),
            ax.text(0.01, 0.02, "", transform=ax.transAxes, va="bottom", fontsize=8,
                    family="monospace"))


def _show_time_and_mode(anim, i: int) -> None:
    """An animator's time and mode texts at sample ``i`` (the stop reason at the last sample
    of a run that stopped early)."""
    traj = anim.traj
    speed = "" if anim.speed == 1.0 else f"  (×{anim.speed:g} speed)"
    anim.time_text.set_text(f"t = {float(traj.t[i]):6.3f} s{speed}")
    mode = anim.mode_name(i)
    stopped = i == len(traj) - 1 and traj.stop_reason != "duration"
    anim.mode_text.set_text(f"stopped: {traj.stop_reason}" if stopped else f"mode: {mode}")
    anim.mode_text.get_bbox_patch().set_facecolor(mode_color(mode))


def _open(anim, traj, figsize, dpi: int, speed: float, window, box) -> np.ndarray:
    """An animator's record (the states returned), its inputs (non-finite ones as 0), its time
    window (the record's span, or ``window`` (t0, t1); never empty) and its figure: the scene
    ``ax`` above the inputs' inset ``uax``, both at (left, width) of ``box``, ``ax`` its height."""
    s, anim._t, anim._ok, anim._last_ok = _finite_record(traj)
    anim.traj, anim.speed = traj, float(speed)
    u = np.asarray(traj.inputs, dtype=float)
    anim._u = np.where(np.isfinite(u), u, 0.0)
    t0, t1 = (anim._t[0], anim._t[-1]) if window is None else (float(window[0]), float(window[1]))
    anim.window = (t0, t1 if t1 > t0 else t0 + 1e-3)
    anim.fig = _new_figure(figsize)
    anim.fig.set_dpi(dpi)
    left, width, height = box
    anim.ax = anim.fig.add_axes((left, 0.31, width, height))
    anim.uax = anim.fig.add_axes((left, 0.075, width, 0.17))
    return s


def _shipped_chain(traj):
    """The chain (``dipc.plants.chain.SHIPPED``) of a run's plant; one line if it is none."""
    from ..plants.chain import SHIPPED

    if not isinstance(traj, Trajectory):
        return None   # not a run: _open refuses it in its own words
    if traj.plant not in SHIPPED:
        raise field_error(ConfigError, "plant", traj.plant,
                          "a shipped chain to animate: " + ", ".join(SHIPPED))
    return SHIPPED[traj.plant]


class ChainAnimator:
    """A frame of a run of any shipped plant (``dipc.plants.chain``: the pendubot, the triple
    pendulum on a cart, …): the cart on its rail (if the chain has one) or the fixed pivot,
    every link from the recorded state and parameters, the mode and the time; below, every
    input over the whole window (each divided by its peak, the peaks in the legend) with a
    cursor. The same interface as :class:`Animator` (``update``, ``render``, ``frames``,
    ``geometry``)."""

    def __init__(self, traj: Trajectory, figsize=(8.0, 5.4), dpi: int = 100, speed: float = 1.0,
                 window: tuple[float, float] | None = None):
        from ..core.registry import plant as registered_plant

        chain = _shipped_chain(traj)
        s = _open(self, traj, figsize, dpi, speed, window, (0.07, 0.90, 0.66))
        pl = registered_plant(traj.plant)
        rec = (traj.scenario or {}).get("params") or {}
        params = {f: float(rec.get(f, getattr(pl.params, f))) for f in pl.param_fields}
        pos = chain_positions(traj.plant, params, s[self._ok])
        self._pos = np.full((len(s),) + pos.shape[1:], np.nan)
        self._pos[self._ok] = pos
        self.has_cart = chain.has_cart
        n_links = pos.shape[1] - 1
        reach = sum(params[f"l{i + 1}"] for i in range(n_links))
        self.u_peak = np.max(np.abs(self._u), axis=0) if len(self._u) else np.zeros(0)
        #: the inset's scale of each input: a round number near its 95th percentile of |u| (the
        #: peaks of the impulses would flatten everything else), the inset clipped at CAP times it
        self.u_scale = np.array([_u_scale(self._u[:, j]) for j in range(self._u.shape[1])])
        self._setup_scene(pos, reach, n_links)
        self._setup_inputs(traj, pl)
        self._moving = [self.cart, *self.links, self.joints, self.time_text, self.mode_text,
                        self.u_text, self.cursor]
        self.follow = False
        self.update(0)

    def _setup_scene(self, pos: np.ndarray, reach: float, n_links: int) -> None:
        """The view (every recorded position in it, at equal aspect), the rail or the pivot,
        the cart, the links and the texts."""
        ax = self.ax
        xs = pos[:, :, 0]
        lo, hi = float(np.min(xs)), float(np.max(xs))
        half = max(reach + 0.1, 0.5 * (hi - lo) + 0.1)
        mid = 0.5 * (lo + hi)
        x0, x1 = _scene_view(ax, (mid - half, mid + half), (-reach - 0.12, reach + 0.12))
        half = 0.5 * (x1 - x0)
        w, h = self._cart_size = (0.2 * reach, 0.1 * reach)   # the DIPC's cart for its reach
        if self.has_cart:
            ax.plot([mid - 10 * half, mid + 10 * half], [-h / 2 - 0.01] * 2, color="0.35",
                    lw=2.5, zorder=1, solid_capstyle="butt")
        else:
            ax.plot([0], [0], marker="s", ms=10, color="0.35", zorder=1)
        self.cart = Rectangle((0, 0), w, h, facecolor="#1f77b4", edgecolor="#0b3d66",
                              lw=1.2, zorder=3, visible=self.has_cart)
        ax.add_patch(self.cart)
        # each link thinner than the one below: a link folded back over another leaves it seen
        self.links = [ax.plot([], [], color=LINK_COLORS[i % len(LINK_COLORS)], lw=6.0 / (1 + 0.5 * i),
                              solid_capstyle="round", zorder=4 + i, label=f"link {i + 1}")[0]
                      for i in range(n_links)]
        self.joints, = ax.plot([], [], "o", color="k", ms=4, zorder=4 + n_links)
        ax.legend(handles=self.links, loc="lower right", fontsize=7, framealpha=0.8)
        self.time_text, self.mode_text, self.u_text = _scene_texts(ax)

    def _setup_inputs(self, traj: Trajectory, pl) -> None:
        """Every input over the window, each divided by its scale (clipped at CAP), and the
        cursor."""
        self._names = list((traj.scenario or {}).get("input_names") or
                           [f"u{j + 1}" for j in range(self._u.shape[1])])
        sel = (self._t >= self.window[0]) & (self._t <= self.window[1])
        ua = self.uax
        units = list((traj.scenario or {}).get("input_units") or pl.inputs.units)
        for j in range(self._u.shape[1]):
            ua.plot(self._t[sel], np.clip(self._u[sel, j] / self.u_scale[j], -CAP, CAP), lw=0.8,
                    label=f"{self._names[j]} / {self.u_scale[j]:g} {units[j]} "
                          f"(peak {self.u_peak[j]:.3g})")
        ua.set(xlim=self.window, ylim=(-1.15 * CAP, 1.15 * CAP))
        ua.tick_params(labelsize=7)
        ua.set_xlabel("t [s]", fontsize=8, labelpad=1)
        ua.set_ylabel("u / scale", fontsize=8)
        ua.legend(loc="upper right", fontsize=7, ncol=max(1, self._u.shape[1]))
        ua.grid(alpha=0.25, lw=0.5)
        self.cursor = ua.axvline(self._t[0], color="k", lw=1)

    mode_name = Animator.mode_name

    def update(self, i: int, since: int | None = None):
        """Move every artist to sample ``i`` (the last finite state if that one is not)."""
        i = _frame_index(i, len(self.traj))
        self.index = i
        p = self._pos[int(self._last_ok[i])]
        w, h = self._cart_size
        self.cart.set_xy((p[0, 0] - w / 2, p[0, 1] - h / 2))
        for k, ln in enumerate(self.links):
            ln.set_data([p[k, 0], p[k + 1, 0]], [p[k, 1], p[k + 1, 1]])
        self.joints.set_data(p[:-1, 0], p[:-1, 1])
        self.cursor.set_xdata([self._t[i], self._t[i]])
        _show_time_and_mode(self, i)
        self.u_text.set_text("   ".join(f"{nm} = {v:+8.2f}" for nm, v in
                                        zip(self._names, self._u[i], strict=True)))
        return tuple(self._moving)

    def geometry(self) -> dict:
        """What is drawn now: the joints' points (base first), the cart's centre, the texts."""
        pts = [(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in self.links]
        last = self.links[-1]
        pts.append((float(last.get_xdata()[1]), float(last.get_ydata()[1])))
        cx, cy = self.cart.get_xy()
        w, h = self._cart_size
        return {"points": pts, "cart": (float(cx + w / 2), float(cy + h / 2)),
                "mode_text": self.mode_text.get_text(), "time_text": self.time_text.get_text()}

    render = Animator.render
    frames = Animator.frames


__all__ = ["Animator", "ChainAnimator", "chain_positions", "render_frame", "frame_geometry", "frame_indices", "animation", "save",
           "to_html", "show", "find_ffmpeg", "check_output", "FORMATS", "DEFAULT_DPI"]
