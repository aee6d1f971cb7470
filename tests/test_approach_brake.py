"""The approach of the paper's controller hands link 1 to the brake at its target
(``SwingUpConfig.approach_brake``, on in the realistic profile; Hardening 0.2, item 15): the
lost runs of the profile's random-start check had link 2 spinning while the approach waited for
link 1 at rest, which a model 10 % off never gave (benchmarks/realistic_random.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc.boxes import load

#: a start of the check that was lost: hanging, the cart at −0.15 m, link 1 at 1 rad/s, link 2 at
#: 5 rad/s (the rig's draw of run 0 from seed 1)
START = np.array([[-0.15, 0.0, -0.5 * math.pi, 1.0, 0.0, 5.0]])
SEED = 1


def _run(**kw):
    return dipc.simulate_many(START, 15.0, seed=SEED, profile="realistic", trajectories=1, **kw)


def test_the_paper_waits_for_rest_and_the_profile_brakes_instead():
    box = load("realistic")
    assert dipc.SwingUpConfig().approach_brake is False      # the paper's algorithm: unchanged
    assert box.settings["approach_brake"] is True
    cfg = dipc.SwingUpConfig(**{k: tuple(v) if isinstance(v, list) else v
                                for k, v in box.settings.items()})
    before = _run(approach_brake=False)
    modes, s = before["modes"][0], before["states"][0]
    ok = np.isfinite(before["t"][0])
    # the cause: the approach never ends; the cart is home and link 1 passes its target again
    # and again, but link 1 is never at rest, because link 2 spins (and the approach pumps it)
    assert np.all(modes[ok] == 0)
    late = ok & (before["t"][0] > 3.0)
    phi = s[late, 2] - 0.5 * math.pi
    at_target = (np.abs(s[late, 0]) < cfg.x_tol) & (np.abs(s[late, 1]) < cfg.xd_tol) & (
        np.abs(phi - cfg.phi_target * cfg.alpha) < cfg.phi_tol * cfg.alpha)
    assert at_target.sum() > 100
    assert np.all(np.abs(s[late, 3][at_target]) >= cfg.rest_tol)
    assert np.min(np.abs(s[late, 5])) > 5.0
    after = _run()
    m = after["modes"][0][np.isfinite(after["t"][0])]
    first = int(np.flatnonzero(m != 0)[0])
    assert dipc.SwingUpController.mode_names[m[first]] == "brake"
    fin = after["final_state"][0]
    # the check's test: caught at least 2 s before the end, upright within 0.05 rad at 15 s
    assert after["t_balance"][0] <= 13.0 and str(after["stop_reason"][0]) == "duration"
    assert abs(fin[2] - 0.5 * math.pi) < 0.05
    assert abs((fin[4] + math.pi) % (2 * math.pi) - math.pi) < 0.05


def _catch_region(q):
    """(the largest |x| of the linear closed loop from the catch region V ≤ 1, the region's
    half-widths in θ1 and θ2): the ZOH of the plant's own linearization at 1 kHz (SciPy's expm)
    under the LQR of weights q; from the state P^(−1/2)·v (|v| = 1) the peak over v of x(t) is
    the norm of row x of Φ(t)·P^(−1/2)."""
    import scipy.linalg

    from dipc.control import DEFAULT_R, lqr_design

    pl = dipc.plant("dipc")
    a, b = pl.linearize(pl.state.target, np.zeros(2))
    big = scipy.linalg.expm(np.block([[a, b], [np.zeros((2, 8))]]) * 1e-3)
    K, P = lqr_design(dipc.PAPER, q, DEFAULT_R)
    acl = big[:6, :6] - big[:6, 6:] @ K
    w, v = np.linalg.eigh(P)
    phi = v @ np.diag(w ** -0.5) @ v.T
    peak = 0.0
    for _ in range(4000):
        peak = max(peak, float(np.linalg.norm(phi[0])))
        phi = acl @ phi
    pinv = np.linalg.inv(P)
    return peak, math.sqrt(pinv[2, 2]), math.sqrt(pinv[4, 4])


def test_the_profiles_catch_needs_less_rail_from_the_same_region():
    """The profile's LQR weighs the cart twice as much as the default (the lost runs left after
    the approach's fix were catches that ran into the ±0.3 m rail): from its catch region the
    linear catch needs at most 0.43 m of cart instead of 0.52 m, while the region reaches as far
    in the links' angles (so the swing-up enters it as often)."""
    from dipc.control import DEFAULT_Q

    q = load("realistic").settings["lqr_q"]
    assert q[0] == pytest.approx(2 * DEFAULT_Q[0]) and tuple(q[1:]) == pytest.approx(DEFAULT_Q[1:])
    x_def, th1_def, th2_def = _catch_region(DEFAULT_Q)
    x_prof, th1_prof, th2_prof = _catch_region(tuple(q))
    assert x_def > 0.5 and x_prof < 0.44
    assert th1_prof == pytest.approx(th1_def, rel=0.01) and th2_prof == pytest.approx(th2_def, rel=0.01)
