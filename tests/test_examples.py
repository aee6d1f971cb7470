"""Every example runs (with short durations): the scenario files and the Python scripts."""

from __future__ import annotations

import ast
import importlib.util
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import dipc
from dipc.cli import cli
from dipc.scenario import default_scenario, load_scenario

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
TOMLS = sorted(EXAMPLES.glob("*.toml"))
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


def test_the_promised_examples_exist():
    assert {p.name for p in TOMLS} >= {"paper.toml", "hanging.toml", "actuator_limited.toml",
                                       "noisy.toml"}
    assert {p.name for p in SCRIPTS} >= {"reproduce.py", "own_start_state.py",
                                         "actuator_limits.py", "custom_controller.py"}


def test_scenario_files_say_what_they_promise():
    paper = load_scenario(EXAMPLES / "paper.toml")
    d = default_scenario()
    assert (paper.params, paper.config, paper.sim, paper.initial_state, paper.duration) == (
        d.params, d.config, d.sim, d.initial_state, d.duration)
    hanging = load_scenario(EXAMPLES / "hanging.toml")
    assert hanging.initial_state == (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)
    limited = load_scenario(EXAMPLES / "actuator_limited.toml")
    assert (limited.sim.u1_max, limited.sim.u2_max) == (22.3, 6.35)
    noisy = load_scenario(EXAMPLES / "noisy.toml")
    assert all(0 < v < 0.01 for v in noisy.sim.noise_std) and noisy.seed == 1


@pytest.mark.parametrize("path", TOMLS, ids=lambda p: p.name)
def test_scenario_file_runs(path, tmp_path):
    sc = load_scenario(path).replace(duration=0.4)
    traj = sc.run()
    assert traj.stop_reason == "duration" and traj.t[-1] == pytest.approx(0.4)
    res = CliRunner().invoke(cli, ["simulate", "--scenario", str(path), "--duration", "0.2",
                                   "--out", str(tmp_path / "o"), "-q"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "o" / "metrics.json").is_file()


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"example_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


ARGS = {
    "reproduce.py": ["--duration", "0.5", "--out", "{tmp}/rep"],
    "own_start_state.py": ["--duration", "0.5", "--initial-state=-0.1,0,pi/2,0,pi,0",
                           "--figure", "{tmp}/own.png"],
    "actuator_limits.py": ["--duration", "0.5"],
    "custom_controller.py": ["--duration", "0.6", "--figure", "{tmp}/custom.png"],
}
EXPECT = {
    "reproduce.py": ["t_pump_end", "paper", "wrote"],
    "own_start_state.py": ["Trajectory(", "balanced at the end", "wrote"],
    "actuator_limits.py": ["22.3", "6.35"],
    "custom_controller.py": ["hold", "catch", "balanced at the end"],
}


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_script_runs(path, tmp_path, capsys):
    args = [a.replace("{tmp}", str(tmp_path)) for a in ARGS.get(path.name, ["--duration", "0.5"])]
    assert _load(path).main(args) == 0
    out = capsys.readouterr().out
    for needle in EXPECT.get(path.name, []):
        assert needle in out, (needle, out)
    for a in args:
        if a.endswith(".png"):
            assert Path(a).read_bytes()[:4] == b"\x89PNG"


def test_a_script_as_a_real_process(tmp_path):
    res = subprocess.run([sys.executable, str(EXAMPLES / "custom_controller.py"), "--duration",
                          "0.4"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "catch" in res.stdout


def test_a_quick_benchmark_run_writes_only_untracked_files():
    """benchmarks/run.py --quick must not overwrite the tracked results (latest-quick.*)."""
    path = EXAMPLES.parent / "benchmarks" / "run.py"
    spec = importlib.util.spec_from_file_location("bench_run", path)
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    quick = run.output_dir(run.parse_args(["--quick"]))
    assert quick == path.parent / "results" / "local"
    assert run.output_dir(run.parse_args([])) == path.parent / "results"
    assert run.output_dir(run.parse_args(["--quick", "--out", "x"])) == Path("x")
    if shutil.which("git") and (EXAMPLES.parent / ".git").exists():
        probe = (quick / "latest-quick.json").relative_to(EXAMPLES.parent).as_posix()
        res = subprocess.run(["git", "-C", str(EXAMPLES.parent), "check-ignore", "-q", "--no-index",
                              probe])
        assert res.returncode == 0, f"{probe} is not ignored by git"


def test_the_runs_the_example_docstrings_show_balance():
    """A docstring shows its command's output (tests/test_docs.py keeps it current); the runs
    it shows must be ones that work: 'balanced at the end: True', never False."""
    shown = 0
    for path in SCRIPTS:
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
        for line in doc.splitlines():
            if "balanced at the end" in line:
                shown += 1
                assert "balanced at the end: True" in line, (path.name, line)
    assert shown >= 2


def test_the_impulse_examples_are_the_documented_runs():
    """examples/pendubot_impulse.toml is the dfki box's run (its plant, start, duration, rate,
    limit and the controller's settings); examples/triple_impulse.toml the triple's run from
    hanging of benchmarks/triple.py (its settings, rate and start)."""
    from dipc.boxes import load as load_box

    box = load_box("dfki")
    sc = load_scenario(EXAMPLES / "pendubot_impulse.toml")
    assert sc.plant == "pendubot" and sc.controller == "impulse"
    def same(a, b):
        return {k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in a.items()} == {
            k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in b.items()}

    st = dict(sc.settings)
    assert same({k: st[k] for k in box.settings}, box.settings)
    from dipc.controllers.impulse import ImpulseSettings

    defaults = ImpulseSettings()
    assert all(v == getattr(defaults, k) for k, v in st.items() if k not in box.settings)
    assert sc.initial_state == pytest.approx(box.initial_state) and sc.duration == box.duration
    rs = box.sim_config()
    assert (sc.sim.control_rate, sc.sim.substeps, sc.sim.u_max) == (rs.control_rate,
                                                                   rs.substeps, rs.u_max)
    tri = load_scenario(EXAMPLES / "triple_impulse.toml")
    tb = _load(Path(__file__).resolve().parents[1] / "benchmarks" / "triple.py")
    assert tri.plant == "triple" and tri.controller == "impulse"
    ts = dict(tri.settings)
    assert {k: ts[k] for k in tb.SETTINGS} == tb.SETTINGS and tri.sim.control_rate == tb.RATE
    assert all(v == getattr(defaults, k) for k, v in ts.items() if k not in tb.SETTINGS)
    assert tri.initial_state == pytest.approx(tuple(dipc.plant("triple").start))
