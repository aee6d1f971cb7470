"""The three reference runs and the ROA batch equal 0.1.0's (golden file recorded from the 0.1.0 release
by ``tests/golden/make_golden.py``; never regenerated to make this pass).

The runs use the LQR gain 0.1.0 designed when the file was made (kept in it): the gain comes
from SciPy's Riccati solver on the machine's LAPACK, whose last bits differ from one CPU to
another, and the balance phase follows it. With that gain, what is compared is this code's
loop against 0.1.0's, at 1e-12; the gain designed here is checked against 0.1.0's on its own.
"""

from pathlib import Path

import numpy as np
import pytest

import dipc

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"
GOLDEN = np.load(HERE / "golden" / "v0_1_0.npz")
EVERY = 10


@pytest.fixture
def golden_gain(monkeypatch):
    """lqr_design gives 0.1.0's gain for the design these runs use (PAPER, default weights,
    1 kHz), and designs every other one as usual."""
    import dipc.control as control

    real = control.lqr_design

    def design(params, q=control.DEFAULT_Q, r=control.DEFAULT_R, control_rate=1000.0):
        if (params == dipc.PAPER and tuple(q) == tuple(control.DEFAULT_Q)
                and tuple(r) == tuple(control.DEFAULT_R) and control_rate == 1000.0):
            return GOLDEN["lqr_K"].copy(), GOLDEN["lqr_P"].copy()
        return real(params, q, r, control_rate)

    monkeypatch.setattr(control, "lqr_design", design)


def test_the_lqr_gain_designed_here_equals_0_1_0s():
    """The design itself (linearization, ZOH, the Riccati solve) is unchanged since 0.1.0: its
    gain agrees to 1e-10 relative (what a different LAPACK build leaves: ~1e-13 seen)."""
    from dipc.control import lqr_design

    K, P = lqr_design(dipc.PAPER)
    np.testing.assert_allclose(K, GOLDEN["lqr_K"], rtol=1e-10, atol=0)
    np.testing.assert_allclose(P, GOLDEN["lqr_P"], rtol=1e-10, atol=0)


@pytest.mark.parametrize("name, file", [("paper", "paper.toml"), ("hanging", "hanging.toml"),
                                        ("limited", "actuator_limited.toml")])
def test_reference_run_equals_0_1_0(name, file, golden_gain):
    traj = dipc.load_scenario(EXAMPLES / file).run()
    assert str(GOLDEN["version"]) == "0.1.0"
    np.testing.assert_array_equal(traj.modes.astype(np.int8), GOLDEN[f"{name}_modes"])
    np.testing.assert_allclose(traj.t[::EVERY], GOLDEN[f"{name}_t"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.states[::EVERY], GOLDEN[f"{name}_states"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.inputs[::EVERY], GOLDEN[f"{name}_inputs"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("tag, u1, u2", [("free", np.inf, np.inf), ("limited", 22.3, 6.35)])
def test_roa_batch_equals_0_1_0(tag, u1, u2):
    from dipc.studies.roa import lqr_batch

    K, P = GOLDEN["lqr_K"], GOLDEN["lqr_P"]
    r = lqr_batch(dipc.PAPER, K, P, GOLDEN["roa_starts"], 4.0, u1_max=u1, u2_max=u2, rail=0.3)
    for k, v in r.items():
        want = GOLDEN[f"roa_{tag}_{k}"]
        if v.dtype.kind == "f":
            np.testing.assert_array_equal(v, want, err_msg=k)
        else:
            assert list(v) == list(want), k


# ---- 0.2.0 ------------------------------------------------------------------------------------
# What 0.2 added, recorded from the 0.2.0 release by tests/golden/make_golden_0_2_0.py (never
# regenerated to make this pass). The LQR gains of these runs are designed on this machine's
# LAPACK, so the states are compared at 1e-9 (the architecture issue's bound for a run that is
# not bit-identical) and the mode of every sample exactly.
GOLDEN_0_2_0 = np.load(HERE / "golden" / "v0_2_0.npz")

#: runs whose results were changed on purpose after 0.2.0: name -> why. A change of results
#: moves the version (a study resumed across it must not take the old results as its own), so
#: an entry here needs a version other than 0.2.0, and the run must really differ (else the
#: entry is stale).
CHANGED_SINCE_0_2_0: dict[str, str] = {
    "realistic": "0.3.0.dev1: the realistic profile hands link 1 to the brake at the approach's "
                 "target (approach_brake) and weighs the catch's cart twice (lqr_q[0]): 67 of 67 "
                 "random and named starts balance against 63-64 (benchmarks/realistic_random.py)",
    "pendubot": "0.3.0.dev1: the dfki box's impulse settings are the shaped maneuvers' row "
                "SHAPED_V2 of a seeded search against the dfki score and robustness v2 together "
                "(benchmarks/impulse_pendubot.py, docs/decisions.md): score 0.4803 against 0.3466, "
                "robustness v2 0.864 against 0.823 at the benchmark's seed; "
                "examples/pendubot_impulse.toml is that box's run",
}


def _golden_0_2_0_scenarios():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_golden_0_2_0",
                                                  HERE / "golden" / "make_golden_0_2_0.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    names = [str(s) for s in GOLDEN_0_2_0["pendubot_param_names"]]
    values = GOLDEN_0_2_0["pendubot_param_values"].tolist()
    return mod.scenarios(dict(zip(names, values, strict=True))), mod.record


def _equal_to_golden(rec: dict, name: str) -> bool:
    g = {k: GOLDEN_0_2_0[f"{name}_{k}"] for k in ("t", "states", "inputs", "modes")}
    return (rec["modes"].shape == g["modes"].shape and bool(np.all(rec["modes"] == g["modes"]))
            and rec["states"].shape == g["states"].shape
            and bool(np.allclose(rec["t"], g["t"], rtol=0, atol=1e-12))
            and bool(np.allclose(rec["states"], g["states"], rtol=0, atol=1e-9))
            and bool(np.allclose(rec["inputs"], g["inputs"], rtol=1e-9, atol=1e-9)))


@pytest.mark.parametrize("name", ["pendubot", "triple", "realistic", "noisy"])
def test_run_added_in_0_2_equals_0_2_0(name):
    assert str(GOLDEN_0_2_0["version"]) == "0.2.0"
    scenarios, record = _golden_0_2_0_scenarios()
    rec = record(scenarios[name].run())
    if name in CHANGED_SINCE_0_2_0:
        assert dipc.__version__ != "0.2.0", f"{name} changed on purpose: the version must move"
        assert not _equal_to_golden(rec, name), f"{name} equals 0.2.0 again: drop its entry"
        return
    g = {k: GOLDEN_0_2_0[f"{name}_{k}"] for k in ("t", "states", "inputs", "modes")}
    np.testing.assert_array_equal(rec["modes"], g["modes"])
    np.testing.assert_allclose(rec["t"], g["t"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec["states"], g["states"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec["inputs"], g["inputs"], rtol=1e-9, atol=1e-9)
