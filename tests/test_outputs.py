"""Output files and folders (issue 14, items 3, 5, 9, 12, 13, 22): nothing a user saved is lost,
overwritten or deleted unasked; two writers of one folder never mix (the second is refused);
every output is checked before any work; damaged input files get a one-line answer.

Truth: the bytes the user put on disk before the command (still there, unchanged), the exit
status and message the issue asks for, and a second process that holds the folder's lock
(started and waited for, so nothing depends on timing).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from dipc import _outdir, control

P = dipc.PAPER
SRC = str(Path(dipc.__file__).resolve().parent.parent)

STUDY = """\
[study]
name = "files"
duration = 0.2
seed = 3
chunk_size = 4
metrics = ["success", "times", "peaks", "stop_reason"]

[[sweep]]
name = "m2"
plant_m2 = { relative = [-0.1, 0.1], steps = 3 }
"""


@pytest.fixture(scope="module")
def traj():
    return dipc.simulate(P, control.ConstantInput(0.5, 0.0), dipc.PAPER_START, 0.05,
                         engine="python")


@pytest.fixture(scope="module")
def npz(traj, tmp_path_factory):
    return traj.save(tmp_path_factory.mktemp("npz") / "trajectory.npz")


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


# ----------------------------------------------------------------------------- a lock holder

class Holder:
    """Another process holding ``folder``'s lock until told to stop (or killed)."""

    def __init__(self, folder: Path):
        # the lock's own module, without the package's __init__ (numpy, numba, the plants:
        # a second of CPU per holder that holds no lock)
        code = textwrap.dedent(f"""
            import sys, types
            sys.path.insert(0, {SRC!r})
            pkg = types.ModuleType("dipc")
            pkg.__path__ = [{str(Path(SRC) / "dipc")!r}]
            sys.modules["dipc"] = pkg
            from dipc._util import outdir as _outdir
            with _outdir.folder_lock({str(folder)!r}, "holder test"):
                print("locked", flush=True)
                sys.stdin.readline()
        """)
        self.p = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True)
        assert self.p.stdout.readline().strip() == "locked"  # waits: no timing involved

    def stop(self):
        if self.p.poll() is None:
            self.p.stdin.write("\n")
            self.p.stdin.flush()
        self.p.wait(timeout=30)

    def kill(self):
        self.p.send_signal(signal.SIGKILL)
        self.p.wait(timeout=30)


# ----------------------------------------------------------------------------- item 5: one writer

def test_second_simulate_into_a_held_folder_is_refused(tmp_path):
    out = tmp_path / "run"
    h = Holder(out)
    try:
        res = run("simulate", "--duration", "0.05", "--out", out, "--force", "-q")
        line = one_line_error(res, str(out), "being written", f"process {h.p.pid}",
                              "holder test")
        assert "Traceback" not in line
        assert sorted(p.name for p in out.iterdir()) == [_outdir.LOCK_NAME]  # nothing written
    finally:
        h.stop()
    assert not out.exists()  # the holder created it, wrote nothing and removed it again
    assert run("simulate", "--duration", "0.05", "--out", out, "-q").exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ("trajectory.npz", "trajectory.csv", "metrics.json", "scenario.toml"))


def test_a_killed_writer_leaves_no_lock_behind(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    h = Holder(out)
    h.kill()  # SIGKILL: no cleanup ran; the lock file stays, the kernel dropped the lock
    assert (out / _outdir.LOCK_NAME).exists()
    assert run("simulate", "--duration", "0.05", "--out", out, "-q").exit_code == 0
    assert not (out / _outdir.LOCK_NAME).exists()


def test_plot_into_a_held_folder_is_refused_before_drawing(tmp_path, npz):
    out = tmp_path / "run"
    h = Holder(out)
    try:
        one_line_error(run("plot", npz, "-o", out / "fig.png"), "being written")
        with pytest.raises(dipc.DipcError, match="being written"):
            dipc.Trajectory.load(npz).save(out / "t.npz")
    finally:
        h.stop()


def test_second_study_on_a_held_folder_is_refused(tmp_path, capsys):
    from dipc.studies.cli import study_command

    study = tmp_path / "s.toml"
    study.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "out"
    h = Holder(out)
    try:
        assert study_command([str(study), "--out", str(out), "--workers", "1", "-q"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "being written" in err[0] and str(h.p.pid) in err[0], err
        assert sorted(p.name for p in out.iterdir()) == [_outdir.LOCK_NAME]
        assert study_command([str(study), "--out", str(out), "--report-only", "-q"]) == 2
        assert "being written" in capsys.readouterr().err
    finally:
        h.stop()


def test_temporary_names_are_unique_and_publishing_never_clobbers(tmp_path, traj):
    """Two writers of one name: each writes its own temporary file, and without overwrite the
    one that finishes second is refused instead of replacing the first one's file."""
    target = tmp_path / "run.csv"
    seen = {}
    with pytest.raises(dipc.DipcError, match="appeared while"):
        with _outdir.atomic_write(target) as tmp_a:
            tmp_a.write_text("writer A\n")
            traj.to_csv(target)  # writer B starts and finishes meanwhile
            seen["b"] = target.read_bytes()
            assert tmp_a.read_text() == "writer A\n"  # B did not touch A's temporary file
    assert target.read_bytes() == seen["b"]  # and A, finishing second, did not replace B's file
    traj.to_csv(target, overwrite=True)  # asked to: replaces
    assert not [p for p in tmp_path.iterdir() if _outdir.is_temp(p)]


def test_without_hard_links_a_name_that_appeared_is_still_refused(tmp_path, monkeypatch):
    """A file system without hard links (os.link raises OSError): the write is published by a
    rename, after the name is looked at again, so a file that appeared meanwhile is refused with
    the line a hard link's failure gives, and kept; a new name is published whole."""
    monkeypatch.setattr(os, "link", lambda *a: (_ for _ in ()).throw(OSError("no links")))
    target = tmp_path / "out.txt"
    with pytest.raises(dipc.DipcError) as err:
        with _outdir.atomic_write(target) as tmp:
            tmp.write_text("mine\n")
            target.write_text("the user's\n")   # appears while ours is being written
    assert str(err.value) == (f"path = {str(target)!r}: must be a file that does not exist yet "
                              "(or pass overwrite=True); it appeared while this one was being "
                              "written")
    assert target.read_text() == "the user's\n"
    fresh = _outdir.write_text(tmp_path / "new.txt", "whole\n")
    assert fresh.read_text() == "whole\n"
    assert not [q for q in tmp_path.iterdir() if _outdir.is_temp(q)]


def test_two_saves_of_one_trajectory_file_interleaved(tmp_path, traj, monkeypatch):
    """Writer B saves the same file while writer A is half-way (A's data written, not yet
    renamed): with a shared temporary name B took A's file away (FileNotFoundError, or A
    published B's bytes). Each must finish with its own complete file; the last one wins."""
    path = tmp_path / "trajectory.npz"
    short = dipc.Trajectory(t=traj.t[:3], states=traj.states[:3], inputs=traj.inputs[:3],
                            modes=traj.modes[:3], mode_names=traj.mode_names)
    real = np.savez
    calls = []

    def savez_then_b(*args, **kw):
        real(*args, **kw)
        calls.append(1)
        if len(calls) == 1:  # inside writer A, before its rename: B runs to completion
            short.save(path, overwrite=True)

    monkeypatch.setattr(np, "savez", savez_then_b)
    traj.save(path, overwrite=True)  # writer A
    monkeypatch.undo()
    assert len(dipc.Trajectory.load(path)) == len(traj)  # A finished last: A's file, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.npz"]


# ----------------------------------------------------------------------------- item 3: studies

def _study(tmp_path, text=STUDY, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _user_folder(folder: Path) -> dict:
    (folder / "figures").mkdir(parents=True)
    (folder / "report.md").write_text("my report\n")
    (folder / "summary.json").write_text('{"mine": true}\n')
    (folder / "figures" / "mine.png").write_bytes(b"\x89PNG my figure")
    (folder / "notes.tmp").write_text("my notes\n")
    return snapshot(folder)


def test_study_refuses_a_folder_that_is_not_a_studys(tmp_path):
    from dipc.studies import InlineExecutor, run_study

    out = tmp_path / "mine"
    before = _user_folder(out)
    with pytest.raises(dipc.ConfigError, match="not a study's folder.*--force"):
        run_study(_study(tmp_path), out, InlineExecutor())
    assert snapshot(out) == before


def test_study_deletes_only_what_it_wrote(tmp_path):
    """--force into a user's folder, then --force with another study file, then a report
    again: the user's own files stay (a user's report.md is not replaced even with --force:
    the study is refused until it is moved), and the study's stale files go."""
    from dipc.studies import InlineExecutor, run_study

    out = tmp_path / "mine"
    before = _user_folder(out)
    with pytest.raises(dipc.ConfigError, match="holds report.md, summary.json, which no study"):
        run_study(_study(tmp_path), out, InlineExecutor(), force=True)
    assert snapshot(out) == before
    for name in ("report.md", "summary.json"):
        (out / name).unlink()
        del before[name]
    run_study(_study(tmp_path), out, InlineExecutor(), force=True)
    for name in ("figures/mine.png", "notes.tmp"):
        assert (out / name).read_bytes() == before[name]
    (out / "figures" / "added-later.png").write_bytes(b"mine too")
    man = json.loads((out / "manifest.json").read_text())
    ours = set(man["files"])
    assert {"report.md", "summary.json", "results.parquet", "study.toml"} <= ours
    assert "figures/mine.png" not in ours and "notes.tmp" not in ours
    parts = sorted((out / "parts").iterdir())
    assert parts
    # another study file, forced: the first study's parts and files go, the user's stay
    other = _study(tmp_path, STUDY.replace("seed = 3", "seed = 4"), "t.toml")
    run_study(other, out, InlineExecutor(), force=True, report=False)
    assert not (out / "report.md").exists() and not (out / "summary.json").exists()
    for name in ("figures/mine.png", "notes.tmp"):
        assert (out / name).read_bytes() == before[name]
    assert (out / "figures" / "added-later.png").read_bytes() == b"mine too"
    assert not any(f.startswith("figures/") and f != "figures/mine.png"
                   and (out / f).exists() for f in ours)
    # the report again (it clears its own earlier figures only)
    run_study(other, out, InlineExecutor())
    assert (out / "figures" / "added-later.png").read_bytes() == b"mine too"
    assert (out / "figures" / "mine.png").read_bytes() == before["figures/mine.png"]


def test_a_users_figure_of_a_report_figures_name_is_not_replaced(tmp_path):
    from dipc.studies import InlineExecutor, run_study

    out = tmp_path / "out"
    run_study(_study(tmp_path), out, InlineExecutor(), report=False)
    (out / "figures").mkdir()
    (out / "figures" / "distributions.png").write_bytes(b"mine")
    with pytest.raises(dipc.ConfigError, match="figures/distributions.png, which no study"):
        run_study(_study(tmp_path), out, InlineExecutor())
    assert (out / "figures" / "distributions.png").read_bytes() == b"mine"


# ----------------------------------------------------------------------------- links (0.2, item 2)

def test_a_lock_that_is_a_link_is_refused_not_written_through(tmp_path, monkeypatch):
    """The issue's command: o/.dipc-lock, a link to the file victim beside o; before, simulate wrote the lock's JSON
    into victim (and removed the link)."""
    monkeypatch.chdir(tmp_path)
    out, victim = tmp_path / "o", tmp_path / "victim"
    out.mkdir()
    victim.write_text("precious\n")
    (out / _outdir.LOCK_NAME).symlink_to("../victim")
    line = one_line_error(run("simulate", "--duration", "0.05", "--out", "o", "-q"),
                          "symbolic link", "../victim")
    assert "Traceback" not in line
    for holder in (lambda: _outdir.folder_lock(out).acquire(),
                   lambda: _outdir.ensure_not_locked(out)):
        with pytest.raises(dipc.ConfigError, match="not a symbolic link"):
            holder()
    assert victim.read_text() == "precious\n"
    assert (out / _outdir.LOCK_NAME).is_symlink() and sorted(os.listdir(out)) == [".dipc-lock"]
    (out / _outdir.LOCK_NAME).unlink()
    (out / _outdir.LOCK_NAME).symlink_to("../nowhere")   # a dangling link: not created either
    with pytest.raises(dipc.ConfigError, match="not a symbolic link"):
        _outdir.folder_lock(out).acquire()
    assert not (tmp_path / "nowhere").exists()


def test_a_studys_parts_folder_that_is_a_link_is_refused(tmp_path):
    from dipc.studies import InlineExecutor, run_study

    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    run_study(_study(tmp_path), out, InlineExecutor(), report=False)
    (out / "parts").rename(elsewhere)   # the user's copy of the parts, linked back
    (elsewhere / "keep.txt").write_text("mine")
    (out / "parts").symlink_to(elsewhere)
    before = snapshot(elsewhere)
    for force in (False, True):
        with pytest.raises(dipc.ConfigError, match="parts.*not a symbolic link"):
            run_study(_study(tmp_path), out, InlineExecutor(), force=force)
        assert snapshot(elsewhere) == before
    (out / "parts").unlink()
    # and a file written below a held folder through a linked subfolder, by any writer
    (out / "figures").symlink_to(elsewhere)
    with _outdir.folder_lock(out), pytest.raises(dipc.ConfigError, match="not a symbolic link"):
        _outdir.write_text(out / "figures" / "x.txt", "through the link")
    assert snapshot(elsewhere) == before


def test_a_manifest_cannot_make_a_study_delete_outside_its_folder(tmp_path):
    from dipc.studies import InlineExecutor, run_study

    out, outside = tmp_path / "out", tmp_path / "outside.txt"
    outside.write_text("keep me")
    run_study(_study(tmp_path), out, InlineExecutor(), report=False)
    man = json.loads((out / "manifest.json").read_text())
    man["files"] += ["../outside.txt", str(outside)]
    (out / "manifest.json").write_text(json.dumps(man))
    other = _study(tmp_path, STUDY.replace("seed = 3", "seed = 5"), "t.toml")
    run_study(other, out, InlineExecutor(), force=True, report=False)
    assert outside.read_text() == "keep me"


def test_damaged_manifest_is_reported_as_damaged(tmp_path, capsys):
    from dipc.studies import InlineExecutor, run_study
    from dipc.studies.cli import study_command

    study, out = _study(tmp_path), tmp_path / "out"
    run_study(study, out, InlineExecutor(), report=False)
    (out / "manifest.json").write_text('{"study_hash": "ab', encoding="utf-8")
    assert study_command([str(study), "--out", str(out), "-q", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "manifest.json is damaged" in err and "--force" in err and "missing" not in err
    res = run_study(study, out, InlineExecutor(), force=True, report=False)
    assert res.computed == res.n_runs
    assert json.loads((out / "manifest.json").read_text())["study_hash"] == res.spec.hash


def test_damaged_results_parquet_is_one_line(tmp_path, capsys):
    from dipc.studies import InlineExecutor, read_table, run_study
    from dipc.studies.cli import study_command

    study, out = _study(tmp_path), tmp_path / "out"
    run_study(study, out, InlineExecutor(), report=False)
    raw = (out / "results.parquet").read_bytes()
    (out / "results.parquet").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(dipc.ConfigError, match="damaged"):
        read_table(out)
    assert study_command([str(study), "--out", str(out), "--report-only", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "results.parquet" in err[0] and "damaged" in err[0], err
    assert "unexpected" not in err[0]
    # running the study again rebuilds it from the parts
    assert study_command([str(study), "--out", str(out), "-q", "--workers", "1"]) == 0
    assert read_table(out).num_rows == 3


# ------------------------------------------------------------------------- item 9: damaged files

def _bad_npz(tmp_path, kind, good: Path, traj) -> Path:
    p = tmp_path / f"{kind}.npz"
    if kind == "truncated":
        raw = good.read_bytes()
        p.write_bytes(raw[: len(raw) // 2])
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "random":
        p.write_bytes(np.random.default_rng(1).bytes(4000))
    elif kind == "json":
        p = tmp_path / "metrics.json"
        p.write_text('{"success": true}\n')
    elif kind == "no_samples":
        dipc.Trajectory(t=np.zeros(0), states=np.zeros((0, 6)), inputs=np.zeros((0, 2)),
                        modes=np.zeros(0, dtype=np.int64), mode_names=("balance",)).save(p)
    elif kind == "lengths":
        dipc.Trajectory(t=traj.t, states=traj.states[:-3], inputs=traj.inputs,
                        modes=traj.modes, mode_names=traj.mode_names).save(p)
    elif kind == "columns":
        dipc.Trajectory(t=traj.t, states=traj.states[:, :4], inputs=traj.inputs,
                        modes=traj.modes, mode_names=traj.mode_names).save(p)
    elif kind == "mode_codes":
        dipc.Trajectory(t=traj.t, states=traj.states, inputs=traj.inputs,
                        modes=traj.modes + 7, mode_names=traj.mode_names).save(p)
    elif kind == "foreign":
        np.savez(p, a=np.arange(3))
    return p


KINDS = ["truncated", "empty", "random", "json", "no_samples", "lengths", "columns",
         "mode_codes", "foreign"]


@pytest.mark.parametrize("kind", KINDS)
def test_damaged_trajectory_is_refused_by_load(kind, tmp_path, npz, traj):
    p = _bad_npz(tmp_path, kind, npz, traj)
    with pytest.raises(dipc.ConfigError) as err:
        dipc.Trajectory.load(p)
    msg = str(err.value)
    assert msg.startswith(f"trajectory = {str(p)!r}") and "\n" not in msg
    assert "pickle" not in msg  # never suggest loading a file unsafely


@pytest.mark.parametrize("kind", KINDS)
def test_damaged_trajectory_is_one_line_in_the_cli(kind, tmp_path, npz, traj):
    p = _bad_npz(tmp_path, kind, npz, traj)
    for cmd in ("plot", "animate"):
        ext = "png" if cmd == "plot" else "gif"
        line = one_line_error(run(cmd, p, "-o", tmp_path / f"o.{ext}"))
        assert "pickle" not in line and "interrupted" not in line and str(p.name) in line


def test_a_file_that_ends_early_is_not_reported_as_interrupted(tmp_path, npz, monkeypatch):
    """click turns any EOFError into Abort; the command must not call it a Ctrl-C (exit 130)."""
    def early(path):
        raise EOFError("No data left in file")

    monkeypatch.setattr(dipc.Trajectory, "load", staticmethod(early))
    res = run("plot", npz, "-o", tmp_path / "o.png")
    assert res.exit_code == 1 and "interrupted" not in res.stderr, res.stderr
    assert "EOFError" in res.stderr


def test_scenario_and_study_files_may_start_with_a_byte_order_mark(tmp_path):
    from dipc.scenario import load_scenario
    from dipc.studies.spec import load_study

    sc = tmp_path / "s.toml"
    sc.write_bytes(b"\xef\xbb\xbf" + b"duration = 2.5\n")
    assert load_scenario(sc).duration == 2.5
    st = tmp_path / "study.toml"
    st.write_bytes(b"\xef\xbb\xbf" + STUDY.encode())
    assert load_study(st).name == "files"
    assert run("simulate", "--scenario", sc, "--print-scenario").exit_code == 0


# ----------------------------------------------------------------------------- item 12: check first

def test_figure_into_an_unwritable_place_fails_before_the_run(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    out = tmp_path / "run"
    places = [blocker / "fig.png"]
    if sys.platform.startswith("linux") and Path("/sys/kernel").is_dir():
        places.append(Path("/sys/dipc-test-out/fig.png"))  # not writable even by root
    for fig in places:
        one_line_error(run("simulate", "--duration", "0.05", "--out", out, "--figure", fig, "-q"),
                       "--figure")
        assert not out.exists()  # nothing was written: the run never started


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="root may write into a read-only folder")
def test_read_only_folder_fails_before_the_run(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        one_line_error(run("simulate", "--duration", "0.05", "--out", tmp_path / "run",
                           "--figure", ro / "fig.png", "-q"), "write")
        assert not (tmp_path / "run").exists()
        one_line_error(run("simulate", "--duration", "0.05", "--out", ro / "run", "-q"), "write")
    finally:
        ro.chmod(0o755)


# ----------------------------------------------------------------------------- item 13: --out ''

def test_empty_output_names_are_refused(tmp_path, monkeypatch, traj):
    monkeypatch.chdir(tmp_path)
    for args in (["simulate", "--duration", "0.05", "--out", ""],
                 ["simulate", "--duration", "0.05", "--figure", ""],
                 ["reproduce", "--out", ""]):
        res = run(*args)
        assert res.exit_code == 2 and "empty" in res.stderr, (args, res.output)
    from dipc.studies.cli import study_command

    _study(tmp_path)
    assert study_command(["s.toml", "--out", ""]) == 2
    with pytest.raises(dipc.ConfigError, match="empty"):
        traj.save("")
    from dipc.studies import InlineExecutor, run_study

    with pytest.raises(dipc.ConfigError, match="empty"):
        run_study(tmp_path / "s.toml", "", InlineExecutor())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


# ----------------------------------------------------------------------------- item 22: messages

def test_plot_messages_name_the_right_fix(tmp_path, npz):
    run_dir = npz.parent
    line = one_line_error(run("plot", run_dir, tmp_path / "fig.png"))
    assert "--initial-state" not in line and "-o FILE" in line
    empty = tmp_path / "empty"
    empty.mkdir()
    line = one_line_error(run("plot", empty), "trajectory.npz")
    assert "--initial-state" not in line
    (tmp_path / "metrics.json").write_text("{}\n")
    line = one_line_error(run("plot", tmp_path / "metrics.json"))
    assert "pickle" not in line and "trajectory.npz" in line


def _savers(traj):
    from dipc import animate, metrics, plot, report
    from dipc.plot import _new_figure
    from dipc.scenario import default_scenario

    return {
        "Trajectory.save": (".npz", lambda p, **kw: traj.save(p, **kw)),
        "Trajectory.to_csv": (".csv", lambda p, **kw: traj.to_csv(p, **kw)),
        "metrics.write_json": (".json", lambda p, **kw: metrics.write_json({"a": 1}, p, **kw)),
        "Scenario.save": (".toml", lambda p, **kw: default_scenario().save(p, **kw)),
        "plot.fig5": (".png", lambda p, **kw: plot.fig5(traj, p, **kw)),
        "plot.overview": (".svg", lambda p, **kw: plot.overview(traj, p, **kw)),
        "plot.phase_portrait": (".png", lambda p, **kw: plot.phase_portrait(traj, p, **kw)),
        "plot.energy": (".pdf", lambda p, **kw: plot.energy(traj, p, **kw)),
        "plot.save_figure": (".png", lambda p, **kw: plot.save_figure(_new_figure((2, 2)), p,
                                                                      **kw)),
        "report.brake_peaks_figure": (".png", lambda p, **kw: report.brake_peaks_figure(
            [], p, dipc.SwingUpConfig(), **kw)),
        "animate.save": (".html", lambda p, **kw: animate.save(traj, p, fps=5, dpi=20, **kw)),
    }


@pytest.mark.parametrize("name", ["fig5", "overview", "phase_portrait", "energy",
                                  "plant_series", "replay_figure"])
def test_a_figure_for_an_existing_file_is_refused_before_it_is_drawn(name, tmp_path, traj,
                                                                     monkeypatch):
    """The figure functions check their ``path`` first, as the commands do: a refusal costs
    no drawing (a figure of Fig. 5 takes a fifth of a second to build). ``replay_figure``
    takes a replay, not a run: nothing of its first argument is read before the check."""
    from dipc.analysis import plot

    def drawn(*a, **k):
        raise AssertionError("a figure was built before the path was checked")

    monkeypatch.setattr(plot, "_new_figure", drawn)
    path = tmp_path / "out.png"
    path.write_bytes(b"the user's file")
    with pytest.raises(dipc.DipcError, match="overwrite=True"):
        getattr(plot, name)(traj, path)
    with pytest.raises(dipc.DipcError, match="a file name ending in"):
        getattr(plot, name)(traj, tmp_path / "out.txt", overwrite=True)
    assert path.read_bytes() == b"the user's file"
    with pytest.raises(AssertionError, match="was built"):   # the check alone lets a free
        getattr(plot, name)(traj, tmp_path / "free.png")      # path through to the drawing


@pytest.mark.parametrize("name", list(_savers(None)))
def test_every_saving_function_refuses_an_existing_file(name, tmp_path, traj):
    ext, save = _savers(traj)[name]
    path = tmp_path / f"out{ext}"
    path.write_bytes(b"the user's file")
    with pytest.raises(dipc.DipcError) as err:
        save(path)
    assert "overwrite=True" in str(err.value) and "--force" not in str(err.value)
    assert path.read_bytes() == b"the user's file"
    save(path, overwrite=True)
    assert path.read_bytes() != b"the user's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]  # no temporary left
