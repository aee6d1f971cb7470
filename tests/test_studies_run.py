"""Running studies: executors agree run for run, resuming after Ctrl-C / a killed client / a
killed worker loses and recomputes nothing, the store refuses another study's results, the CLI
never shows a traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import dipc
from dipc.studies import InlineExecutor, LocalExecutor, executors, run_study
from dipc.studies.cli import study_command
from dipc.studies.runner import run_chunk
from dipc.studies.spec import parse_study
from dipc.studies.store import META_HASH, META_STUDY, META_VERSION, tables_equal

STUDY = """\
[study]
name = "tiny"
duration = 1.5
seed = 9
chunk_size = 8
metrics = ["success", "times", "peaks", "travel", "final_state", "stop_reason"]

[fixed]
u1_max = 60.0

[starts]
sampling = "lhs"
n = 4
start_th2 = { offset = [-0.2, 0.2] }

[[sweep]]
name = "m2"
plant_m2 = { relative = [-0.3, 0.3], steps = 3 }

[[sweep]]
name = "noisy"
sampling = "random"
n = 3
alpha = { range = [0.15, 0.25] }
noise_level = [0.0, 1.0]
"""
N_RUNS = 3 * 4 + 3 * 2 * 4


def write_study(tmp_path, text=STUDY, name="tiny.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted study, run inline (one process)."""
    d = tmp_path_factory.mktemp("ref")
    res = run_study(write_study(d), d / "out", InlineExecutor(), report=False)
    return res.table


def test_inline_study_rows_metadata_and_resume(reference, tmp_path):
    t = reference
    assert t.num_rows == N_RUNS
    assert t.column("run").to_pylist() == list(range(N_RUNS))
    for c in ("sweep", "plant_m2", "plant_m2_rel", "alpha", "noise_level", "start_th2",
              "start_th2_offset", "success", "t_balance", "max_abs_u1", "final_th2", "stop_reason"):
        assert c in t.column_names, c
    meta = t.schema.metadata
    assert meta[META_STUDY].decode() == STUDY
    assert meta[META_VERSION].decode() == dipc.__version__
    assert meta[META_HASH].decode() == parse_study(STUDY).hash
    # the inputs are respected: u1 saturated at the fixed limit
    assert np.all(t.column("max_abs_u1").to_numpy() <= 60.0 + 1e-9)
    # running again in the same folder reuses everything
    out = tmp_path / "out"
    first = run_study(write_study(tmp_path), out, InlineExecutor(), report=False)
    again = run_study(write_study(tmp_path), out, InlineExecutor(), report=False)
    assert first.computed == N_RUNS and again.computed == 0
    assert tables_equal(again.table, reference)


def test_local_processes_equal_inline_run_for_run(reference, tmp_path):
    with LocalExecutor(workers=2) as ex:
        res = run_study(write_study(tmp_path), tmp_path / "out", ex, report=False)
    assert tables_equal(res.table, reference)


def test_a_row_equals_a_direct_simulate_many_call(reference):
    t = reference.to_pydict()
    i = 5
    start = [t[f"start_{s}"][i] for s in ("x", "xd", "th1", "th1d", "th2", "th2d")]
    r = dipc.simulate_many(np.array([start]), 1.5, u1_max=60.0, plant_m2=t["plant_m2"][i])
    assert r["max_abs_u1"][0] == t["max_abs_u1"][i]
    assert r["t_pump_end"][0] == t["t_pump_end"][i] or (
        np.isnan(r["t_pump_end"][0]) and np.isnan(t["t_pump_end"][i]))
    assert r["final_state"][0][4] == t["final_th2"][i]


def test_changed_study_is_refused_unless_forced(tmp_path):
    out = tmp_path / "out"
    run_study(write_study(tmp_path), out, InlineExecutor(), report=False)
    changed = write_study(tmp_path, STUDY.replace("seed = 9", "seed = 10"), "changed.toml")
    with pytest.raises(dipc.ConfigError, match="different study file.*--force"):
        run_study(changed, out, InlineExecutor(), report=False)
    res = run_study(changed, out, InlineExecutor(), force=True, report=False)
    assert res.computed == N_RUNS
    assert res.table.schema.metadata[META_HASH].decode() == parse_study(changed.read_text()).hash


# ---- a worker that dies mid-chunk ---------------------------------------------------------

def dying_chunk(task):
    """run_chunk, except that the worker process dies the first time it gets run 16's chunk."""
    marker = Path(os.environ["DIPC_TEST_MARKER"])
    if 16 in list(task["columns"]["run"]) and not marker.exists():
        marker.write_text("died once\n")
        os._exit(17)
    return run_chunk(task)


class DyingExecutor(LocalExecutor):
    def run(self, fn, tasks, on_result):
        return super().run(dying_chunk, tasks, on_result)


def test_killed_worker_has_its_chunk_redone(reference, tmp_path, monkeypatch):
    marker = tmp_path / "marker"
    monkeypatch.setenv("DIPC_TEST_MARKER", str(marker))
    with DyingExecutor(workers=2) as ex:
        res = run_study(write_study(tmp_path), tmp_path / "out", ex, report=False)
    assert marker.exists()
    assert tables_equal(res.table, reference)


# ---- interrupting the client ----------------------------------------------------------------

SLOW = STUDY.replace("chunk_size = 8", "chunk_size = 3").replace("duration = 1.5", "duration = 3.0")


GATED = Path(__file__).with_name("_gated_study.py")


def _start(study, out, gate):
    """The study in a subprocess whose worker runs one chunk per token in ``gate``."""
    # faulthandler: a client that does not end is sent SIGABRT by _end, which prints where
    # each of its threads stood
    # the client starts with Ctrl-C's default action, as from a shell: a child inherits an
    # ignored SIGINT, and Python then leaves it ignored (no KeyboardInterrupt at all), so the
    # test must not depend on what earlier tests in this worker process did to SIGINT
    env = dict(os.environ, DIPC_TEST_GATE=str(gate), PYTHONFAULTHANDLER="1")
    return subprocess.Popen([sys.executable, str(GATED), str(study), "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _end(proc, timeout=60.0):
    """(stdout, stderr) of ``proc`` once it has exited; if it has not within ``timeout``, fail
    with the processes left in its group and the client's thread stacks (never hang)."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        ps = subprocess.run(["ps", "-o", "pid,ppid,stat,etime,wchan:20,args", "-g",
                             str(proc.pid)], capture_output=True, text=True).stdout
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGABRT)   # faulthandler prints the stacks
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = proc.communicate(timeout=30)
        pytest.fail(f"the study client did not end within {timeout:.0f} s; client exited: "
                    f"{proc.returncode}; this process's SIGINT handler: "
                    f"{signal.getsignal(signal.SIGINT)}\nprocesses:\n{ps}\nstderr:\n{err}")


def _give_tokens(gate, first, n):
    for i in range(first, first + n):
        (gate / f"tok-{i:03d}").write_text("")


def _wait_parts(proc, out, n, timeout=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if len(list((out / "parts").glob("*.parquet"))) >= n:
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def test_interrupted_study_resumes_without_recomputing(tmp_path, monkeypatch):
    study = write_study(tmp_path, SLOW, "slow.toml")
    n_chunks = -(-N_RUNS // 3)
    ref = run_study(study, tmp_path / "ref", InlineExecutor(), report=False).table
    out = tmp_path / "out"
    gate = tmp_path / "gate"
    gate.mkdir()
    # 1) Ctrl-C: exit 130, a one-line message, no traceback, the finished chunk on disk
    p = _start(study, out, gate)
    _give_tokens(gate, 0, 1)
    assert _wait_parts(p, out, 1), _end(p, 5)
    os.killpg(p.pid, signal.SIGINT)
    _, err = _end(p)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == [   # one line, no traceback
        f"interrupted: 3 finished runs are saved in {out}; run the same command again to "
        "resume"], err
    assert len(list((out / "parts").glob("*.parquet"))) == 1
    # 2) a killed client (and its worker): SIGKILL to the whole process group
    p = _start(study, out, gate)
    _give_tokens(gate, 1, 2)
    assert _wait_parts(p, out, 3), _end(p, 5)
    os.killpg(p.pid, signal.SIGKILL)
    _end(p)
    parts = {f.name: f.stat().st_mtime_ns for f in (out / "parts").glob("*.parquet")}
    assert len(parts) == 3 < n_chunks
    assert not (out / "results.parquet").exists()
    # 3) start again: only the missing chunks run, and the table equals the uninterrupted one
    # (in this process, on the inline executor: what is resumed is the store's, whatever
    # executor runs the rest; steps 1) and 2) ran the study as a process with its own worker)
    monkeypatch.setattr(executors, "make_executor", lambda *a, **k: InlineExecutor())
    assert study_command([str(study), "--out", str(out), "--quiet", "--no-report"]) == 0
    for name, mtime in parts.items():
        assert (out / "parts" / name).stat().st_mtime_ns == mtime, name
    assert not list((out / "parts").glob("*.tmp"))
    table = pq.read_table(out / "results.parquet")
    assert tables_equal(table, ref)


# ---- the command line -----------------------------------------------------------------------

def test_study_command_closes_its_executor_when_the_study_is_refused(tmp_path, monkeypatch):
    """A study refused after its executor started (here: run_study raising a DipcError) still
    closes the executor (its worker processes or Dask client), and the refusal is status 2."""
    from dipc.studies import cli as study_cli

    closed = []

    class Recording(InlineExecutor):
        def close(self):
            closed.append(True)

    def refused(*args, **kwargs):
        raise dipc.DipcError("refused mid-study")

    monkeypatch.setattr(executors, "make_executor", lambda *a, **k: Recording())
    monkeypatch.setattr(study_cli, "run_study", refused)
    assert study_command([str(write_study(tmp_path)), "--out", str(tmp_path / "o"), "-q"]) == 2
    assert closed == [True]


@pytest.mark.parametrize("exc, status, word", [("Terminated", 143, "terminated"),
                                               ("KeyboardInterrupt", 130, "interrupted")])
def test_study_command_status_of_an_interrupted_study(tmp_path, monkeypatch, capsys, exc,
                                                      status, word):
    """SIGTERM (Terminated) and Ctrl-C inside a study end study_command with 143 and 130 and
    one line, the way a shell reports them (click hands back the status the study chose)."""
    from dipc.studies import cli as study_cli

    def interrupted(*args, **kwargs):
        raise getattr(study_cli, exc, KeyboardInterrupt)()

    monkeypatch.setattr(executors, "make_executor", lambda *a, **k: InlineExecutor())
    monkeypatch.setattr(study_cli, "run_study", interrupted)
    out = tmp_path / "out"
    assert study_command([str(write_study(tmp_path)), "--out", str(out), "-q"]) == status
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{word}: 0 finished runs are saved in {out}; run the same command again "
                   "to resume"], err


def test_cli_bad_input_is_one_line_and_status_2(tmp_path, capsys):
    # a long path is shortened in the middle: the file name stays in the line
    assert study_command([str(tmp_path / ("deep" * 20) / "missing.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "missing.toml'" in err[0], err
    bad = write_study(tmp_path, STUDY.replace("plant_m2 =", "plant_mass2 ="), "bad.toml")
    assert study_command([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "sweep[0].plant_mass2" in err and "did you mean 'plant_m2'" in err
    assert "Traceback" not in err
    assert study_command([str(write_study(tmp_path)), "--scheduler", "nonsense"]) == 2
    assert "tcp://HOST:PORT" in capsys.readouterr().err


def test_cli_help_has_examples(capsys):
    from click.testing import CliRunner

    from dipc.cli import cli

    res = CliRunner().invoke(cli, ["study", "--help"])
    assert res.exit_code == 0
    assert "Examples:\n    dipc study builtin:smoke" in res.output
    for flag in ("--check", "--print", "--scheduler tcp://", "--report-only"):
        assert flag in res.output.split("Options:")[0], flag
    assert "--allow-other-version" in res.output


def test_cli_check_list_print_and_report(tmp_path, capsys):
    study = write_study(tmp_path)
    assert study_command([str(study), "--check"]) == 0
    assert f"{N_RUNS} runs in {-(-N_RUNS // 8)} chunks" in capsys.readouterr().out
    assert study_command(["--list"]) == 0
    assert "builtin:robustness" in capsys.readouterr().out
    assert study_command(["builtin:smoke", "--print"]) == 0
    assert capsys.readouterr().out.startswith("# A small study")
    out = tmp_path / "out"
    run_study(study, out, InlineExecutor(), report=True)
    for f in ("report.md", "summary.json", "study.toml", "manifest.json",
              "figures/success_vs_axes.png", "figures/distributions.png"):
        assert (out / f).is_file(), f
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| m2 |" in report and "success overall" in report
    (out / "report.md").unlink()
    assert study_command([str(study), "--out", str(out), "--report-only", "--quiet"]) == 0
    assert (out / "report.md").is_file()


def test_energy_metric_equals_the_recorded_runs(tmp_path):
    """energy_spent, accumulated in the compiled loop, equals metrics.energy_spent computed
    with NumPy from a recorded dipc.simulate of the same row; asking for it changes no other
    column."""
    text = """
[study]
duration = 1.0
metrics = ["success", "t_pump_end", "max_abs_u1", "final_state", "energy_spent"]
[[sweep]]
start_th2 = { offset = [-0.1, 0.1], steps = 3 }
"""
    res = run_study(parse_study(text, "e.toml"), tmp_path / "e", InlineExecutor(), report=False)
    t = res.table.to_pydict()
    e = np.asarray(t["energy_spent"])
    assert np.all(np.isfinite(e)) and np.all(e > 0)
    for i in range(len(e)):
        start = [t[f"start_{s}"][i] for s in ("x", "xd", "th1", "th1d", "th2", "th2d")]
        tr = dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), start, 1.0)
        assert e[i] == pytest.approx(dipc.metrics.energy_spent(tr), rel=1e-12)
    plain = run_study(parse_study(text.replace(', "energy_spent"', ""), "p.toml"), tmp_path / "p",
                      InlineExecutor(), report=False)
    for c in ("max_abs_u1", "final_th2", "success"):
        assert np.array_equal(plain.table.column(c).to_numpy(), res.table.column(c).to_numpy())


def test_progress_bar_shows_runs_success_and_time_left():
    import io

    from dipc.studies.engine import _Progress, show_progress

    assert show_progress(quiet=True) is False
    buf = io.StringIO()
    bar = _Progress(40, 10, 5, True, "demo", file=buf)
    bar.update(10, 10)
    bar.bar.refresh()
    text = buf.getvalue()
    bar.close()
    assert "demo" in text and "20/40" in text and "success 75.0 %" in text and "<" in text
    quiet = _Progress(40, 0, 0, False, "demo")
    quiet.update(10, 1)
    assert quiet.bar is None


# ---- a client that dies takes its workers with it; SIGTERM is Ctrl-C ------------------------

def _workers_of(proc, timeout=60.0):
    """The processes a gated study's client started (once its pool has started)."""
    psutil = pytest.importorskip("psutil")
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = psutil.Process(proc.pid).children(recursive=True)
        if any("resource_tracker" not in " ".join(k.cmdline()) for k in kids):
            return kids   # the workers and multiprocessing's resource tracker
        time.sleep(0.05)
    raise AssertionError("the study started no worker process")


def _gone(procs, timeout=15.0) -> list:
    """The processes still alive after ``timeout`` s (they are killed then, not left over)."""
    psutil = pytest.importorskip("psutil")
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    for p in alive:
        p.kill()
    return alive


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_client_leaves_no_worker_behind(tmp_path, sig):
    study = write_study(tmp_path, SLOW, "slow.toml")
    out, gate = tmp_path / "out", tmp_path / "gate"
    gate.mkdir()
    p = _start(study, out, gate)
    _give_tokens(gate, 0, 1)
    assert _wait_parts(p, out, 1), _end(p, 5)
    workers = _workers_of(p)
    os.kill(p.pid, sig)          # the client only, not its process group
    p.wait(timeout=60)
    alive = _gone(workers)       # (the workers hold the client's stderr open)
    _, err = _end(p)
    assert alive == [], "worker processes outlived their client"
    if sig == signal.SIGTERM:    # handled like Ctrl-C: one line, the saved runs, status 143
        assert p.returncode == 143, err
        assert err.strip().splitlines() == [
            f"terminated: 3 finished runs are saved in {out}; run the same command again to "
            "resume"], err
    assert len(list((out / "parts").glob("*.parquet"))) == 1


# ---- results of another dipc version ---------------------------------------------------------

def test_results_of_another_version_are_refused_unless_allowed(tmp_path, monkeypatch, capsys):
    from dipc.studies import store

    study = write_study(tmp_path)
    out = tmp_path / "out"
    with monkeypatch.context() as m:   # a folder filled by "dipc 0.0.9"
        m.setattr(store, "version", lambda: "0.0.9")
        run_study(study, out, InlineExecutor(), report=False)
    with pytest.raises(dipc.ConfigError, match=r"computed by dipc 0\.0\.9, this is dipc "
                       + dipc.__version__.replace(".", r"\.") + ".*--allow-other-version"):
        run_study(study, out, InlineExecutor(), report=False)
    assert study_command([str(study), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--allow-other-version" in err[0], err
    # asked for: reused, and the table says which version computed its rows
    res = run_study(study, out, InlineExecutor(), report=True, allow_other_version=True)
    assert res.computed == 0
    assert res.table.schema.metadata[store.META_VERSIONS] == b"0.0.9"
    man = store.StudyStore(out, res.spec).manifest()
    assert man["dipc_versions"] == sorted(["0.0.9", dipc.__version__])
    assert "computed by dipc 0.0.9" in (out / "report.md").read_text(encoding="utf-8")
    assert study_command([str(study), "--out", str(out), "--quiet", "--no-report",
                          "--allow-other-version"]) == 0


# ---- a script without a main guard -------------------------------------------------------------

def test_script_without_main_guard_is_told_what_to_add(tmp_path):
    study = write_study(tmp_path)
    script = tmp_path / "unguarded.py"
    script.write_text("from dipc.studies import LocalExecutor, run_study\n"
                      f"run_study({str(study)!r}, {str(tmp_path / 'out')!r}, "
                      "LocalExecutor(workers=1), report=False)\n", encoding="utf-8")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path)
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("dipc.errors.ConfigError: run_study was called while a local worker "
                           "process was starting"), r.stderr
    assert 'if __name__ == "__main__":' in last and "died" not in r.stderr


# ---- "caught, not settled" apart from "failed"; the smoke study lets its runs settle --------

def test_outcome_categories():
    from dipc.studies.runner import outcomes

    got = outcomes([True, False, False, False, False],
                   [1.3, 1.4, np.nan, 2.0, np.nan],
                   ["duration", "duration", "duration", "rail_limit", "non_finite"])
    assert got.tolist() == ["success", "caught, not settled", "failed", "failed", "failed"]


def test_caught_runs_that_have_not_settled_are_told_from_failures(tmp_path):
    """At 3 s the −10 % link-2 mass runs are caught (t_balance ≈ 1.4 s) but not yet settled:
    they are "caught, not settled", and the same runs given the smoke study's duration succeed."""
    from dipc.studies.builtin import BUILTIN

    smoke = parse_study(BUILTIN["smoke"], "builtin:smoke")
    assert smoke.duration >= 5.0
    text = ("[study]\nname = 'settle'\nduration = {d}\n[[sweep]]\nname = 'mass'\n"
            "fixed = {{ plant_m2 = {{ relative = -0.1 }} }}\nstart_th2 = {{ offset = [-0.1, 0.1], steps = 4 }}\n")
    short = run_study(parse_study(text.format(d=3.0), "s.toml"), tmp_path / "s", InlineExecutor())
    t = short.table.to_pydict()
    assert not any(t["success"]) and all(np.isfinite(t["t_balance"]))
    assert set(t["outcome"]) == {"caught, not settled"}
    report = (tmp_path / "s" / "report.md").read_text(encoding="utf-8")
    assert "outcomes: success 0, caught, not settled 4, failed 0" in report
    assert "| mass | 4 | 0.0 % | 100.0 % |" in report
    long = run_study(parse_study(text.format(d=smoke.duration), "l.toml"), tmp_path / "l",
                     InlineExecutor(), report=False)
    assert all(long.table.column("success").to_pylist())
    assert set(long.table.column("outcome").to_pylist()) == {"success"}


# ---- figures name their axes with symbol and unit; the ROA curves do not hide each other ---

def test_figure_axes_have_symbols_and_units():
    from dipc.studies.axes import AXES
    from dipc.studies.summary import _label

    # units from the laws: θ̈1 = −k3·θ̇1 and ẍ = −k2·ẋ give 1/s; α is an angle; k1 is a number
    assert _label("alpha", AXES) == "α [rad]"
    assert _label("k3", AXES) == "k₃ [1/s]" and _label("k2", AXES) == "k₂ [1/s]" and _label("k1", AXES) == "k₁"
    assert _label("plant_m2", AXES, rel=True) == "m₂ of the plant change [%]"
    assert _label("start_th2", AXES) == "θ₂ at the start [rad]"
    assert _label("u1_max", AXES) == "u₁ limit [N]" and _label("delay", AXES) == "measurement delay [samples]"
    for name, ax in AXES.items():   # a unit is always shown; only gains keep their field name
        assert not ax.unit or _label(name, AXES).endswith(f" [{ax.unit}]"), name
        assert ax.group == "control" or (ax.symbol and ax.symbol != name), name


def test_roa_figure_has_one_panel_per_variant(tmp_path, monkeypatch):
    from dipc.studies import summary

    seen = {}

    def keep(fig, path):
        seen["fig"] = fig
        return path.name

    monkeypatch.setattr(summary, "_save", keep)
    hist = [{"step": 0, "level": 10.0, "confirmed": False, "success_rate": 0.5},
            {"step": 1, "level": 0.1, "confirmed": True, "success_rate": 1.0}]
    levels = {n: {"history": hist, "confirmed_level": 0.1} for n in ("a", "b", "c", "d")}
    summary._roa_figure(levels, tmp_path / "roa.png")
    axes = seen["fig"].axes
    assert [a.get_title() for a in axes] == ["a", "b", "c", "d"]   # the same curves, apart
    assert {a.get_xlim() for a in axes} == {axes[0].get_xlim()}    # on the same scale


def test_a_worker_is_silent_about_what_the_plan_warned_of_once(monkeypatch):
    """0.2 item 10: a sweep of l1 that puts d1 beyond l1 (the shipped robustness study's own
    axis) warns once, in the process that validates the plan (the dipc command prints it as
    one line); a worker process running a chunk (a fresh process: nothing warned yet) printed
    it again, in Python's two-line format."""
    import warnings

    from dipc import params
    from dipc.errors import DipcWarning
    from dipc.studies.engine import chunk_task
    from dipc.studies.runner import validate_plan
    from dipc.studies.sampling import build_plan

    spec = parse_study(STUDY.replace("plant_m2 = { relative = [-0.3, 0.3]",
                                     "plant_l1 = { relative = [-0.5, 0.5]"))
    plan = build_plan(spec)
    for stage in ("plan", "worker"):
        monkeypatch.setattr(params, "_WARNED", set())   # a fresh process
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            if stage == "plan":
                validate_plan(spec, plan)
            else:
                run_chunk(chunk_task(spec, plan, 0))
        said = [str(w.message) for w in seen if issubclass(w.category, DipcWarning)]
        if stage == "plan":
            assert len(said) == 1 and "d1 = " in said[0] and "> l1" in said[0], said
        else:
            assert said == []
