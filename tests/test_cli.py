"""The dipc command: every subcommand's happy path, bad input (exit 2, one line), overwrites."""

from __future__ import annotations

import io
import json
import math
import os
import shutil
import subprocess
import sys

import pytest
from PIL import Image

import dipc
from _cli import one_line_error, run
from dipc._progress import Progress, wanted
from dipc.scenario import default_scenario, load_scenario, loads

STABLE_KEYS = {"success", "t_pump_end", "t_balance", "maneuvers", "max_abs_u1", "max_abs_u2",
               "max_abs_x", "max_abs_x_before_balance", "final_state", "E2T"}
OUTPUTS = ("trajectory.npz", "trajectory.csv", "metrics.json", "scenario.toml")


def assert_bad_input(res, *needles):
    line = one_line_error(res, *needles)
    assert "Traceback" not in res.output
    return line


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run1"
    res = run("simulate", "--initial-state=-0.02,0,1.45,0,-2*pi/3,0", "--duration", "1.5",
              "--out", out, "--quiet")
    assert res.exit_code == 0, res.output
    return out


# ----------------------------------------------------------------------------- simulate

def test_simulate_writes_every_output(run_dir):
    for name in OUTPUTS:
        assert (run_dir / name).is_file()
    m = json.loads((run_dir / "metrics.json").read_text())
    assert STABLE_KEYS <= set(m)
    assert m["E2T"] == pytest.approx(0.615087, abs=1e-6)
    traj = dipc.Trajectory.load(run_dir / "trajectory.npz")
    assert traj.t[-1] == pytest.approx(1.5)
    assert traj.states[0, 0] == -0.02
    assert m["final_state"] == pytest.approx(traj.states[-1].tolist())
    header = (run_dir / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,x,xd,th1,th1d,th2,th2d,u1,u2,mode"
    sc = load_scenario(run_dir / "scenario.toml")
    assert sc.initial_state[0] == -0.02 and sc.duration == 1.5


def test_simulate_prints_a_summary(tmp_path):
    res = run("simulate", "--duration", "0.2", "--out", tmp_path / "r")
    assert res.exit_code == 0
    assert "dipc simulate:" in res.stdout and "wrote" in res.stdout
    assert res.stderr == ""  # progress only on a terminal
    res = run("simulate", "--duration", "0.2")
    assert res.exit_code == 0 and "nothing written" in res.stdout
    res = run("simulate", "--duration", "0.2", "--out", tmp_path / "q", "-q")
    assert res.exit_code == 0 and res.output == ""


@pytest.mark.parametrize("form", [["--initial-state=-0.1,0,pi/2,0,0.2,0"],
                                  ["--initial-state", "-0.1,0,pi/2,0,0.2,0"],
                                  ["--initial-state", "-0.1, 0, 1.5707963267948966, 0, 0.2, 0"]])
def test_negative_first_number_both_forms(form):
    res = run("simulate", *form, "--print-scenario")
    assert res.exit_code == 0, res.output
    assert loads(res.stdout).initial_state == (-0.1, 0.0, math.pi / 2, 0.0, 0.2, 0.0)


def test_print_scenario_round_trip(tmp_path):
    res = run("simulate", "--k1", "1.5", "--k2", "2", "--k3", "400", "--alpha", "0.15",
              "--control-rate", "500", "--u1-max", "22.3", "--u2-max", "6.35", "--rail", "0.5",
              "--noise-std", "1e-4", "--delay", "1", "--seed", "9", "--duration", "3",
              "--set", "controller.catch_level=2", "--set", "sim.th1_limits=[0, 3.2]",
              "--print-scenario")
    assert res.exit_code == 0, res.output
    sc = loads(res.stdout)
    assert (sc.config.k1, sc.config.k2, sc.config.k3, sc.config.alpha) == (1.5, 2.0, 400.0, 0.15)
    assert (sc.sim.control_rate, sc.sim.u1_max, sc.sim.u2_max, sc.sim.rail) == (500, 22.3, 6.35, 0.5)
    assert sc.sim.noise_std == (1e-4,) * 6 and sc.sim.delay == 1 and sc.seed == 9
    assert sc.config.catch_level == 2.0 and sc.sim.th1_limits == (0.0, 3.2)
    assert sc.duration == 3.0
    # the printed file loads back to the same objects, and printing it again gives the same text
    f = tmp_path / "s.toml"
    f.write_text(res.stdout)
    again = run("simulate", "--scenario", f, "--print-scenario")
    assert again.stdout == res.stdout
    assert load_scenario(f) == sc


def test_default_print_scenario_is_the_papers():
    res = run("simulate", "--print-scenario")
    assert loads(res.stdout) == default_scenario()


def test_command_line_overrides_the_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("duration = 5\n[controller]\nk3 = 800\n[sim]\nu1_max = 10\n")
    sc = loads(run("simulate", "--scenario", f, "--k3", "600", "--print-scenario").stdout)
    assert sc.config.k3 == 600 and sc.sim.u1_max == 10 and sc.duration == 5


def test_simulate_figure(tmp_path):
    for ext, magic in ((".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")):
        res = run("simulate", "--duration", "0.3", "--figure", tmp_path / f"f{ext}", "-q")
        assert res.exit_code == 0, res.output
        assert (tmp_path / f"f{ext}").read_bytes()[:len(magic)] == magic


def test_figure_on_another_pair_is_refused_before_a_controller_is_built(tmp_path, monkeypatch):
    """The overview figure draws the paper's pair only: another plant or controller is refused
    (one line, status 2, nothing written) before the scenario builds its controller."""
    import dipc.sim.runs

    def built(*args, **kwargs):
        raise AssertionError("a controller was built before the refusal")

    monkeypatch.setattr(dipc.sim.runs, "build_controller", built)
    for pair in (["--plant", "pendubot"], ["--plant", "triple"], ["--controller", "lqr"]):
        res = run("simulate", *pair, "--duration", "0.2", "--out", tmp_path / "r",
                  "--figure", tmp_path / "f.png")
        assert_bad_input(res, "--figure", "must be absent", "the overview figure draws the paper's pair")
        assert list(tmp_path.iterdir()) == []


def test_overwrite_protection_checks_every_target_first(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "metrics.json").write_text("mine")
    res = run("simulate", "--duration", "0.2", "--out", out)
    assert_bad_input(res, "metrics.json", "already exists", "--force")
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json"]  # nothing half-written
    assert (out / "metrics.json").read_text() == "mine"
    fig = tmp_path / "f.png"
    fig.write_bytes(b"x")
    res = run("simulate", "--duration", "0.2", "--out", tmp_path / "new", "--figure", fig)
    assert_bad_input(res, "f.png")
    assert not (tmp_path / "new").exists()
    res = run("simulate", "--duration", "0.2", "--out", out, "--figure", fig, "--force", "-q")
    assert res.exit_code == 0
    assert json.loads((out / "metrics.json").read_text())["duration"] == 0.2
    assert fig.read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)


@pytest.mark.parametrize("args, needles", [
    (["--initial-state", "0,0,nan,0,0,0"], ["initial_state.th1", "--initial-state"]),
    (["--initial-state", "0,0,inf,0,0,0"], ["initial_state.th1 = inf: must be finite"]),
    (["--initial-state", "0,0,1"], ["6 comma-separated"]),
    (["--initial-state", "0", "0", "1.45", "0", "0", "0"], ["one comma-separated value"]),
    (["--k3", "-1"], ["controller.k3 = -1.0", "(from --k3)"]),
    (["--k3", "2000"], ["sim.control_rate = 1000.0: must be ≥ 2000 Hz", "--control-rate"]),
    (["--control-rate", "100"], ["sim.control_rate = 100.0", "(from --control-rate)"]),
    (["--alpha", "3"], ["controller.alpha = 3.0", "π/2"]),
    (["--u1-max", "0"], ["sim.u1_max = 0.0"]),
    (["--rail", "nan"], ["sim.rail = nan"]),
    (["--delay", "-2"], ["sim.delay = -2"]),
    (["--delay", "1.5"], ["'1.5' is not a valid integer"]),
    (["--duration", "abc"], ["'--duration'", "not a valid float"]),
    (["--duration", "0"], ["duration = 0.0"]),
    (["--noise-std", "1,2"], ["sim.noise_std"]),
    (["--noise-std", "-1"], ["sim.noise_std"]),
    (["--set", "params.m0=-1"], ["params.m0 = -1.0: must be > 0 kg"]),
    (["--set", "controller.k33=1"], ["did you mean 'controller.k3'"]),
    (["--set", "nonsense"], ["KEY=VALUE"]),
    (["--k4", "1"], ["No such option", "--k3"]),
    (["--scenario", "no/such.toml"], ["no such file"]),
    (["--figure", "f.jpg"], [".png, .svg, .pdf"]),
])
def test_simulate_bad_input(args, needles):
    assert_bad_input(run("simulate", *args), *needles)


def test_bad_scenario_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller]\nk3 = \n")
    assert_bad_input(run("simulate", "--scenario", bad), "bad.toml: not valid TOML")
    neg = tmp_path / "neg.toml"
    neg.write_text("[params]\nm1 = -0.2\n")
    assert_bad_input(run("info", "--scenario", neg), "params.m1 = -0.2: must be > 0 kg")
    typo = tmp_path / "typo.toml"
    typo.write_text("[sim]\nu1max = 3\n")
    assert_bad_input(run("simulate", "--scenario", typo), "did you mean 'sim.u1_max'")


def test_out_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    assert_bad_input(run("simulate", "--duration", "0.1", "--out", f))


# ----------------------------------------------------------------------------- plot, animate

def test_plot(run_dir, tmp_path):
    res = run("plot", run_dir, "-o", tmp_path / "o.svg")
    assert res.exit_code == 0 and "wrote" in res.stdout
    assert b"<svg" in (tmp_path / "o.svg").read_bytes()[:3000]
    res = run("plot", run_dir / "trajectory.npz", "-o", tmp_path / "f5.pdf", "--kind", "fig5")
    assert res.exit_code == 0
    assert (tmp_path / "f5.pdf").read_bytes()[:4] == b"%PDF"
    assert_bad_input(run("plot", run_dir, "-o", tmp_path / "o.svg"), "already exists")
    assert run("plot", run_dir, "-o", tmp_path / "o.svg", "--force").exit_code == 0


def test_plot_default_output_next_to_the_trajectory(tmp_path, run_dir):
    src = tmp_path / "t.npz"
    shutil.copy(run_dir / "trajectory.npz", src)
    assert run("plot", src, "-q").exit_code == 0
    assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, needles", [
    (["nope.npz"], ["trajectory = 'nope.npz'"]),
    (["{dir}", "-o", "x.gif"], [".png, .svg, .pdf"]),
    (["{dir}", "--kind", "pie"], ["'pie' is not one of"]),
])
def test_plot_bad_input(args, needles, run_dir):
    args = [a.replace("{dir}", str(run_dir)) for a in args]
    assert_bad_input(run("plot", *args), *needles)


def test_plot_not_a_trajectory(tmp_path):
    f = tmp_path / "x.npz"
    f.write_bytes(b"not a zip")
    assert_bad_input(run("plot", f), "an NPZ written by dipc")
    assert_bad_input(run("plot", tmp_path), "holding trajectory.npz")


def test_animate(run_dir, tmp_path):
    out = tmp_path / "a.gif"
    res = run("animate", run_dir, "-o", out, "--fps", "5", "--end", "0.6", "--dpi", "30")
    assert res.exit_code == 0, res.output
    assert "4 frames" in res.stdout
    with Image.open(out) as im:
        assert im.n_frames == 4
    assert_bad_input(run("animate", run_dir, "-o", out), "already exists", "--force")
    res = run("animate", run_dir, "-o", out, "--fps", "5", "--end", "0.2", "--dpi", "30",
              "--force", "--speed", "0.5")
    assert res.exit_code == 0
    with Image.open(out) as im:
        assert im.n_frames == 3


@pytest.mark.parametrize("args, needles", [
    (["-o", "x.avi"], [".gif, .mp4 or .html"]),
    (["--fps", "0"], ["fps = 0.0"]),
    (["--speed", "-1"], ["speed = -1.0"]),
    (["--start", "5", "--end", "1"], ["start/end"]),
    (["--dpi", "5"], ["--dpi"]),
])
def test_animate_bad_input(args, needles, run_dir, tmp_path):
    args = [a if a != "x.avi" else str(tmp_path / a) for a in args]
    assert_bad_input(run("animate", run_dir, "-o", tmp_path / "a.gif", *args)
                     if "-o" not in args else run("animate", run_dir, *args), *needles)


def test_animate_mp4_without_ffmpeg(run_dir, tmp_path, monkeypatch):
    import dipc.animate as A

    monkeypatch.setattr(A, "find_ffmpeg", lambda: None)
    assert_bad_input(run("animate", run_dir, "-o", tmp_path / "a.mp4"),
                     "pip install imageio-ffmpeg", "apt-get install ffmpeg")


# ----------------------------------------------------------------------------- info, reproduce

def test_info():
    res = run("info")
    assert res.exit_code == 0
    out = res.stdout
    for needle in ("E2T = m2·g·(l1 + d2) = 0.615087 J", "K columns", "closed-loop poles",
                   "linearized loop stable", "safe for k3 = 1000 from 1000 Hz", "catch:",
                   "m0  = 1.1"):
        assert needle in out, needle


def test_info_follows_overrides():
    res = run("info", "--k3", "500", "--control-rate", "500", "--set",
              "controller.lqr_design='continuous'")
    assert res.exit_code == 0
    assert "safe for k3 = 500 from 500 Hz" in res.stdout
    assert "continuous, stable if Re < 0" in res.stdout
    assert_bad_input(run("info", "--control-rate", "10"), "sim.control_rate = 10.0")


def test_reproduce(tmp_path):
    out = tmp_path / "rep"
    res = run("reproduce", "--out", out, "--quiet")
    assert res.exit_code == 0, res.output
    assert STABLE_KEYS <= set(json.loads((out / "metrics.json").read_text()))
    assert (out / "report.md").is_file()
    # the first call's compiling is not called the run time: the run alone is timed again
    timing = (out / "report.md").read_text(encoding="utf-8")
    assert "Run time:" not in timing and "the first time (compiling" in timing
    assert "s run again" in timing
    assert_bad_input(run("reproduce", "--out", out))  # existing files: refused without --force


def test_reproduce_needs_out():
    assert_bad_input(run("reproduce"), "Missing option '--out'")


# ----------------------------------------------------------------------------- the frame

def test_version_and_help():
    res = run("--version")
    assert res.exit_code == 0 and res.stdout.strip() == f"dipc {dipc.__version__}"
    assert run().exit_code == 0
    for cmd in ("simulate", "reproduce", "plot", "animate", "info"):
        res = run(cmd, "--help")
        assert res.exit_code == 0
        assert "Example" in res.stdout and f"dipc {cmd}" in res.stdout
    assert_bad_input(run("bogus"), "No such command 'bogus'")


def test_unexpected_crash_is_exit_1_without_traceback(monkeypatch):
    from dipc import scenario

    def broken(self, engine="auto"):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(scenario.Scenario, "run", broken)
    res = run("simulate", "--duration", "0.1")
    assert res.exit_code == 1
    assert res.stderr.startswith("dipc: internal error: RuntimeError: kaboom")
    assert "Traceback" not in res.output


def test_progress_only_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    assert not wanted(stream=io.StringIO())
    assert wanted(stream=Tty()) and not wanted(quiet=True, stream=Tty())
    tty = Tty()
    import time

    with Progress("working", enabled=True, stream=tty, delay=0.0, interval=0.01) as p:
        p(3, 10)
        t0 = time.monotonic()  # wait for the drawing thread, however busy the machine
        while "working 3/10" not in tty.getvalue() and time.monotonic() - t0 < 10.0:
            time.sleep(0.01)
    text = tty.getvalue()
    assert "working 3/10 (30%)" in text and text.endswith("\r\x1b[K")
    quiet = Tty()
    with Progress("working", enabled=False, stream=quiet, delay=0.0):
        time.sleep(0.03)
    assert quiet.getvalue() == ""


def _dipc_command():
    exe = shutil.which("dipc")
    return [exe] if exe else [sys.executable, "-c", "from dipc.cli import main; main()"]


def test_real_process_exit_codes(tmp_path):
    env = dict(os.environ, DIPC_DEBUG="")
    bad = subprocess.run(_dipc_command() + ["simulate", "--initial-state=0,0,nan,0,0,0",
                                            "--duration", "1"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.startswith("dipc: error: initial_state.th1")
    assert len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr
    good = subprocess.run(_dipc_command() + ["simulate", "--initial-state", "-0.1,0,1.45,0,-2.1,0",
                                             "--duration", "0.3", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert good.returncode == 0, good.stderr
    assert good.stderr == ""
    assert (tmp_path / "r" / "metrics.json").is_file()


# ----------------------------------------------------------------------------- issue 14: bad input

@pytest.mark.parametrize("args,needles", [
    (["--set", "sim.substeps=1e8"], ["sim.substeps = 100000000", "≤ 125000", "RK4 steps",
                                     "(from --set sim.substeps)"]),
    (["--control-rate", "1e12"], ["sim.control_rate = 1000000000000.0", "≤ 1.25e+08 Hz",
                                  "(from --control-rate)"]),
    (["--duration", "1e5"], ["duration = 100000.0", "bytes", "record_every", "(from --duration)"]),
    (["--duration", "1e-9"], ["duration = 1e-09", "at least one control period", "(from --duration)"]),
    (["--set", "params.m0=1e300"], ["params.m0 = 1e+300", "LQR"]),
    (["--set", "plant.m2=-0.1"], ["plant.m2 = -0.1: must be > 0 kg", "(from --set plant.m2)"]),
    (["--set", "plant.kind='pendubot'"], ["plant.kind = 'pendubot': must be 'dipc' in a change",
                                          "start from it with --plant"]),
    (["--set", "plant.mass=1"], ["plant.mass = 1: unknown key"]),
])
def test_simulate_refuses_work_limits_degenerate_models_and_bad_plants(args, needles):
    """One line, exit 2, before anything runs (these used to hang, end in a MemoryError or a
    LinAlgError reported as a bug, or be refused as an unknown key)."""
    for cmd in ("simulate", "info"):
        if cmd == "info" and "params.m0=1e300" not in args and "plant" not in " ".join(args):
            continue
        line = assert_bad_input(run(cmd, *args), *needles)
        assert "Warning" not in line


def test_degrees_and_odd_parameters_warn_in_one_line():
    res = run("simulate", "--initial-state", "0,0,90,0,-120,0", "--duration", "0.01")
    assert res.exit_code == 0, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dipc: warning: initial_state.th1 = 90"), lines
    assert "radians" in lines[0] and "pi/2" in lines[0] and "-2*pi/3" in lines[0]
    from dipc import params as params_module

    params_module._WARNED.clear()
    res = run("simulate", "--set", "params.d1=0.5", "--duration", "0.01")
    assert res.exit_code == 0
    assert res.stderr.strip().splitlines() == [
        l for l in res.stderr.strip().splitlines() if l.startswith("dipc: warning: d1 = 0.5 m > l1 = 0.39 m")]
    assert len(res.stderr.strip().splitlines()) == 1
    assert run("simulate", "--duration", "0.01").stderr == ""


def test_a_plant_that_differs_from_the_model(tmp_path):
    """--set plant.m2 simulates a heavier link 2 under a controller that believes the paper's;
    the run's scenario.toml keeps the [plant] table and runs the same again."""
    res = run("simulate", "--set", "plant.m2=0.12", "--duration", "0.5", "--out", tmp_path / "a")
    assert res.exit_code == 0, res.output
    assert "simulated plant differs from the controller's model: m2 = 0.12 kg (model 0.1)" in res.stdout
    sc = load_scenario(tmp_path / "a" / "scenario.toml")
    assert sc.plant == (("m2", 0.12),) and sc.params == dipc.PAPER
    traj = dipc.Trajectory.load(tmp_path / "a" / "trajectory.npz")
    direct = dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.5,
                           plant=dipc.PAPER.replace(m2=0.12))
    assert traj.states.tolist() == direct.states.tolist()
    text = run("simulate", "--set", "plant.m2=0.12", "--print-scenario").stdout
    assert "[plant]" in text and "m2 = 0.12" in text and loads(text).plant == sc.plant
    again = run("simulate", "--scenario", tmp_path / "a" / "scenario.toml", "--out", tmp_path / "b", "-q")
    assert again.exit_code == 0
    assert dipc.Trajectory.load(tmp_path / "b" / "trajectory.npz").states.tolist() == traj.states.tolist()
    info = run("info", "--scenario", tmp_path / "a" / "scenario.toml")
    assert info.exit_code == 0 and "m2 = 0.12 kg (model 0.1)" in info.stdout
