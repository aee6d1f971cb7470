"""The swing-up on a plant that behaves like hardware: the `realistic` profile against today's
controller under the same rig, the robustness study under the profile, and the real-time step
with the estimator (docs/hardware.md, the real-rig issue's targets).

    python benchmarks/realistic.py            # ~6 min on 2 cores
    python benchmarks/realistic.py --quick    # the success table only, fewer starts: ~1 min

Writes ``results/realistic.{json,md}`` (``--quick``: ``results/local/``, ignored by git).

*Balanced* here is the studies' outcome "success" or "caught, not settled": the catch LQR
holds both links up to the end of the 15 s. The plant's own success test (within 0.01 m/rad
and 0.05 m/s, rad/s of upright) cannot be met on this rig: Coulomb friction at the passive
joint 2, which no actuator reaches, leaves the balance in a limit cycle of a few centimetres;
the table gives that strict rate too.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import dipc
from dipc.boxes import load as load_box

HERE = Path(__file__).resolve().parent
DURATION = 15.0
SEED_STARTS = 20261217     # the 200 random starts
SEED_HELD_OUT = 7          # 200 more, never looked at while the profile was chosen
SEED_RUNS = 5              # the rig's draws (model error) of each run


def robustness_starts() -> np.ndarray:
    """The 37 starts of the robustness study (builtin:robustness's [starts], its own seed)."""
    from dipc.studies import sampling
    from dipc.studies.builtin import ROBUSTNESS
    from dipc.studies.spec import parse_study

    spec = parse_study(ROBUSTNESS)
    base = sampling.resolve_base(spec)
    rng = sampling._seed(spec.seed, 2) if spec.starts.seed is None else sampling._seed(spec.starts.seed)
    pts = sampling.sweep_points(spec.starts, base, rng)
    s = np.tile(np.array(dipc.PAPER_START, dtype=float), (spec.starts.n, 1))
    for k, v in pts.items():
        s[:, dipc.model.STATE_NAMES.index(k[len("start_"):])] = v
    return s


def random_starts(n: int, seed: int) -> np.ndarray:
    """Both links anywhere, at rest: θ1 within π of upright, θ2 in [−π, π)."""
    rng = np.random.default_rng(seed)
    s = np.zeros((n, 6))
    s[:, 2] = rng.uniform(-0.5 * math.pi, 1.5 * math.pi, n)
    s[:, 4] = rng.uniform(-math.pi, math.pi, n)
    return s


def variants(box) -> dict:
    """name -> simulate_many keywords. "today": the rig of the profile with the estimator a
    user has without this issue (finite differences, no prediction) and the paper's settings."""
    prof = box.batch_overrides()
    rig = prof["rig"]
    limits = {k: prof[k] for k in ("control_rate", "u1_max", "u2_max", "rail")}
    return {
        "profile (observer, prediction, its settings)": {"profile": box.source},
        "profile without prediction": {"profile": box.source, "rig": rig.replace(predict=False)},
        "profile, finite differences instead of the observer": {
            "profile": box.source, "rig": rig.replace(estimator="difference")},
        "today's controller: finite differences, no prediction, paper's settings": {
            **limits, "rig": rig.replace(estimator="difference", predict=False)},
        "today's controller, 2 ms low-pass on the velocities": {
            **limits, "rig": rig.replace(estimator="difference", predict=False, velocity_filter=0.002)},
    }


def outcome(res) -> tuple[np.ndarray, np.ndarray]:
    from dipc.studies.runner import outcomes

    o = outcomes(res["success"], res["t_balance"], res["stop_reason"])
    return res["success"], o != "failed"


def success_table(sets: dict, box) -> list[dict]:
    rows = []
    for name, kw in variants(box).items():
        row = {"variant": name}
        t0 = time.perf_counter()
        for label, starts in sets.items():
            r = dipc.simulate_many(starts, DURATION, seed=SEED_RUNS, **kw)
            strict, balanced = outcome(r)
            row[label] = {"runs": len(starts), "balanced": float(balanced.mean()),
                          "strict": float(strict.mean()),
                          "median_t_balance": float(np.nanmedian(r["t_balance"][balanced]))
                          if balanced.any() else math.nan}
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
        print(f"  {name}: " + ", ".join(f"{k} {v['balanced']:.1%}" for k, v in row.items()
                                         if isinstance(v, dict)), flush=True)
    return rows


def robustness_under(box) -> dict:
    """builtin:robustness with ``[fixed] profile`` = the box, run in-process chunk by chunk
    (the study's own plan and chunk runner): per sweep the balanced and strict rates, and the
    delay sweep value by value."""
    from dipc.studies.builtin import ROBUSTNESS
    from dipc.studies.engine import chunk_task
    from dipc.studies.runner import run_chunk
    from dipc.studies.sampling import build_plan
    from dipc.studies.spec import parse_study

    text = ROBUSTNESS.replace("duration = 8.0", f"duration = {DURATION}", 1).replace(
        "[starts]", f'[fixed]\nprofile = "{box.source}"\n\n[starts]', 1)
    spec = parse_study(text)
    plan = build_plan(spec)
    cols: dict = {}
    for i in range(plan.n_chunks):
        res = run_chunk(chunk_task(spec, plan, i))
        lo, hi = plan.chunk_bounds(i)
        rows = plan.rows(lo, hi)
        for k in ("sweep", "delay"):
            cols.setdefault(k, []).append(np.asarray(rows[k]))
        for k in ("success", "outcome"):
            cols.setdefault(k, []).append(np.asarray(res[k]))
    cols = {k: np.concatenate(v) for k, v in cols.items()}
    bal = cols["outcome"] != "failed"
    out = {"runs": int(plan.n), "sweeps": {}}
    for name in dict.fromkeys(cols["sweep"].astype(str)):
        sel = cols["sweep"].astype(str) == name
        out["sweeps"][name] = {"balanced": float(bal[sel].mean()),
                               "strict": float(cols["success"][sel].mean())}
    sel = cols["sweep"].astype(str) == "delay"
    out["delay"] = {int(d): float(bal[sel & (cols["delay"] == d)].mean())
                    for d in np.unique(cols["delay"][sel])}
    out["score_balanced"] = float(np.mean([v["balanced"] for v in out["sweeps"].values()]))
    return out


def step_cost(box, rounds: int = 5, n: int = 20000) -> dict:
    """µs per real-time step from Python: the profile's controller behind its estimator and
    predictor (positions in) against the same controller on the whole state (best of a round;
    median over interleaved rounds)."""
    from dipc.realtime import Realtime
    from dipc.sim import SimConfig, swingup_controller

    prof = box.batch_overrides()
    cfg = dipc.SwingUpConfig(**{k: v for k, v in prof.items()
                                if k in dipc.SwingUpConfig.__dataclass_fields__})
    ctrl = swingup_controller(dipc.PAPER, cfg, SimConfig(control_rate=prof["control_rate"]))
    plain = Realtime(ctrl, "dipc")
    rig = Realtime(ctrl, "dipc", rig=prof["rig"], control_rate=prof["control_rate"])
    traj = dipc.simulate(dipc.PAPER, ctrl, dipc.PAPER_START, n / 1000.0)
    states = np.ascontiguousarray(traj.states[:n])
    pos = np.ascontiguousarray(states[:, 0::2])
    times = {"estimator": [], "plain": []}
    for _ in range(rounds):
        for name, rt, meas in (("estimator", rig, pos), ("plain", plain, states)):
            rt.reset()
            step = rt.step_at
            t0 = time.perf_counter()
            for k in range(n):
                step(k * 1e-3, meas[k])
            times[name].append((time.perf_counter() - t0) / n * 1e6)
    return {k: {"median_us": float(np.median(v)), "min_us": float(np.min(v)),
                "max_us": float(np.max(v))} for k, v in times.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the success table only, 37 + 50 starts")
    args = ap.parse_args(argv)
    box = load_box("realistic")
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    n_random = 50 if args.quick else 200
    sets = {"robustness starts (37)": robustness_starts(),
            f"random starts ({n_random})": random_starts(n_random, SEED_STARTS)}
    if not args.quick:
        sets["held-out random starts (200)"] = random_starts(200, SEED_HELD_OUT)
    print("success under the realistic profile, 15 s runs:", flush=True)
    result = {"date": started, "box": box.text(), "duration": DURATION,
              "success": success_table(sets, box)}
    if not args.quick:
        print("robustness study under the profile …", flush=True)
        result["robustness"] = robustness_under(box)
        print("real-time step …", flush=True)
        result["step"] = step_cost(box)
    out = HERE / "results" / ("local" if args.quick else "")
    out.mkdir(parents=True, exist_ok=True)
    (out / "realistic.json").write_text(json.dumps(result, indent=1))
    (out / "realistic.md").write_text(markdown(result))
    print(markdown(result))
    return 0


def markdown(r: dict) -> str:
    sets = [k for k in r["success"][0] if isinstance(r["success"][0][k], dict)]
    lines = [f"# The realistic profile ({r['date']}, `python benchmarks/realistic.py`)", "",
             f"Box: {r['box']}. Runs of {r['duration']:g} s; balanced = caught and held to the "
             "end (strict = inside the plant's success tolerances).", "",
             "| variant | " + " | ".join(sets) + " |", "|---|" + "---:|" * len(sets)]
    for row in r["success"]:
        lines.append(f"| {row['variant']} | " + " | ".join(
            f"{row[s]['balanced']:.1%} (strict {row[s]['strict']:.1%})" for s in sets) + " |")
    if "robustness" in r:
        rb = r["robustness"]
        lines += ["", f"Robustness study under the profile ({rb['runs']} runs): balanced rate per "
                  f"sweep; mean {rb['score_balanced']:.1%}", "", "| sweep | balanced | strict |",
                  "|---|---:|---:|"]
        lines += [f"| {k} | {v['balanced']:.1%} | {v['strict']:.1%} |" for k, v in rb["sweeps"].items()]
        lines += ["", "Delay sweep (measurement delay [samples] on top of the profile's computation "
                  "delay): " + ", ".join(f"{d}: {v:.0%}" for d, v in rb["delay"].items())]
    if "step" in r:
        s = r["step"]
        lines += ["", "Real-time step from Python [µs], median (min–max) over rounds: behind the "
                  f"estimator {s['estimator']['median_us']:.2f} ({s['estimator']['min_us']:.2f}–"
                  f"{s['estimator']['max_us']:.2f}), on the whole state {s['plain']['median_us']:.2f} "
                  f"({s['plain']['min_us']:.2f}–{s['plain']['max_us']:.2f})"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
