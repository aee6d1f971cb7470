"""``hybrid``: trajopt's plan and LQR, handing over to the impulse method off the plan.

Truth: the run of ``trajopt`` itself (a nominal hybrid run must be it, sample for sample), the
rules' own final-state test of robustness v2 (:func:`dipc.dfki._final_ok`) on a kicked run
that trajopt alone does not take, and the off-plan measure recomputed here from the plan's
points and the catch's P.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import dipc  # noqa: E402
from dipc.benchmark import dfki  # noqa: E402
from dipc.core.registry import controller  # noqa: E402
from dipc.errors import ConfigError  # noqa: E402
from dipc.sim.runs import simulate_many_plant  # noqa: E402

PB = dipc.plant("pendubot")
#: a short plan (20 knots) in the dfki box's limit, as tests/test_trajopt.py's
SHORT = {"knots": 20, "u1_max": 6.0}
#: the hybrid's own tracker and catch weights on the pendubot, as docs/generalization.md names
#: them (θ2's weight half trajopt's alone: Q = diag(25, 2.5, 25, 0.4), R = 10)
HYBRID_Q, HYBRID_R = (25.0, 2.5, 12.5, 0.4), (10.0,)
TRAJOPT_Q = (25.0, 2.5, 25.0, 0.4)


pytestmark = pytest.mark.usefixtures("own_trajopt_cache")   # its plans solved once, in a cache of its own


def _kicked(name, kick, at=5.0):
    """Runs of ``name`` in the dfki loop from hanging, θ̇1 kicked by each of ``kick`` at ``at``."""
    params = PB.preset(dfki.PRESET)
    return simulate_many_plant(np.tile(PB.start, (len(kick), 1)), 10.0, plant="pendubot",
                               controller=name, params=params, control_rate=500.0, substeps=1,
                               u_max=[6.0], pushes=[[(at, (0.0, a, 0.0, 0.0))] for a in kick],
                               **SHORT)


def test_the_nominal_run_is_trajopts_and_never_recovers():
    """From hanging under the rules, the hybrid's run is trajopt's with the hybrid's weights to
    rounding (states and torques), its modes track then balance, its metric ``recovered`` 0 and
    its dfki score trajopt's."""
    a = dfki.run("trajopt", q=HYBRID_Q, r=HYBRID_R, **SHORT)
    b = dfki.run("hybrid", **SHORT)
    assert np.max(np.abs(a.states - b.states)) < 1e-12
    assert np.max(np.abs(a.inputs - b.inputs)) < 1e-12
    assert [e.data["mode"] for e in b.events if e.name == "mode"] == ["track", "balance"]
    assert b.scenario["metrics"]["recovered"] == 0.0
    params = PB.preset(dfki.PRESET)
    assert dfki.evaluate(b, params)["score"] == pytest.approx(dfki.evaluate(a, params)["score"], abs=1e-12)


def _upright_lqr_gain(q, r):
    """The continuous LQR's gain at upright, A and B by central differences of the plant's
    ṡ = f(s, u) under dfki's parameters, solved here with SciPy's Riccati solver."""
    import scipy.linalg

    params, x0, h = PB.preset(dfki.PRESET), np.array(PB.state.target, dtype=float), 1e-6
    f = [lambda d, j=j: PB.derivative(x0 + d * np.eye(4)[j], (0.0,), params) for j in range(4)]
    a = np.column_stack([(fj(h) - fj(-h)) / (2 * h) for fj in f])
    b = ((PB.derivative(x0, (h,), params) - PB.derivative(x0, (-h,), params)) / (2 * h))[:, None]
    p = scipy.linalg.solve_continuous_are(a, b, np.diag(q), np.diag(r))
    return np.linalg.solve(np.diag(r), b.T @ p)


@pytest.mark.parametrize(("name", "q"), [("hybrid", HYBRID_Q), ("trajopt", TRAJOPT_Q)])
def test_each_tracker_ends_on_the_lqr_of_its_own_weights(name, q):
    """The TVLQR's gain at the plan's end is the continuous LQR's at upright: with the hybrid's
    Q = diag(25, 2.5, 12.5, 0.4), R = 10 for ``hybrid``, trajopt alone's default unchanged
    (Q = diag(25, 2.5, 25, 0.4)); the two differ."""
    c = controller(name, PB, params=PB.preset(dfki.PRESET), control_rate=500.0, **SHORT)
    tracker = c.plan if name == "hybrid" else c
    k = _upright_lqr_gain(q, HYBRID_R)
    np.testing.assert_allclose(tracker.gains[-1], k, rtol=1e-5, atol=1e-6)
    other = _upright_lqr_gain(TRAJOPT_Q if name == "hybrid" else HYBRID_Q, HYBRID_R)
    assert np.max(np.abs(other - k)) > 1e-2 * np.max(np.abs(k))


def test_a_kick_trajopt_cannot_take_hands_over_and_the_run_balances():
    """θ̇1 kicked by 2 and −4 rad/s at 5 s while balancing: trajopt's LQR under 6 N·m does not
    take them (the rules' final-state test fails); the hybrid hands over to the impulse method
    (``recovered`` 1, after the kick) and ends upright by the same test."""
    kick = [2.0, -4.0]
    a, b = _kicked("trajopt", kick), _kicked("hybrid", kick)
    assert dfki._final_ok(a["final_state"]).tolist() == [False, False]
    assert dfki._final_ok(b["final_state"]).tolist() == [True, True]
    assert b["recovered"].tolist() == [1.0, 1.0]
    assert np.all(b["t_recover"] >= 5.0) and np.all(b["t_recover"] < 10.0)


@pytest.mark.parametrize("rate_weight", [0.0, 0.5, 1.0])
def test_the_off_plan_measure_is_the_catchs_cost_of_the_error_to_the_plan(rate_weight):
    """V = eᵀPe with e the error to the plan's state at its points (t < T) and to upright
    after T (θ2 wrapped), its rate entries × ``rate_weight``, P the catch LQR's: recomputed here
    from the plan's arrays."""
    c = controller("hybrid", PB, params=PB.preset(dfki.PRESET), control_rate=500.0,
                   rate_weight=rate_weight, **SHORT)
    plan, p = c.plan.plan, c.plan.catch.P
    w = np.array([1.0, rate_weight, 1.0, rate_weight])
    rng = np.random.default_rng(3)
    for i in (0, 7, len(plan.t) // 2, len(plan.t) - 2):
        y = plan.states[i] + rng.normal(0.0, 0.1, 4)
        e = (y - plan.states[i]) * w
        assert c.off_plan(plan.t[i], y) == pytest.approx(e @ p @ e, rel=1e-9)
    y = np.array([0.5 * math.pi + 0.1, 0.2, 2 * math.pi - 0.05, -0.1])   # θ2 wraps to −0.05
    e = np.array([0.1, 0.2, -0.05, -0.1]) * w
    assert c.off_plan(plan.T + 1.0, y) == pytest.approx(e @ p @ e, rel=1e-9)


def _hand_overs(c, far, pattern):
    """After each sample of ``pattern`` (1: the state ``far`` off the plan, 0: on it, at the
    plan's points in turn), whether ``c`` has handed over: (its Python path, its compiled
    kernels' ``recovered`` slot)."""
    plan = c.plan.plan
    cc = c.compiled()
    ctx = cc.prepare(cc.config)
    mem = cc.memory.copy()
    cc.reset(mem, *ctx)
    c.reset()
    py, nb = [], []
    for i, off in enumerate(pattern):
        t, y = plan.t[i], plan.states[i] + (far if off else 0.0)
        c(t, y)
        cc.step(t, tuple(float(v) for v in y), mem, *ctx)   # the loop passes a tuple
        py.append(c.recovering)
        nb.append(bool(mem[cc.metrics["recovered"]] > 0.5))
    return py, nb


@pytest.mark.parametrize("n", [1, 3])
def test_the_hand_over_waits_for_n_samples_in_a_row_above_the_level(n):
    """``hand_over_samples`` n: a run of fewer than n samples above ``track_level`` (a sample
    back on the plan resets the count) stays trajopt's; the n-th in a row hands over, in the
    Python path and the compiled kernels alike."""
    c = controller("hybrid", PB, params=PB.preset(dfki.PRESET), control_rate=500.0,
                   hand_over_samples=n, **SHORT)
    far = np.array([1.0, 0.0, 0.0, 0.0])
    plan = c.plan.plan
    assert all(c.off_plan(plan.t[i], plan.states[i] + far) > c.settings_.track_level
               for i in range(12))
    short = ([1] * (n - 1) + [0]) * 3 + [0] * (12 - 3 * n)   # runs of n − 1 above, then back
    then = [0, 0] + [1] * n + [0] * (10 - n)                 # n in a row from the third sample
    py, nb = _hand_overs(c, far, short)
    assert py == nb == [False] * 12
    py, nb = _hand_overs(c, far, then)
    want = [i >= 2 + n - 1 for i in range(12)]
    assert py == nb == want


def _run_both(c, states):
    """``c`` at the plan's point times in turn, fed ``states``: per sample (handed over, torque)
    of its Python path and of its compiled kernels."""
    plan, cc = c.plan.plan, c.compiled()
    ctx = cc.prepare(cc.config)
    mem = cc.memory.copy()
    cc.reset(mem, *ctx)
    c.reset()
    py, nb = [], []
    for t, y in zip(plan.t[:len(states)], states, strict=True):
        u = c(t, y)
        v = cc.step(t, tuple(float(x) for x in y), mem, *ctx)
        py.append((c.recovering, float(u[0])))
        nb.append((bool(mem[cc.metrics["recovered"]] > 0.5), float(v[0])))
    return py, nb


@pytest.mark.parametrize("resync", [False, True])
def test_resync_sets_the_plans_clock_to_the_point_the_state_is_at(resync):
    """From the 4th sample on the state runs 8 plan points ahead of the clock (eᵀPe ≥ 119, above
    ``track_level`` 30): without ``resync`` the hybrid hands over there; with it the clock is
    moved on by those 8 points (8·T/40) and trajopt tracks on, its torque at every sample
    u_ref + K·(x_ref − y) = u_ref of the point the state is at. A state 1 rad off every plan
    point (eᵀPe ≥ 85) hands over either way. Python path and compiled kernels alike."""
    c = controller("hybrid", PB, params=PB.preset(dfki.PRESET), control_rate=500.0,
                   resync=resync, **SHORT)
    plan, n = c.plan.plan, 12
    ahead = [plan.states[i + (8 if i >= 3 else 0)] for i in range(n)]
    py, nb = _run_both(c, ahead)
    assert [h for h, _ in py] == [h for h, _ in nb] == [not resync and i >= 3 for i in range(n)]
    np.testing.assert_allclose([u for _, u in py], [u for _, u in nb], rtol=0, atol=1e-9)
    if resync:
        assert c.shift == pytest.approx(8 * plan.T / 40, rel=1e-12)
        want = [plan.inputs[i + (8 if i >= 3 else 0), 0] for i in range(n)]
        np.testing.assert_allclose([u for _, u in py], want, rtol=0, atol=1e-9)
    far = [plan.states[i] + (np.array([1.0, 0.0, 0.0, 0.0]) if i >= 3 else 0.0) for i in range(10)]
    py, nb = _run_both(c, far)
    assert [h for h, _ in py] == [h for h, _ in nb] == [i >= 3 for i in range(10)]


@pytest.mark.parametrize(("settings", "field"), [
    ({"track_level": 0.0}, "track_level"), ({"track_level": -1.0}, "track_level"),
    ({"balance_level": math.nan}, "balance_level"), ({"balance_level": "x"}, "balance_level"),
    ({"balance_level": True}, "balance_level"), ({"rate_weight": 1.5}, "rate_weight"),
    ({"hand_over_samples": 0}, "hand_over_samples"),
    ({"hand_over_samples": 2.0}, "hand_over_samples"),
    ({"hand_over_samples": 1001}, "hand_over_samples"), ({"resync": 1}, "resync"),
    ({"recover_box": "no_such_box"}, "recover_box"), ({"recover_box": "ideal"}, "recover_box"),
])
def test_bad_settings_are_refused_in_one_line(settings, field):
    with pytest.raises(ConfigError) as exc:
        controller("hybrid", PB, params=PB.preset(dfki.PRESET), control_rate=500.0,
                   **SHORT, **settings)
    msg = str(exc.value)
    assert field in msg and "\n" not in msg


def test_the_pendubot_benchmark_lists_it_with_the_rules_limits():
    from dipc import benchmark as B
    from dipc.boxes import load

    assert "hybrid" in B.swingup_controllers("pendubot")
    assert "hybrid" not in B.swingup_controllers("dipc")
    assert B._rules_settings("hybrid", load("dfki")) == {"u1_max": 6.0}
