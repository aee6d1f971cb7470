"""Boxes (scenario fragments, dipc simulate --box) and dipc benchmark (leaderboard, resumable
folder, refusals, any registered controller on the generic batch path)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from dipc import benchmark as B
from dipc import boxes
from dipc import criteria as C
from dipc.errors import ConfigError
from dipc.scenario import default_scenario, loads

# ---------------------------------------------------------------------------- boxes

def test_shipped_boxes_hold_the_issues_limits():
    assert {"ideal", "paper", "restricted"} <= set(boxes.names())
    real = boxes.load("realistic").limits()   # the real-rig issue's profile's limits
    assert (real["u1_max"], real["u2_max"], real["rail"]) == (30.0, 10.0, 0.3)
    ideal = boxes.load("ideal").limits()
    assert all(math.isinf(v) for v in (ideal["u1_max"], ideal["u2_max"], ideal["rail"]))
    paper = boxes.load("paper").limits()
    assert (paper["u1_max"], paper["u2_max"], paper["rail"]) == (22.3, 6.35, 0.3)
    r = boxes.load("restricted")
    lim = r.limits()
    assert (lim["u1_max"], lim["u2_max"], lim["rail"]) == (22.3, 6.35, 0.15)
    assert lim["th1_limits"] == pytest.approx((math.pi / 2 - 0.3, math.pi / 2 + 0.3), abs=1e-15)
    # its start set: link 1 near upright (inside its limits)
    names, starts, skipped = B.start_set(r, 8)
    assert names[0] == "paper" and not skipped
    assert np.all(np.abs(starts[:, 2] - math.pi / 2) <= 0.3)


def test_box_is_applied_before_the_other_options():
    sc = default_scenario().with_overrides(boxes.load("paper").overrides())
    assert (sc.sim.u1_max, sc.sim.u2_max, sc.sim.rail) == (22.3, 6.35, 0.3)
    res = run("simulate", "--box", "paper", "--rail", "0.1", "--print-scenario")
    assert res.exit_code == 0, res.output
    got = loads(res.output)
    assert (got.sim.u1_max, got.sim.u2_max, got.sim.rail) == (22.3, 6.35, 0.1)
    # the same run as the limits given one by one
    a = run("simulate", "--box", "paper", "--duration", "3")
    b = run("simulate", "--u1-max", "22.3", "--u2-max", "6.35", "--rail", "0.3", "--duration", "3")
    assert a.exit_code == 0 and a.output == b.output


def test_box_on_another_controller_of_the_dipc_names_its_joint_limits():
    res = run("simulate", "--controller", "lqr", "--box", "restricted", "--print-scenario")
    assert res.exit_code == 0, res.output
    sim = loads(res.output).sim
    assert sim.rail == 0.15 and sim.u_max == (22.3, 6.35)
    assert dict(sim.joint_limits)["joint1"] == pytest.approx((math.pi / 2 - 0.3, math.pi / 2 + 0.3))
    one_line_error(run("simulate", "--plant", "pendubot", "--box", "paper"), "must be used on the dipc")


def test_user_box_file_and_its_errors(tmp_path):
    f = tmp_path / "narrow.toml"
    f.write_text('description = "narrow"\n[sim]\nrail = 0.05\nu1_max = 5.0\n')
    assert boxes.load(str(f)).limits()["rail"] == 0.05
    res = run("simulate", "--box", f, "--print-scenario")
    assert res.exit_code == 0 and loads(res.output).sim.rail == 0.05
    bad = tmp_path / "bad.toml"
    bad.write_text("[sim]\nrali = 0.1\n")
    one_line_error(run("simulate", "--box", bad), "sim.rali", "did you mean 'sim.rail'")
    one_line_error(run("simulate", "--box", "restricte"), "did you mean 'restricted'")
    neg = tmp_path / "neg.toml"
    neg.write_text("[sim]\nu1_max = -1.0\n")
    one_line_error(run("simulate", "--box", neg), "u1_max")
    # a start outside the restricted box's link-1 limits is refused in one line
    one_line_error(run("simulate", "--box", "restricted", "--initial-state=0,0,-pi/2,0,0,0"),
                   "initial_state.th1")


def test_a_violated_link1_limit_ends_the_run_as_a_failure():
    sc = default_scenario().with_overrides({**boxes.load("restricted").overrides(),
                                            "initial_state": [0, 0, math.pi / 2 + 0.25, 6.0, 0, 0],
                                            "duration": 2.0})
    traj = sc.run()
    assert traj.stop_reason == "joint1_limit"
    assert not C.success(traj)
    assert C.max_th1_dev(traj) >= 0.3 - 1e-3


# ---------------------------------------------------------------------------- the benchmark

def test_quick_benchmark_writes_the_leaderboard_and_resumes(tmp_path):
    out = tmp_path / "bench"
    # the paper's controller alone (the default list, every controller registered for the
    # dipc, is tests/test_energy_baseline.py's): this test is about the folder and its rows
    res = run("benchmark", "--out", out, "--quick", "--boxes", "paper,restricted",
              "--controllers", "albahkali")
    assert res.exit_code == 0, res.output
    with open(out / "leaderboard.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:len(B.COLUMNS)] == list(B.COLUMNS)
    assert [(r["controller"], r["box"]) for r in rows] == [("albahkali", "paper"),
                                                           ("albahkali", "restricted")]
    assert all(r["robustness"] == "" for r in rows)   # not computed: empty (NaN)
    md = (out / "leaderboard.md").read_text()
    assert "dipc benchmark --out" in md and "## restricted" in md and "—" in md
    for name in list(B.CHARTS) + ["paper_start_paper", "paper_start_restricted"]:
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000
    # every run: the criteria's success is the closed loop's own verdict; the row's columns
    # are the cell's runs reduced as documented
    for box in ("paper", "restricted"):
        cell = json.loads((out / "runs" / f"albahkali--{box}.json").read_text())["rows"]
        assert len(cell) == (2 if box == "paper" else 1) + B.N_RANDOM_QUICK
        assert all(bool(r["success"]) == r["loop_success"] for r in cell)
        row = next(r for r in rows if r["box"] == box)
        assert int(row["runs"]) == len(cell)
        assert float(row["max_abs_x"]) == pytest.approx(max(r["max_cart_travel"] for r in cell), rel=1e-5)
        assert float(row["score"]) == pytest.approx(np.mean([r["score"] for r in cell]), rel=1e-5)
        lim = boxes.load(box).limits()
        assert all(r["max_abs_u_u1"] <= lim["u1_max"] + 1e-12 and r["max_cart_travel"] <= lim["rail"]
                   for r in cell)
    again = run("benchmark", "--out", out, "--quick", "--boxes", "paper,restricted",
                "--controllers", "albahkali")
    assert again.exit_code == 0 and again.output.count("reused") == 2
    # other settings in the same folder: refused unless --force
    before = (out / "benchmark.json").read_text()
    one_line_error(run("benchmark", "--out", out, "--boxes", "paper"), "other settings", "--force")
    assert (out / "benchmark.json").read_text() == before   # refused before anything is written


def test_benchmark_refusals(tmp_path):
    one_line_error(run("benchmark", "--out", tmp_path / "a", "--controllers", "albahkal"),
                   "did you mean 'albahkali'")
    one_line_error(run("benchmark", "--out", tmp_path / "a", "--boxes", "papr"), "did you mean 'paper'")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    one_line_error(run("benchmark", "--out", mine, "--quick"), "not a benchmark's folder")
    assert (mine / "notes.txt").read_text() == "mine" and len(list(mine.iterdir())) == 1
    one_line_error(run("benchmark", "--out", tmp_path / "a", "--starts", tmp_path / "none.toml"),
                   "--starts")
    assert not (tmp_path / "a").exists()


def _finished(folder, controllers=("albahkali",), boxes=("paper",)):
    """A benchmark folder as a finished ``--quick`` run of these settings leaves it (its
    manifest and leaderboard; what the refusals below look at)."""
    folder.mkdir()
    (folder / "benchmark.json").write_text(json.dumps(
        {"kind": "dipc benchmark", "controllers": list(controllers), "boxes": list(boxes),
         "quick": True, "starts_file": None}))
    (folder / "leaderboard.md").write_text("the first benchmark's leaderboard\n")


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def test_benchmark_never_replaces_what_it_did_not_write(tmp_path):
    """0.2 items 7 and 12: a user's leaderboard.md is kept even with --force; a second
    benchmark of other controllers does not replace a finished one's leaderboard unasked;
    damaged files are called damaged. Every refusal comes before any run (no file changes)."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "leaderboard.md").write_text("my notes\n")
    before = _files(mine)
    one_line_error(run("benchmark", "--out", mine, "--quick", "--force", "--boxes", "paper"),
                   "holds leaderboard.md, which no benchmark wrote", "not with --force")
    assert _files(mine) == before
    done = tmp_path / "done"
    _finished(done)
    before = _files(done)
    one_line_error(run("benchmark", "--out", done, "--quick", "--boxes", "paper",
                       "--controllers", "energy"),
                   "other settings", "controllers albahkali there, energy now", "--force")
    assert _files(done) == before
    (done / "benchmark.json").write_text('{"kind": "dipc bench')
    one_line_error(run("benchmark", "--out", done, "--quick", "--boxes", "paper",
                       "--controllers", "albahkali"), "benchmark.json is damaged", "--force")
    _finished(tmp_path / "cell")
    (tmp_path / "cell" / "runs").mkdir()
    (tmp_path / "cell" / "runs" / "albahkali--paper.json").write_text("[1, 2")
    one_line_error(run("benchmark", "--out", tmp_path / "cell", "--quick", "--boxes", "paper",
                       "--controllers", "albahkali"), "albahkali--paper.json is damaged")
    other = tmp_path / "other"
    other.mkdir()
    (other / "benchmark.json").write_text('{"kind": "something else"}')
    one_line_error(run("benchmark", "--out", other, "--quick", "--force"),
                   "not a dipc benchmark's")
    assert (other / "benchmark.json").read_text() == '{"kind": "something else"}'


def test_any_registered_controller_runs_on_the_generic_path(tmp_path):
    """A starts file and the registry's constant controller (zero inputs: the passive plant):
    from both links hanging nothing moves, so the run fails (it never swings up) and spends
    nothing; the paper's start is outside the restricted box only when its rail is too short."""
    starts = tmp_path / "starts.toml"
    starts.write_text('down = [0.0, 0.0, "-pi/2", 0.0, 0.0, 0.0]\nfar = [0.2, 0.0, 1.45, 0.0, 0.0, 0.0]\n')
    rows, _ = B.run_cell("constant", boxes.load("ideal"), ["down"],
                         np.array([[0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0]]), duration=1.0,
                         time_steps=False)
    assert rows[0]["success"] == 0.0 and rows[0]["energy"] == 0.0 and rows[0]["score"] == 0.0
    assert rows[0]["velocity_cost"] < 1e-20 and rows[0]["max_th1_dev"] == pytest.approx(math.pi)
    # the generic path has the box's joint-1 limits: passive from the paper's start, link 1
    # falls out of π/2 ± 0.3 and the run stops there
    rows, _ = B.run_cell("constant", boxes.load("restricted"), ["paper"],
                         np.array([B.NAMED_STARTS["paper"]]), duration=3.0, time_steps=False)
    assert rows[0]["stop_reason"] == "joint1_limit" and rows[0]["success"] == 0.0
    assert rows[0]["max_th1_dev"] == pytest.approx(0.3, abs=0.02)
    names, _, skipped = B.start_set(boxes.load("restricted"), 0, named=B.load_starts(starts))
    assert names == [] and skipped == ["down", "far"]   # θ1 outside, |x| = 0.2 > 0.15
    with pytest.raises(ConfigError, match="controllers"):
        B.check_controllers(["nope"])
    assert "albahkali" in B.swingup_controllers() and "lqr" not in B.swingup_controllers()
    assert dipc.plant("dipc").actuated == (0, 2)


def test_robustness_share_equals_single_runs_of_the_changed_plant(monkeypatch):
    """The batch sweep against single runs (dipc.Scenario with a [plant] change: the controller
    keeps its model) of the same values."""
    monkeypatch.setattr(B, "ROBUST_PARAMS", ("m1",))
    monkeypatch.setattr(B, "ROBUST_STEPS", 5)
    monkeypatch.setattr(B, "ROBUST_SPAN", 0.6)
    monkeypatch.setattr(B, "ROBUST_OTHERS", {"delay_ms": (0.0, 40.0)})
    monkeypatch.setattr(B, "ROBUST_PARTS", ("parameters", "delay_ms"))
    box = boxes.load("restricted")
    start = np.array([B.NAMED_STARTS["paper"]])
    got = B.run_robustness("albahkali", box, start, duration=4.0)
    base = default_scenario().with_overrides({**box.overrides(), "duration": 4.0})
    single = []
    for f in np.linspace(0.4, 1.6, 5):
        traj = base.replace(plant={"m1": f * dipc.PAPER.m1}).run()
        single.append(C.success(traj))
    assert got["m1"] == pytest.approx(np.mean(single)) and got["parameters"] == got["m1"]
    assert 0 < sum(single) < 5   # the span is wide enough to fail somewhere, not everywhere
    # the delay sweep: 0, 10, 20, 30, 40 ms of measurement delay at 1 kHz, run one by one (a
    # scenario refuses a delay that k3 = 1000 cannot take; the batch runs it, as the sweep does)
    lim = {k: getattr(box.sim_config(), k) for k in ("u1_max", "u2_max", "rail", "th1_limits")}
    delayed = [bool(dipc.simulate_many(start, 4.0, delay=d, **lim)["success"][0])
               for d in (0, 10, 20, 30, 40)]
    assert got["delay_ms"] == pytest.approx(np.mean(delayed))
    assert got["robustness"] == pytest.approx((got["parameters"] + got["delay_ms"]) / 2)


def test_robustness_refuses_a_box_under_rules_before_any_run(monkeypatch):
    """A rules box's robustness is dfki's v2 (the benchmark calls dipc.dfki.robustness for
    it); run_robustness's sweeps are the DIPC's (PAPER's parameters) and its per-run settings
    never reached a rules box's runs, so it refuses such a box in one line, running nothing."""
    def ran(*a, **k):
        raise AssertionError("a run was started")

    monkeypatch.setattr(B, "_run_batch", ran)
    with pytest.raises(ConfigError, match=r"^box: 'dfki' is under rules \(dfki\)") as e:
        B.run_robustness("impulse", boxes.load("dfki"), [np.zeros(4)], duration=1.0)
    assert "\n" not in str(e.value)


def test_the_timed_controller_is_the_one_the_runs_used(monkeypatch):
    """The step-time column times the controller of the cell's runs: every setting of it that
    also went to the runs (the box's [settings] among them: the realistic box's k3, friction
    compensation, ...) is the runs' value. (It once timed the controller before the box's
    settings were applied: the default paper controller in the realistic box.)"""
    sent = {}
    monkeypatch.setattr(B.runs, "simulate_many_plant",
                        lambda starts, duration, **kw: sent.update(kw) or {})
    for name in ("realistic", "restricted", "ideal"):
        box = boxes.load(name)
        sent.clear()
        _, ctrl = B._run_batch(box.controller or "albahkali", box,
                               np.array([B.NAMED_STARTS["paper"]]), 1.0, 1)
        own = ctrl.settings()
        shared = [k for k in own if k in sent and k != "plan_start"]
        assert set(box.settings) <= set(shared), name
        for k in shared:
            np.testing.assert_equal(np.asarray(own[k]), np.asarray(sent[k]), err_msg=f"{name}: {k}")


def test_named_starts_are_the_papers_and_hanging():
    assert B.NAMED_STARTS["paper"] == tuple(dipc.PAPER_START)
    assert dipc.plant("dipc").start == B.NAMED_STARTS["paper"]
    assert B.NAMED_STARTS["paper"] == (0.0, 0.0, 1.45, 0.0, -2 * math.pi / 3, 0.0)   # (34)
    assert B.NAMED_STARTS["hanging"] == (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)
