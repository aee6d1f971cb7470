"""Bad input is a tested property of the project, not a list (Hardening 0.2).

Every option and argument of the ``dipc`` command (enumerated from the click command tree, so a
new option is covered by being added) is given each bad value of a table for its kind: empty,
blank, NaN, ±inf, 1e308, negative, huge, text for a number, a missing file, a folder, a
damaged, empty or dangling (symlinked) file, an output whose folder is a file, a user's own file
where an output would go, an output folder whose lock is a link to a user's file. The contract
(docs/usage.md, the developers' guide): exit status 2; one line on stderr, ``dipc: error: …``,
naming the option (or the value given); no traceback; no file changed, removed or added outside
the output folder, and nothing the user wrote replaced. Bad values are refused before any work:
the points where a command's work starts (a simulation, a fit, a drawing, the benchmark's cells,
the study's run, the reproduction) raise here, so a value that got through shows as a failure, not a run.

The main public API entries get the same treatment: each bad value raises a DipcError whose
message is one line naming the field.

Truth: the contract itself and the bytes on disk before the call; nothing is taken from the
code's own output.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner

import dipc
from dipc import _outdir
from dipc.cli import cli

# ---------------------------------------------------------------------------- the command tree


def _params(cmd: click.Command, path: tuple = ()):
    """(command path, parameter) for every parameter of every command of the tree."""
    for p in cmd.params:
        yield path, p
    for name, sub in sorted(getattr(cmd, "commands", {}).items()):
        yield from _params(sub, path + (name,))


#: what each command needs to get as far as its work: its arguments and required options (the
#: files are made by the ``folder`` fixture); the option or argument under test replaces its own
BASE = {
    ("simulate",): {"--duration": "0.05"},
    ("reproduce",): {"--out": "out"},
    ("plot",): {"TRAJ": "run.npz", "--output": "out/fig.png"},
    ("animate",): {"TRAJ": "run.npz", "--output": "out/a.gif"},
    ("info",): {},
    ("excite",): {"--out": "out/log.csv", "--duration": "5"},
    ("identify",): {"LOG [LOG ...]": "log.csv", "--out": "out/p.toml"},
    ("replay",): {"LOG": "run.npz", "--plant": "dipc", "--out": "out"},
    ("profile",): {"LOG": "log.csv", "--plant": "dipc", "--out": "out/p.toml"},
    ("study",): {"STUDY": "study.toml", "--out": "out"},
    ("benchmark",): {"--out": "out", "--quick": None, "--boxes": "paper",
                     "--controllers": "albahkali"},
}
#: the options that name an output (a folder or a file the command writes)
OUTPUTS = {"--out", "--output", "--figure"}

NUMBER = ["nan", "inf", "-inf", "1e308", "-1", "abc", "", "0x"]
INTEGER = ["-1", "99999999999999999999", "1.5", "abc", ""]
TEXT = ["", " ", "nan", ",", "missing.toml", "adir", "garbage.toml", "empty.toml",
        "dangling.toml", "big.toml"]
INPUT_FILE = ["", " ", "missing.toml", "adir", "garbage.toml", "empty.toml", "dangling.toml"]
OUTPUT_DIR = ["", " ", "afile/sub", "userfile", "linked"]
OUTPUT_FILE = ["", " ", "afile/x.png", "userfile", "adir", "out/x.unknown"]

_SCENARIO = ("simulate", "info")
#: (command, option, value) that are good input after all, with why
ALLOWED = {
    **{(c, o, v): "a limit of inf is none (the default); 1e308 is none in effect"
       for c in _SCENARIO for o in ("--u1-max", "--u2-max", "--rail") for v in ("inf", "1e308")},
    **{(c, o, "1e308"): "a gain has no upper bound (the run reports what it does)"
       for c in _SCENARIO for o in ("--k1", "--k2")},
    **{(c, "--seed", "99999999999999999999"): "any integer ≥ 0 seeds numpy's generator"
       for c in _SCENARIO + ("excite",)},
    ("study", "--connect-timeout", "1e308"): "waited for only with a scheduler: wait long",
    **{("animate", "--start", v): "before the run's start: from its start" for v in ("-1", "-inf")},
    **{("animate", "--end", v): "after the run's end: to its end" for v in ("1e308", "inf")},
    ("replay", "--horizon", "1e308"): "past the log's end: to its end",
    ("replay", "--tol", "1e308"): "a tolerance no error reaches: the whole replay is within it",
    **{(c, "--out", "out/x.unknown"): "the log is CSV, the parameters TOML, whatever the name"
       for c in ("excite", "identify")},
}


def _name(p: click.Parameter) -> str:
    """An option's long name (``--out`` of ``-o/--out``), an argument's metavar."""
    if isinstance(p, click.Option):
        return max(p.opts, key=len)
    return p.human_readable_name


def _values(cmd_name: str, p: click.Parameter) -> list[str]:
    t = getattr(p.type, "inner", p.type)
    name = _name(p)
    if isinstance(t, click.IntRange):
        lo = t.min if t.min is not None else 0
        hi = t.max if t.max is not None else 10 ** 9
        return [str(lo - 1), str(hi + 1), "abc", ""]
    if isinstance(t, click.Choice):
        return ["bogus", ""]
    if isinstance(t, click.types.FloatParamType):
        return NUMBER
    if isinstance(t, click.types.IntParamType):
        return INTEGER
    if isinstance(t, click.Path) and name in OUTPUTS:
        return OUTPUT_DIR if not t.file_okay else OUTPUT_FILE
    if isinstance(t, click.Path):
        return INPUT_FILE
    if isinstance(p, click.Argument):
        return INPUT_FILE + ["garbage.npz"]
    return TEXT


def _cases():
    for path, p in _params(cli):
        if isinstance(p, click.Option) and (p.is_flag or p.name in ("help", "version")):
            continue
        name = _name(p)
        for v in _values(path[0], p):
            if (path[0], name, v) in ALLOWED:
                continue
            yield pytest.param(path, p, v, id=f"{' '.join(path)} {name}={v!r}")


CASES = list(_cases())


def test_every_option_of_every_command_is_covered():
    """The table reaches every command and every option that takes a value."""
    covered = {(path, id(p)) for path, p, _ in (c.values for c in CASES)}
    for path, p in _params(cli):
        if path and not (isinstance(p, click.Option) and p.is_flag):
            assert (path, id(p)) in covered, (path, p.name)
    assert {path[0] for path, _ in _params(cli) if path} == {k[0] for k in BASE}


# ---------------------------------------------------------------------------- the files


class _Reached(Exception):
    """A command's work started: the bad value got through."""


def _reached(*_a, **_k):
    raise _Reached("the command's work started: the bad value was not refused before it")


STUDY = """\
[study]
name = "bad-input"
duration = 0.1
seed = 1
chunk_size = 4
metrics = ["success"]

[[sweep]]
name = "m2"
plant_m2 = { relative = [-0.1, 0.1], steps = 2 }
"""


def _log_text() -> str:
    """An encoder log that moves every coordinate (a valid file; the fit is not reached)."""
    t = np.arange(1200) / 1000.0
    cols = [t, 0.05 * np.sin(3 * t), -math.pi / 2 + 0.3 * np.sin(5 * t), 0.4 * np.sin(7 * t),
            2.0 * np.sin(11 * t), 0.3 * np.sin(13 * t)]
    rows = ["t,x,th1,th2,u1,u2"] + [",".join(f"{c[k]:.9g}" for c in cols) for k in range(len(t))]
    return "\n".join(rows) + "\n"


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """The files a case may name: valid inputs, bad ones, a user's files."""
    d = tmp_path_factory.mktemp("template")
    traj = dipc.simulate(dipc.PAPER, dipc.control.ConstantInput(0.5, 0.0), dipc.PAPER_START,
                         0.05, engine="python")
    traj.save(d / "run.npz")
    (d / "log.csv").write_text(_log_text())
    (d / "study.toml").write_text(STUDY)
    (d / "adir").mkdir()
    (d / "folder.npz").mkdir()
    (d / "garbage.toml").write_bytes(b"\xff\xfe\x00garbage[[\n")
    (d / "garbage.npz").write_bytes(b"PK\x03\x04 not really a zip")
    (d / "empty.toml").write_text("")
    (d / "big.toml").write_text("[sim]\ncontrol_rate = 1e308\nu1_max = 1e308\n")
    os.symlink("nowhere.toml", d / "dangling.toml")
    (d / "afile").write_text("a user's file\n")
    (d / "userfile").write_text("a user's file\n")
    (d / "victim").write_text("precious\n")
    (d / "linked").mkdir()
    os.symlink("../victim", d / "linked" / _outdir.LOCK_NAME)
    return d


def _snapshot(folder: Path) -> dict:
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_file():
            out[rel] = p.read_bytes()
        else:
            out[rel] = "folder"
    return out


@pytest.fixture(scope="module")
def pristine(template, tmp_path_factory):
    """The folder the cases run in (a copy of the template) and its bytes."""
    d = tmp_path_factory.mktemp("cwd") / "cwd"
    shutil.copytree(template, d, symlinks=True)
    return d, _snapshot(d)


@pytest.fixture
def folder(pristine, template, monkeypatch):
    """The case's working folder, as the template left it (restored after a case that changed
    it, which then fails); the work of every command stubbed out."""
    d, snap = pristine
    monkeypatch.chdir(d)
    from dipc import (
        animate,
        benchmark,
        identify,
        logs,
        plant_scenario,
        plot,
        replay,
        report,
        scenario,
    )
    from dipc.studies import engine

    for owner, name in ((scenario.Scenario, "run"), (plant_scenario.PlantScenario, "run"),
                        (identify, "_simulate"), (identify, "_positions"), (animate, "save"),
                        (report, "reproduce"), (benchmark, "run_cell"),
                        (benchmark, "run_robustness"), (engine, "run_study"),
                        (replay, "replay"), (replay, "prediction_horizons"),
                        (logs, "rig_profile"),
                        *((plot, f) for f in ("overview", "fig5", "phase_portrait", "energy",
                                              "plant_series"))):
        monkeypatch.setattr(owner, name, _reached)
    yield d
    if (d / "out").exists():
        shutil.rmtree(d / "out")
    if _snapshot(d) != snap:   # the case failed on it; the next one starts clean
        shutil.rmtree(d)
        shutil.copytree(template, d, symlinks=True)


def _argv(path, p, value) -> list[str]:
    given = dict(BASE[path])
    key = _name(p)
    given[key] = value
    argv = list(path)
    for k, v in given.items():
        if k.startswith("-"):
            argv += [k] if v is None else [k, v]
    argv += [v for k, v in given.items() if not k.startswith("-")]
    return argv


def _names(p: click.Parameter, value: str) -> list[str]:
    """The words a message may name the parameter by (or the file given)."""
    if isinstance(p, click.Argument):
        words = [p.human_readable_name.split(".")[0], p.name]
    else:
        words = [o.lstrip("-") for o in p.opts if o.startswith("--")] + [p.name]
    words = [w.lower() for w in words] + [w.lower().replace("-", "_") for w in words]
    if value.strip() and not value.strip().startswith(("-", "nan", "inf")):
        words.append(value.strip().lower())
    return words


# ---------------------------------------------------------------------------- the CLI property


@pytest.mark.parametrize("path, p, value", CASES)
def test_a_bad_value_is_one_line_status_2_and_changes_nothing(path, p, value, folder):
    before = _snapshot(folder)
    res = CliRunner().invoke(cli, _argv(path, p, value), catch_exceptions=True)
    assert not isinstance(res.exception, _Reached) and "_Reached" not in res.stderr, \
        f"accepted: the work started ({res.stderr.strip()})"
    assert res.exit_code == 2, (res.exit_code, res.output)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dipc: error: "), res.stderr
    assert "Traceback" not in res.output
    low = lines[0].lower()
    assert any(w in low for w in _names(p, value)), f"names neither the option nor the value: {lines[0]}"
    after = _snapshot(folder)
    assert {k: v for k, v in after.items() if k in before} == before   # nothing changed or gone
    new = sorted(set(after) - set(before))
    assert all(k == "out" or k.startswith("out/") for k in new), new   # only in the output


# ---------------------------------------------------------------------------- the API property

BAD_NUMBERS = [math.nan, math.inf, -math.inf, -1.0, "1", None, [1.0], True]


def _one_line_dipc_error(call, *names):
    with pytest.raises(dipc.DipcError) as exc:
        call()
    msg = str(exc.value)
    assert "\n" not in msg and any(n in msg for n in names), msg
    return msg


@pytest.mark.parametrize("field", dipc.Params.__dataclass_fields__)
@pytest.mark.parametrize("value", BAD_NUMBERS, ids=repr)
def test_a_bad_parameter_is_refused_naming_it(field, value):
    _one_line_dipc_error(lambda: dipc.PAPER.replace(**{field: value}), field)


@pytest.mark.parametrize("value", [math.nan, -1.0, -math.inf, "x", [1.0], True], ids=repr)
@pytest.mark.parametrize("field", ("control_rate", "u1_max", "u2_max", "rail", "delay",
                                   "substeps", "record_every"))
def test_a_bad_simulator_setting_is_refused_naming_it(field, value):
    _one_line_dipc_error(lambda: dipc.SimConfig(**{field: value}), field)


@pytest.mark.parametrize("field, value", [("profile", "square"), ("profile", None),
                                          ("profile", 1), ("reswing_profile", "impulse"),
                                          *[(f, v) for f in ("profile_time",)
                                            for v in (0.0, -1.0, math.nan, math.inf, "0.2",
                                                      True)]], ids=repr)
def test_a_bad_maneuver_profile_is_refused_naming_its_range(field, value):
    from dipc.controllers.impulse import ImpulseSettings

    msg = _one_line_dipc_error(lambda: ImpulseSettings(**{field: value}), field)
    assert ("> 0" if field == "profile_time" else "step, quintic, cycloid") in msg


@pytest.mark.parametrize("value", [-1.0, 0.5, 11.0, math.nan, math.inf, "2", True], ids=repr)
def test_a_bad_drive_kick_is_refused_naming_its_range(value):
    msg = _one_line_dipc_error(lambda: dipc.SwingUpConfig(drive_kick=value), "drive_kick")
    assert "[1, 10]" in msg


@pytest.mark.parametrize("field, value", [
    ("lock_bound_torque", -0.05), ("lock_bound_torque", math.nan), ("lock_bound_torque", math.inf),
    ("lock_bound_torque", 0.05),   # without lock_hold: it acts only where the hold binds
    ("lock_bound_cart", 0.0), ("lock_bound_cart", -1.0), ("lock_bound_cart", "10"),
], ids=repr)
def test_a_bad_bound_locked_gain_is_refused_naming_its_field(field, value):
    _one_line_dipc_error(lambda: dipc.SwingUpConfig(**{field: value}), field)


@pytest.mark.parametrize("value", [-0.1, 1.6, math.nan, math.inf, "0.1", True], ids=repr)
def test_a_bad_lock_band_is_refused_naming_its_range(value):
    msg = _one_line_dipc_error(lambda: dipc.SwingUpConfig(lock_band=value), "lock_band")
    assert "[0, π/2]" in msg


@pytest.mark.parametrize("duration", [math.nan, math.inf, -1.0, "8", None, 1e308],
                         ids=repr)
@pytest.mark.filterwarnings("ignore:ConstantInput has no compiled form")
def test_simulate_refuses_a_bad_duration_before_running(duration):
    ctrl = dipc.control.ConstantInput(0.0, 0.0)
    _one_line_dipc_error(lambda: dipc.simulate(dipc.PAPER, ctrl, dipc.PAPER_START, duration),
                         "duration")


@pytest.mark.parametrize("state", [[0.0] * 5, [math.nan] * 6, [[0.0] * 6] * 2, "0,0,0,0,0,0",
                                   None, [math.inf] * 6], ids=repr)
@pytest.mark.filterwarnings("ignore:ConstantInput has no compiled form")
def test_simulate_refuses_a_bad_start_state(state):
    ctrl = dipc.control.ConstantInput(0.0, 0.0)
    _one_line_dipc_error(lambda: dipc.simulate(dipc.PAPER, ctrl, state, 0.01), "state")


@pytest.mark.parametrize("value", ["", " ", None, 3, "run.npz", "folder.npz", "afile/x.npz"],
                         ids=repr)
def test_saving_refuses_a_bad_path_and_keeps_the_users_file(value, folder):
    traj = dipc.Trajectory.load("run.npz")
    before = _snapshot(folder)
    with pytest.raises(dipc.DipcError):
        traj.save(value)
    assert _snapshot(folder) == before


@pytest.mark.parametrize("kw", [
    {"initial_states": np.zeros((2, 5))}, {"initial_states": np.full((1, 6), np.nan)},
    {"initial_states": "x"}, {"duration": math.nan}, {"duration": "1"}, {"seed": -1},
    {"threads": 0}, {"u1_max": math.nan}, {"plant": "bogus"}, {"controller": "bogus"},
    {"control_rate": 1e308},
], ids=repr)
def test_simulate_many_refuses_bad_arguments_naming_them(kw):
    args = {"initial_states": np.array([dipc.PAPER_START]), "duration": 0.1, **kw}
    name = next(iter(kw)).split("_")[0]
    _one_line_dipc_error(lambda: dipc.simulate_many(**args), name)


@pytest.mark.parametrize("out", ["", " ", 3, "afile", "afile/sub", "linked"], ids=repr)
def test_run_study_refuses_a_bad_folder_before_running(out, folder):
    from dipc.studies import InlineExecutor, run_study

    before = _snapshot(folder)
    with pytest.raises(dipc.DipcError):
        run_study("study.toml", out, InlineExecutor())
    assert _snapshot(folder) == before
