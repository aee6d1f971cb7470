"""Parameter identification (dipc.identify, ``dipc excite``, ``dipc identify``).

Truth: the regressor against the model's own A, B, G (dipc.model) and against the independent
SymPy derivation (tests/_sympy_model.py); the recovered base parameters against the plant that
made the log (a plant that differs from the prior by 8–20 %), computed from its Params by the
definitions M = m0 + m1 + m2, …; a Coulomb friction the model of dipc does not have, simulated
here by a Runge–Kutta loop of this file with the friction force written out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import _sympy_model as sm
import dipc
from _cli import one_line_error, run
from dipc import identify as I
from dipc import model

P = dipc.PAPER
#: the rig: every mass, centre of mass and inertia off the paper's, and viscous cart friction
RIG = P.replace(m0=P.m0 * 1.12, m1=P.m1 * 0.92, m2=P.m2 * 1.15, d1=P.d1 * 1.06, d2=P.d2 * 0.90,
                I1=P.I1 * 1.20, I2=P.I2 * 0.85, b0=0.8)
MECHANICAL = ("M", "a1", "a2", "J1", "J2")
QUANTUM = 2 * math.pi / 4096


def true_base(p: dipc.Params) -> dict:
    """The base parameters by their definitions (module docstring of dipc.identify)."""
    return {"M": p.m0 + p.m1 + p.m2, "a1": p.m1 * p.d1 + p.m2 * p.l1, "a2": p.m2 * p.d2,
            "J1": p.I1 + p.m1 * p.d1 ** 2 + p.m2 * p.l1 ** 2, "J2": p.I2 + p.m2 * p.d2 ** 2,
            "b0": p.b0}


# ---------------------------------------------------------------------------- the regressor

def _random_case(rng):
    ns = sm.random_params(rng)
    ns.l2 = max(ns.l2, 1.1 * ns.d2)     # (l2 does not enter the dynamics; no d2 > l2 warning)
    params = dipc.Params(**vars(ns), b0=rng.uniform(0.0, 3.0))
    s = sm.random_state(rng)
    acc = rng.uniform(-30.0, 30.0, 3)
    return params, s, acc


def test_regressor_times_base_parameters_is_the_models_generalized_force(rng):
    """Y(q, q̇, q̈)·β = A(q)·q̈ + B(q, q̇) + G(q) + (b0·ẋ, 0, 0), with A, B, G both from
    dipc.model and from the SymPy Lagrangian, on random parameters, states and accelerations."""
    for _ in range(200):
        params, s, acc = _random_case(rng)
        q, qd = s[[0, 2, 4]], s[[1, 3, 5]]
        Y = I.regressor(params.l1, params.g, q, qd, acc, coulomb=False)
        beta = np.array([true_base(params)[n] for n in I.column_names(coulomb=False)])
        friction = np.array([params.b0 * s[1], 0.0, 0.0])
        dipc_side = (model.mass_matrix(params, s[2], s[4]) @ acc + model.bias_vector(params, s)
                     + model.gravity_vector(params, s[2], s[4]) + friction)
        sympy_side = (sm.mass_matrix(params, s) @ acc + sm.bias_vector(params, s)
                      + sm.gravity_vector(params, s) + friction)
        scale = max(1.0, np.abs(dipc_side).max())
        assert np.abs(Y @ beta - dipc_side).max() <= 1e-12 * scale
        assert np.abs(Y @ beta - sympy_side).max() <= 1e-11 * scale
        # along a motion of the plant (accelerations from its forward dynamics under u), the
        # regressor gives back τ = (u1, u2, 0): joint 2 is passive
        u = rng.uniform(-20.0, 20.0, 2)
        real = model.forward_dynamics(params, s, u)
        tau = I.regressor(params.l1, params.g, q, qd, real, coulomb=False) @ beta
        np.testing.assert_allclose(tau, [u[0], u[1], 0.0], rtol=0, atol=1e-10 * max(1.0, *abs(u)))


def test_the_dynamics_depend_on_the_base_parameters_only(rng):
    """Two parameter sets with the same (M, a1, a2, J1, J2, b0), g and l1 but other masses,
    centres of mass and inertias have the same forward dynamics: nothing else is identifiable."""
    for _ in range(50):
        params, s, _ = _random_case(rng)
        b = true_base(params)
        m1, m2 = params.m1 * rng.uniform(0.5, 2.0), params.m2 * rng.uniform(0.5, 2.0)
        d1, d2 = (b["a1"] - m2 * params.l1) / m1, b["a2"] / m2
        I1, I2 = b["J1"] - m1 * d1 ** 2 - m2 * params.l1 ** 2, b["J2"] - m2 * d2 ** 2
        if min(d1, d2, I1, I2, b["M"] - m1 - m2) <= 0:
            continue
        other = params.replace(m0=b["M"] - m1 - m2, m1=m1, m2=m2, d1=d1, d2=d2, I1=I1, I2=I2,
                               l2=max(params.l2, 1.1 * d2))
        u = rng.uniform(-10, 10, 2)
        np.testing.assert_allclose(model.forward_dynamics(other, s, u),
                                   model.forward_dynamics(params, s, u), rtol=1e-9, atol=1e-9)


def test_friction_columns_dissipate_what_each_friction_dissipates(rng):
    """q̇·(friction column) is the power of that friction: b0·ẋ², fc0·|ẋ|, and at the joints
    θ̇1², |θ̇1|, θ̇2², |θ̇2| — joint 2's friction acts on the relative rate θ̇2."""
    names = I.column_names(coulomb=True, joint_friction=True)
    expect = {"b0": lambda v: v[0] ** 2, "fc0": lambda v: abs(v[0]), "bj1": lambda v: v[1] ** 2,
              "fj1": lambda v: abs(v[1]), "bj2": lambda v: v[2] ** 2, "fj2": lambda v: abs(v[2])}
    for _ in range(20):
        _, s, acc = _random_case(rng)
        qd = s[[1, 3, 5]]
        Y = I.regressor(0.4, 9.81, s[[0, 2, 4]], qd, acc, coulomb=True, joint_friction=True)
        for name, power in expect.items():
            assert qd @ Y[:, names.index(name)] == pytest.approx(power(qd), rel=1e-12)


# ---------------------------------------------------------------------------- the fit

@pytest.fixture(scope="module")
def rig_log():
    return I.excite(RIG, duration=30.0, seed=1)


@pytest.fixture(scope="module")
def rig_fit(rig_log):
    return I.identify(rig_log, prior=P)


def test_excite_logs_encoder_counts(rig_log):
    """Angles are whole counts of 4096 per revolution, the cart whole 1e-5 m, and the run
    moves everything (both links swing over more than a radian; the cart stays on a rail)."""
    for a, q in ((rig_log.th1, QUANTUM), (rig_log.th2, QUANTUM), (rig_log.x, 1e-5)):
        np.testing.assert_allclose(a / q, np.round(a / q), atol=1e-6)
    assert np.ptp(rig_log.th1) > 1.0 and np.ptp(rig_log.th2) > 1.0
    assert 0.01 < np.abs(rig_log.x).max() < 0.5
    assert np.all(np.diff(rig_log.t) > 0) and len(rig_log) == 30001


def test_base_parameters_of_a_rig_that_differs_from_the_prior_within_1_percent(rig_fit):
    truth = true_base(RIG)
    prior = true_base(P)
    for n in MECHANICAL + ("b0",):
        est, se = rig_fit.estimate[n], rig_fit.stderr[n]
        assert abs(est - truth[n]) <= 0.01 * truth[n], (n, est, truth[n])
        if n != "b0":   # the prior is off by more than the tolerance: the fit did the work
            assert abs(prior[n] - truth[n]) > 0.03 * truth[n]
        # honest uncertainty: the truth within 4 standard errors
        assert abs(est - truth[n]) <= 4.0 * se, (n, est, truth[n], se)
    assert abs(rig_fit.estimate["fc0"]) <= 4.0 * rig_fit.stderr["fc0"]   # the plant has none
    assert rig_fit.residual < 0.05


def test_the_split_keeps_the_priors_masses_and_lengths_and_loads(rig_fit, tmp_path):
    p = rig_fit.params()
    for k in I.KEPT:
        assert getattr(p, k) == getattr(P, k)
    split = true_base(p)
    for n in MECHANICAL + ("b0",):
        assert split[n] == pytest.approx(rig_fit.estimate[n], rel=1e-12)
    # the file loads through --params and gives every field
    path = rig_fit.write(tmp_path / "params.toml")
    from dipc.cli import _params_of

    loaded = _params_of(str(path), "--params")
    assert loaded == p
    # and the identified plant accelerates like the rig (not like the prior)
    rng = np.random.default_rng(5)
    for _ in range(20):
        s = sm.random_state(rng)
        u = rng.uniform(-5, 5, 2)
        a_true = model.forward_dynamics(RIG, s, u)
        scale = np.abs(a_true).max()
        assert np.abs(model.forward_dynamics(p, s, u) - a_true).max() < 0.01 * scale


def test_a_split_that_gives_a_negative_length_is_refused(rig_fit):
    heavy = P.replace(m2=1.0)      # m2·l1 = 0.39 kg·m > a1: d1 would be negative
    fit = I.Identification(**{**rig_fit.__dict__, "prior_params": heavy})
    with pytest.raises(I.IdentificationError) as err:
        fit.params()
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("d1 = (a1 − m2·l1)/m1 = -") and "must be > 0 m" in msg


def _friction_log(params, duration, seed, fc0=0.0, joint=(0.0, 0.0, 0.0, 0.0), rate=1000.0,
                  v_s=1e-3):
    """The excitation input on a plant with friction dipc's Params does not have, as explicit
    external forces: a cart Coulomb force fc0·tanh(ẋ/v_s) and joint torques
    bj1·θ̇1 + fj1·tanh(θ̇1/ω_s), bj2·θ̇2 + fj2·tanh(θ̇2/ω_s) (ω_s = v_s/0.01 m), against the
    motion. Classical RK4 written here (on eq. (1): A·q̈ = U − B − G − friction), one step per
    sample, inputs held; quantized like encoders."""
    from dipc import _physics as ph

    rng = np.random.default_rng(seed)
    s1 = I.multisine(duration, rate, I.EXCITE_BAND, rng)
    s2 = I.multisine(duration, rate, I.EXCITE_BAND, rng)
    mass, wc = params.m0 + params.m1 + params.m2, 2 * math.pi * 0.5
    ctrl = I.ExcitationInput(s1, s2, rate, 6.0, 0.8, mass * wc ** 2, 1.4 * mass * wc)
    p, h, w_s = params.as_array(), 1.0 / rate, v_s / 0.01
    bj1, fj1, bj2, fj2 = joint

    def f(s, u1, u2):
        _, xd, th1, t1d, th2, t2d = s
        A = ph.mass_entries(p, th1, th2)
        b1, b2, b3 = ph.bias_entries(p, th1, th2, t1d, t2d)
        g2, g3 = ph.gravity_entries(p, th1, th2)
        cart = params.b0 * xd + fc0 * math.tanh(xd / v_s)
        tq1 = bj1 * t1d + fj1 * math.tanh(t1d / w_s)
        tq2 = bj2 * t2d + fj2 * math.tanh(t2d / w_s)
        xdd, t1dd, t2dd = ph.solve_mass(*A, u1 - b1 - cart, u2 - b2 - g2 - tq1, -b3 - g3 - tq2)
        return np.array([xd, xdd, t1d, t1dd, t2d, t2dd])

    s = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0])
    rows = np.empty((len(s1), 5))
    for k in range(len(s1)):
        u1, u2 = ctrl(k / rate, s)
        rows[k] = s[0], s[2], s[4], u1, u2
        k1 = f(s, u1, u2)
        k2 = f(s + 0.5 * h * k1, u1, u2)
        k3 = f(s + 0.5 * h * k2, u1, u2)
        k4 = f(s + h * k3, u1, u2)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return I.Log(t=np.arange(len(s1)) * h, x=np.round(rows[:, 0] / 1e-5) * 1e-5,
                 th1=np.round(rows[:, 1] / QUANTUM) * QUANTUM,
                 th2=np.round(rows[:, 2] / QUANTUM) * QUANTUM, u1=rows[:, 3], u2=rows[:, 4],
                 source="friction")


def test_coulomb_and_viscous_cart_friction_are_recovered():
    """Base parameters within 3 %, b0 and fc0 within 5 %: the simulated friction is
    fc0·tanh(ẋ/1 mm/s), the model's fc0·sign(ẋ); the two differ only below 1 mm/s, where
    the smooth one acts like a steep viscous term, which the fit shares between b0 and fc0
    (seen: 0.3–1.5 % on b0, 0.1–0.8 % on fc0 over three seeds)."""
    rig = RIG.replace(b0=0.5)
    fit = I.identify(_friction_log(rig, 20.0, seed=2, fc0=0.3), prior=P)
    truth = dict(true_base(rig), fc0=0.3)
    for n in MECHANICAL:
        assert abs(fit.estimate[n] - truth[n]) <= 0.03 * truth[n], (n, fit.estimate[n], truth[n])
    for n in ("b0", "fc0"):
        assert abs(fit.estimate[n] - truth[n]) <= 0.05 * truth[n], (n, fit.estimate[n], truth[n])


def test_joint_friction_is_recovered_when_asked_for():
    """Viscous and Coulomb friction at both joints (fit with joint_friction=True): the base
    parameters within 3 %, the joint terms within 10 % (the simulated Coulomb torque is
    smoothed below 0.1 rad/s, as on the cart; seen: 0.7–3.6 % over three seeds)."""
    joint = {"bj1": 0.004, "fj1": 0.02, "bj2": 0.0008, "fj2": 0.004}
    log = _friction_log(RIG, 20.0, seed=3, joint=tuple(joint.values()))
    fit = I.identify(log, prior=P, joint_friction=True)
    truth = dict(true_base(RIG), fc0=0.0, **joint)
    for n in MECHANICAL + ("b0",):
        assert abs(fit.estimate[n] - truth[n]) <= 0.03 * truth[n], (n, fit.estimate[n], truth[n])
    for n in joint:
        assert abs(fit.estimate[n] - truth[n]) <= 0.10 * truth[n], (n, fit.estimate[n], truth[n])


def test_an_idle_log_is_refused_naming_every_parameter():
    log = I.excite(P, duration=10.0, u1_peak=0.0, u2_peak=0.0)
    assert np.ptp(log.th1) == 0.0     # nothing moved
    with pytest.raises(I.IdentificationError) as err:
        I.identify(log)
    msg = str(err.value)
    assert "\n" not in msg and "not excited" in msg
    for n in I.column_names():
        assert f"{n} (" in msg, (n, msg)


def test_a_log_that_moves_the_cart_but_hardly_the_links_names_the_links_parameters():
    """u1 only and small: the cart travels ±6 mm (600 counts), the links swing by some 30
    counts. The cart's mass and friction are identified; the links' parameters are not."""
    log = I.excite(P, duration=20.0, u1_peak=0.3, u2_peak=0.0)
    assert np.ptp(log.x) > 300 * 1e-5 and np.ptp(log.th1) < 50 * QUANTUM
    with pytest.raises(I.IdentificationError) as err:
        I.identify(log)
    msg = str(err.value)
    named = msg.split("not excited: ")[1].split(" (uncertainty")[0]
    assert {"a1", "a2", "J1", "J2"} <= {part.split(" ")[0] for part in named.split(", ")}
    assert "M (" not in named and "b0 (" not in named and "fc0 (" not in named
    assert "link 1 and link 2" in msg


# ---------------------------------------------------------------------------- the log file

def test_a_log_round_trips_through_csv(rig_log, tmp_path):
    path = rig_log.to_csv(tmp_path / "log.csv")
    assert path.read_text().splitlines()[0] == "t,x,th1,th2,u1,u2"
    back = I.read_log(path)
    for c in I.LOG_COLUMNS:
        np.testing.assert_array_equal(getattr(back, c), getattr(rig_log, c))
    with pytest.raises(dipc.ConfigError, match="does not exist yet"):
        rig_log.to_csv(path)



def test_the_encoder_log_is_read_by_the_one_log_reader(rig_log, tmp_path):
    """issue 21: the encoder log is dipc's log of the dipc plant without the rates, read by
    dipc.logs: gzip-compressed too, the same positions and inputs as dipc.logs.read_log gives,
    the rates there the central differences of the positions; the fit's one extra demand is
    the last row's input, which a log may leave empty elsewhere."""
    import gzip

    from dipc.logs import read_log

    path = rig_log.to_csv(tmp_path / "log.csv")
    gz = tmp_path / "log.csv.gz"
    gz.write_bytes(gzip.compress(path.read_bytes()))
    back = I.read_log(gz)
    for c in I.LOG_COLUMNS:
        np.testing.assert_array_equal(getattr(back, c), getattr(rig_log, c))
    run_log = read_log(path, dipc.plant("dipc"))
    np.testing.assert_array_equal(run_log.states[:, [0, 2, 4]],
                                  np.column_stack([rig_log.x, rig_log.th1, rig_log.th2]))
    np.testing.assert_array_equal(run_log.inputs, np.column_stack([rig_log.u1, rig_log.u2]))
    np.testing.assert_allclose(run_log.states[1:-1, 1],
                               (rig_log.x[2:] - rig_log.x[:-2]) / (rig_log.t[2:] - rig_log.t[:-2]),
                               rtol=1e-9, atol=1e-9)
    lines = path.read_text().splitlines()
    last = lines[-1].split(",")
    cut = tmp_path / "cut.csv"
    cut.write_text("\n".join(lines[:-1] + [",".join(last[:4] + ["", ""])]) + "\n")
    assert np.isnan(read_log(cut, dipc.plant("dipc")).inputs[-1]).all()
    with pytest.raises(I.IdentificationError, match=rf"line {len(lines)}: u1 = '': must be a "
                                                    r"finite number \[N\]"):
        I.read_log(cut)


def test_a_bad_line_after_blank_lines_is_named_by_its_line_in_the_file(tmp_path):
    """The error line counts the blank lines the reader skips (dipc.logs numbered the rows)."""
    from dipc.logs import read_log

    path = tmp_path / "blank.csv"
    path.write_text("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n\n\n0.001,0,0,0,0,0\n0.001,0,0,0,0,0\n")
    for read in (I.read_log, lambda p: read_log(p, dipc.plant("dipc"))):
        with pytest.raises(dipc.DipcError, match=r"blank.csv line 6: t = 0.001: must be greater"):
            read(path)

@pytest.mark.parametrize("text, needles", [
    ("t,x,th1,u1,u2\n0,0,0,0,0\n", ["column 'th2' missing", "t,x,th1,th2,u1,u2"]),
    ("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n0.001,0,0,0,abc,0\n",
     ["line 3: u1 = 'abc'", "finite number [N]"]),
    ("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n0.001,0,nan,0,0,0\n", ["line 3: th1 = 'nan'", "[rad]"]),
    ("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n0.001,0,0,0,0,inf\n", ["line 3: u2 = 'inf'"]),
    ("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n0.002,0,0,0,0,0\n0.001,0,0,0,0,0\n",
     ["line 4: t = 0.001", "greater than the previous line's t = 0.002"]),
    ("t,x,th1,th2,u1,u2\n0,0,0,0,0,0\n0.001,0,0,0\n", ["line 3: 4 values: must have 6"]),
    ("", ["empty", "t,x,th1,th2,u1,u2"]),
    ("t,x,th1,th2,u1,u2\n", ["no data"]),
])
def test_bad_logs_are_one_line_errors_naming_the_column_and_line(tmp_path, text, needles):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(I.IdentificationError) as err:
        I.read_log(path)
    assert "\n" not in str(err.value)
    for n in needles:
        assert n in str(err.value), str(err.value)
    one_line_error(run("identify", path, "--out", tmp_path / "p.toml"), *needles)
    assert not (tmp_path / "p.toml").exists()


def test_a_gap_in_t_and_a_bad_cutoff_are_refused(rig_log):
    t = rig_log.t.copy()
    t[1000:] += 0.01          # ten samples missing
    gappy = I.Log(t, rig_log.x, rig_log.th1, rig_log.th2, rig_log.u1, rig_log.u2, "gappy")
    with pytest.raises(I.IdentificationError, match=r"gappy sample 1000: t = 1\.01.*uniform"):
        I.identify(gappy)
    with pytest.raises(dipc.ConfigError, match=r"cutoff = 600.*\(0, 400\]"):
        I.identify(rig_log, cutoff=600)
    with pytest.raises(dipc.ConfigError, match=r"fit_cutoff = 50.*at most the position"):
        I.identify(rig_log, fit_cutoff=50)


# ---------------------------------------------------------------------------- the commands

def test_cli_excite_identify_simulate_round_trip(tmp_path):
    rig = tmp_path / "rig.toml"
    rig.write_text("".join(f"{k} = {getattr(RIG, k)!r}\n" for k in ("m0", "m1", "m2", "d1", "d2",
                                                                    "I1", "I2", "b0")))
    log, params = tmp_path / "log.csv", tmp_path / "params.toml"
    res = run("excite", "--params", rig, "--duration", 20, "--seed", 4, "--out", log)
    assert res.exit_code == 0, res.output
    assert f"wrote {log} (20001 samples)" in res.output
    res = run("identify", log, "--out", params)
    assert res.exit_code == 0, res.output
    for n in MECHANICAL:     # the table: each base parameter with its prior
        row = next(line for line in res.output.splitlines() if line.strip().startswith(n + " "))
        assert f"{true_base(P)[n]:.6g}" in row
    assert "residual" in res.output and f"wrote {params}" in res.output
    from dipc.cli import _params_of

    fitted = _params_of(str(params), "--params")
    truth = true_base(RIG)
    for n in MECHANICAL:
        assert true_base(fitted)[n] == pytest.approx(truth[n], rel=0.03)
    # dipc simulate takes the file (--print-scenario: the scenario it would run, not the run)
    res = run("simulate", "--params", params, "--print-scenario")
    assert res.exit_code == 0, res.output
    from dipc.scenario import loads

    assert loads(res.output).params == fitted
    # never overwritten without --force, and nothing happens before the refusal
    before = params.read_text()
    one_line_error(run("identify", log, "--out", params), str(params), "already exists", "--force")
    one_line_error(run("excite", "--out", log), str(log), "already exists")
    assert params.read_text() == before
    res = run("identify", log, "--out", params, "--force", "--fit-cutoff", 5, "--quiet")
    assert res.exit_code == 0 and res.output == ""


def test_cli_refuses_a_poor_log_and_a_bad_prior_in_one_line(tmp_path):
    idle = tmp_path / "idle.csv"
    I.excite(P, duration=5.0, u1_peak=0.0, u2_peak=0.0).to_csv(idle)
    one_line_error(run("identify", idle, "--out", tmp_path / "p.toml"), "too poor to identify",
                   "not excited: M (")
    bad = tmp_path / "prior.toml"
    bad.write_text("m1 = -0.2\n")
    one_line_error(run("identify", idle, "--prior", bad, "--out", tmp_path / "p.toml"),
                   "params.m1 = -0.2", "--prior")
    one_line_error(run("excite", "--duration", -1, "--out", tmp_path / "x.csv"), "duration = -1",
                   "(from --duration)")
    one_line_error(run("identify", idle, "--cutoff", 600, "--out", tmp_path / "p.toml"),
                   "cutoff = 600.0: must be a number of Hz in (0, 400]", "(from --cutoff)")
    assert not (tmp_path / "p.toml").exists() and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("kw, needle", [
    ({"duration": 0.05}, "duration = 0.05: must be in [0.1, 3600] s"),
    ({"band": (3.0, 1.0)}, "band = (3.0, 1.0): must be two frequencies 0 < lo < hi < 500 Hz"),
    ({"seed": -1}, "seed = -1: must be an integer ≥ 0 or a numpy.random.Generator"),
    ({"u2_peak": float("nan")}, "u2_peak = nan: must be a finite number ≥ 0 and ≤ 1e+12 N·m"),
    ({"u1_peak": 1e308}, "u1_peak = 1e+308: must be a finite number ≥ 0 and ≤ 1e+12 N"),
    ({"counts_per_rev": 0}, "counts_per_rev = 0: must be an integer ≥ 1"),
])
def test_bad_excitation_settings_are_refused_naming_the_field(kw, needle):
    with pytest.raises(dipc.ConfigError) as err:
        I.excite(P, **kw)
    assert needle in str(err.value)


@pytest.mark.parametrize("column, factor, needle", [
    ("th1", 180 / math.pi, "th1 and th2 look like degrees"),
    ("x", 1000.0, "x looks like mm"),
    ("u1", 1e-3, "u1 looks like kN"),
    ("u2", 1e3, "u2 looks like mN·m"),
])
def test_a_log_in_other_units_is_told_which_column_to_convert(rig_log, column, factor, needle):
    """0.2 item 12: the same rig's log with one column in degrees, mm, kN or mN·m (the factor
    is the unit's definition) is too poor to fit, and the refusal names the unit; the log in
    SI units fits (rig_fit)."""
    import dataclasses

    cols = {column: getattr(rig_log, column) * factor}
    if column == "th1":
        cols["th2"] = rig_log.th2 * factor
    with pytest.raises(dipc.DipcError, match="too poor") as exc:
        I.identify(dataclasses.replace(rig_log, **cols), prior=P)
    assert needle in str(exc.value) and "convert the log" in str(exc.value)


def test_a_log_of_absurd_size_is_refused_without_numpy_warnings(rig_log, tmp_path):
    """0.2 item 10: u1 ≈ 1e300 made the fit overflow (two RuntimeWarnings before the line)."""
    import dataclasses

    log = tmp_path / "big.csv"
    dataclasses.replace(rig_log, u1=np.full_like(rig_log.u1, 1e300)).to_csv(log)
    res = run("identify", log, "--out", tmp_path / "p.toml")
    one_line_error(res, "u1 = 1e+300", "at most 1e+12", "units")
    assert "RuntimeWarning" not in res.stderr and not (tmp_path / "p.toml").exists()
