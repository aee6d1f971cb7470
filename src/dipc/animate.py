"""Animations of a recorded run: the cart on its rail, both links, the inputs and E2.

Reads only the :class:`~dipc.Trajectory` (and its recorded scenario, for the link lengths and
the rail); nothing here simulates. One frame shows the cart (a box centred at x, joint 1 at its
centre), link 1 and link 2 (from :func:`dipc.model.positions`), u1 as an arrow pushing the cart
and u2 as an arrow turning link 1 (lengths scaled to the run's typical |u|, the value printed),
the rail and its limits when finite, a bar of E2 against the E2T line, the supervisor's mode
and the time.

* :func:`save` — GIF (Pillow, no ffmpeg), MP4 (ffmpeg, from ``PATH`` or the ``imageio-ffmpeg``
  package) or a self-contained HTML page (plays offline); by the extension of the path.
* :func:`to_html` / :func:`show` — the same HTML for a notebook.
* :class:`Animator`, :func:`render_frame`, :func:`frame_geometry` — one frame as pixels or as
  the coordinates of what is drawn (what the tests check against the state).

``fps`` frames per second of the output; ``speed`` the playback speed (1 = real time, 0.25 =
four times slower, for the impulsive braking).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from matplotlib.patches import Rectangle

from ._outdir import as_path, atomic_write, check_file
from .errors import ConfigError, DipcError, field_error
from .model import positions
from .params import Params
from .plot import _new_figure, link2_energy_series, mode_color, params_of
from .trajectory import Trajectory

FORMATS = (".gif", ".mp4", ".html")
CART_WIDTH = 0.16
CART_HEIGHT = 0.08


def _finite_rows(states: np.ndarray) -> np.ndarray:
    return np.all(np.isfinite(states), axis=1)


def _rail(traj: Trajectory) -> float:
    v = ((traj.scenario or {}).get("sim") or {}).get("rail", math.inf)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.inf
    return v if v > 0 else math.inf


def _u_scale(u: np.ndarray) -> float:
    a = np.abs(u[np.isfinite(u)])
    a = a[a > 0]
    return float(np.percentile(a, 95)) if a.size else 1.0


class Animator:
    """The drawing of one run: a figure whose artists :meth:`update` moves to sample ``i``.

    ``fig`` the matplotlib figure, ``ax`` the scene (metres, equal aspect), ``eax`` the E2 bar.
    :meth:`geometry` reads back what is drawn; :meth:`render` gives the RGB pixels.
    """

    def __init__(self, traj: Trajectory, params: Params | None = None, figsize=(8.0, 4.8),
                 dpi: int = 100, arrow_length: float = 0.2, speed: float = 1.0):
        if not isinstance(traj, Trajectory):
            raise field_error(ConfigError, "traj", type(traj).__name__, "a dipc.Trajectory")
        if not len(traj):
            raise field_error(ConfigError, "traj", "empty", "a trajectory with samples")
        self.traj = traj
        self.params = params_of(traj, params)
        self.speed = float(speed)
        self.arrow_length = float(arrow_length)
        s = np.asarray(traj.states, dtype=float)
        self._ok = _finite_rows(s)
        if not self._ok.any():
            raise field_error(ConfigError, "traj", "no finite state", "a trajectory with a finite state")
        self._last_ok = np.maximum.accumulate(np.where(self._ok, np.arange(len(s)), -1))
        self._last_ok[self._last_ok < 0] = int(np.argmax(self._ok))
        pos = positions(self.params, s[self._ok])
        self._pos = {k: np.full((len(s), 2), np.nan) for k in pos}
        for k, v in pos.items():
            self._pos[k][self._ok] = v
        self._e2 = link2_energy_series(traj, self.params)
        self.e2t = float((traj.scenario or {}).get("E2T", self.params.E2T))
        u = np.asarray(traj.inputs, dtype=float)
        self.u_scale = (_u_scale(u[:, 0]), _u_scale(u[:, 1]))
        self.rail = _rail(traj)
        self.reach = self.params.l1 + self.params.l2

        self.fig = _new_figure(figsize)
        self.fig.set_dpi(dpi)
        self.ax = self.fig.add_axes((0.06, 0.09, 0.80, 0.86))
        self.eax = self.fig.add_axes((0.91, 0.15, 0.03, 0.7))
        self._setup_scene(s)
        self._setup_energy()
        self.index = -1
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
        # widen the view to fill the axes box at equal aspect (more rail, no empty margins)
        fw, fh = self.fig.get_size_inches()
        box = self.ax.get_position()
        width = (ylim[1] - ylim[0]) * (box.width * fw) / (box.height * fh)
        if width > xlim[1] - xlim[0]:
            mid = 0.5 * (xlim[0] + xlim[1])
            xlim = (mid - width / 2, mid + width / 2)
        self._half_width = max(self._half_width, 0.5 * (xlim[1] - xlim[0]))
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.grid(alpha=0.25, lw=0.5)
        rail_y = -CART_HEIGHT / 2 - 0.012
        far = 1e3
        rail_lo = -self.rail if math.isfinite(self.rail) else -far
        rail_hi = self.rail if math.isfinite(self.rail) else far
        self.rail_line, = ax.plot([rail_lo, rail_hi], [rail_y, rail_y], color="0.35", lw=2.5,
                                  zorder=1, solid_capstyle="butt")
        self.rail_limits = []
        if math.isfinite(self.rail):
            for xr in (-self.rail, self.rail):
                ln, = ax.plot([xr, xr], [rail_y - 0.05, rail_y + 0.12], color="C3", lw=3, zorder=1)
                self.rail_limits.append(ln)
        self.cart = Rectangle((0, 0), CART_WIDTH, CART_HEIGHT, facecolor="#1f77b4",
                              edgecolor="#0b3d66", lw=1.2, zorder=3)
        ax.add_patch(self.cart)
        self.link1, = ax.plot([], [], color="#2ca02c", lw=5, solid_capstyle="round", zorder=4)
        self.link2, = ax.plot([], [], color="#d62728", lw=4, solid_capstyle="round", zorder=5)
        self.joints, = ax.plot([], [], "o", color="k", ms=4, zorder=6)
        arrow = dict(arrowstyle="-|>", lw=2.0, mutation_scale=14, shrinkA=0, shrinkB=0)
        self.u1_arrow = ax.annotate("", xy=(0, 0), xytext=(0, 0), zorder=7,
                                    arrowprops=dict(arrow, color="#ff7f0e"))
        self.u2_arrow = ax.annotate("", xy=(0, 0), xytext=(0, 0), zorder=7,
                                    arrowprops=dict(arrow, color="#9467bd"))
        self.time_text = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9,
                                 family="monospace")
        self.mode_text = ax.text(0.99, 0.98, "", transform=ax.transAxes, va="top", ha="right",
                                 fontsize=9, bbox=dict(boxstyle="round", fc="w", ec="0.6"))
        self.u_text = ax.text(0.01, 0.02, "", transform=ax.transAxes, va="bottom", fontsize=8,
                              family="monospace")

    def _setup_energy(self) -> None:
        eax, e2t = self.eax, self.e2t
        e = self._e2[np.isfinite(self._e2)]
        lo = min(0.0, float(e.min()) if e.size else 0.0, -0.05 * e2t)
        hi = max(1.15 * e2t, float(e.max()) * 1.05 if e.size else e2t)
        eax.set_xlim(0, 1)
        eax.set_ylim(lo, hi)
        eax.set_xticks([])
        eax.tick_params(labelsize=7)
        eax.set_title("E2 [J]", fontsize=8)
        eax.axhline(0.0, color="0.5", lw=0.6)
        self.e2t_line = eax.axhline(e2t, color="C2", ls="--", lw=1.5)
        eax.text(1.05, e2t, "E2T", transform=eax.get_yaxis_transform(), va="center",
                 fontsize=7, color="C2")
        self.e2_bar = Rectangle((0.15, 0), 0.7, 0, facecolor="k", alpha=0.75)
        eax.add_patch(self.e2_bar)

    # -- the moving parts
    def update(self, i: int):
        """Move every artist to sample ``i`` (the last finite state if that one is not)."""
        traj = self.traj
        n = len(traj)
        i = int(i)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise field_error(ConfigError, "frame", i, f"a sample index in [0, {n - 1}]")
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
        u1, u2 = (float(v) for v in traj.inputs[i])
        self._u1 = u1 if math.isfinite(u1) else 0.0
        self._u2 = u2 if math.isfinite(u2) else 0.0
        l1 = self.arrow_length * float(np.clip(self._u1 / self.u_scale[0], -1.5, 1.5))
        base1 = (x + math.copysign(CART_WIDTH / 2, l1), float(cart[1]))
        self._set_arrow(self.u1_arrow, base1, (base1[0] + l1, base1[1]))
        th1 = float(traj.states[j, 2])
        l2 = self.arrow_length * float(np.clip(self._u2 / self.u_scale[1], -1.5, 1.5))
        mid = 0.5 * (cart + j2)
        perp = np.array([-math.sin(th1), math.cos(th1)])
        self._set_arrow(self.u2_arrow, tuple(mid), tuple(mid + l2 * perp))
        e2 = float(self._e2[j])
        self.e2_bar.set_height(e2 if math.isfinite(e2) else 0.0)
        self.e2_bar.set_facecolor("C2" if abs(e2 - self.e2t) <= 0.02 * abs(self.e2t) else "k")
        t = float(traj.t[i])
        speed = "" if self.speed == 1.0 else f"  (×{self.speed:g} speed)"
        self.time_text.set_text(f"t = {t:6.3f} s{speed}")
        mode = self.mode_name(i)
        stopped = i == n - 1 and traj.stop_reason != "duration"
        self.mode_text.set_text(f"stopped: {traj.stop_reason}" if stopped else f"mode: {mode}")
        self.mode_text.get_bbox_patch().set_facecolor(mode_color(mode))
        def show(v, w):
            return f"{v:{w}.2f}" if math.isfinite(v) else "—".rjust(w)

        self.u_text.set_text(f"u1 = {show(u1, 8)} N    u2 = {show(u2, 7)} N·m    "
                             f"E2 = {e2:.4f} J")
        return (self.cart, self.link1, self.link2, self.joints, self.u1_arrow, self.u2_arrow,
                self.e2_bar, self.time_text, self.mode_text, self.u_text)

    @staticmethod
    def _set_arrow(ann, base, tip) -> None:
        ann.xy = (float(tip[0]), float(tip[1]))
        ann.set_position((float(base[0]), float(base[1])))
        ann.set_visible(math.hypot(tip[0] - base[0], tip[1] - base[1]) > 1e-4)

    def mode_name(self, i: int) -> str:
        code = int(self.traj.modes[i])
        names = self.traj.mode_names
        return names[code] if 0 <= code < len(names) else "init"

    def geometry(self) -> dict:
        """What is drawn now, read back from the artists (scene coordinates, metres)."""
        cx, cy = self.cart.get_xy()
        w, h = self.cart.get_width(), self.cart.get_height()

        def line(ln):
            return np.column_stack([np.asarray(ln.get_xdata(), float),
                                    np.asarray(ln.get_ydata(), float)])

        def arrow(ann):
            if not ann.get_visible():
                return None
            return np.array([ann.xyann, ann.xy], dtype=float)

        return {"index": self.index, "t": float(self.traj.t[self.index]),
                "cart_center": np.array([cx + w / 2, cy + h / 2]), "cart_size": (w, h),
                "link1": line(self.link1), "link2": line(self.link2),
                "u1_arrow": arrow(self.u1_arrow), "u2_arrow": arrow(self.u2_arrow),
                "E2_bar": float(self.e2_bar.get_height()), "E2T": float(self.e2t_line.get_ydata()[0]),
                "rail_limits": [float(ln.get_xdata()[0]) for ln in self.rail_limits],
                "mode_text": self.mode_text.get_text(), "time_text": self.time_text.get_text(),
                "xlim": self.ax.get_xlim()}

    def render(self) -> np.ndarray:
        """The current frame as an (H, W, 3) uint8 RGB array."""
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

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


def frame_geometry(traj: Trajectory, i: int, params: Params | None = None) -> dict:
    """What frame ``i`` draws: cart centre, link end points, input arrows, E2 bar, texts."""
    a = Animator(traj, params)
    a.update(i)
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
    idx = np.clip(np.searchsorted(t, times - 1e-12), 0, len(t) - 1)
    return idx


def animation(traj: Trajectory, fps: float = 25, speed: float = 1.0, params: Params | None = None,
              start: float | None = None, end: float | None = None, dpi: int = 100):
    """A :class:`matplotlib.animation.FuncAnimation` of the run (``.animator`` is attached)."""
    from matplotlib.animation import FuncAnimation

    idx = frame_indices(traj, fps, speed, start, end)
    anim_obj = Animator(traj, params, dpi=dpi, speed=speed)
    anim = FuncAnimation(anim_obj.fig, anim_obj.update, frames=idx, interval=1000.0 / fps,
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
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - the package exists but has no binary for this platform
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


def to_html(traj: Trajectory, fps: float = 25, speed: float = 1.0, params: Params | None = None,
            start: float | None = None, end: float | None = None, dpi: int = 80) -> str:
    """The animation as one self-contained HTML page with player controls (plays offline)."""
    import matplotlib

    anim = animation(traj, fps, speed, params, start, end, dpi=dpi)
    with matplotlib.rc_context({"animation.embed_limit": 2048.0}):
        return anim.to_jshtml(fps=fps, embed_frames=True, default_mode="loop")


def show(traj: Trajectory, **kw):
    """In a notebook: ``dipc.animate.show(traj)`` displays the animation (IPython HTML)."""
    from IPython.display import HTML

    return HTML(to_html(traj, **kw))


def save(traj: Trajectory, path, fps: float = 25, speed: float = 1.0,
         params: Params | None = None, start: float | None = None, end: float | None = None,
         dpi: int = 100, overwrite: bool = False, progress=None) -> Path:
    """Write the animation to ``path``: ``.gif`` (Pillow), ``.mp4`` (ffmpeg) or ``.html``.

    Refuses an existing file unless ``overwrite``; everything is checked before any frame is
    drawn, and the file appears only when complete. ``progress(done, total)`` is called per frame.
    """
    import matplotlib
    from matplotlib.animation import FFMpegWriter, PillowWriter

    path = check_output(path, overwrite)
    fps, speed = _check_playback(fps, speed)
    ext = path.suffix.lower()
    # the writers choose the format by the extension: the temporary name keeps it
    with atomic_write(path, overwrite, keep_suffix=True, field="output") as tmp:
        if ext == ".html":
            tmp.write_text(to_html(traj, fps, speed, params, start, end, dpi=min(dpi, 80)),
                           encoding="utf-8")
        else:
            anim = animation(traj, fps, speed, params, start, end, dpi=dpi)
            cb = None if progress is None else (lambda i, n: progress(i + 1, n))
            if ext == ".gif":
                anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=dpi, progress_callback=cb)
            else:
                with matplotlib.rc_context({"animation.ffmpeg_path": find_ffmpeg()}):
                    writer = FFMpegWriter(fps=fps, codec="h264",
                                          extra_args=["-pix_fmt", "yuv420p", "-vf",
                                                      "scale=trunc(iw/2)*2:trunc(ih/2)*2"])
                    anim.save(str(tmp), writer=writer, dpi=dpi, progress_callback=cb)
    return path


__all__ = ["Animator", "render_frame", "frame_geometry", "frame_indices", "animation", "save",
           "to_html", "show", "find_ffmpeg", "check_output", "FORMATS"]
