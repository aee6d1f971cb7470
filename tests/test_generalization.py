"""The identities of docs/generalization.md (G1–G5), one test each, against the plants' kernels.

Truth: the DIPC's hand-tuned kernels against the generated pendubot (two independent derivations
of the same links), closed forms derived on paper (the docs), the exact time derivative of the
kernel's energy along the kernel's own motion, and a second integrator (SciPy's DOP853).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

import dipc
from dipc import _physics as ph
from dipc.controllers import _impulse_kernels as ik
from dipc.controllers.impulse import ImpulseSettings, ImpulseSwing, chain_roles
from dipc.plants import _dipc_kernels as dipc_k
from dipc.plants.generated import dipc as dipc_gen
from dipc.plants.generated import pendubot as pend
from dipc.plants.generated import triple as trip

HALF_PI = 0.5 * math.pi
KERNELS = {"pendubot": pend, "dipc": dipc_k, "triple": trip}
MASS = {"pendubot": pend, "dipc": dipc_gen, "triple": trip}


def _random_params(name, rng):
    """A random physical parameter set of the plant, as (dict, tuple in kernel order)."""
    from dipc.plants.chain import SHIPPED

    fields = dipc.plant(name).param_fields
    p = dict(SHIPPED[name].drive_defaults)   # no rotors, no joint friction
    for f in fields:
        if f in p:
            continue
        if f.startswith("m"):
            p[f] = rng.uniform(0.1, 1.5)
        elif f.startswith("l"):
            p[f] = rng.uniform(0.15, 0.5)
        elif f.startswith("I"):
            p[f] = rng.uniform(0.001, 0.05)
        elif f == "g":
            p[f] = 9.81
        elif f == "b0":
            p[f] = 0.0
    for f in fields:
        if f.startswith("d"):
            p[f] = rng.uniform(0.3, 0.9) * p["l" + f[1:]]
    return p, tuple(float(p[f]) for f in fields)


def _mass(name, p, s):
    (up, h) = MASS[name].mass_bias(p, tuple(float(v) for v in s))   # the kernels' signature
    nq = len(h)
    m = np.empty((nq, nq))
    i = 0
    for a in range(nq):
        for b in range(a, nq):
            m[a, b] = m[b, a] = up[i]
            i += 1
    return m, np.array(h)


def _passive_energy(name, p, s):
    """E_n from the plant's energy kernel: E(p) − E(p with m_n = I_n = 0) (G5)."""
    fields = dipc.plant(name).param_fields
    n = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    p0 = list(p)
    p0[fields.index(f"m{n}")] = 0.0
    p0[fields.index(f"I{n}")] = 0.0
    k = KERNELS[name]
    return sum(k.energy(p, tuple(s))) - sum(k.energy(tuple(p0), tuple(s)))


def _held_inputs(name, p, s, tau):
    """Inputs with the pumping torque ``tau`` and the held coordinates' accelerations zero (the
    held inputs solved from the kernel's deriv, which is affine in u)."""
    k = KERNELS[name]
    m = k.N_INPUT
    held_rows = {"pendubot": [], "dipc": [1], "triple": [1, 3]}[name]
    if not held_rows:
        return (tau,)

    def acc(uh):
        d = k.deriv(p, tuple(s), tuple(list(uh) + [tau]))
        return np.array([d[r] for r in held_rows])

    base = acc(np.zeros(m - 1))
    jac = np.column_stack([acc(np.eye(m - 1)[i]) - base for i in range(m - 1)])
    return tuple(list(np.linalg.solve(jac, -base)) + [tau])


def _random_state(name, rng, held_at_rest=True):
    k = KERNELS[name]
    s = rng.uniform(-math.pi, math.pi, k.N_STATE)
    s[1::2] = rng.uniform(-4, 4, k.N_STATE // 2)
    if name != "pendubot":
        s[0] = rng.uniform(-0.3, 0.3)
        if held_at_rest:
            s[1] = 0.0
    if name == "triple" and held_at_rest:
        s[3] = 0.0
    return s


# ---- G1 ---------------------------------------------------------------------------------------

#: the pendubot's rotor and joint-friction fields at zero (the rigid arms of the DIPC's links)
_NO_DRIVES = __import__("dipc.plants.chain", fromlist=["PENDUBOT"]).PENDUBOT.drive_defaults

def test_g1_pair_on_a_held_base_is_the_pendubot(rng):
    """The DIPC with its cart held moves as the pendubot of the same links (identity map); the
    triple's rows (θ2, θ3) with cart and link 1 at rest are the pendubot of links 2 and 3."""
    for _ in range(40):
        pd, p = _random_params("dipc", rng)
        s = _random_state("dipc", rng)
        u2 = rng.uniform(-5, 5)
        u = _held_inputs("dipc", p, s, u2)
        d = dipc_k.deriv(p, tuple(s), u)
        assert abs(d[1]) < 1e-9
        pp = tuple({**_NO_DRIVES, **pd}[f] for f in pend.PARAM_FIELDS)
        dp = pend.deriv(pp, (s[2], s[3], s[4], s[5]), (u2,))
        np.testing.assert_allclose([d[3], d[5]], [dp[1], dp[3]], rtol=1e-10, atol=1e-9)
    for _ in range(40):
        pt, p = _random_params("triple", rng)
        s = _random_state("triple", rng)
        m, h = _mass("triple", p, s)
        mapped = (pt["m2"], pt["m3"], pt["l2"], pt["l3"], pt["d2"], pt["d3"], pt["I2"], pt["I3"],
                  pt["g"]) + tuple(_NO_DRIVES.values())
        mp, hp = _mass("pendubot", mapped, (s[2] + s[4], s[5], s[6], s[7]))
        np.testing.assert_allclose(m[2:, 2:], mp, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(h[2:], hp, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ["pendubot", "dipc", "triple"])
def test_g1_coupling_of_the_last_pair(name, rng):
    """M_nn = I_n + m_n·d_n² and M_nk − M_nn = m_n·l_k·d_n·cos θn in every chain."""
    n_link = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    for _ in range(30):
        pd, p = _random_params(name, rng)
        s = _random_state(name, rng, held_at_rest=False)
        m, _ = _mass(name, p, s)
        mn, dn, lk = pd[f"m{n_link}"], pd[f"d{n_link}"], pd[f"l{n_link - 1}"]
        assert m[-1, -1] == pytest.approx(pd[f"I{n_link}"] + mn * dn ** 2, rel=1e-12)
        assert m[-1, -2] - m[-1, -1] == pytest.approx(mn * lk * dn * math.cos(s[-2]), abs=1e-12)


# ---- G2 ---------------------------------------------------------------------------------------

def _psi(name, s):
    return (s[0], s[1]) if name == "pendubot" else (s[2], s[3]) if name == "dipc" else \
        (s[2] + s[4], s[3] + s[5])


@pytest.mark.parametrize("name", ["pendubot", "dipc", "triple"])
def test_g2_power_of_F_with_the_base_held(name, rng):
    """dE_n/dt (the kernel's E_n along the kernel's own motion) = F·l_k·ψ̇, F of (8) general."""
    n_link = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    k = KERNELS[name]
    for _ in range(30):
        pd, p = _random_params(name, rng)
        s = _random_state(name, rng)
        u = _held_inputs(name, p, s, rng.uniform(-5, 5))
        sd = np.array(k.deriv(p, tuple(s), u))
        eps = 1e-6
        dedt = (_passive_energy(name, p, s + eps * sd) - _passive_energy(name, p, s - eps * sd)) / (2 * eps)
        psi, psid = _psi(name, s)
        psidd = _psi(name, sd)[1]
        beta, w = s[-2], psid + s[-1]
        wd = psidd + sd[-1]
        mn, dn, lk, g = pd[f"m{n_link}"], pd[f"d{n_link}"], pd[f"l{n_link - 1}"], pd["g"]
        f = mn * (lk * psidd + dn * wd * math.cos(beta) - dn * w * w * math.sin(beta) + g * math.cos(psi))
        assert dedt == pytest.approx(f * lk * psid, rel=1e-6, abs=1e-6)


# ---- G3 ---------------------------------------------------------------------------------------

def _swing(name, params=None, **kw):
    pl = dipc.plant(name)
    P = np.eye(pl.n_state)
    return ImpulseSwing(pl, pl.params if params is None else params, ImpulseSettings(**kw),
                        1000.0, P)


def _case1(name, sw, s, k1):
    """(ψ̈, u) of the controller's Case I at s (its kernels, on the plant's M and h)."""
    p, p0, cfg, (hold, act), (pm, tgt, ang), (M, hv, acc, u, ys) = sw._ctx
    k = KERNELS[name]
    sm = MASS[name]
    ik.fill(sm.mass_bias(k.param_tuple(p), tuple(s)), M, hv)
    psidd = ik.case1_acc(cfg, tuple(s), M, hv, act, acc, k1)
    ik.inputs_of(M, hv, act, acc, u)
    return psidd, tuple(u)


@pytest.mark.parametrize("name", ["pendubot", "dipc", "triple"])
def test_g3_case1_acceleration_closed_form(name, rng):
    """ψ̈ of Case I = [g·cos ψ − d_n·ω²·Sβ − d_n·Cβ·h_n/J_n] / [l_k·(k1 + m_n·d_n²·Cβ²/J_n)] with
    h_n = m_n·l_k·d_n·Sβ·ψ̇² + m_n·g·d_n·cos(ψ + β) (the held coordinates at rest)."""
    sw = _swing(name)
    pd = sw.params.as_dict()
    n_link = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    mn, dn, lk, g, i_n = pd[f"m{n_link}"], pd[f"d{n_link}"], pd[f"l{n_link - 1}"], pd["g"], pd[f"I{n_link}"]
    jn = i_n + mn * dn * dn
    for k1 in (1.0, 2.5, -3.0):
        for _ in range(20):
            s = _random_state(name, rng)
            psidd, _ = _case1(name, sw, s, k1)
            psi, psid = _psi(name, s)
            beta, w = s[-2], psid + s[-1]
            cb, sb = math.cos(beta), math.sin(beta)
            hn = mn * lk * dn * sb * psid ** 2 + mn * g * dn * math.cos(psi + beta)
            want = (g * math.cos(psi) - dn * w * w * sb - dn * cb * hn / jn) / (lk * (k1 + mn * dn * dn * cb * cb / jn))
            assert psidd == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("name", ["pendubot", "triple"])
def test_g3_case1_energy_identity(name):
    """Along Case I, E_n(t) − E_n(0) = ½·(1 + k1)·m_n·l_k²·(ψ̇² − ψ̇0²) (DOP853, rtol 1e-11)."""
    k1 = 1.0
    sw = _swing(name)
    pd = sw.params.as_dict()
    p = tuple(sw.params.as_array())
    n_link = {"pendubot": 2, "triple": 3}[name]
    mn, lk = pd[f"m{n_link}"], pd[f"l{n_link - 1}"]
    k = KERNELS[name]
    if name == "pendubot":
        s0 = np.array([HALF_PI - 0.1, 0.0, 2.0, 1.5])
    else:
        s0 = np.array([0.0, 0.0, HALF_PI, 0.0, -0.1, 0.0, 2.0, 1.5])

    def rhs(_t, s):
        _, u = _case1(name, sw, s, k1)
        return k.deriv(p, tuple(s), u)

    sol = scipy.integrate.solve_ivp(rhs, (0.0, 0.25), s0, method="DOP853", rtol=1e-11,
                                    atol=1e-11, dense_output=True)
    e0 = _passive_energy(name, p, s0)
    psid0 = _psi(name, s0)[1]
    moved = 0.0
    for t in np.linspace(0.0, 0.25, 26):
        s = sol.sol(t)
        psid = _psi(name, s)[1]
        moved = max(moved, abs(psid))
        gain = 0.5 * (1 + k1) * mn * lk ** 2 * (psid ** 2 - psid0 ** 2)
        assert _passive_energy(name, p, s) - e0 == pytest.approx(gain, abs=1e-8)
    assert moved > 0.5   # the maneuver did move link k


# ---- G4 ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["pendubot", "dipc", "triple"])
def test_g4_stopping_loss(name, rng):
    """The momentum-keeping stop (the controller's, from the plant's M) loses
    ½·m_n·l_k²·(m_n·d_n²·Cβ²/J_n − 1)·ψ̇⁻² of E_n (19); a brake of k3 = 1e5 integrated with the
    plant's RK4 loses the same, to its finite duration."""
    sw = _swing(name)
    pd = sw.params.as_dict()
    p = tuple(sw.params.as_array())
    n_link = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    mn, dn, lk, i_n = pd[f"m{n_link}"], pd[f"d{n_link}"], pd[f"l{n_link - 1}"], pd[f"I{n_link}"]
    jn = i_n + mn * dn * dn
    pp, p0, cfg, (hold, act), (pm, tgt, ang), (M, hv, acc, u, ys) = sw._ctx
    k = KERNELS[name]
    for trial in range(10):
        s = _random_state(name, rng)
        ik.fill(MASS[name].mass_bias(p, tuple(s)), M, hv)
        ik.stopped_state(cfg, tuple(s), M, ys)
        psid = _psi(name, s)[1]
        assert abs(_psi(name, ys)[1]) < 1e-14
        loss = 0.5 * mn * lk ** 2 * (mn * dn * dn * math.cos(s[-2]) ** 2 / jn - 1.0) * psid ** 2
        e_before = _passive_energy(name, p, s)
        assert _passive_energy(name, p, ys) - e_before == pytest.approx(loss, rel=1e-10, abs=1e-12)
        if trial < 3:   # the brake ψ̈ = −k3·ψ̇ over 20 time constants, RK4 at h = 1/(20·k3)
            k3, st = 1e5, tuple(s)
            for _ in range(400):
                ik.fill(MASS[name].mass_bias(p, st), M, hv)
                ik.case2_acc(cfg, st, M, hv, act, acc, k3)
                ik.inputs_of(M, hv, act, acc, u)
                st = k.rk4_step(p, st, tuple(u), 1.0 / (20 * k3))
            assert abs(_psi(name, st)[1]) < 1e-6 * max(1.0, abs(psid))
            assert _passive_energy(name, p, st) - e_before == pytest.approx(loss, rel=2e-3, abs=2e-4)


# ---- G5 ---------------------------------------------------------------------------------------

def test_g5_passive_link_energy_from_the_kernel(rng):
    """E_n from the energy kernel (E(p) − E(p, m_n = I_n = 0)) is the paper's (9) on the DIPC."""
    p = tuple(dipc.PAPER.as_array())
    for _ in range(50):
        s = rng.uniform(-3, 3, 6)
        assert _passive_energy("dipc", p, s) == pytest.approx(
            ph.link2_energy(np.array(p), *s), rel=1e-12, abs=1e-13)


@pytest.mark.parametrize("name", ["pendubot", "dipc", "triple"])
def test_g5_energy_at_the_top_over_the_held_chain(name, rng):
    """E_nT(ψ) = m_n·g·(Y_O + l_k·sin ψ + d_n): the controller's E_nT (ψ = π/2, from the kernel)
    and the kernel's E_n at the top over link k held at any ψ."""
    sw = _swing(name)
    pd = sw.params.as_dict()
    p = tuple(sw.params.as_array())
    n_link = {"pendubot": 2, "dipc": 2, "triple": 3}[name]
    mn, dn, lk, g = pd[f"m{n_link}"], pd[f"d{n_link}"], pd[f"l{n_link - 1}"], pd["g"]
    y_o = pd["l1"] if name == "triple" else 0.0      # the triple's link 1 held upright
    assert sw.e_top == pytest.approx(mn * g * (y_o + lk + dn), rel=1e-13)
    if name == "dipc":
        assert sw.e_top == pytest.approx(dipc.PAPER.E2T, rel=1e-13)
    k, n, th0, hold, act = chain_roles(dipc.plant(name))
    for _ in range(10):
        psi = HALF_PI + rng.uniform(-0.5, 0.5)
        s = np.zeros(len(p) and KERNELS[name].N_STATE)
        s[0::2] = hold
        s[2 * k] = psi - sum(s[2 * j] for j in range(th0, k))
        s[2 * n] = HALF_PI - psi
        assert _passive_energy(name, p, s) == pytest.approx(
            mn * g * (y_o + lk * math.sin(psi) + dn), rel=1e-12)
