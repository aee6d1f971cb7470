"""The generated plant kernels (dipc.plants.generated) against independent truth.

* the committed files are what the generator writes (byte for byte);
* the generated DIPC equals the hand-tuned kernels of ``dipc._physics`` and the independent
  SymPy model of ``tests/_sympy_model.py``;
* every chain's M and h satisfy Lagrange's equations of a Lagrangian written here from scratch
  (positions of the centres of mass in numpy, velocities by complex-step differentiation,
  derivatives in q by central differences);
* the pendubot's M equals the dfki closed form with their inertias about the joints;
* energy is conserved by the free frictionless plant and its rate is the input power minus the
  rail friction's; M is symmetric positive definite; the upright is an equilibrium;
* the compiled kernels equal the same code run as plain Python (``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import importlib
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import dipc
from dipc import _physics as ph
from dipc import model
from dipc.plants import chain as chainmod
from dipc.plants.chain import SHIPPED, load_presets, load_source

NAMES = tuple(SHIPPED)
GEN = {n: importlib.import_module(f"dipc.plants.generated.{n}") for n in NAMES}


def _tuple(a) -> tuple:
    return tuple(float(v) for v in a)


def _random_params(ch, rng) -> dict[str, float]:
    """A physically sensible random parameter set for a chain (d_i within link i)."""
    p = {}
    for f in ch.param_fields:
        kind = f[0]
        if f == "m0":
            p[f] = rng.uniform(0.2, 5.0)
        elif f == "b0":
            p[f] = rng.uniform(0.0, 2.0)
        elif f == "g":
            p[f] = rng.uniform(1.0, 20.0)
        elif kind == "m":
            p[f] = rng.uniform(0.05, 2.0)
        elif kind == "l":
            p[f] = rng.uniform(0.1, 1.0)
        elif f.startswith("Ir"):
            p[f] = rng.uniform(0.0, 1e-3)
        elif f.startswith("gr"):
            p[f] = rng.uniform(0.0, 10.0)
        elif f.startswith("cf"):
            p[f] = rng.uniform(0.0, 0.3)
        elif f == "kf":
            p[f] = rng.uniform(10.0, 200.0)
        elif kind == "b":
            p[f] = rng.uniform(0.0, 0.05)
        elif kind == "I":
            p[f] = rng.uniform(1e-4, 0.05)
    for f in ch.param_fields:
        if f[0] == "d":
            p[f] = rng.uniform(0.05, 1.0) * p["l" + f[1:]]
    return p


def _ptuple(ch, p: dict) -> tuple:
    return tuple(float(p[f]) for f in ch.param_fields)


def _random_state(ch, rng, vel=4.0) -> tuple:
    out = []
    for n in ch.state_names:
        if n == "x":
            out.append(rng.uniform(-1.0, 1.0))
        elif n == "xd":
            out.append(rng.uniform(-2.0, 2.0))
        elif n.endswith("d"):
            out.append(rng.uniform(-vel, vel))
        else:
            out.append(rng.uniform(-math.pi, math.pi))
    return tuple(out)


def _mass_matrix(mod, p, s) -> np.ndarray:
    upper, _ = mod.mass_bias(p, s)
    n = mod.N_Q
    M = np.zeros((n, n))
    k = 0
    for i in range(n):
        for j in range(i, n):
            M[i, j] = M[j, i] = upper[k]
            k += 1
    return M


# ---- (a) the committed files are the generator's output ------------------------------------------

def test_committed_files_equal_the_generator():
    pytest.importorskip("sympy")
    from dipc.plants import generate

    for name in NAMES:
        committed = (generate.GENERATED_DIR / f"{name}.py").read_bytes()
        assert generate.render(name).encode("utf-8") == committed, name
        assert committed.startswith(generate.HEADER.encode())
    assert generate.main(["--check"]) == 0


def test_check_reports_a_stale_file_and_leaves_it(tmp_path, monkeypatch, capsys):
    pytest.importorskip("sympy")
    from dipc.plants import generate

    stale = tmp_path / "pendubot.py"
    stale.write_text("# edited by hand\n", encoding="utf-8")
    monkeypatch.setattr(generate, "GENERATED_DIR", tmp_path)
    assert generate.main(["--check", "pendubot"]) == 1
    assert stale.read_text(encoding="utf-8") == "# edited by hand\n"
    assert "out of date" in capsys.readouterr().err
    assert generate.main(["--check", "acrobat"]) == 2


# ---- the description ------------------------------------------------------------------------------

def test_chain_layouts_follow_the_conventions():
    d, pb, tr = SHIPPED["dipc"], SHIPPED["pendubot"], SHIPPED["triple"]
    assert d.param_fields == dipc.params.PARAM_FIELDS
    drives2 = ("Ir1", "Ir2", "gr1", "gr2", "b1", "b2", "cf1", "cf2", "kf")
    assert pb.param_fields == ("m1", "m2", "l1", "l2", "d1", "d2", "I1", "I2", "g") + drives2
    assert tr.param_fields == ("m0", "m1", "m2", "m3", "l1", "l2", "l3", "d1", "d2", "d3",
                               "I1", "I2", "I3", "g", "b0", "Ir1", "Ir2", "Ir3", "gr1", "gr2",
                               "gr3", "b1", "b2", "b3", "cf1", "cf2", "cf3", "kf")
    # the pendubot and the acrobot are the double pendulum's actuation variants: one description
    dp, ac = SHIPPED["double_pendulum"], SHIPPED["acrobot"]
    assert (pb.params_file, ac.params_file, dp.params_file) == ("double_pendulum",) * 3
    assert (dp.actuated, pb.actuated, ac.actuated) == ((True, True), (True, False), (False, True))
    assert pb.param_fields == dp.param_fields == ac.param_fields
    assert d.state_names == ("x", "xd", "th1", "th1d", "th2", "th2d")
    assert pb.state_names == ("th1", "th1d", "th2", "th2d")
    assert tr.state_names == ("x", "xd", "th1", "th1d", "th2", "th2d", "th3", "th3d")
    for ch in (d, pb, tr):
        mod = GEN[ch.name]
        assert (mod.NAME, mod.PARAM_FIELDS, mod.STATE_NAMES) == (ch.name, ch.param_fields,
                                                                 ch.state_names)
        assert (mod.N_Q, mod.N_STATE, mod.N_INPUT) == (ch.n_q, 2 * ch.n_q, sum(ch.actuated))
        B = np.array(mod.ACTUATION)
        assert B.shape == (ch.n_q, ch.n_input)
        # each input drives one actuated coordinate, in order; passive rows are zero
        assert [int(np.flatnonzero(B[:, j])[0]) for j in range(ch.n_input)] == \
            [i for i, a in enumerate(ch.actuated) if a]
        assert B.sum() == ch.n_input
    assert GEN["triple"].ACTUATION == ((1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 0))


@pytest.mark.parametrize("kw, field", [
    ({"base": "wall"}, "base"), ({"n_links": 0}, "n_links"),
    ({"actuated": (True, False)}, "actuated"), ({"actuated": (False, False, False)}, "actuated"),
    ({"name": "two words"}, "name")])
def test_bad_chain_is_one_line_error(kw, field):
    args = dict(name="toy", base="cart", n_links=2, actuated=(True, True, False))
    args.update(kw)
    with pytest.raises(dipc.errors.DipcError) as exc:
        chainmod.Chain(**args)
    msg = str(exc.value)
    assert msg.startswith(f"{field} = ") and "\n" not in msg


def test_presets_load_with_their_sources():
    for name in ("pendubot", "triple"):
        presets = load_presets(name)
        assert "default" in presets
        for values in presets.values():
            assert tuple(values) == SHIPPED[name].param_fields
        src = load_source(name)
        assert src["citation"] and src["notes"]
    assert load_presets("pendubot")["default"] == load_presets("pendubot")["dfki_c1"]
    with pytest.raises(dipc.errors.DipcError, match="^plant = 'acrobat'"):
        load_presets("acrobat")


def test_bad_preset_file_names_the_field(tmp_path, monkeypatch):
    monkeypatch.setattr(chainmod, "PARAMS_DIR", tmp_path)
    chainmod._read_cached.cache_clear()
    try:
        (tmp_path / "double_pendulum.toml").write_text(
            "[source]\ncitation = 'x'\n[a]\nm1 = 1.0\nm2 = 'heavy'\n", encoding="utf-8")
        with pytest.raises(dipc.errors.ParameterError,
                           match=r"^double_pendulum.toml \[a\]: missing l1, "):
            load_presets("pendubot")
        (tmp_path / "double_pendulum.toml").write_text(
            "[a]\nm1 = 1.0\nm2 = 'heavy'\nl1 = 1\nl2 = 1\nd1 = 1\nd2 = 1\nI1 = 1\nI2 = 1\n"
            "g = 1\n", encoding="utf-8")
        chainmod._read_cached.cache_clear()
        with pytest.raises(dipc.errors.ParameterError,
                           match=r"^double_pendulum.toml \[a\] m2 = 'heavy'"):
            load_presets("pendubot")
        (tmp_path / "double_pendulum.toml").write_text("[a]\nm1 = 1.0\nmass = 2\n",
                                                       encoding="utf-8")
        chainmod._read_cached.cache_clear()
        with pytest.raises(dipc.errors.ParameterError,
                           match=r"^double_pendulum.toml \[a\] mass = 2"):
            load_presets("pendubot")
    finally:
        chainmod._read_cached.cache_clear()


def test_triple_preset_is_the_paper_links():
    """The triple's construction (ERRATA 6): links 1 and 2 are the paper's link 1, link 3 the
    paper's link 2; every derived value recomputed from 0.08 kg rods with lumped masses."""
    p = load_presets("triple")["default"]
    P = dipc.PAPER

    def rod_with_tip(length, tip):  # (mass, d, I about the COM) of a 0.08 kg rod + a tip mass
        m = 0.08 + tip
        d = (0.08 * length / 2 + tip * length) / m
        inertia = 0.08 * length ** 2 / 12 + 0.08 * (d - length / 2) ** 2 + tip * (length - d) ** 2
        return m, d, inertia

    paper_link = {1: 1, 2: 1, 3: 2}
    for i, (length, tip) in ((1, (0.39, 0.12)), (2, (0.39, 0.12)), (3, (0.395, 0.02))):
        k = paper_link[i]
        # the paper's printed values (as dipc.PAPER), which the rod model reproduces to the
        # printed precision (the paper rounds I2 = 0.0016642667 to 0.00166427)
        assert (p[f"m{i}"], p[f"l{i}"], p[f"d{i}"], p[f"I{i}"]) == \
            (getattr(P, f"m{k}"), getattr(P, f"l{k}"), getattr(P, f"d{k}"), getattr(P, f"I{k}"))
        m, d, inertia = rod_with_tip(length, tip)
        assert p[f"l{i}"] == length
        assert (p[f"m{i}"], p[f"d{i}"], p[f"I{i}"]) == pytest.approx((m, d, inertia), rel=3e-6)
    assert (p["m0"], p["g"], p["b0"]) == (P.m0, P.g, P.b0)


# ---- (b) the generated DIPC is the hand-tuned DIPC -------------------------------------------------

def test_generated_dipc_equals_hand_tuned_kernels(rng):
    gd = GEN["dipc"]
    for _ in range(300):
        params = dipc.PAPER.replace(b0=rng.uniform(0.0, 3.0))
        pa = params.as_array()
        p = _tuple(pa)
        s = _random_state(SHIPPED["dipc"], rng, vel=8.0)
        u = (rng.uniform(-30, 30), rng.uniform(-10, 10))
        want = ph.accelerations(pa, *s, *u)
        got = gd.deriv(p, s, u)
        assert got[0::2] == pytest.approx((s[1], s[3], s[5]), abs=0.0)
        np.testing.assert_allclose(got[1::2], want, rtol=1e-12, atol=1e-12)
        T, V = gd.energy(p, s)
        assert T + V == pytest.approx(model.total_energy(params, np.array(s)), rel=1e-12, abs=1e-12)
        # drawing: joint 2 at (x + l1·C1, l1·S1), the tip at joint 2 + l2·(C12, S12)
        X = gd.positions(p, s)
        c1, s1 = math.cos(s[2]), math.sin(s[2])
        c12, s12 = math.cos(s[2] + s[4]), math.sin(s[2] + s[4])
        want_pts = (s[0], 0.0, s[0] + params.l1 * c1, params.l1 * s1,
                    s[0] + params.l1 * c1 + params.l2 * c12, params.l1 * s1 + params.l2 * s12)
        np.testing.assert_allclose(X, want_pts, rtol=0, atol=1e-14)


def test_generated_dipc_equals_the_independent_sympy_model(rng):
    pytest.importorskip("sympy")
    import _sympy_model as sm

    gd = GEN["dipc"]
    for _ in range(20):
        ns = sm.random_params(rng)
        b0 = rng.uniform(0.0, 2.0)
        p = tuple(float(getattr(ns, f)) for f in sm.PARAM_NAMES) + (b0,)
        s = tuple(sm.random_state(rng))
        M = _mass_matrix(gd, p, s)
        np.testing.assert_allclose(M, sm.mass_matrix(ns, s), rtol=1e-12, atol=1e-12)
        h = np.array(gd.mass_bias(p, s)[1])
        want = sm.bias_vector(ns, s) + sm.gravity_vector(ns, s) + np.array([b0 * s[1], 0, 0])
        np.testing.assert_allclose(h, want, rtol=1e-11, atol=1e-11)


# ---- an independent Lagrangian, numerically -------------------------------------------------------

def _com_positions(ch, p, q):
    """Centres of mass (X_i, Y_i) written from the conventions: the base at (x, 0) or (0, 0),
    φ_i = θ1 + … + θi, joint i+1 = joint i + l_i·(cos φ_i, sin φ_i), COM_i at d_i from joint i."""
    off = 1 if ch.has_cart else 0
    jx = q[0] if ch.has_cart else 0.0 * q[0]
    jy = 0.0 * q[0]
    phi = 0.0 * q[0]
    out = []
    for i in range(1, ch.n_links + 1):
        phi = phi + q[off + i - 1]
        e = np.array([np.cos(phi), np.sin(phi)])
        out.append(np.array([jx, jy]) + p[f"d{i}"] * e)
        jx, jy = jx + p[f"l{i}"] * e[0], jy + p[f"l{i}"] * e[1]
    return out


def _lagrangian_parts(ch, p, q, qd):
    """(T, V) from the COM positions; velocities by complex-step differentiation (exact to
    rounding), angular velocity of link i φ̇_i = θ̇1 + … + θ̇i."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    eps = 1e-30
    coms = _com_positions(ch, p, q + 1j * eps * qd)
    off = 1 if ch.has_cart else 0
    T = 0.5 * p["m0"] * qd[0] ** 2 if ch.has_cart else 0.0
    V = 0.0
    for i, c in enumerate(coms, start=1):
        v = c.imag / eps
        w = qd[off:off + i].sum()
        T += 0.5 * p[f"m{i}"] * (v @ v) + 0.5 * p[f"I{i}"] * w * w
        V += p[f"m{i}"] * p["g"] * c[1].real
        if ch.drives:  # the rotor at joint i turns at gr_i·θ̇_i against the body carrying it
            wr = qd[off:off + i - 1].sum() - p[f"gr{i}"] * qd[off + i - 1]
            T += 0.5 * p[f"Ir{i}"] * wr * wr
    return T, V


def _joint_friction(ch, p, qd) -> np.ndarray:
    """The generalized joint-friction torques b_i·θ̇_i + cf_i·atan(kf·θ̇_i) (zero at the cart)."""
    off = 1 if ch.has_cart else 0
    out = np.zeros(ch.n_q)
    if ch.drives:
        for i in range(1, ch.n_links + 1):
            v = qd[off + i - 1]
            out[off + i - 1] = p[f"b{i}"] * v + p[f"cf{i}"] * math.atan(p["kf"] * v)
    return out


def _lagrange_mass_bias(ch, p, q, qd):
    """M = ∂²T/∂q̇² (T is quadratic in q̇: exact by polarization) and
    h = Ṁ·q̇ − ∂T/∂q + ∂V/∂q + b0·ẋ·ê_x (central differences in q)."""
    n = ch.n_q
    eye = np.eye(n)

    def mass(qq):
        M = np.zeros((n, n))
        for i in range(n):
            for j in range(n):
                tij = _lagrangian_parts(ch, p, qq, eye[i] + eye[j])[0]
                ti = _lagrangian_parts(ch, p, qq, eye[i])[0]
                tj = _lagrangian_parts(ch, p, qq, eye[j])[0]
                M[i, j] = tij - ti - tj
        return M

    q, qd = np.asarray(q, float), np.asarray(qd, float)
    e = 1e-6
    Mdot = (mass(q + e * qd) - mass(q - e * qd)) / (2 * e)
    grad = np.zeros(n)
    for k in range(n):
        tp, vp = _lagrangian_parts(ch, p, q + e * eye[k], qd)
        tm, vm = _lagrangian_parts(ch, p, q - e * eye[k], qd)
        grad[k] = -(tp - tm) / (2 * e) + (vp - vm) / (2 * e)
    h = Mdot @ qd + grad + _joint_friction(ch, p, qd)
    if ch.has_cart:
        h[0] += p["b0"] * qd[0]
    return mass(q), h


@pytest.mark.parametrize("name", NAMES)
def test_mass_and_bias_satisfy_lagranges_equations(name, rng):
    ch, mod = SHIPPED[name], GEN[name]
    for _ in range(15):
        p = _random_params(ch, rng)
        s = _random_state(ch, rng)
        q, qd = np.array(s[0::2]), np.array(s[1::2])
        M_want, h_want = _lagrange_mass_bias(ch, p, q, qd)
        pt = _ptuple(ch, p)
        np.testing.assert_allclose(_mass_matrix(mod, pt, s), M_want, rtol=1e-12, atol=1e-12)
        scale = 1.0 + np.abs(h_want).max()
        np.testing.assert_allclose(mod.mass_bias(pt, s)[1], h_want, rtol=0, atol=1e-7 * scale)
        T, V = mod.energy(pt, s)
        assert (T, V) == pytest.approx(_lagrangian_parts(ch, p, q, qd), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_positions_are_the_joints_and_the_tip(name, rng):
    ch, mod = SHIPPED[name], GEN[name]
    p = _random_params(ch, rng)
    s = _random_state(ch, rng)
    q = np.array(s[0::2])
    off = 1 if ch.has_cart else 0
    x = q[0] if ch.has_cart else 0.0
    want = [x, 0.0]
    phi = 0.0
    for i in range(1, ch.n_links + 1):
        phi += q[off + i - 1]
        want += [want[-2] + p[f"l{i}"] * math.cos(phi), want[-1] + p[f"l{i}"] * math.sin(phi)]
    got = mod.positions(_ptuple(ch, p), s)
    assert mod.N_POINTS == ch.n_links + 1
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)


# ---- (c) the pendubot preset against the dfki closed form -----------------------------------------

def test_pendubot_mass_matrix_is_dfkis(rng):
    """DFKI's plant.py ("UnderactuatedLecture"): M00 = I1 + I2 + m2·l1² + 2·m2·l1·r2·cos q2
    + gr²·Ir + Ir, M01 = I2 + m2·l1·r2·cos q2 − gr·Ir, M11 = I2 + gr²·Ir, with I1, I2 about the
    joints: the numbers of their C.1 model 1.0 file as printed there; q1 = θ1 + π/2, q2 = θ2.
    dfki_c1 is the same model without the rotor (Ir = 0)."""
    m2, l1, r2, gr, Ir = 0.6255677234174437, 0.2, 0.25569305436052964, 6.0, 6.287203962819607e-05
    I1j, I2j = 0.031887199591513114, 0.05086984812807257
    pre = load_presets("pendubot")["dfki_c1"]
    assert (pre["m1"], pre["m2"], pre["l1"], pre["l2"], pre["d1"], pre["d2"], pre["g"]) == \
        (0.5234602302310271, m2, 0.2, 0.3, 0.2, r2, 9.81)
    mod = GEN["pendubot"]
    for preset, ir in (("dfki_c1", 0.0), ("dfki_c1_model_1_0", Ir)):
        p = _ptuple(SHIPPED["pendubot"], load_presets("pendubot")[preset])
        for _ in range(25):
            q1, q2 = rng.uniform(-math.pi, math.pi, 2)
            s = (q1 - math.pi / 2, rng.uniform(-3, 3), q2, rng.uniform(-3, 3))
            c2 = math.cos(q2)
            want = np.array([[I1j + I2j + m2 * l1 ** 2 + 2 * m2 * l1 * r2 * c2 + gr ** 2 * ir + ir,
                              I2j + m2 * l1 * r2 * c2 - gr * ir],
                             [I2j + m2 * l1 * r2 * c2 - gr * ir, I2j + gr ** 2 * ir]])
            np.testing.assert_allclose(_mass_matrix(mod, p, s), want, rtol=1e-12, atol=1e-14)
            # the tip height of their success rule: l1·sin θ1 + l2·sin(θ1 + θ2)
            tip_y = mod.positions(p, s)[-1]
            assert tip_y == pytest.approx(0.2 * math.sin(s[0]) + 0.3 * math.sin(s[0] + s[2]),
                                          abs=1e-15)


# ---- (d) conservation, power balance, definiteness, equilibria -------------------------------------

def _preset(name):
    if name == "dipc":
        return dipc.PAPER.as_dict()
    return load_presets(name)["default"]


@pytest.mark.parametrize("name", NAMES)
def test_free_frictionless_motion_conserves_energy(name):
    ch, mod = SHIPPED[name], GEN[name]
    p = dict(_preset(name))
    if ch.has_cart:
        p["b0"] = 0.0
    pt = _ptuple(ch, p)
    # from link 1 near horizontal, the others bent and moving: a lively free motion
    s = tuple({"x": 0.1, "xd": 0.3, "th1": 0.2, "th1d": 1.0}.get(n, 0.7 if not n.endswith("d")
                                                                 else -1.5)
              for n in ch.state_names)
    u = (0.0,) * ch.n_input
    e0 = sum(mod.energy(pt, s))
    scale = abs(e0) + sum(abs(v) for v in mod.energy(pt, s))
    h = 2e-4
    drift = 0.0
    for _ in range(int(2.0 / h)):
        s = mod.rk4_step(pt, s, u, h)
        drift = max(drift, abs(sum(mod.energy(pt, s)) - e0))
    assert drift / scale < 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_power_balance(name, rng):
    """dE/dt along the flow = (B·u)·q̇ − b0·ẋ² − (joint friction)·θ̇ (the rotors' kinetic
    energy in E), by central differences of E along deriv."""
    ch, mod = SHIPPED[name], GEN[name]
    B = np.array(mod.ACTUATION, dtype=float)
    for _ in range(50):
        p = _random_params(ch, rng)
        pt = _ptuple(ch, p)
        s = np.array(_random_state(ch, rng))
        u = tuple(rng.uniform(-5, 5, ch.n_input))
        f = np.array(mod.deriv(pt, tuple(s), u))
        e = 1e-6
        ep = sum(mod.energy(pt, tuple(s + e * f)))
        em = sum(mod.energy(pt, tuple(s - e * f)))
        rate = (ep - em) / (2 * e)
        qd = s[1::2]
        want = (B @ np.array(u)) @ qd - (p["b0"] * qd[0] ** 2 if ch.has_cart else 0.0) \
            - _joint_friction(ch, p, qd) @ qd
        # rounding of E over the step 2e: ~1e-16·|E|·|f|/e
        scale = 1.0 + np.abs(f).max() * (1.0 + sum(abs(v) for v in mod.energy(pt, tuple(s))))
        assert rate == pytest.approx(want, abs=1e-8 * scale)


@pytest.mark.parametrize("name", NAMES)
def test_mass_matrix_is_symmetric_positive_definite(name, rng):
    ch, mod = SHIPPED[name], GEN[name]
    for _ in range(100):
        pt = _ptuple(ch, _random_params(ch, rng))
        s = _random_state(ch, rng)
        M = _mass_matrix(mod, pt, s)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0
        # deriv's LDLᵀ solve equals numpy's solve of M·q̈ = B·u − h
        u = tuple(rng.uniform(-5, 5, ch.n_input))
        rhs = np.array(mod.ACTUATION, float) @ np.array(u) - np.array(mod.mass_bias(pt, s)[1])
        np.testing.assert_allclose(mod.deriv(pt, s, u)[1::2], np.linalg.solve(M, rhs),
                                   rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_upright_and_hanging_are_equilibria(name, rng):
    ch, mod = SHIPPED[name], GEN[name]
    u = (0.0,) * ch.n_input
    for _ in range(5):
        pt = _ptuple(ch, _random_params(ch, rng))
        for th1 in (math.pi / 2, -math.pi / 2):
            s = tuple(th1 if n == "th1" else 0.0 for n in ch.state_names)
            np.testing.assert_allclose(mod.deriv(pt, s, u), 0.0, atol=1e-12)
            np.testing.assert_allclose(mod.rk4_step(pt, s, u, 0.01), s, atol=1e-12)
    assert ch.upright == tuple(math.pi / 2 if n == "th1" else 0.0 for n in ch.state_names)


# ---- (e) compiled under numba, equal to plain Python -----------------------------------------------

_CHILD = r"""
import importlib, json, sys
import numpy as np
from dipc.plants.chain import SHIPPED
cases = json.loads(sys.stdin.read())
out = {}
for name, (p, s, u) in cases.items():
    mod = importlib.import_module(f"dipc.plants.generated.{name}")
    p, s, u = tuple(p), tuple(s), tuple(u)
    out[name] = [list(mod.deriv(p, s, u)), list(mod.rk4_step(p, s, u, 0.01)),
                 [v for x in mod.mass_bias(p, s) for v in x], list(mod.energy(p, s)),
                 list(mod.positions(p, s))]
print(json.dumps(out))
"""


def test_compiled_kernels_equal_plain_python(rng):
    from dipc._jit import HAVE_NUMBA, jit_disabled

    cases = {}
    for name in NAMES:
        ch = SHIPPED[name]
        cases[name] = (_ptuple(ch, _random_params(ch, rng)), _random_state(ch, rng),
                       tuple(rng.uniform(-3, 3, ch.n_input)))
    compiled = {}
    for name, (p, s, u) in cases.items():
        mod = GEN[name]
        compiled[name] = [list(mod.deriv(p, s, u)), list(mod.rk4_step(p, s, u, 0.01)),
                          [v for x in mod.mass_bias(p, s) for v in x], list(mod.energy(p, s)),
                          list(mod.positions(p, s))]
        if HAVE_NUMBA and not jit_disabled():
            for fn in (mod.deriv, mod.rk4_step, mod.mass_bias, mod.energy, mod.positions):
                assert fn.signatures, f"{name}.{fn.__name__} did not compile"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run([sys.executable, "-c", _CHILD], input=json.dumps(cases), env=env,
                         capture_output=True, text=True, timeout=120, check=True)
    plain = json.loads(res.stdout)
    for name in NAMES:
        for got, want in zip(compiled[name], plain[name], strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)


def _assert_classical_rk4(step, deriv, p, s, u, extra, h):
    """``step`` is the classical RK4 combination of four ``deriv`` evaluations (written out
    here), and its source inlines the derivative once, in a loop over the stages."""
    import inspect

    k1 = np.array(deriv(p, s, u, *extra))
    k2 = np.array(deriv(p, tuple(np.add(s, 0.5 * h * k1)), u, *extra))
    k3 = np.array(deriv(p, tuple(np.add(s, 0.5 * h * k2)), u, *extra))
    k4 = np.array(deriv(p, tuple(np.add(s, h * k3)), u, *extra))
    want = np.add(s, h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    np.testing.assert_allclose(step(p, s, u, *extra, h), want, rtol=1e-13, atol=1e-13)
    src = inspect.getsource(getattr(step, "py_func", step))
    assert src.count("_deriv") == 1 and "for i in range(4):" in src, step.__name__


@pytest.mark.parametrize("name", ["pendubot", "triple"])
def test_rk4_step_is_the_classical_rule_around_one_inlined_derivative(name, rng):
    """rk4_step and its friction form: the classical rule, the derivative inlined once (the four
    inlined copies made the triple's rk4_step take 4.6× the compile time, its friction form
    inside a rig's loop 6.8×)."""
    mod, ch = GEN[name], SHIPPED[name]
    p, s = _ptuple(ch, _random_params(ch, rng)), _random_state(ch, rng)
    u = tuple(rng.uniform(-3, 3, ch.n_input))
    f = tuple(rng.uniform(0.0, 0.5, 2 * ch.n_q))
    _assert_classical_rk4(mod.rk4_step, mod.deriv, p, s, u, (), 0.01)
    _assert_classical_rk4(mod.rk4_step_friction, mod._deriv_friction, p, s, u, (f,), 0.01)


def test_the_dipcs_friction_step_is_the_classical_rule_around_one_inlined_derivative(rng):
    """The DIPC's hand-written friction step (the rig's): the same (four copies cost 4.4×)."""
    from dipc.plants.dipc import kernels as k

    s = tuple(rng.uniform(-2, 2, 6))
    _assert_classical_rk4(k.rk4_step_friction, k._deriv_friction, _tuple(dipc.PAPER.as_array()),
                          s, (3.0, -0.5), (tuple(rng.uniform(0.0, 0.5, 6)),), 0.01)
