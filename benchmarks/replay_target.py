"""The replay target (docs/real-data.md): how long an open-loop replay of DFKI's real logs stays
within 0.05 rad, the median over starts every 0.5 s, with and without the rotor and friction.

Run: ``python benchmarks/replay_target.py [DATA]`` where DATA holds DFKI's full logs as
``dfki-c1/20230629-154220.csv.gz`` and ``dfki-a0/20220819-*-pendubot-swingup.csv.gz`` (DFKI's
``data/experiment_records`` logs, named as ``dipc/data/dfki/README.md`` says; without DATA the
logs shipped in ``dipc/data/dfki``, the A.0 one cut to 8 s, are used). About a minute.
"""

from __future__ import annotations

import sys
from pathlib import Path

import dipc
from dipc.data import DFKI
from dipc.logs import read_dfki
from dipc.replay import prediction_horizons

#: (log, the model with rotor and friction, the model without them)
CASES = (("dfki-c1/20230629-154220.csv.gz", "c1_20230629-154220-swingup.csv.gz",
          ("dfki_c1_model_1_0", "dfki_c1_model_2_0"), "dfki_c1"),
         ("dfki-a0/20220819-174435-pendubot-swingup.csv.gz",
          "a0_20220819-174435-pendubot-swingup.csv.gz", ("dfki_a0_model_2_0",), "dfki_a0_model_2_1"),
         ("dfki-a0/20220819-174932-pendubot-swingup.csv.gz", None, ("dfki_a0_model_2_0",),
          "dfki_a0_model_2_1"))


def main(argv: list[str]) -> None:
    data = Path(argv[0]) if argv else None
    pl = dipc.plant("double_pendulum")
    for full, shipped, with_terms, without in CASES:
        path = data / full if data is not None and (data / full).is_file() else (DFKI / shipped if shipped else None)
        if path is None:
            continue
        for torque in ("commanded", "measured"):
            log = read_dfki(path, torque)
            for preset in with_terms + (without,):
                h = prediction_horizons(log, pl, pl.preset(preset), every=0.5, horizon=5.0)
                print(f"{path.name:48s} {torque:9s} {preset:18s} median "
                      f"{h['median_time_within_tol']:.3f} s over {len(h['starts'])} starts")


if __name__ == "__main__":
    main(sys.argv[1:])
