"""Record the golden trajectories of 0.1.0 (run once, from the 0.1.0 release; never re-run to
make a failing test pass).

    python tests/golden/make_golden.py      # writes tests/golden/v0_1_0.npz

The three runs the architecture issue names: the paper's start (34), both links hanging, and the
paper's run with the actuators limited to its reported peaks, each from its example scenario
(8 s at 1 kHz). Every 10th sample of the state and the inputs is kept (a deviation anywhere
grows into them: the runs are chaotic), with every sample's mode code.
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
    np.savez_compressed(HERE / "v0_1_0.npz", **out)


if __name__ == "__main__":
    main()
