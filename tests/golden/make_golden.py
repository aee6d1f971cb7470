"""Record the golden trajectories of 0.1.0 (run once, from the 0.1.0 release; never re-run to
make a failing test pass).

    PYTHONPATH=<0.1.0 checkout>/src python tests/golden/make_golden.py   # tests/golden/v0_1_0.npz

The three runs the architecture issue names: the paper's start (34), both links hanging, and the
paper's run with the actuators limited to its reported peaks, each from its example scenario
(8 s at 1 kHz). Every 10th sample of the state and the inputs is kept (a deviation anywhere
grows into them: the runs are chaotic), with every sample's mode code. And the ROA study's
batch of the LQR catch alone (``dipc.studies.roa.lqr_batch``) from 300 seeded starts near the
upright, without limits and with the paper's limits and a ±0.3 m rail.
"""

from pathlib import Path

import numpy as np

import dipc

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent.parent / "examples"
EVERY = 10
RUNS = {"paper": "paper.toml", "hanging": "hanging.toml", "limited": "actuator_limited.toml"}


def main() -> None:
    out = {"version": np.array(dipc.__version__)}
    for name, file in RUNS.items():
        traj = dipc.load_scenario(EXAMPLES / file).run()
        out[f"{name}_t"] = traj.t[::EVERY]
        out[f"{name}_states"] = traj.states[::EVERY]
        out[f"{name}_inputs"] = traj.inputs[::EVERY]
        out[f"{name}_modes"] = traj.modes.astype(np.int8)
    from dipc.control import lqr_design
    from dipc.studies.roa import lqr_batch

    K, P = lqr_design(dipc.PAPER)
    out["roa_starts"] = roa_starts()
    for tag, u1, u2 in (("free", np.inf, np.inf), ("limited", 22.3, 6.35)):
        r = lqr_batch(dipc.PAPER, K, P, out["roa_starts"], 4.0, u1_max=u1, u2_max=u2, rail=0.3)
        for k, v in r.items():
            out[f"roa_{tag}_{k}"] = v
    np.savez_compressed(HERE / "v0_1_0.npz", **out)


def roa_starts():
    rng = np.random.default_rng(5)
    return np.tile([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0], (300, 1)) + rng.normal(0, 0.15, (300, 6))


if __name__ == "__main__":
    main()
