"""dipc identify for any shipped chain (dipc.plants.regressor, dipc.identify.identify_chain).

Truth: the regressor against the chain's dynamics at random states and parameters (and the
DIPC's against its hand-written paper regressor); the recovered base parameters against the
plant that made a simulated log, computed from its fields by the definitions written out here
(a plant 10–20 % off the prior); a real C.1 log's torque predicted by a fit on another C.1 log,
against DFKI's own model 1.0 on the same samples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from dipc import identify as I
from dipc.logs import RunLog, read_dfki, read_log
from dipc._jit import njit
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


@njit
def _run(step, p, s0, u, dt, sub):
    """The states at each sample of the input ``u`` held over it, ``sub`` RK4 steps a sample."""
    n, ns = u.shape[0], s0.shape[0]
    out = np.empty((n, ns))
    s = s0.copy()
    for k in range(n):
        out[k] = s
        for _ in range(sub):
            s = np.array(step(p, s, u[k], dt / sub))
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
        # the columns are independent: the base parameters are all determined by rich motion
        A = Y.reshape(-1, Y.shape[2])
        sv = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
        assert sv[-1] / sv[0] > 1e-3, name
