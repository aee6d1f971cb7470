"""Side-by-side benchmarks of the compiled fast path (one command, all workloads).

    python benchmarks/run.py            # full run (about 10–15 min on 2 cores)
    python benchmarks/run.py --quick    # under a minute: fewer rounds, smaller batches
    python benchmarks/run.py --only swingup,lqr

A full run writes ``benchmarks/results/latest-full.json`` and ``latest-full.md`` (and a dated
copy of each), the tracked measurements the docs quote; a ``--quick`` run writes to
``benchmarks/results/local/`` (ignored by git), so trying it never changes a tracked file.
``--out DIR`` writes elsewhere.
Every workload runs in interleaved rounds (all contenders once per round, in turn), the ratio
is taken within each round, and the median and range over rounds are reported, so a neighbour
that loads the machine for a while shifts both sides of a ratio alike.

Workloads
1. One full swing-up from the paper's start (8 s, 1 kHz, RK4): ``dipc.simulate`` compiled, the
   same code as plain Python (``NUMBA_DISABLE_JIT=1``, a subprocess) and
   ``dipc.simulate_ivp`` (``solve_ivp`` per control period); substeps 1, 2, 4.
2. Batches of 1,000 and 10,000 full swing-ups from seeded random starts, 1 and 2 threads,
   substeps 1 and 4: trajectories per second (and CPU time per run).
3. The plant under u = −K·e for 5 s at 1 kHz (one RK4 step per period): ours vs MuJoCo's RK4
   ``mujoco.rollout`` replaying the same inputs, one thread each, steps per second.
4. The supervisor step from Python (µs per call) and its first-call cost with an empty and with
   a warm numba cache, in fresh subprocesses.
5. A second ``dipc reproduce`` in a fresh process: seconds outside plotting.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import dipc  # noqa: E402
from dipc.sim import SimConfig  # noqa: E402

START = np.array(dipc.PAPER_START)


# ---- helpers ------------------------------------------------------------------------------------

def _best(fn, reps):
    best = math.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _stats(values):
    v = [float(x) for x in values if x is not None and math.isfinite(x)]
    if not v:
        return {"median": None, "min": None, "max": None, "rounds": 0}
    return {"median": statistics.median(v), "min": min(v), "max": max(v), "rounds": len(v)}


def _child(code: str, env_extra: dict | None = None, timeout: float = 1200.0) -> dict:
    env = dict(os.environ)
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"benchmark child failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def machine() -> dict:
    import numba
    import scipy

    model = "unknown"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    try:
        import mujoco

        mj = mujoco.__version__
    except ImportError:
        mj = None
    return {"date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "nproc": os.cpu_count(), "cpu": model, "python": platform.python_version(),
            "numba": numba.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "mujoco": mj, "dipc": dipc.__version__,
            "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "load_average_at_start": os.getloadavg()}


# ---- 1. one swing-up ------------------------------------------------------------------------------

_PLAIN = r"""
import json, sys, time
import dipc
from dipc._jit import jit_disabled
from dipc.sim import SimConfig
assert jit_disabled()
dur, sub = float(sys.argv[1]), int(sys.argv[2])
c = dipc.SwingUpController(dipc.PAPER)
t0 = time.perf_counter()
tr = dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, dur, SimConfig(substeps=sub), engine="compiled")
print(json.dumps({"seconds": time.perf_counter() - t0, "success": bool(dipc.metrics.success(tr))}))
"""


def _kernel_time(ctrl, duration, substeps, reps):
    """The compiled closed loop alone (no recording, no Trajectory)."""
    from dipc import loop

    n = int(round(duration * 1000.0))
    plant = dipc.plant("dipc")
    p = dipc.PAPER.as_array()
    box = plant.box()
    u_max = (math.inf, math.inf)
    kernels = ctrl.compiled()

    def run():
        ctrl.reset()
        loop.run(plant, kernels, loop.Sim(p, START, n, 1e-3, substeps, u_max, box,
                                          np.zeros((0, 6))), record=False)

    return _best(run, reps)


def bench_swingup(rounds, duration, reps):
    ctrl = dipc.SwingUpController(dipc.PAPER)
    dipc.simulate(dipc.PAPER, ctrl, START, 0.1)  # warm (compile or load the cache)
    rows = {f"compiled_sub{s}": [] for s in (1, 2, 4)}
    rows.update({f"kernel_sub{s}": [] for s in (1, 2, 4)})
    rows.update({"plain_python_sub1": [], "solve_ivp": [], "ratio_plain_vs_compiled": [],
                 "ratio_ivp_vs_compiled": [], "ratio_plain_vs_kernel": []})
    for _ in range(rounds):
        for s in (1, 2, 4):
            cfg = SimConfig(substeps=s)
            rows[f"compiled_sub{s}"].append(_best(
                lambda cfg=cfg: dipc.simulate(dipc.PAPER, ctrl, START, duration, cfg), reps))
            rows[f"kernel_sub{s}"].append(_kernel_time(ctrl, duration, s, reps))
        plain = _child(_PLAIN.replace("sys.argv[1]", repr(str(duration))).replace(
            "sys.argv[2]", "'1'"), {"NUMBA_DISABLE_JIT": "1"})["seconds"]
        rows["plain_python_sub1"].append(plain)
        t0 = time.perf_counter()
        dipc.simulate_ivp(dipc.PAPER, ctrl, START, duration)
        ivp = time.perf_counter() - t0
        rows["solve_ivp"].append(ivp)
        comp = rows["compiled_sub1"][-1]  # the default: one RK4 step per 1 kHz sample
        rows["ratio_plain_vs_compiled"].append(plain / comp)
        rows["ratio_ivp_vs_compiled"].append(ivp / comp)
        rows["ratio_plain_vs_kernel"].append(plain / rows["kernel_sub1"][-1])
    return {"duration_s": duration, "unit": "seconds per run (ratios: times)",
            **{k: _stats(v) for k, v in rows.items()}}


# ---- 2. batches ----------------------------------------------------------------------------------

def random_starts(n, seed=2024):
    """Seeded random rest states: link 1 anywhere above the rail, link 2 anywhere, the cart
    near the origin."""
    rng = np.random.default_rng(seed)
    x0 = np.zeros((n, 6))
    x0[:, 0] = rng.uniform(-0.1, 0.1, n)
    x0[:, 2] = rng.uniform(0.2, math.pi - 0.2, n)
    x0[:, 4] = rng.uniform(-math.pi, math.pi, n)
    return x0


def bench_batch(rounds, sizes, duration):
    dipc.simulate_many(random_starts(4), duration=0.1, substeps=1)
    dipc.simulate_many(random_starts(4), duration=0.1, substeps=4)
    out = {}
    for n in sizes:
        x0 = random_starts(n)
        for sub in (1, 4):
            walls = {1: [], 2: []}
            cpus = {1: [], 2: []}
            ratio = []
            success = None
            for _ in range(rounds):
                for th in (1, 2):
                    t0, c0 = time.perf_counter(), time.process_time()
                    r = dipc.simulate_many(x0, duration=duration, threads=th, substeps=sub)
                    walls[th].append(time.perf_counter() - t0)
                    cpus[th].append((time.process_time() - c0) / n * 1e3)
                    success = float(np.mean(r["success"]))
                ratio.append(walls[1][-1] / walls[2][-1])
            out[f"n{n}_sub{sub}"] = {
                "runs": n, "substeps": sub, "success_fraction": success,
                "runs_per_s_1thread": _stats([n / w for w in walls[1]]),
                "runs_per_s_2threads": _stats([n / w for w in walls[2]]),
                "speedup_2_vs_1": _stats(ratio),
                "cpu_ms_per_run_1thread": _stats(cpus[1]),
                "cpu_ms_per_run_2threads": _stats(cpus[2])}
    return {"duration_s": duration, **out}


# ---- 3. u = −K·e: ours vs MuJoCo ----------------------------------------------------------------

def lqr_starts(n, seed=7):
    rng = np.random.default_rng(seed)
    x0 = np.zeros((n, 6))
    x0[:, 0] = rng.uniform(-0.05, 0.05, n)
    x0[:, 2] = math.pi / 2 + rng.uniform(-0.05, 0.05, n)
    x0[:, 4] = rng.uniform(-0.05, 0.05, n)
    x0[:, 5] = rng.uniform(-0.2, 0.2, n)
    return x0


def bench_lqr(rounds, n_runs, reps):
    import _kernels

    from dipc.control import lqr_design

    h, n_steps = 1e-3, 5000
    K, _ = lqr_design(dipc.PAPER, control_rate=1000.0)
    p = dipc.PAPER.as_array()
    x0 = lqr_starts(n_runs)
    final, u = _kernels.lqr_batch(p, K, x0, n_steps, h, record=True)
    res = {"steps_per_run": n_steps, "runs": n_runs, "h_s": h,
           "final_max_abs_error_from_upright": float(np.max(np.abs(
               final - np.array([0, 0, math.pi / 2, 0, 0, 0]))))}
    ours, lanes, lanes_ratio = [], [], []
    fl = _kernels.lqr_batch_lanes(p, K, x0, n_steps, h)
    res["lanes_vs_scalar_final_state_max_abs_diff"] = float(np.max(np.abs(fl - final)))
    try:
        import mujoco
        import mujoco.rollout as mjr

        from dipc import export
    except ImportError:
        mujoco = None
    mj, ratio = [], []
    if mujoco is not None:
        model = export.load_model(dipc.PAPER, h)
        data = mujoco.MjData(model)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        nstate = mujoco.mj_stateSize(model, spec)
        init = np.empty((n_runs, nstate))
        for i in range(n_runs):
            mujoco.mj_resetData(model, data)
            q, v = export.to_qpos_qvel(x0[i])
            data.qpos[:], data.qvel[:] = q, v
            mujoco.mj_getState(model, data, init[i], spec)
        ctrl = np.ascontiguousarray(u)
        state_out = np.empty((n_runs, n_steps, nstate))
        mjr.rollout(model, data, init, ctrl, state=state_out)  # warm
        # the replay follows our closed loop until the unstable open loop drifts off
        qpos_idx = slice(1, 4)  # FULLPHYSICS: time, qpos (3), qvel (3), ...
        ours1, _ = _kernels.lqr_batch(p, K, x0[:1], 500, h)
        dev = float(np.max(np.abs(state_out[0, 499, qpos_idx] - ours1[0, 0::2])))
        res["mujoco_replay_deviation_after_0.5s_rad_or_m"] = dev
    for _ in range(rounds):
        t = _best(lambda: _kernels.lqr_batch(p, K, x0, n_steps, h), reps)
        ours.append(n_runs * n_steps / t)
        t = _best(lambda: _kernels.lqr_batch_lanes(p, K, x0, n_steps, h), reps)
        lanes.append(n_runs * n_steps / t)
        if mujoco is not None:
            tm = _best(lambda: mjr.rollout(model, data, init, ctrl, state=state_out), reps)
            mj.append(n_runs * n_steps / tm)
            ratio.append(ours[-1] / mj[-1])
            lanes_ratio.append(lanes[-1] / mj[-1])
    res["ours_steps_per_s"] = _stats(ours)
    res["ours_lanes_steps_per_s"] = _stats(lanes)
    if mujoco is None:
        res["mujoco"] = "skipped: mujoco is not installed (pip install 'dipc[mujoco]')"
    else:
        res["mujoco_steps_per_s"] = _stats(mj)
        res["ratio_ours_vs_mujoco"] = _stats(ratio)
        res["ratio_ours_lanes_vs_mujoco"] = _stats(lanes_ratio)
    return res


# ---- 4. supervisor latency and first-call cost ---------------------------------------------------

_LATENCY = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
import dipc
from dipc.realtime import RealtimeController
t1 = time.perf_counter()
rt = RealtimeController(dipc.PAPER)
t2 = time.perf_counter()
y = np.array(dipc.PAPER_START)
rt.step(y)
t3 = time.perf_counter()
c = dipc.SwingUpController(dipc.PAPER)
c(0.0, y)
t4 = time.perf_counter()
rt.reset()
tr = dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, 8.0)
S = np.ascontiguousarray(tr.states)
def per_call(fn, n=len(S)):
    best = 1e9
    for _ in range(5):
        a = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - a)
    return best / n * 1e6
def rt_run():
    rt.reset()
    for i in range(len(S)):
        rt.step(S[i])
def sc_run():
    c.reset()
    for i in range(len(S)):
        c(i * 1e-3, S[i])
lat_rt = per_call(rt_run)
lat_sc = per_call(sc_run)
print(json.dumps({"import_s": t1 - t0, "construct_s": t2 - t1, "first_step_s": t3 - t2,
                  "first_swingupcontroller_call_s": t4 - t3,
                  "realtime_step_us": lat_rt, "swingupcontroller_call_us": lat_sc}))
"""


def bench_latency(rounds):
    res = {"cold": [], "warm": []}
    for _ in range(rounds):
        with tempfile.TemporaryDirectory(prefix="dipc-numba-") as tmp:
            env = {"NUMBA_CACHE_DIR": tmp}
            res["cold"].append(_child(_LATENCY, env))
            res["warm"].append(_child(_LATENCY, env))
    out = {}
    for kind in ("cold", "warm"):
        for key in res[kind][0]:
            out[f"{kind}_{key}"] = _stats([r[key] for r in res[kind]])
    return out


# ---- 5. the second dipc reproduce ----------------------------------------------------------------

_REPRO = r"""
import json, sys, time
t0 = time.perf_counter()
import matplotlib
matplotlib.use("Agg")
import matplotlib.figure, matplotlib.pyplot  # plotting's own import cost, counted as plotting
t_mpl = time.perf_counter() - t0
import dipc
from dipc import plot, report
plot_time = [t_mpl]
def timed(f):
    def g(*a, **k):
        s = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            plot_time.append(time.perf_counter() - s)
    return g
plot.fig5 = timed(plot.fig5)
report.brake_peaks_figure = timed(report.brake_peaks_figure)
report.reproduce(sys.argv[1], force=True)
total = time.perf_counter() - t0
print(json.dumps({"total_s": total, "plotting_s": sum(plot_time), "outside_plotting_s": total - sum(plot_time)}))
"""


def bench_reproduce(rounds):
    try:
        from dipc import report  # noqa: F401
    except ImportError:
        return {"skipped": "dipc.report is not available"}
    first, second = [], []
    with tempfile.TemporaryDirectory(prefix="dipc-repro-") as out:
        code = _REPRO.replace("sys.argv[1]", repr(out))
        first.append(_child(code))  # may compile into the package's own numba cache
        for _ in range(rounds):
            second.append(_child(code))
    return {"first": first[0],
            **{f"second_{k}": _stats([r[k] for r in second]) for k in second[0]}}


# ---- report --------------------------------------------------------------------------------------

def _fmt(s, scale=1.0, digits=3):
    if not isinstance(s, dict) or s.get("median") is None:
        return "—"
    m, lo, hi = (s[k] * scale for k in ("median", "min", "max"))
    return f"{m:.{digits}g} ({lo:.{digits}g}–{hi:.{digits}g})"


def markdown(res) -> str:
    m = res["machine"]
    lines = [f"# Benchmark results ({'quick' if res['quick'] else 'full'} run)", "",
             f"{m['date']} · {m['nproc']} cores · {m['cpu']} · Python {m['python']} · "
             f"numba {m['numba']} · numpy {m['numpy']} · mujoco {m['mujoco']} · "
             f"load average at start {', '.join(f'{v:.2f}' for v in m['load_average_at_start'])}",
             "", "Median (min–max) over interleaved rounds.", ""]
    if "swingup" in res:
        s = res["swingup"]
        lines += [f"## 1. One swing-up from the paper's start ({s['duration_s']:g} s at 1 kHz)", "",
                  "| contender | time [ms] |", "|---|---|"]
        for k in ("kernel_sub1", "kernel_sub2", "kernel_sub4", "compiled_sub1", "compiled_sub2",
                  "compiled_sub4", "plain_python_sub1", "solve_ivp"):
            lines.append(f"| {k} | {_fmt(s[k], 1e3)} |")
        lines += ["", f"plain Python / compiled (substeps 1, the default, `dipc.simulate`): "
                  f"{_fmt(s['ratio_plain_vs_compiled'])}×; plain Python / compiled kernel: "
                  f"{_fmt(s['ratio_plain_vs_kernel'])}×; solve_ivp per period / compiled: "
                  f"{_fmt(s['ratio_ivp_vs_compiled'])}×", ""]
    if "batch" in res:
        b = res["batch"]
        lines += [f"## 2. Batches of full swing-ups ({b['duration_s']:g} s each, random starts)", "",
                  "| runs | substeps | runs/s 1 thread | runs/s 2 threads | 2 vs 1 | CPU ms/run (1 / 2 threads) | success |",
                  "|---|---|---|---|---|---|---|"]
        for v in b.values():
            if not isinstance(v, dict):
                continue
            lines.append(f"| {v['runs']} | {v['substeps']} | {_fmt(v['runs_per_s_1thread'])} | "
                         f"{_fmt(v['runs_per_s_2threads'])} | {_fmt(v['speedup_2_vs_1'])} | "
                         f"{_fmt(v['cpu_ms_per_run_1thread'])} / {_fmt(v['cpu_ms_per_run_2threads'])} | "
                         f"{v['success_fraction']:.3f} |")
        lines.append("")
    if "lqr" in res:
        q = res["lqr"]
        lines += [f"## 3. u = −K·e, {q['steps_per_run']} RK4 steps of {q['h_s'] * 1e3:g} ms, "
                  f"{q['runs']} runs, one thread", "",
                  f"- ours, one run after another (scalar): {_fmt(q['ours_steps_per_s'], 1e-6)} M steps/s",
                  f"- ours, runs in SIMD lanes (structure of arrays): "
                  f"{_fmt(q['ours_lanes_steps_per_s'], 1e-6)} M steps/s (final states within "
                  f"{q['lanes_vs_scalar_final_state_max_abs_diff']:.1e} of the scalar loop's)"]
        if "mujoco_steps_per_s" in q:
            lines += [f"- MuJoCo rollout (RK4): {_fmt(q['mujoco_steps_per_s'], 1e-6)} M steps/s",
                      f"- ours / MuJoCo: scalar {_fmt(q['ratio_ours_vs_mujoco'])}×, "
                      f"lanes {_fmt(q['ratio_ours_lanes_vs_mujoco'])}×",
                      f"- MuJoCo's replay of our inputs deviates by "
                      f"{q['mujoco_replay_deviation_after_0.5s_rad_or_m']:.2g} after 0.5 s"]
        else:
            lines.append(f"- MuJoCo: {q['mujoco']}")
        lines.append("")
    if "latency" in res:
        lt = res["latency"]
        lines += ["## 4. Supervisor step from Python and first-call cost (fresh processes)", "",
                  "| | empty cache | warm cache |", "|---|---|---|"]
        for key, label, sc_ in (("import_s", "import dipc [s]", 1),
                                ("construct_s", "RealtimeController() [s]", 1),
                                ("first_step_s", "first step (compile or load) [s]", 1),
                                ("first_swingupcontroller_call_s", "first SwingUpController call [s]", 1),
                                ("realtime_step_us", "RealtimeController.step [µs]", 1),
                                ("swingupcontroller_call_us", "SwingUpController() call [µs]", 1)):
            lines.append(f"| {label} | {_fmt(lt['cold_' + key], sc_)} | {_fmt(lt['warm_' + key], sc_)} |")
        lines.append("")
    if "reproduce" in res:
        r = res["reproduce"]
        lines += ["## 5. `dipc reproduce` in a fresh process", ""]
        if "skipped" in r:
            lines.append(r["skipped"])
        else:
            lines += [f"- first: {r['first']['total_s']:.2f} s total, "
                      f"{r['first']['outside_plotting_s']:.2f} s outside plotting",
                      f"- second: {_fmt(r['second_total_s'])} s total, "
                      f"{_fmt(r['second_outside_plotting_s'])} s outside plotting, "
                      f"{_fmt(r['second_plotting_s'])} s plotting"]
        lines.append("")
    return "\n".join(lines) + "\n"


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds, smaller batches (< 1 min)")
    ap.add_argument("--only", default="swingup,batch,lqr,latency,reproduce",
                    help="comma-separated workloads")
    ap.add_argument("--out", default=None,
                    help="output folder (default: benchmarks/results/ for a full run, "
                         "benchmarks/results/local/, not tracked, for --quick)")
    return ap.parse_args(argv)


def output_dir(args: argparse.Namespace) -> Path:
    """Where the tables go: a quick run never overwrites the tracked results."""
    if args.out:
        return Path(args.out)
    return HERE / "results" / "local" if args.quick else HERE / "results"


def main(argv=None) -> int:
    args = parse_args(argv)
    only = set(args.only.split(","))
    q = args.quick
    res = {"quick": q, "machine": machine()}
    plan = [
        ("swingup", lambda: bench_swingup(rounds=1 if q else 3, duration=2.0 if q else 8.0, reps=3 if q else 7)),
        ("batch", lambda: bench_batch(rounds=1 if q else 3, sizes=(200,) if q else (1000, 10000), duration=8.0)),
        ("lqr", lambda: bench_lqr(rounds=2 if q else 5, n_runs=32 if q else 128, reps=2 if q else 3)),
        ("latency", lambda: bench_latency(rounds=1 if q else 2)),
        ("reproduce", lambda: bench_reproduce(rounds=1 if q else 3)),
    ]
    for name, fn in plan:
        if name in only:
            t0 = time.perf_counter()
            print(f"[bench] {name} …", flush=True)
            res[name] = fn()
            print(f"[bench] {name} done in {time.perf_counter() - t0:.1f} s", flush=True)
    out = output_dir(args)
    out.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    text = json.dumps(res, indent=2)
    md = markdown(res)
    tag = "quick" if q else "full"
    if set(only) != {name for name, _ in plan}:  # a partial run never replaces a whole one
        tag += "-" + "+".join(sorted(only))
    for name in (f"latest-{tag}", f"{stamp}-{tag}"):
        (out / f"{name}.json").write_text(text + "\n")
        (out / f"{name}.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
