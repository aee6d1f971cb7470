"""The three reference runs and the ROA batch equal 0.1.0's (golden file recorded from the 0.1.0 release
by ``tests/golden/make_golden.py``; never regenerated to make this pass)."""

from pathlib import Path

import numpy as np
import pytest

import dipc

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"
GOLDEN = np.load(HERE / "golden" / "v0_1_0.npz")
EVERY = 10


@pytest.mark.parametrize("name, file", [("paper", "paper.toml"), ("hanging", "hanging.toml"),
                                        ("limited", "actuator_limited.toml")])
def test_reference_run_equals_0_1_0(name, file):
    traj = dipc.load_scenario(EXAMPLES / file).run()
    assert str(GOLDEN["version"]) == "0.1.0"
    np.testing.assert_array_equal(traj.modes.astype(np.int8), GOLDEN[f"{name}_modes"])
    np.testing.assert_allclose(traj.t[::EVERY], GOLDEN[f"{name}_t"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.states[::EVERY], GOLDEN[f"{name}_states"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.inputs[::EVERY], GOLDEN[f"{name}_inputs"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("tag, u1, u2", [("free", np.inf, np.inf), ("limited", 22.3, 6.35)])
def test_roa_batch_equals_0_1_0(tag, u1, u2):
    from dipc.control import lqr_design
    from dipc.studies.roa import lqr_batch

    K, P = lqr_design(dipc.PAPER)
    r = lqr_batch(dipc.PAPER, K, P, GOLDEN["roa_starts"], 4.0, u1_max=u1, u2_max=u2, rail=0.3)
    for k, v in r.items():
        want = GOLDEN[f"roa_{tag}_{k}"]
        if v.dtype.kind == "f":
            np.testing.assert_array_equal(v, want, err_msg=k)
        else:
            assert list(v) == list(want), k
