"""The approach of the paper's controller hands link 1 to the brake at its target
(``SwingUpConfig.approach_brake``, on in the realistic profile; Hardening 0.2, item 15): the
lost runs of the profile's random-start check had link 2 spinning while the approach waited for
link 1 at rest, which a model 10 % off never gave (benchmarks/realistic_random.py)."""

from __future__ import annotations

import math

import numpy as np

import dipc
from dipc.boxes import load

#: a start of the check that was lost: hanging, the cart at −0.15 m, link 1 at 1 rad/s, link 2 at
#: 5 rad/s (the rig's draw of run 0 from seed 1)
START = np.array([[-0.15, 0.0, -0.5 * math.pi, 1.0, 0.0, 5.0]])
SEED = 1


def _run(**kw):
    return dipc.simulate_many(START, 8.0, seed=SEED, profile="realistic", trajectories=1, **kw)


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
    assert np.isfinite(after["t_balance"][0]) and str(after["stop_reason"][0]) == "duration"
    assert abs(fin[2] - 0.5 * math.pi) < 0.05
    assert abs((fin[4] + math.pi) % (2 * math.pi) - math.pi) < 0.05
