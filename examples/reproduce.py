"""Reproduce the paper's Sec. VI run by hand with the library (what `dipc reproduce` automates).

    $ python examples/reproduce.py                    # 8 s, writes reproduce-by-hand/
    quantity       this run    paper
    t_pump_end        1.161     2.36
    t_balance         1.343     2.95
    max_abs_u1        438.8     22.3
    max_abs_u2        162.5     6.35
    max_abs_x       0.02942     0.15
    E2T = 0.615087 J (paper: 0.615087 J); balanced at the end: True
    wrote reproduce-by-hand/metrics.json and reproduce-by-hand/fig5.png
    $ python examples/reproduce.py --duration 3 --out reproduce-3s --force

Prints the run's numbers next to the ones the paper reports and writes Fig. 5 and metrics.json.
For the full report (report.md) use `dipc reproduce --out DIR`.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import dipc
import dipc.metrics
import dipc.plot
from dipc.scenario import default_scenario

#: what Sec. VI of the paper reports
PAPER_REPORTS = {"t_pump_end": 2.36, "t_balance": 2.95, "max_abs_u1": 22.3, "max_abs_u2": 6.35,
                 "max_abs_x": 0.15}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=8.0, help="simulated time [s]")
    ap.add_argument("--out", type=Path, default=Path("reproduce-by-hand"), help="output directory")
    ap.add_argument("--force", action="store_true", help="overwrite existing files")
    args = ap.parse_args(argv)

    scenario = default_scenario().replace(duration=args.duration)
    traj = scenario.run()
    m = dipc.metrics.summary(traj)

    print(f"{'quantity':<12} {'this run':>10} {'paper':>8}")
    for key, reported in PAPER_REPORTS.items():
        v = m[key]
        print(f"{key:<12} {'never' if math.isnan(v) else f'{v:.4g}':>10} {reported:>8g}")
    print(f"E2T = {m['E2T']:.6g} J (paper: 0.615087 J); balanced at the end: {m['success']}")

    args.out.mkdir(parents=True, exist_ok=True)
    dipc.metrics.write_json(m, args.out / "metrics.json", overwrite=args.force)
    fig_path = args.out / "fig5.png"
    dipc.plot.fig5(traj, fig_path, overwrite=args.force)
    print(f"wrote {args.out / 'metrics.json'} and {fig_path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
