"""The three reference runs equal 0.1.0's to 1e-12 (golden file recorded from the 0.1.0 release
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
