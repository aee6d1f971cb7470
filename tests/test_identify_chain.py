"""dipc identify for any shipped chain (dipc.plants.regressor, dipc.identify.identify_chain).

Truth: the regressor against the chain's dynamics at random states and parameters (and the
DIPC's against its hand-written paper regressor); the recovered base parameters against the
plant that made a simulated log, computed from its fields by the definitions written out here
(a plant 10–20 % off the prior); a real C.1 log's torque predicted by a fit on another C.1 log,
against DFKI's own model 1.0 on the same samples.
"""

from __future__ import annotations

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from dipc import identify as I
from dipc.logs import RunLog, read_dfki
from dipc.plants import regressor as R

OFF = {"m1": 1.12, "m2": 0.9, "d1": 0.88, "d2": 1.15, "I1": 1.2, "I2": 0.85, "Ir1": 1.15,
       "Ir2": 1.15, "b1": 1.2, "b2": 0.8, "cf1": 0.85, "cf2": 1.18}


def true_base_arm(p: dict) -> dict:
    """The two-link arm's base parameters by their definitions (rotor 1 adds gr1²·Ir1 to J1)."""
    return {"a1": p["m1"] * p["d1"] + p["m2"] * p["l1"], "a2": p["m2"] * p["d2"],
            "J1": p["I1"] + p["m1"] * p["d1"] ** 2 + p["m2"] * p["l1"] ** 2
            + p["gr1"] ** 2 * p["Ir1"],
            "J2": p["I2"] + p["m2"] * p["d2"] ** 2, "Ir2": p["Ir2"],
            **{k: p[k] for k in ("b1", "b2", "cf1", "cf2")}}


def simulated_log(plant_name: str, params: dict, seconds: float = 20.0, rate: float = 500.0,
                  seed: int = 0, peak: float = 0.6) -> RunLog:
    """Multisines (0.2–3 Hz) on every input from hanging, the plant's RK4 in 0.25 ms steps with
    the inputs held over each sample; positions and rates logged."""
    pl = dipc.plant(plant_name)
    p = np.array([params[f] for f in pl.param_fields])
    rng = np.random.default_rng(seed)
    u = np.column_stack([peak * I.multisine(seconds, rate, (0.2, 3.0), rng)
                         for _ in range(pl.n_input)])
    states = _run(pl.k.rk4_step, p, np.array(pl.start), u, 1.0 / rate, 8)
    return RunLog(np.arange(len(u)) / rate, states, u, plant_name, f"sim-{plant_name}")


def _run(step, p, s0, u, dt, sub):
    """The states at each sample of the input ``u`` held over it, ``sub`` RK4 steps a sample:
    a Python loop over the plant's compiled (and cached) ``rk4_step``; a loop compiled here
    would be compiled again in every test process (numba cannot cache a function that takes
    another as its argument). Tuples in, as the loops and ``dipc replay`` call it: the
    signature they compile (arrays would compile ``rk4_step`` a second time)."""
    n, ns = u.shape[0], s0.shape[0]
    out = np.empty((n, ns))
    p, s = tuple(float(v) for v in p), tuple(float(v) for v in s0)
    for k in range(n):
        out[k] = s
        uk = tuple(float(v) for v in u[k])
        for _ in range(sub):
            s = step(p, s, uk, dt / sub)
    return out


def test_regressor_is_the_chain_dynamics_at_random_states():
    rng = np.random.default_rng(3)
    for name in ("dipc", "double_pendulum", "pendubot", "triple"):
        pl = dipc.plant(name)
        bp = R.base_parameters(name)
        base = pl.params.as_dict()
        p = {k: (v * rng.uniform(0.8, 1.2) if v else rng.uniform(0.01, 0.1))
             for k, v in base.items()}
        n = 200
        q, qd, qdd = (rng.uniform(-3, 3, (n, pl.n_state // 2)) for _ in range(3))
        Y = R.regressor(bp, p, q, qd, qdd)
        pa = pl.make_params(**p)
        for k in range(0, n, 20):
            s = np.empty(pl.n_state)
            s[0::2], s[1::2] = q[k], qd[k]
            # M·q̈ + h = B·u: choose u = 0 and read q̈ from the derivative kernel instead
            acc = pl.derivative(s, np.zeros(pl.n_input), pa)[1::2]
            Yk = R.regressor(bp, p, q[k:k + 1], qd[k:k + 1], acc[None])[0]
            tau = Yk @ bp.values(p)
            assert np.allclose(tau, 0.0, atol=1e-9 * max(1.0, np.abs(Yk).max())), name
        if name == "double_pendulum":   # a rotor without gear is part of the link before it
            flat = dict(p, gr2=0.0)
            bf = R.base_parameters(name, flat)
            assert "Ir2" not in bf.names and bf.folded == (2,)
            Yf = R.regressor(bf, flat, q, qd, qdd)
            full = R.regressor(bp, flat, q, qd, qdd) @ bp.values(flat)
            np.testing.assert_allclose(Yf @ bf.values(flat), full, atol=1e-12)
        # the columns are independent: the base parameters are all determined by rich motion
        A = Y.reshape(-1, Y.shape[2])
        sv = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
        assert sv[-1] / sv[0] > 1e-3, name


@pytest.mark.parametrize("name, peak", [("pendubot", 2.5), ("double_pendulum", 1.5)])
def test_identify_recovers_the_base_parameters_of_a_plant_off_the_prior(name, peak):
    """A log simulated on the plant 10–20 % off DFKI's C.1 model 1.0 (every mass, centre of
    mass, inertia, rotor and friction): the first moments, the inertias about the joints and
    the Coulomb friction within 1 % of the truth, where the prior is off by more; the rotor
    within 10 %; the small viscous terms (0.001 N·m·s) within 5 standard errors."""
    pl = dipc.plant(name)
    prior = pl.preset("dfki_c1_model_1_0")
    truth = {k: v * OFF.get(k, 1.0) for k, v in prior.as_dict().items()}
    res = I.identify_chain([simulated_log(name, truth, peak=peak)], pl, prior)
    want, before = true_base_arm(truth), true_base_arm(prior.as_dict())
    assert set(res.names) == set(want)
    for n in ("a1", "a2", "J1", "J2", "cf1", "cf2"):
        assert res.estimate[n] == pytest.approx(want[n], rel=0.01), n
        assert abs(before[n] / want[n] - 1) > 0.01, n
    assert res.estimate["Ir2"] == pytest.approx(want["Ir2"], rel=0.1)
    for n in ("b1", "b2"):
        assert abs(res.estimate[n] - want[n]) <= 5 * res.stderr[n], n
    assert res.fit_band in I.FIT_BANDS and len(res.cv) == len(I.FIT_BANDS)
    # the physical set written has exactly these base parameters (the split is consistent)
    phys = res.physical()
    again = R.base_parameters(name).values(phys)
    np.testing.assert_allclose(again, [res.estimate[n] for n in res.names], rtol=1e-12)
    assert phys["Ir1"] == phys["Ir2"] == res.estimate["Ir2"]
    # a log that does not move: nothing is determined, refused in one line naming them
    with pytest.raises(I.IdentificationError, match=r"not determined by these logs: a1, a2"):
        I.identify_chain([simulated_log(name, truth, peak=0.0, seconds=6.0)], pl, prior)


def test_a_fit_on_one_real_c1_log_predicts_another_at_least_as_well_as_dfkis_model():
    """Real robot: fitted on the C.1 system-identification log 143524 (both joints driven by
    sinusoids), the swing-up 154220 (not seen; to upright and back) is predicted from its
    motion with the measured torque: each joint's rms error no larger than DFKI's model 1.0's
    on the same samples, and at least 93 % / 96 % of the variance explained (3 Hz band)."""
    from dipc.data import DFKI

    pl = dipc.plant("double_pendulum")
    prior = pl.preset("dfki_c1_model_1_0")
    fit_log = read_dfki(DFKI / "c1_20230629-143524-sysid.csv.gz", torque="measured")
    held = read_dfki(DFKI / "c1_20230629-154220-swingup.csv.gz", torque="measured")
    res = I.identify_chain([fit_log], pl, prior)
    ours = I.torque_prediction(held, pl, res.physical())
    dfki = I.torque_prediction(held, pl, prior)
    assert np.all(ours[1] <= dfki[1]), (ours, dfki)
    assert ours[0][0] >= 0.93 and ours[0][1] >= 0.96, ours
    # the single log was cross-validated on its halves, each predicted by the other
    assert len(res.heldout) == 2 and all("half" in h["source"] for h in res.heldout)


def test_cli_identify_writes_a_dfki_model_file_that_reads_back(tmp_path):
    """--out model.yml: DFKI's form (angles, inertias about the joints, r the CoM distance),
    which --params and dipc.dfki_files read back to the identified base parameters; the TOML
    form too; an existing --out is kept without --force."""
    from dipc.data import DFKI
    from dipc.dfki_files import read_model
    from dipc.plant_scenario import load_params_file

    log = DFKI / "c1_20230629-143524-sysid.csv.gz"
    yml, toml = tmp_path / "model.yml", tmp_path / "model.toml"
    res = run("identify", log, "--plant", "double_pendulum", "--prior", "dfki_c1_model_1_0",
              "--torque", "measured", "--fit-cutoff", 3, "--out", yml)
    assert res.exit_code == 0, res.output
    assert "fit band 3 Hz as given" in res.output and f"wrote {yml}" in res.output
    assert "th1: " in res.output and "th2: " in res.output   # the halves held out
    model = read_model(yml)
    pl = dipc.plant("double_pendulum")
    bp = R.base_parameters("double_pendulum")
    fit = I.identify_chain([read_dfki(log, torque="measured")], pl,
                           pl.preset("dfki_c1_model_1_0"), fit_cutoff=3.0)
    want = [fit.estimate[n] for n in bp.names]
    np.testing.assert_allclose(bp.values(model.params), want, rtol=1e-9)
    assert model.raw["r1"] == model.params["d1"] and model.raw["Ir"] == model.params["Ir2"]
    res = run("identify", log, "--plant", "double_pendulum", "--prior", "dfki_c1_model_1_0",
              "--torque", "measured", "--fit-cutoff", 3, "--out", toml, "--quiet")
    assert res.exit_code == 0 and res.output == ""
    np.testing.assert_allclose(bp.values(load_params_file(toml, pl)), want, rtol=1e-12)
    one_line_error(run("identify", log, "--plant", "double_pendulum", "--out", yml), str(yml),
                   "already exists", "--force")
    one_line_error(run("identify", log, log, "--out", tmp_path / "p.toml"), "LOG", "one")
    one_line_error(run("identify", log, "--plant", "nope", "--out", tmp_path / "p.toml"),
                   "plant", "double_pendulum")
    one_line_error(run("identify", log, "--plant", "double_pendulum", "--fit-cutoff", 0,
                       "--out", tmp_path / "z.toml"), "fit_cutoff", "(from --fit-cutoff)")
    one_line_error(run("identify", log, "--plant", "triple", "--out", tmp_path / "t.yml"),
                   "--out", ".toml", "two-link arm")
