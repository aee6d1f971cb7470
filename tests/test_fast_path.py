"""The compiled fast path: one closed loop for single runs and batches, held to the reference.

Truth: the Python engine (a Python loop over samples calling the same kernels) for the compiled
closed loop; :func:`dipc.metrics.summary` of single runs for the batch's in-loop metrics; the
textbook RK4 on :func:`dipc._physics.accelerations` for the RK4 step's shared trigonometry;
``math.sin``/``math.cos`` for :func:`dipc._physics.sincos`; and the plain-Python run of the same
source (``NUMBA_DISABLE_JIT=1`` in a subprocess). No test here times anything: speed is measured
by ``benchmarks/run.py``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

import dipc
from dipc import _physics as ph
from dipc import metrics
from dipc.batch import simulate_many
from dipc.control import SwingUpConfig, SwingUpController
from dipc.sim import SimConfig, simulate

P = dipc.PAPER
START = np.array(dipc.PAPER_START)
HANGING = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0])
STARTS = [
    START,
    HANGING + np.array([0.01, 0.0, 0.02, 0.0, -0.03, 0.0]),  # near hanging: approach, pump
    np.array([0.05, -0.1, 1.3, 0.4, -1.0, 0.2]),             # moving start
    np.array([0.0, 0.0, math.pi / 2 + 0.03, 0.0, -0.04, 0.1]),  # near upright: catch at once
]


def _ctrl(params=P, sim=None, **cfg):
    sim = SimConfig() if sim is None else sim
    return SwingUpController(params, SwingUpConfig(**cfg), control_rate=sim.control_rate)


# ---- sine and cosine, the RK4 step ------------------------------------------------------------

def test_sincos_matches_libm():
    rng = np.random.default_rng(1)
    a = np.concatenate([rng.uniform(-7, 7, 4000), rng.uniform(-1e4, 1e4, 2000),
                        np.arange(-16, 17) * (math.pi / 4),           # octant boundaries
                        np.arange(-8, 9) * (math.pi / 2) + 1e-12, [0.0, -0.0, 1e6, -1e6]])
    s, c = np.array([ph.sincos(float(v)) for v in a]).T
    assert np.max(np.abs(s - np.sin(a))) < 3e-16
    assert np.max(np.abs(c - np.cos(a))) < 3e-16
    for bad in (math.nan, math.inf, -math.inf):
        assert all(math.isnan(v) for v in ph.sincos(bad))


def test_trig_and_shifted_trig():
    rng = np.random.default_rng(2)
    for _ in range(300):
        th1, th2 = rng.uniform(-20, 20, 2)
        tr = ph.trig(th1, th2)
        want = (math.sin(th1), math.cos(th1), math.sin(th2), math.cos(th2),
                math.sin(th1 + th2), math.cos(th1 + th2))
        # math.sin(th1 + th2) carries the rounding of th1 + th2 (half an ulp of ~40 here)
        assert np.max(np.abs(np.array(tr) - want)) < 4e-16 * (1.0 + abs(th1) + abs(th2))
        d1, d2 = rng.uniform(-0.2, 0.2, 2)  # both branches: angle sums (≤ 0.05) and direct
        sh = ph.trig_shifted(tr, th1 + d1, th2 + d2, d1, d2)
        diff = np.max(np.abs(np.array(sh) - np.array(ph.trig(th1 + d1, th2 + d2))))
        assert diff < 6e-16 * (1.0 + abs(th1) + abs(th2))


def _textbook_rk4(p, s, u1, u2, h):
    def f(y):
        a = ph.accelerations(p, *y, u1, u2)
        return np.array([y[1], a[0], y[3], a[1], y[5], a[2]])

    k1 = f(s)
    k2 = f(s + 0.5 * h * k1)
    k3 = f(s + 0.5 * h * k2)
    k4 = f(s + h * k3)
    return s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("h", [2.5e-4, 1e-3, 2e-2])
def test_rk4_step_is_the_textbook_rk4(h):
    """The RK4 step takes the stages' trigonometry from the step's start (angle sums); large h
    (2e-2 s with fast rates) exercises the direct branch."""
    rng = np.random.default_rng(3)
    p = P.as_array()
    for _ in range(100):
        s = np.concatenate([rng.uniform(-1, 1, 1), rng.uniform(-2, 2, 1), rng.uniform(-7, 7, 1),
                            rng.uniform(-15, 15, 1), rng.uniform(-7, 7, 1), rng.uniform(-25, 25, 1)])
        u1, u2 = rng.uniform(-5, 5), rng.uniform(-1, 1)
        got = np.array(ph.rk4_step(p, *s, u1, u2, h))
        want = _textbook_rk4(p, s, u1, u2, h)
        scale = 1.0 + np.abs(want)
        assert np.max(np.abs(got - want) / scale) < 1e-12
        # the tuple form of the parameters (what the closed loops pass): the same to rounding
        # (fused multiply-adds may be placed differently in the two compiled forms)
        tup = np.array(ph.rk4_step(ph.param_tuple(p), *s, u1, u2, h))
        assert np.max(np.abs(got - tup) / scale) < 1e-14


# ---- compiled closed loop vs the Python engine -------------------------------------------------

def _assert_same(a, b, tol=1e-12):
    assert a.stop_reason == b.stop_reason
    assert a.t.shape == b.t.shape
    np.testing.assert_array_equal(a.modes, b.modes)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=tol)
    fin = np.isfinite(a.inputs)
    np.testing.assert_array_equal(fin, np.isfinite(b.inputs))
    np.testing.assert_allclose(a.inputs[fin], b.inputs[fin], rtol=tol, atol=tol)


@pytest.mark.parametrize("i", range(len(STARTS)))
def test_compiled_equals_python_engine(i):
    ctrl = _ctrl()
    a = simulate(P, ctrl, STARTS[i], 3.0, engine="compiled")
    b = simulate(P, ctrl, STARTS[i], 3.0, engine="python")
    _assert_same(a, b)


def test_compiled_equals_python_engine_with_noise_delay_limits_substeps():
    sim = SimConfig(noise_std=(1e-4, 1e-4, 2e-4, 1e-3, 2e-4, 1e-3), delay=2, substeps=2,
                    u1_max=40.0, u2_max=8.0, rail=2.0)
    ctrl = _ctrl(sim=sim, u1_max=40.0, u2_max=8.0, k3=500.0)  # k3/f < 0.618: stable with 2 delays
    a = simulate(P, ctrl, START, 3.0, sim, rng=np.random.default_rng(7), engine="compiled")
    b = simulate(P, ctrl, START, 3.0, sim, rng=np.random.default_rng(7), engine="python")
    _assert_same(a, b)


def test_compiled_equals_python_engine_mismatched_plant():
    plant = P.replace(m2=0.105, l1=0.395)
    ctrl = _ctrl()
    a = simulate(P, ctrl, START, 3.0, engine="compiled", plant=plant)
    b = simulate(P, ctrl, START, 3.0, engine="python", plant=plant)
    _assert_same(a, b)


# ---- the batch: the same runs, the same numbers ---------------------------------------------------

_SCALAR_KEYS = ("t_pump_end", "t_balance", "max_abs_u1", "max_abs_u2", "max_abs_x",
                "max_abs_x_before_balance")


def _single(s0, duration, plant=None, **over):
    cfg_fields = set(SwingUpConfig.__dataclass_fields__)
    sim_fields = set(SimConfig.__dataclass_fields__)
    ck = {k: v for k, v in over.items() if k in cfg_fields}
    sk = {k: v for k, v in over.items() if k in sim_fields}
    sim = SimConfig(**sk)
    ctrl = SwingUpController(P, SwingUpConfig(**ck), control_rate=sim.control_rate)
    traj = simulate(P, ctrl, s0, duration, sim, engine="compiled", plant=plant)
    return metrics.summary(traj, P)  # E2T: the controller's target (simulate_many's for plant_<p>)


def _check_batch_row(res, i, m):
    assert bool(res["success"][i]) == m["success"]
    assert int(res["maneuvers"][i]) == m["maneuvers"]
    assert int(res["drains"][i]) == m["drains"]
    assert str(res["stop_reason"][i]) == m["stop_reason"]
    for key in _SCALAR_KEYS:
        want, got = m[key], float(res[key][i])
        if math.isnan(want):
            assert math.isnan(got), key
        else:
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12), key
    np.testing.assert_allclose(res["final_state"][i], m["final_state"], rtol=0, atol=1e-12)
    assert float(res["E2T"][i]) == pytest.approx(m["E2T"], rel=1e-15)


def test_batch_metrics_equal_single_run_summaries():
    x0 = np.array(STARTS)
    res = simulate_many(x0, duration=3.0)
    for i in range(len(x0)):
        _check_batch_row(res, i, _single(x0[i], 3.0))


def test_batch_per_run_overrides():
    x0 = np.array([START] * 4)
    over = {"k3": [1000.0, 800.0, 1000.0, 600.0], "alpha": [0.2, 0.25, 0.15, 0.2],
            "u1_max": [np.inf, 60.0, 500.0, np.inf], "k1": [1.0, 1.0, 2.0, 0.5],
            "substeps": [4, 2, 1, 4]}
    m2 = [0.1, 0.1, 0.11, 0.095]
    res = simulate_many(x0, duration=3.0, plant_m2=m2, **over)
    for i in range(4):
        row = {k: v[i] for k, v in over.items()}
        _check_batch_row(res, i, _single(x0[i], 3.0, plant=P.replace(m2=m2[i]), **row))
    assert len(set(np.round(res["max_abs_u1"], 9))) > 1  # the overrides did act


def test_batch_runs_that_share_settings_land_on_their_own_rows():
    """Runs with equal settings are designed once (grouped); interleaved groups, a repeated
    plant object and a constant column must still give each row its own run."""
    x0 = np.array([START, STARTS[1], START, STARTS[2], STARTS[1], START])
    k3 = [1000.0, 600.0, 1000.0, 600.0, 1000.0, 600.0]
    heavy = P.replace(m2=0.11)
    plants = [P, heavy, P, heavy, heavy, P]
    res = simulate_many(x0, duration=2.0, plant=plants, k3=k3, alpha=0.2)
    for i in range(len(x0)):
        _check_batch_row(res, i, _single(x0[i], 2.0, plant=plants[i], k3=k3[i], alpha=0.2))
    # and every run alike: one group
    same = simulate_many(np.array([START] * 3), duration=2.0, k3=[600.0] * 3)
    for i in range(3):
        _check_batch_row(same, i, _single(START, 2.0, k3=600.0))


def test_batch_noise_is_seeded_and_thread_independent():
    rng = np.random.default_rng(5)
    x0 = START + rng.normal(0, 0.05, (12, 6)) * np.array([0.1, 0.1, 1, 1, 1, 1])
    kw = {"duration": 2.0, "noise_std": (1e-4,) * 6, "delay": 1, "seed": 11, "k3": 500.0}
    one = simulate_many(x0, threads=1, **kw)
    two = simulate_many(x0, threads=2, **kw)
    again = simulate_many(x0, **kw)
    for key in one:
        for other in (two, again):
            if one[key].dtype.kind == "f":
                np.testing.assert_array_equal(np.isnan(one[key]), np.isnan(other[key]))
                np.testing.assert_array_equal(np.nan_to_num(one[key]), np.nan_to_num(other[key]))
            else:
                np.testing.assert_array_equal(one[key], other[key])


def test_batch_trajectories_equal_single_runs():
    x0 = np.array(STARTS[:2])
    res = simulate_many(x0, duration=1.0, trajectories=1)
    for i in range(2):
        traj = simulate(P, _ctrl(), x0[i], 1.0, engine="compiled")
        n = len(traj)
        np.testing.assert_array_equal(res["states"][i, :n], traj.states)
        np.testing.assert_array_equal(res["modes"][i, :n], traj.modes)


@pytest.mark.parametrize("kw,field", [
    ({"k3": -1.0}, "k3"),
    ({"alpha": [0.2, 2.0]}, "alpha"),
    ({"plant_m2": [0.1, -0.1]}, "m2"),
    ({"substeps": 0}, "substeps"),
    ({"u1_max": [1.0]}, "u1_max"),
    ({"k9": 1.0}, "k9"),
    ({"noise_std": (1.0, 2.0)}, "noise_std"),
])
def test_bad_overrides_name_the_field(kw, field):
    with pytest.raises(dipc.DipcError, match=field):
        simulate_many(np.array([START, START]), duration=0.01, **kw)


def test_batch_memory_bound_100k_runs():
    """A metrics-only batch allocates O(n) small arrays (inputs, metrics), nothing per sample:
    100,000 runs stay far below 1 GiB. (tracemalloc sees numpy's buffers; the compiled loop's
    per-run scratch — the controller memory and a few copies, < 1 kB — is freed per run.)"""
    n = 100_000
    x0 = np.tile(START, (n, 1))
    tracemalloc.start()
    try:
        res = simulate_many(x0, duration=0.003)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert res["final_state"].shape == (n, 6)
    assert peak < 1 << 30
    assert peak / n < 4096  # bytes per run, whatever the duration


# ---- plain Python (JIT off) runs the same source -------------------------------------------------

_CHILD = r"""
import json, sys, numpy as np, dipc
from dipc._jit import jit_disabled
assert jit_disabled()
c = dipc.SwingUpController(dipc.PAPER)
tr = dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, float(sys.argv[1]), engine="compiled")
json.dump({"states": tr.states.tolist(), "modes": tr.modes.tolist()}, sys.stdout)
"""


def test_plain_python_equals_compiled():
    duration = 0.25
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, str(duration)], env=env,
                         capture_output=True, text=True, timeout=240, check=True)
    plain = json.loads(out.stdout)
    traj = simulate(P, _ctrl(), START, duration, engine="compiled")
    np.testing.assert_array_equal(np.array(plain["modes"]), traj.modes)
    np.testing.assert_allclose(np.array(plain["states"]), traj.states, rtol=0, atol=1e-9)


# ---- freshly compiled and cached machine code give the same numbers ------------------------------

_BATCH_CHILD = r"""
import json, sys, numpy as np, dipc
x0 = np.array([dipc.PAPER_START, [0.05, 0.0, 1.3, 0.0, -1.0, 0.0], [0.0, 0.0, -1.5, 0.0, 0.3, 0.0]])
r = dipc.simulate_many(x0, 2.0, u1_max=60.0, plant_m2=[0.07, 0.1, 0.13], seed=3,
                       noise_std=(0.0, 0.0, 1e-4, 1e-3, 1e-4, 1e-3))
json.dump([float(v).hex() for v in r["final_state"].ravel()], sys.stdout)
"""


def test_fresh_compile_and_cache_load_agree_bit_for_bit(tmp_path):
    """A study resumed in another process must equal the uninterrupted one run for run, so the
    code numba compiles on an empty cache and the code it loads from that cache must compute
    the same bits (they did not, once: a kernel specialized on an array argument)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    runs = [subprocess.run([sys.executable, "-c", _BATCH_CHILD], env=env, capture_output=True,
                           text=True, timeout=600, check=True).stdout for _ in range(2)]
    assert any((tmp_path / "numba-cache").rglob("*.nbi"))   # the second run had a cache to load
    assert runs[0] == runs[1]


# ---- the benchmarks' own calls of the loop keep up with it --------------------------------------

def test_the_instruction_counts_workload_calls_the_loop_as_it_is():
    """benchmarks/loop_instructions.py calls a rendered loop's ``run`` with its blocks written
    out (callgrind counts only inside compiled calls); it fell behind once, when the rig block
    grew the external torques, and raised numba's TypingError. Its run is the paper's swing-up:
    it lasts the 8 s, every sample recorded (8,001 rows at 1 kHz)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "loop_instructions.py"
    spec = importlib.util.spec_from_file_location("loop_instructions", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.workload()() == 8001
