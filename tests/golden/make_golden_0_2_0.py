"""Record the golden runs of 0.2.0 (run once, from the 0.2.0 release; never re-run to make a
failing test pass).

    PYTHONPATH=<0.2.0 checkout>/src python tests/golden/make_golden_0_2_0.py   # tests/golden/v0_2_0.npz

0.1.0's golden file (``make_golden.py``) keeps the paper's three runs and the ROA batch; this one
keeps what 0.2 added, each from a scenario the release ships:
- ``pendubot``: the pendubot swung up by the general impulse controller under the dfki rules
  (``examples/pendubot_impulse.toml``), with the preset's values as 0.2.0 had them written into
  the file (a later preset change is not a change of the loop);
- ``triple``: the triple pendulum on a cart from hanging (``examples/triple_impulse.toml``);
- ``realistic``: the paper's start behind the ``realistic`` profile (encoders, the observer,
  computation delay, actuator lag, friction at every joint, a model 10 % off from the run's
  seed; ``dipc simulate --profile realistic``), 8 s;
- ``noisy``: ``examples/noisy.toml`` (sensor noise and delay, the seeded single run).
Every 10th sample of the state and the inputs is kept, with every sample's mode code. The LQR
gains come from SciPy's Riccati solver on the machine's LAPACK (last bits differ between CPUs,
see ``make_golden.py``): ``tests/test_golden.py`` compares these runs at 1e-9, the bound the
architecture issue sets when a run is not bit-identical.
"""

from pathlib import Path

import numpy as np

import dipc

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent.parent / "examples"
EVERY = 10


def scenarios(pendubot_params: dict | None = None) -> dict:
    """The four runs, as scenarios: the shipped files, the pendubot's with explicit parameters
    (``pendubot_params``: the values recorded in the golden file), the profile applied as
    ``dipc simulate --profile realistic`` applies it."""
    from dipc.boxes import load as load_box

    pend = dipc.load_scenario(EXAMPLES / "pendubot_impulse.toml")
    if pendubot_params is not None:
        pend = pend.with_overrides({"params": dict(pendubot_params)})
    paper = dipc.load_scenario(EXAMPLES / "paper.toml")
    real = paper.with_overrides({**load_box("realistic", "--profile").overrides_for(paper),
                                 "duration": 8.0})
    return {"pendubot": pend, "triple": dipc.load_scenario(EXAMPLES / "triple_impulse.toml"),
            "realistic": real, "noisy": dipc.load_scenario(EXAMPLES / "noisy.toml")}


def record(traj) -> dict:
    return {"t": traj.t[::EVERY], "states": traj.states[::EVERY],
            "inputs": traj.inputs[::EVERY], "modes": traj.modes.astype(np.int8)}


def main() -> None:
    import platform

    import numba
    import scipy

    pend = dipc.plant("pendubot")
    fields = list(pend.param_fields)
    preset = pend.preset("dfki_c1")
    values = np.array([float(getattr(preset, f)) for f in fields])
    out = {"version": np.array(dipc.__version__), "pendubot_param_names": np.array(fields),
           "pendubot_param_values": values,
           "made_on": np.array(f"{platform.machine()} {platform.processor() or '?'}; "
                               f"numpy {np.__version__}, scipy {scipy.__version__}, "
                               f"numba {numba.__version__}")}
    for name, sc in scenarios(dict(zip(fields, values.tolist(), strict=True))).items():
        for k, v in record(sc.run()).items():
            out[f"{name}_{k}"] = v
    np.savez_compressed(HERE / "v0_2_0.npz", **out)


if __name__ == "__main__":
    main()
