"""The pendubot's shipped controllers under the identified C.1 robot and its measured rig
(issue 21; the table in docs/real-data.md, "The controllers under the identified robot").

The identified plant: ``identify_chain`` on the two shipped C.1 logs (143524, system
identification, and 154220, a swing-up; both joints driven, the measured torque), the prior
DFKI's model 1.0, as ``dipc identify`` fits them. The rig: the shipped profile
``dfki_c1_measured`` (encoder step, backward-difference velocities, 2 samples of delay), measured
from the swing-up log by ``dipc profile``. The rules: the dfki box's (500 Hz RK4, |τ1| ≤ 6 N·m,
10 s from hanging), its success test and score (``dipc.dfki``).

Each controller runs with its shipped settings (``impulse``: the dfki box's; ``fantoni``: its
defaults; ``lqr``: the plant's default weights, from hanging and from 0.1 rad off upright) in
five conditions: the nominal ``dfki_c1`` (the box), the same under the measured rig, the identified plant with the controller's
model still ``dfki_c1``, the same under the measured rig, and the identified plant under the rig
with the controller's model the identified one (friction and rotor included where the
controller reads them from its model).

Run: ``python benchmarks/identified_pendubot.py`` (under a minute once compiled).
"""

from __future__ import annotations

import math

import numpy as np

import dipc
from dipc import dfki
from dipc.boxes import load
from dipc.data import DFKI
from dipc.identify import identify_chain
from dipc.logs import read_dfki
from dipc.rig import Rig
from dipc.runs import RunSettings, simulate_plant

LOGS = ("c1_20230629-143524-sysid.csv.gz", "c1_20230629-154220-swingup.csv.gz")
PRIOR = "dfki_c1_model_1_0"
#: (controller, its settings, start): the pendubot's shipped controllers
CONTROLLERS = (("impulse", "box", "hanging"), ("fantoni", None, "hanging"),
               ("lqr", None, "hanging"), ("lqr", None, "near upright"))
STARTS = {"hanging": (-0.5 * math.pi, 0.0, 0.0, 0.0),
          "near upright": (0.5 * math.pi - 0.1, 0.0, 0.1, 0.0)}


def identified():
    """The pendubot's parameters identified from the shipped C.1 logs (a PlantParams)."""
    arm = dipc.plant("double_pendulum")
    logs = [read_dfki(DFKI / name, "measured") for name in LOGS]
    fit = identify_chain(logs, arm, arm.preset(PRIOR))
    return dipc.plant("pendubot").params.replace(**dict(fit.physical()))


def conditions(ident):
    nominal = dipc.plant("pendubot").preset(dfki.PRESET)
    rig = Rig(**load("dfki_c1_measured").rig)
    return {"nominal dfki_c1": (nominal, nominal, None),
            "nominal + measured rig": (nominal, nominal, rig),
            "identified plant": (nominal, ident, None),
            "identified plant + measured rig": (nominal, ident, rig),
            "… controller's model identified": (ident, ident, rig)}


def run(name, start, model, plant, rig, settings=None):
    """One run under the rules: (the dfki criteria, the loop's own success)."""
    rs = RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,), rig=rig)
    tr = simulate_plant("pendubot", name, STARTS[start], 10.0, params=model, plant_params=plant,
                        settings=rs, controller_settings_=settings, rng=np.random.default_rng(0))
    return dfki.evaluate(tr, plant), bool(tr.scenario["metrics"]["success"])


def lqr_attribution(ident) -> None:
    """The LQR's catch from 0.1 rad off upright with the identified plant's parts one at a time
    on the nominal model (the controller's model stays dfki_c1)."""
    nominal = dipc.plant("pendubot").preset(dfki.PRESET)
    friction = {k: getattr(ident, k) for k in ("b1", "b2", "cf1", "cf2")}
    parts = {"identified, friction removed": ident.replace(b1=0, b2=0, cf1=0, cf2=0),
             "nominal + identified rotor": nominal.replace(Ir1=ident.Ir1, Ir2=ident.Ir2,
                                                            gr1=ident.gr1, gr2=ident.gr2),
             "nominal + identified friction": nominal.replace(**friction),
             "nominal + identified joint-2 friction": nominal.replace(b2=ident.b2, cf2=ident.cf2)}
    for cond, plant in parts.items():
        c, ok = run("lqr", "near upright", nominal, plant, None)
        print(f"lqr near upright, {cond}: dfki success {c['success']}, score {c['score']:.4f}, "
              f"loop's success {ok}")


def main() -> None:
    ident = identified()
    print("identified:", {k: float(f"{v:.5g}") for k, v in ident.as_dict().items()})
    box = dict(load("dfki").settings)
    print("| controller | start | condition | dfki success | swing-up [s] | energy [J] | "
          "input cost | smoothness | velocity cost | score | loop's success |")
    print("|---|---|---|---|---:|---:|---:|---:|---:|---:|---|")
    for name, settings, start in CONTROLLERS:
        for cond, (model, plant, rig) in conditions(ident).items():
            c, ok = run(name, start, model, plant, rig, box if settings == "box" else None)
            print(f"| {name} | {start} | {cond} | {'yes' if c['success'] else 'no'} | "
                  f"{c['swingup_time']:.3f} | {c['energy']:.2f} | {c['input_cost']:.2f} | "
                  f"{c['smoothness']:.4f} | {c['velocity_cost']:.1f} | {c['score']:.4f} | "
                  f"{'yes' if ok else 'no'} |", flush=True)
    lqr_attribution(ident)


if __name__ == "__main__":
    main()
