"""Animation: every frame draws the recorded state (checked on the artists and on pixels)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from PIL import Image

import dipc
import dipc.animate as A
from dipc.model import link2_energy, positions
from dipc.scenario import default_scenario

CART_RGB = (0x1F, 0x77, 0xB4)


@pytest.fixture(scope="module")
def traj():
    return default_scenario().replace(duration=1.5).run()


@pytest.fixture(scope="module")
def sliding():
    """A made-up record (animate reads only the record): the cart slides from -0.4 to 0.4 m
    with link 1 vertical and link 2 turning; u1 changes sign half way."""
    n = 9
    t = np.linspace(0.0, 0.8, n)
    s = np.zeros((n, 6))
    s[:, 0] = np.linspace(-0.4, 0.4, n)
    s[:, 2] = math.pi / 2
    s[:, 4] = np.linspace(0.0, 1.2, n)
    u = np.column_stack([np.linspace(-5, 5, n), np.linspace(1, -1, n)])
    return dipc.Trajectory(t=t, states=s, inputs=u, modes=np.zeros(n, dtype=np.int64),
                           mode_names=("hold",), scenario={"sim": {"rail": 0.6}})


def test_geometry_matches_the_state(traj):
    an = A.Animator(traj)
    for i in (0, 137, 400, 800, len(traj) - 1):
        an.update(i)
        g = an.geometry()
        s = traj.states[i]
        pos = {k: v[0] for k, v in positions(dipc.PAPER, s).items()}
        assert g["t"] == traj.t[i]
        assert g["cart_center"][0] == pytest.approx(s[0], abs=1e-12)
        np.testing.assert_allclose(g["link1"], [pos["cart"], pos["joint2"]], atol=1e-12)
        np.testing.assert_allclose(g["link2"], [pos["joint2"], pos["tip"]], atol=1e-12)
        assert g["E2_bar"] == pytest.approx(link2_energy(dipc.PAPER, s), abs=1e-12)
        assert g["E2T"] == pytest.approx(dipc.PAPER.E2T)
        assert g["mode_text"] == f"mode: {traj.mode_at(i)}"
        assert f"{traj.t[i]:6.3f}" in g["time_text"]


def test_input_arrows_point_with_the_inputs(traj):
    an = A.Animator(traj)
    checked = arcs = 0
    for i in range(0, len(traj), 25):
        an.update(i)
        g = an.geometry()
        u1, u2 = traj.inputs[i]
        assert (g["u1"], g["u2"]) == (u1, u2)  # one sample: its own inputs
        if g["u1_arrow"] is not None:
            base, tip = g["u1_arrow"]
            assert np.sign(tip[0] - base[0]) == np.sign(u1) and tip[1] == base[1]
            checked += 1
        if g["u2_arc"] is not None:
            # an arc about joint 1 (the cart's centre), centred on link 1's direction ...
            arc = g["u2_arc"] - g["cart_center"]
            np.testing.assert_allclose(np.hypot(arc[:, 0], arc[:, 1]), A.ARC_RADIUS, rtol=1e-9)
            ang = np.unwrap(np.arctan2(arc[:, 1], arc[:, 0]))
            th1 = traj.states[i, 2]
            assert math.remainder(0.5 * (ang[0] + ang[-1]) - th1, 2 * math.pi) == \
                pytest.approx(0, abs=1e-9)
            # ... running counter-clockwise (tail to head) for u2 > 0, sweep ∝ u2 up to the cap
            sweep = ang[-1] - ang[0]
            assert np.sign(sweep) == np.sign(u2)
            want = A.ARC_PER_SCALE * np.clip(u2 / g["u_scale"][1], -A.CAP, A.CAP)
            assert sweep == pytest.approx(want, rel=1e-9)
            arcs += 1
    assert checked > 10 and arcs > 10


def test_torque_arc_head_points_along_the_turn():
    """The triangle at the arc's end points along the direction of rotation (u2's sign)."""
    from matplotlib.markers import MarkerStyle

    n = 5
    s = np.tile([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0], (n, 1))
    for sign in (1.0, -1.0):
        u = np.column_stack([np.zeros(n), sign * np.ones(n)])
        tr = dipc.Trajectory(t=np.arange(n) * 0.1, states=s, inputs=u,
                             modes=np.zeros(n, dtype=np.int64), mode_names=("hold",))
        an = A.Animator(tr)
        an.update(2)
        arc = an.geometry()["u2_arc"]
        tangent = arc[-1] - arc[-2]
        tip = MarkerStyle(an.u2_head.get_marker()).get_path().transformed(
            MarkerStyle(an.u2_head.get_marker()).get_transform()).vertices
        apex = tip[np.argmax(tip @ tangent)]  # the vertex furthest along the turn
        assert np.dot(apex / np.linalg.norm(apex), tangent / np.linalg.norm(tangent)) > 0.99


def test_every_impulse_is_drawn(traj):
    """Frames come every 40 samples, the braking impulses last one sample: each frame draws
    the largest |u| since the previous one, so the run's peaks are drawn (and flagged)."""
    fps = 25
    idx = A.frame_indices(traj, fps=fps)
    an = A.Animator(traj, window=(traj.t[idx[0]], traj.t[idx[-1]]))
    shown, flashed = [], []
    for k, i in enumerate(idx):
        an.update(i, since=idx[k - 1] + 1 if k else i)
        g = an.geometry()
        shown.append((g["u1"], g["u2"]))
        flashed.append((g["u1_flash"], g["u2_flash"]))
    shown = np.array(shown)
    peak = np.max(np.abs(traj.inputs[: idx[-1] + 1]), axis=0)
    assert peak[0] > 20 * an.u_scale[0]  # the run has impulses far beyond the arrows' scale
    np.testing.assert_array_equal(np.max(np.abs(shown), axis=0), peak)
    # the peak is flagged with its value, and the flag is held for HOLD s of playback
    k1 = int(np.argmax(np.abs(shown[:, 0])))
    assert flashed[k1][0] == shown[k1, 0]
    held = [k for k in range(len(idx)) if flashed[k][0] == shown[k1, 0]]
    assert held == list(range(k1, k1 + len(held)))  # from the impulse's frame on, ...
    assert abs(len(held) - A.HOLD * fps) <= 1  # ... for HOLD s of playback
    assert an.geometry()["cursor_t"] == traj.t[idx[-1]]


def test_saved_frames_draw_the_peaks(tmp_path):
    """A one-sample impulse between frames is in the saved GIF: the red flag appears."""
    n = 101
    t = np.linspace(0.0, 1.0, n)
    s = np.tile([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0], (n, 1))
    u = np.full((n, 2), 0.5)
    u[53, 0] = -400.0  # between frames 5 (sample 50) and 6 (sample 60) at 10 fps
    tr = dipc.Trajectory(t=t, states=s, inputs=u, modes=np.zeros(n, dtype=np.int64),
                         mode_names=("hold",))
    path = A.save(tr, tmp_path / "a.gif", fps=10, dpi=50)
    red = np.array([int(A.FLASH_COLOR[k:k + 2], 16) for k in (1, 3, 5)])
    with Image.open(path) as im:
        counts = []
        for k in range(im.n_frames):
            im.seek(k)
            rgb = np.asarray(im.convert("RGB"), dtype=int)
            counts.append(int((np.abs(rgb - red).sum(axis=2) < 30).sum()))
    assert counts[:6] == [0] * 6 and counts[6] > 30


def test_blitted_frames_equal_full_redraws(traj):
    idx = A.frame_indices(traj, fps=5)[:5]
    an = A.Animator(traj, dpi=40)
    fast = list(an.frames(idx))
    for k, i in enumerate(idx):
        an.update(i, since=idx[k - 1] + 1 if k else i)
        full = an.render()
        assert fast[k].shape == full.shape
        assert (np.abs(fast[k].astype(int) - full).max(axis=2) > 40).mean() < 1e-3


def test_rail_limits_drawn_only_when_finite(traj, sliding):
    assert A.frame_geometry(traj, 0)["rail_limits"] == []
    g = A.frame_geometry(sliding, 0)
    assert g["rail_limits"] == [-0.6, 0.6]
    assert g["xlim"][0] < -0.6 and g["xlim"][1] > 0.6


def test_pixels_follow_the_cart(sliding):
    an = A.Animator(sliding, dpi=80)
    centres = []
    for i in (0, 4, 8):
        an.update(i)
        img = an.render()
        assert img.dtype == np.uint8 and img.shape[2] == 3
        mask = np.all(img == CART_RGB, axis=2)
        assert mask.sum() > 50
        cols = np.nonzero(mask)[1]
        rows = np.nonzero(mask)[0]
        want_col, want_row = an.to_pixels(sliding.states[i, 0], 0.0)
        assert cols.mean() == pytest.approx(want_col, abs=1.5)
        assert rows.mean() == pytest.approx(want_row, abs=1.5)
        centres.append(cols.mean())
    # equal steps in x give equal steps in pixels, left to right
    assert centres[0] < centres[1] < centres[2]
    assert centres[2] - centres[1] == pytest.approx(centres[1] - centres[0], abs=1.0)


def test_render_frame_differs_between_states(traj):
    a = A.render_frame(traj, 0, dpi=60)
    b = A.render_frame(traj, 700, dpi=60)
    assert a.shape == b.shape
    assert (a != b).any(axis=2).sum() > 200


def test_a_stopped_run_shows_the_last_finite_state(traj):
    t = copy.deepcopy(traj)
    t.states = np.vstack([t.states, np.full((1, 6), np.nan)])
    t.inputs = np.vstack([t.inputs, np.full((1, 2), np.nan)])
    t.t = np.append(t.t, t.t[-1] + 1e-3)
    t.modes = np.append(t.modes, t.modes[-1])
    t.stop_reason = "rail_limit"
    g = A.frame_geometry(t, -1)
    assert g["cart_center"][0] == pytest.approx(traj.states[-1, 0])
    assert g["mode_text"] == "stopped: rail_limit"


def test_frame_indices_follow_fps_and_speed(traj):
    real = A.frame_indices(traj, fps=10, speed=1.0)
    slow = A.frame_indices(traj, fps=10, speed=0.5)
    assert len(real) == 16 and len(slow) == 31
    np.testing.assert_allclose(traj.t[real], np.arange(16) * 0.1, atol=1e-9)
    win = A.frame_indices(traj, fps=10, start=0.5, end=1.0)
    assert traj.t[win[0]] == pytest.approx(0.5) and traj.t[win[-1]] == pytest.approx(1.0)
    for bad in ({"fps": 0}, {"speed": -1}, {"fps": math.nan}):
        with pytest.raises(dipc.ConfigError):
            A.frame_indices(traj, **bad)
    with pytest.raises(dipc.ConfigError, match="start/end"):
        A.frame_indices(traj, start=1.2, end=0.3)


def test_gif_written_with_every_frame(sliding, tmp_path):
    path = tmp_path / "a.gif"
    seen = []
    A.save(sliding, path, fps=10, dpi=40, progress=lambda d, n: seen.append((d, n)))
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == len(A.frame_indices(sliding, fps=10))
    assert seen[-1] == (9, 9)
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]  # no partial file left
    with pytest.raises(dipc.ConfigError, match="does not exist yet"):
        A.save(sliding, path, fps=10)
    A.save(sliding, path, fps=5, dpi=40, overwrite=True)
    with Image.open(path) as im:
        assert im.n_frames == 5


def test_html_plays_offline(sliding, tmp_path):
    path = A.save(sliding, tmp_path / "a.html", fps=10, dpi=30)
    text = path.read_text(encoding="utf-8")
    assert text.count("data:image/png;base64") == len(A.frame_indices(sliding, fps=10))
    assert "dipc-player" in text and "<script" in text and text.count("<button") == 9
    # nothing to fetch: no address of any kind, no icon font (see test_player_browser.py)
    for needle in ("http", "//cdn", "font-awesome", "<link", "@import", "url("):
        assert needle not in text.lower()
    frag = A.to_html(sliding, fps=10, dpi=30, page=False)
    assert "<html" not in frag and "dipc-player" in frag


def test_show_without_ipython_names_the_extra(sliding, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "IPython", None)
    monkeypatch.setitem(sys.modules, "IPython.display", None)
    with pytest.raises(dipc.DipcError, match=r"pip install 'dipc\[notebook\]'"):
        A.show(sliding, fps=10, dpi=30)


def test_mp4_without_ffmpeg_says_what_to_install(sliding, tmp_path, monkeypatch):
    import sys

    monkeypatch.setattr(A.shutil, "which", lambda name: None)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(dipc.DipcError) as info:
        A.save(sliding, tmp_path / "a.mp4")
    assert "pip install imageio-ffmpeg" in str(info.value)
    assert "apt-get install ffmpeg" in str(info.value)
    assert not (tmp_path / "a.mp4").exists()


@pytest.mark.skipif(A.find_ffmpeg() is None, reason="no ffmpeg here")
def test_mp4_with_ffmpeg(sliding, tmp_path):
    path = A.save(sliding, tmp_path / "a.mp4", fps=10, dpi=40)
    assert path.stat().st_size > 1000
    try:
        import imageio_ffmpeg
    except ImportError:
        return
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == len(A.frame_indices(sliding, fps=10))


def test_bad_output_name(sliding, tmp_path):
    with pytest.raises(dipc.ConfigError, match=r"\.gif, \.mp4 or \.html"):
        A.save(sliding, tmp_path / "a.avi")


def test_progress_lines_when_not_on_a_terminal(sliding, tmp_path, monkeypatch):
    """`dipc animate` into a log (stderr not a terminal) still reports progress: plain lines,
    no carriage-return bar (of a short record: the lines do not depend on its length)."""
    from click.testing import CliRunner

    import dipc._progress as prog
    from dipc.cli import cli as main

    src = sliding.save(tmp_path / "run.npz")
    monkeypatch.setattr(prog.Progress, "line_delay", 0.0)
    monkeypatch.setattr(prog.Progress, "line_every", 0.2)
    res = CliRunner().invoke(main, ["animate", str(src), "-o",
                                    str(tmp_path / "a.gif"), "--fps", "20", "--dpi", "30"])
    assert res.exit_code == 0, res.output
    n = len(A.frame_indices(sliding, fps=20))
    lines = res.stderr.splitlines()
    assert lines and "\r" not in res.stderr and "\x1b" not in res.stderr
    assert all(ln.startswith("rendering frames") for ln in lines)
    assert lines[-1].startswith(f"rendering frames {n}/{n} (100%)")
    quiet = CliRunner().invoke(main, ["animate", str(src), "-o",
                                      str(tmp_path / "b.gif"), "--fps", "20", "--dpi", "30",
                                      "-q"])
    assert quiet.exit_code == 0 and quiet.stderr == "" and quiet.stdout == ""


def test_default_dpi_by_format(sliding, tmp_path):
    path = A.save(sliding, tmp_path / "a.gif", fps=10)
    with Image.open(path) as im:
        assert im.size == (round(8.0 * A.DEFAULT_DPI[".gif"]), round(5.4 * A.DEFAULT_DPI[".gif"]))
    for bad in (5, 1000, 80.5, True):
        with pytest.raises(dipc.ConfigError, match="dpi"):
            A.save(sliding, tmp_path / "b.gif", dpi=bad)
    assert not (tmp_path / "b.gif").exists()


# ---------------------------------------------------------------- any other plant: the chain

def _chain_record(plant, states, inputs, params=None):
    n = len(states)
    pl = dipc.plant(plant)
    sc = {"plant": plant, "state_names": list(pl.state.names), "input_names": list(pl.inputs.names)}
    if params is not None:
        sc["params"] = params
    return dipc.Trajectory(t=np.linspace(0.0, 0.1 * (n - 1), n), states=np.asarray(states, float),
                           inputs=np.asarray(inputs, float), modes=np.zeros(n, dtype=np.int64),
                           mode_names=("approach",), scenario=sc)


def test_chain_frames_draw_every_link_where_the_state_puts_it():
    """The DIPC's chain drawn by the generic animator has the joints of dipc.model.positions
    (the DIPC's own kinematics); the pendubot's tip is at dfki's tip height; the triple upright
    on a cart at x = 0.3 has its tip at (0.3, l1 + l2 + l3)."""
    from dipc import dfki

    rng = np.random.default_rng(4)
    s6 = rng.uniform(-3, 3, (3, 6))
    p = dipc.PAPER
    geo = A.chain_positions("dipc", p.as_dict(), s6)
    ref = positions(p, s6)
    for i, key in enumerate(("cart", "joint2", "tip")):
        np.testing.assert_allclose(geo[:, i], ref[key], atol=1e-12)
    pend = dipc.plant("pendubot")
    pp = pend.preset("dfki_c1")
    s4 = rng.uniform(-3, 3, (5, 4))
    tip = A.chain_positions("pendubot", pp.as_dict(), s4)[:, -1, 1]
    np.testing.assert_allclose(tip, dfki.tip_height(s4, pp), atol=1e-12)
    tr = dipc.plant("triple")
    up = [0.3, 0, math.pi / 2, 0, 0, 0, 0, 0]
    traj = _chain_record("triple", [tr.start, up], [[1.0, -2.0, 0.5], [0.0, 4.0, -1.0]])
    a = A.ChainAnimator(traj, dpi=30)
    a.update(1)
    g = a.geometry()
    tp = tr.params
    assert g["points"][0] == pytest.approx((0.3, 0.0)) and g["cart"] == pytest.approx((0.3, 0.0))
    assert g["points"][-1] == pytest.approx((0.3, tp.l1 + tp.l2 + tp.l3))
    assert len(g["points"]) == 4 and g["mode_text"] == "mode: approach"
    a.update(0)
    assert a.geometry()["points"][-1] == pytest.approx((0.0, -(tp.l1 + tp.l2 + tp.l3)))


def test_a_run_of_an_unshipped_plant_is_refused_before_its_playback(monkeypatch):
    """A record of a plant that is no shipped chain (a user's own): one line naming the plant,
    before what the call asks of the drawing (a bad speed) and before any figure is made."""
    traj = _chain_record("pendubot", [[0.0] * 4] * 3, [[0.0]] * 3)
    traj.scenario["plant"] = "my_crane"
    made = []
    monkeypatch.setattr(A, "_new_figure", lambda *a, **k: made.append(1) or pytest.fail("drawn"))
    for call in (lambda: A.animation(traj, speed=0.0), lambda: A.ChainAnimator(traj, speed=0.0)):
        with pytest.raises(dipc.ConfigError, match=r"^plant = 'my_crane': .*shipped chain"):
            call()
    assert not made


def test_a_pendubot_run_animates_from_the_command_line(tmp_path):
    """dipc animate draws a run of another plant (here a made-up pendubot record): a GIF with a
    frame per 1/fps s of run, each showing the state (frames differ as the links turn)."""
    from click.testing import CliRunner

    from dipc.cli import cli

    n = 11
    s = np.zeros((n, 4))
    s[:, 0] = np.linspace(-math.pi / 2, math.pi / 2, n)
    traj = _chain_record("pendubot", s, np.linspace(-6, 6, n)[:, None],
                         params=dipc.plant("pendubot").preset("dfki_c1").as_dict())
    src = tmp_path / "t.npz"
    traj.save(src)
    out = tmp_path / "p.gif"
    res = CliRunner().invoke(cli, ["animate", str(src), "-o", str(out), "--fps", "10",
                                   "--dpi", "30", "-q"])
    assert res.exit_code == 0, res.output
    im = Image.open(out)
    assert im.n_frames == n
    im.seek(0)
    first = np.asarray(im.convert("RGB"))
    im.seek(n - 1)
    assert np.any(np.asarray(im.convert("RGB")) != first)
