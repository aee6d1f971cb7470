"""How many RK4 substeps per control period does the 1 kHz loop need? Evidence for the default.

    python benchmarks/accuracy.py [--out benchmarks/results]

Each contender (fixed-step RK4 with 1, 2, 4 substeps per 1 ms hold, and 8 as a reference for
the trend) is compared with :func:`dipc.simulate_ivp`: the same sampled controller, each hold
interval integrated by scipy's DOP853 at rtol = atol = 1e-12.

* passive: ``ConstantInput(0, 0)`` from the paper's start for 2 s and 8 s (chaotic: errors grow);
  the largest state error, and the drift of the total energy (exactly conserved).
* swing-up: the full algorithm from the paper's start for 8 s: the largest state error over the
  run, the sample index where the two runs first differ in mode, and the metrics of Sec. VI
  (switch times, maneuvers, peaks, final state).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import dipc
from dipc import metrics, model
from dipc.control import ConstantInput
from dipc.sim import SimConfig

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
START = np.array(dipc.PAPER_START)
SUBSTEPS = (1, 2, 4, 8)


def _state_err(a, b):
    n = min(len(a.t), len(b.t))
    d = np.abs(a.states[:n] - b.states[:n])
    return {"max_abs_x_m": float(d[:, 0].max()), "max_abs_th1_rad": float(d[:, 2].max()),
            "max_abs_th2_rad": float(d[:, 4].max()), "max_abs_rates": float(d[:, 1::2].max())}


def passive(duration):
    ref = dipc.simulate_ivp(dipc.PAPER, ConstantInput(0, 0), START, duration)
    e0 = model.total_energy(dipc.PAPER, START)
    out = {"duration_s": duration, "ivp_energy_drift_J": float(np.max(np.abs(
        model.total_energy(dipc.PAPER, ref.states) - e0)))}
    for s in SUBSTEPS:
        tr = dipc.simulate(dipc.PAPER, ConstantInput(0, 0), START, duration, SimConfig(substeps=s),
                           engine="python")
        drift = float(np.max(np.abs(model.total_energy(dipc.PAPER, tr.states) - e0)))
        out[f"substeps_{s}"] = {**_state_err(tr, ref), "energy_drift_J": drift}
    return out


_METRICS = ("success", "t_pump_end", "t_balance", "maneuvers", "max_abs_u1", "max_abs_u2",
            "max_abs_x", "max_abs_x_before_balance")


def swingup(duration=8.0):
    ctrl = dipc.SwingUpController(dipc.PAPER)
    ref = dipc.simulate_ivp(dipc.PAPER, ctrl, START, duration)
    mref = metrics.summary(ref, dipc.PAPER)
    out = {"duration_s": duration, "ivp": {k: mref[k] for k in _METRICS},
           "ivp_final_state": mref["final_state"]}
    for s in SUBSTEPS:
        tr = dipc.simulate(dipc.PAPER, ctrl, START, duration, SimConfig(substeps=s))
        m = metrics.summary(tr, dipc.PAPER)
        n = min(len(tr.t), len(ref.t))
        differ = np.nonzero(tr.modes[:n] != ref.modes[:n])[0]
        pre = int(differ[0]) if differ.size else n
        row = {**_state_err(tr, ref), "first_mode_difference_sample": pre if differ.size else None,
               "samples_in_other_mode": int(differ.size)}
        for k in _METRICS:
            v, w = m[k], mref[k]
            row[k] = v
            if isinstance(v, float) and isinstance(w, float) and math.isfinite(v) and math.isfinite(w):
                row[f"d_{k}"] = v - w
        row["final_state_max_abs_diff"] = float(np.max(np.abs(np.array(m["final_state"]) -
                                                              np.array(mref["final_state"]))))
        out[f"substeps_{s}"] = row
    return out


def batch_agreement(n=1000, duration=8.0):
    """The stable metrics of many runs from seeded random rest states, substeps 1, 2 and 8 against 4."""
    import run  # the benchmark's random starts

    x0 = run.random_starts(n)
    res = {s: dipc.simulate_many(x0, duration=duration, substeps=s) for s in (1, 2, 4, 8)}
    ref = res[4]
    out = {"runs": n, "duration_s": duration}
    for s in (1, 2, 8):
        r = res[s]
        same_disc = ((r["success"] == ref["success"]) & (r["maneuvers"] == ref["maneuvers"])
                     & (r["drains"] == ref["drains"]) & (r["stop_reason"] == ref["stop_reason"]))
        tb = np.abs(r["t_balance"] - ref["t_balance"])
        both = np.isfinite(r["t_balance"]) & np.isfinite(ref["t_balance"])
        out[f"substeps_{s}_vs_4"] = {
            "success_fraction": float(np.mean(r["success"])),
            "runs_with_other_success_maneuvers_drains_or_stop": int(np.sum(~same_disc)),
            "runs_with_other_t_balance": int(np.sum(both & (tb > 1e-9)) + np.sum(
                np.isfinite(r["t_balance"]) != np.isfinite(ref["t_balance"]))),
            "max_abs_d_t_balance_s": float(np.max(tb[both])) if both.any() else None,
            "median_abs_d_max_abs_u1_N": float(np.median(np.abs(r["max_abs_u1"] - ref["max_abs_u1"]))),
        }
    out["substeps_4_success_fraction"] = float(np.mean(ref["success"]))
    return out


def markdown(res) -> str:
    lines = ["# RK4 substeps per 1 kHz control period vs solve_ivp (DOP853, 1e-12)", ""]
    for key in ("passive_2s", "passive_8s"):
        p = res[key]
        lines += [f"## Passive plant from the paper's start, {p['duration_s']:g} s", "",
                  "| substeps | max |Δx| [m] | max |Δθ1| [rad] | max |Δθ2| [rad] | max |Δrate| | energy drift [J] |",
                  "|---|---|---|---|---|---|"]
        for s in SUBSTEPS:
            r = p[f"substeps_{s}"]
            lines.append(f"| {s} | {r['max_abs_x_m']:.2e} | {r['max_abs_th1_rad']:.2e} | "
                         f"{r['max_abs_th2_rad']:.2e} | {r['max_abs_rates']:.2e} | {r['energy_drift_J']:.2e} |")
        lines += [f"| solve_ivp | | | | | {p['ivp_energy_drift_J']:.2e} |", ""]
    sw = res["swingup"]
    lines += [f"## Full swing-up from the paper's start, {sw['duration_s']:g} s", "",
              "| substeps | max |Δθ1| [rad] | max |Δθ2| [rad] | max |Δx| [m] | first mode difference (sample) | samples in another mode | Δt_pump_end [s] | Δt_balance [s] | maneuvers | Δmax|u1| [N] | Δmax|u2| [N·m] | max |Δ final state| |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in SUBSTEPS:
        r = sw[f"substeps_{s}"]
        lines.append(
            f"| {s} | {r['max_abs_th1_rad']:.2e} | {r['max_abs_th2_rad']:.2e} | {r['max_abs_x_m']:.2e} | "
            f"{r['first_mode_difference_sample'] if r['first_mode_difference_sample'] is not None else 'none'} | "
            f"{r['samples_in_other_mode']} | {r.get('d_t_pump_end', float('nan')):.1e} | "
            f"{r.get('d_t_balance', float('nan')):.1e} | {r['maneuvers']} | "
            f"{r.get('d_max_abs_u1', float('nan')):.2e} | {r.get('d_max_abs_u2', float('nan')):.2e} | "
            f"{r['final_state_max_abs_diff']:.1e} |")
    if "batch" in res:
        b = res["batch"]
        lines += ["", f"## {b['runs']} runs from seeded random rest states ({b['duration_s']:g} s): "
                  "substeps against 4", "",
                  "| substeps | success | runs differing in success / maneuvers / drains / stop | "
                  "runs with another t_balance | max |Δt_balance| [s] | median |Δmax|u1|| [N] |",
                  "|---|---|---|---|---|---|"]
        for s in (1, 2, 8):
            r = b[f"substeps_{s}_vs_4"]
            mx = r["max_abs_d_t_balance_s"]
            lines.append(f"| {s} | {r['success_fraction']:.3f} | "
                         f"{r['runs_with_other_success_maneuvers_drains_or_stop']} | "
                         f"{r['runs_with_other_t_balance']} | {mx if mx is not None else '—'} | "
                         f"{r['median_abs_d_max_abs_u1_N']:.2e} |")
        lines.append(f"| 4 | {b['substeps_4_success_fraction']:.3f} | | | | |")
    iv = sw["ivp"]
    lines += ["", f"solve_ivp reference: t_pump_end = {iv['t_pump_end']}, t_balance = {iv['t_balance']}, "
              f"maneuvers = {iv['maneuvers']}, max|u1| = {iv['max_abs_u1']:.3f} N, "
              f"max|u2| = {iv['max_abs_u2']:.3f} N·m", ""]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(HERE / "results"))
    ap.add_argument("--runs", type=int, default=1000, help="random starts of the batch comparison")
    args = ap.parse_args(argv)
    res = {"passive_2s": passive(2.0), "passive_8s": passive(8.0), "swingup": swingup(8.0),
           "batch": batch_agreement(args.runs)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "accuracy.json").write_text(json.dumps(metrics.to_jsonable(res), indent=2) + "\n")
    md = markdown(res)
    (out / "accuracy.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
