"""The pendubot leaderboard (``dipc benchmark --plant pendubot``: the dfki box under dfki's rules)
and its energy baseline ``fantoni`` (Fantoni, Lozano & Spong 2000).

Truth: the baseline's Lyapunov rate V̇ = −kV·q̇1² and the plant's passivity Ė = q̇1·τ along
SciPy's integration of the plant's derivative, with E written here from the parameters (not the
plant's energy kernel); the leaderboard's cells against single runs of the same controller
scored by dipc.dfki (another run path: one simulate_plant run, not the benchmark's batch).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from dipc import benchmark as B
from dipc import dfki
from dipc.boxes import load
from dipc.controllers.fantoni import FantoniSettings, FantoniSwing
from dipc.errors import ConfigError

PL = dipc.plant("pendubot")
P = PL.preset(dfki.PRESET)


def _energy(s) -> float:
    """The pendubot's total energy from its parameters (potential zero at the base)."""
    th1, w1, th2, w2 = s
    w12 = w1 + w2
    kin = 0.5 * ((P.I1 + P.m1 * P.d1 ** 2) * w1 ** 2 + P.I2 * w12 ** 2
                 + P.m2 * (P.l1 ** 2 * w1 ** 2 + P.d2 ** 2 * w12 ** 2
                           + 2 * P.l1 * P.d2 * w1 * w12 * math.cos(th2)))
    pot = P.g * (P.m1 * P.d1 * math.sin(th1)
                 + P.m2 * (P.l1 * math.sin(th1) + P.d2 * math.sin(th1 + th2)))
    return kin + pot



def test_fantoni_settings_made_directly_refuse_a_non_number_in_one_line():
    """FantoniSettings(...) in Python: a string, None or a bool for a gain or a level is one
    ConfigError line naming the field (it was a TypeError from math.isfinite, or accepted)."""
    for key, value in (("k_e", "1"), ("k_v", None), ("k_d", True), ("lost_level", "x")):
        with pytest.raises(dipc.ConfigError) as e:
            FantoniSettings(**{key: value})
        msg = str(e.value)
        assert "\n" not in msg and msg.startswith(key), msg

def test_fantoni_lyapunov_rate_along_solve_ivp():
    """V = ½kE·Ẽ² + ½kD·q̇1² + ½kP·q̃1² falls at exactly kV·q̇1² (no torque limit), and the plant's
    energy changes by ∫q̇1·τ dt: both integrated beside the plant's derivative by solve_ivp."""
    from scipy.integrate import solve_ivp

    s = FantoniSettings(k_e=1.0, k_d=2.0, k_p=3.0, k_v=0.7)
    sw = FantoniSwing(PL, P, s)
    e_top = _energy((0.5 * math.pi, 0.0, 0.0, 0.0))

    def lyap(y):
        return 0.5 * (s.k_e * (_energy(y) - e_top) ** 2 + s.k_d * y[1] ** 2
                      + s.k_p * (y[0] - 0.5 * math.pi) ** 2)

    def f(t, z):
        tau = sw.law(z[:4])[0]
        return [*PL.derivative(z[:4], [tau], P), z[1] ** 2, z[1] * tau]

    rng = np.random.default_rng(3)
    for x0 in [(-0.5 * math.pi, 0.0, 0.0, 0.0), *rng.uniform(-2, 2, (3, 4))]:
        sol = solve_ivp(f, (0.0, 2.0), [*x0, 0.0, 0.0], rtol=1e-10, atol=1e-10, dense_output=True)
        for t in np.linspace(0.0, 2.0, 9):
            z = sol.sol(t)
            scale = 1.0 + lyap(x0)
            assert lyap(z[:4]) - lyap(x0) == pytest.approx(-s.k_v * z[4], abs=1e-6 * scale)
            assert _energy(z[:4]) - _energy(x0) == pytest.approx(z[5], abs=1e-6 * scale)
        assert sol.y[4, -1] > 1e-3   # link 1 moved: the rate was tested on a moving state


def test_fantoni_refuses_a_denominator_that_can_vanish():
    # kE·Ẽ + kD·G1 > 0 on every state needs kD·min G1 > kE·(E_top − E_bottom): written from M
    (m00, m01, m11), _ = PL.k.mass_bias(tuple(P.as_array()), (0.0, 0.0, 0.0, 0.0))
    g1_straight = m11 / (m00 * m11 - m01 ** 2)
    drop = _energy((0.5 * math.pi, 0, 0, 0)) - _energy((-0.5 * math.pi, 0, 0, 0))
    with pytest.raises(ConfigError, match="k_d"):
        FantoniSwing(PL, P, FantoniSettings(k_e=1.0, k_d=0.99 * drop / g1_straight))
    with pytest.raises(ConfigError, match="k_v"):
        FantoniSettings(k_v=0.0)
    with pytest.raises(ConfigError, match="pendubot"):
        dipc.controller("fantoni", dipc.plant("dipc"))


def test_swingup_controllers_per_plant():
    # trajopt and hybrid where their extra (casadi) is installed (tests/test_trajopt.py and
    # tests/test_hybrid.py check them there)
    assert set(B.swingup_controllers("pendubot")) - {"trajopt", "hybrid"} == {"fantoni", "impulse"}
    assert "impulse" not in B.swingup_controllers("dipc")   # the DIPC's: registered for it first
    assert [b.name for b in B.check_boxes(None, "pendubot")] == ["dfki"]


def test_benchmark_plant_refusals(tmp_path):
    one_line_error(run("benchmark", "--out", tmp_path / "a", "--plant", "pendubot", "--boxes",
                       "ideal"), "ideal", "--plant dipc")
    one_line_error(run("benchmark", "--out", tmp_path / "b", "--boxes", "dfki"), "dfki",
                   "--plant pendubot")
    one_line_error(run("benchmark", "--out", tmp_path / "c", "--plant", "pendubot",
                       "--controllers", "albahkali"), "albahkali")
    one_line_error(run("benchmark", "--out", tmp_path / "d", "--plant", "nosuch"), "--plant")
    assert not any(tmp_path.iterdir())


def test_benchmark_never_replaces_a_users_start_figure(tmp_path):
    """A folder that is no benchmark's, holding a file under the name the pendubot box's start
    figure takes, is refused before any run, with --force too (the benchmark's list of its
    files named the DIPC's figure, paper_start_dfki.png, so the run replaced the user's file)."""
    # the start figure, and the run's record of the box's start
    for rel in ("figures/start_dfki.png", "runs/impulse--dfki--start.npz"):
        mine = tmp_path / rel.split("/")[0] / "out"
        (mine / rel).parent.mkdir(parents=True)
        (mine / rel).write_bytes(b"mine")
        one_line_error(run("benchmark", "--out", mine, "--plant", "pendubot", "--controllers",
                           "impulse", "--quick", "--force"),
                       f"holds {rel}, which no benchmark wrote")
        assert (mine / rel).read_bytes() == b"mine"
        assert sorted(p.relative_to(mine).as_posix() for p in mine.rglob("*")) == [
            rel.split("/")[0], rel]


def _csv(folder):
    with open(folder / "leaderboard.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def quick_board(tmp_path_factory):
    out = tmp_path_factory.mktemp("pbench") / "b"
    # trajopt's cell in the rules: tests/test_trajopt.py (a short plan; the default's is long)
    res = run("benchmark", "--out", out, "--plant", "pendubot", "--controllers", "fantoni,impulse",
              "--quick", "-q")
    assert res.exit_code == 0, res.output
    return out


def test_leaderboard_cells_equal_single_dfki_runs(quick_board):
    """Each cell's criteria equal dipc.dfki's criteria of one single run of the same controller
    with the box's settings (its own for the box's controller)."""
    box = load("dfki")
    rows = {r["controller"]: r for r in _csv(quick_board)}
    assert set(rows) == {"fantoni", "impulse"}
    for c, row in rows.items():
        crit = dfki.evaluate(dfki.run(c, P, **(box.settings if c == box.controller else {})), P)
        assert row["runs"] == "1"
        assert float(row["success_rate"]) == float(crit["success"])
        assert float(row["score"]) == pytest.approx(crit["score"], rel=1e-5)
        assert float(row["max_abs_u1"]) == pytest.approx(crit["max_abs_tau1"], rel=1e-5)
        for col, key in (("swingup_time_median", "swingup_time"), ("energy_median", "energy"),
                         ("input_cost_median", "input_cost"),
                         ("smoothness_u1_median", "smoothness"),
                         ("velocity_cost_median", "velocity_cost")):
            want = crit[key] if crit["success"] else math.nan
            got = float(row[col]) if row[col] else math.nan
            assert got == pytest.approx(want, rel=1e-5, nan_ok=True), (c, col)
    assert json.loads((quick_board / "benchmark.json").read_text())["plant"] == "pendubot"
    md = (quick_board / "leaderboard.md").read_text()
    assert "## dfki: the pendubot" in md and "| impulse |" in md and "| fantoni |" in md
    for name in ("score", "success_rate", "start_dfki"):
        assert (quick_board / "figures" / f"{name}.png").stat().st_size > 1000


def test_fantoni_swings_up_under_the_dfki_rules(quick_board):
    """The cheap success check: the baseline's defaults swing the pendubot up from hanging
    under dfki's rules (their success test), read off the leaderboard's cell."""
    rows = {r["controller"]: r for r in _csv(quick_board)}
    assert float(rows["fantoni"]["success_rate"]) == 1.0
    assert 0.0 < float(rows["fantoni"]["score"]) < 1.0


def test_gain_search_starts_are_not_the_box_and_the_defaults_are_a_candidate():
    """benchmarks/fantoni_gains.py searches from starts of its own near hanging, none the dfki
    box's start; the defaults are one of its seeded candidates (its pick, to 4 figures)."""
    import importlib.util
    from pathlib import Path

    from dipc.controllers.fantoni import denominator_bound

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "fantoni_gains.py"
    spec = importlib.util.spec_from_file_location("fantoni_gains", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    starts = mod.search_starts()
    box_start = np.asarray(load("dfki").initial_state)
    assert starts.shape == (mod.N_STARTS, 4)
    assert np.abs(starts - box_start).max(axis=1).min() > 1e-3
    assert np.abs(starts - box_start).max() <= max(mod.START_SPREAD)
    g1, drop = denominator_bound(PL, P)
    d = FantoniSettings()
    from dipc.core.settings import filled

    mine = (d.k_e, d.k_d, d.k_p, d.k_v, d.catch_level, tuple(filled(d, PL)["r"]))
    cands = [(c["k_e"], *(float(f"{c[k]:.4g}") for k in ("k_d", "k_p", "k_v")), c["catch_level"],
              tuple(c["r"])) for c in mod.candidates(drop / g1)]
    assert mine in cands


@pytest.mark.slow   # the benchmark's robustness runs of both controllers (their ideal loops)
def test_robustness_cells_equal_dfki_robustness(tmp_path, monkeypatch):
    """A leaderboard's robustness v2 cells equal dipc.dfki.robustness of the same controller and
    settings (one sweep, on a grid of 3, to keep it cheap: the machinery, not the numbers). The
    sweep is the delay's: its runs are the loops the rules' cells compile (a rig sweep's, the
    torque response's, would compile each controller's loop through the rig for this test alone)."""
    monkeypatch.setattr(dfki, "SWEEPS", {"delay": dfki.SWEEPS["delay"]})
    monkeypatch.setattr(dfki, "GRID", 3)
    out = tmp_path / "b"
    B.run_benchmark(out, controllers=("fantoni", "impulse"), plant="pendubot", say=lambda s: None)
    box = load("dfki")
    md = (out / "leaderboard.md").read_text()
    for c in ("fantoni", "impulse"):
        want = dfki.robustness(c, P, 10.0, B.SEED, sweeps=["delay"],
                               **(box.settings if c == box.controller else {}))
        cell = json.loads((out / "runs" / f"{c}--dfki--robustness.json").read_text())["scores"]
        assert cell["delay"] == want["delay"]
        assert cell["robustness"] == want["score"]
        assert f"| {c} | {want['delay']:.2f} | {want['score']:.3f} |" in md
