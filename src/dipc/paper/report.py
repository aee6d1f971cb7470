"""The reproduction of Sec. VI: the paper's run, its numbers beside ours, and why they differ.

:func:`reproduce` runs the paper's scenario (start (34), k1 = k2 = 1, k3 = 1000, α = 0.2,
:data:`~dipc.params.PAPER`), writes ``metrics.json``, the Fig. 5 figure (PNG and PDF), a
per-maneuver table and ``report.md``, and then the runs that isolate each cause of a
difference: the brake gain k3, the control rate, the rate at which peaks are read off the
record, actuator limits at the paper's peaks, l1 = 0.390 vs 0.395, the braking rule, the LQR
weights. The default run is never tuned to imitate the paper: it is what the algorithm does.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _outdir, model
from ..analysis import metrics as _metrics
from ..control import SwingUpConfig
from ..errors import ConfigError, field_error
from ..params import PAPER, PAPER_START, Params
from ..sim import SimConfig, simulate, swingup_controller
from ..trajectory import Trajectory

#: Sec. VI, as printed.
PAPER_RESULTS = {"t_pump_end": 2.36, "t_balance": 2.95, "max_abs_u1": 22.3, "max_abs_u2": 6.35,
                 "max_abs_x": 0.15}
DURATION = 8.0

OUTPUTS = ("metrics.json", "fig5.png", "fig5.pdf", "report.md", "trajectory.npz",
           "brake_peaks.png")


@dataclass
class Row:
    """One isolating run: what was changed and what came out."""

    group: str
    setting: str
    metrics: dict
    note: str = ""


def paper_run(params: Params = PAPER, config: SwingUpConfig | None = None,
              sim: SimConfig | None = None, duration: float = DURATION,
              start=PAPER_START) -> Trajectory:
    """The paper's scenario with optional changes (the default is exactly Sec. VI)."""
    return simulate(params, swingup_controller(params, config, sim), start, duration, sim)


def maneuver_table(traj: Trajectory, params: Params, config: SwingUpConfig) -> list[dict]:
    """Each drive (or drain) and its brake: θ̇1⁻, E2 before/after, the net gain ERRATA 7
    predicts, and the peak inputs of the brake."""
    segs = _metrics.mode_segments(traj)
    E2 = model.link2_energy(params, traj.states)
    j2 = params.I2 + params.m2 * params.d2**2
    rows = []
    for k, (name, i, j) in enumerate(segs):
        if not (name.startswith("drive") or name.startswith("drain")):
            continue
        nxt_name, _, nxt_end = segs[k + 1] if k + 1 < len(segs) else ("", i, j)
        s = traj.states[min(j, len(traj) - 1)]
        k1 = config.k1 if name.startswith("drive") else config.k1_drain
        pred = 0.5 * params.m2 * params.l1**2 * (k1 + params.m2 * params.d2**2 * math.cos(s[4]) ** 2 / j2) * s[3] ** 2
        brake = slice(j, min(nxt_end, j + 20))
        rows.append({"t_start": float(traj.t[i]), "mode": name, "then": nxt_name,
                     "duration": float(traj.t[min(j, len(traj) - 1)] - traj.t[i]),
                     "th1d_minus": float(s[3]), "E2_before": float(E2[i]),
                     "E2_after": float(E2[min(nxt_end, len(traj) - 1)]),
                     "gain_predicted": float(pred),
                     "u1_peak": float(np.nanmax(np.abs(traj.inputs[brake, 0]))),
                     "u2_peak": float(np.nanmax(np.abs(traj.inputs[brake, 1])))})
    return rows


def _m(traj: Trajectory, params: Params) -> dict:
    m = _metrics.summary(traj, params)
    m["max_abs_x_after_balance"] = (_metrics.peak_abs(traj, "x", t_from=m["t_balance"])
                                    if math.isfinite(m["t_balance"]) else math.nan)
    return m


def stop_impulses(traj: Trajectory) -> np.ndarray:
    """Samples that stop link 1 at once: every brake sample and the first sample of a coast
    (which holds link 1 from the end of the last maneuver)."""
    names = np.asarray(traj.mode_names, dtype=object)[np.asarray(traj.modes)]
    first = np.r_[True, names[1:] != names[:-1]]
    return np.flatnonzero((names == "brake") | ((names == "coast") & first))


def _decimated_peaks(traj: Trajectory, every: int) -> tuple[dict, str, float]:
    """The peaks one would read off the record kept only every ``every``-th sample.

    Returns the peaks over the sampling phases whose record misses every stopping impulse (the
    largest of them; NaN if none misses them all), a note, and the fraction of such phases.
    """
    u = np.abs(traj.inputs)
    imp = stop_impulses(traj)
    per_phase = np.array([[np.nanmax(u[k::every, 0]), np.nanmax(u[k::every, 1])]
                          for k in range(every)])
    missing = [k for k in range(every) if not np.any((imp - k) % every == 0)]
    peaks = per_phase[missing].max(axis=0) if missing else (math.nan, math.nan)
    first = {"max_abs_u1": float(peaks[0]), "max_abs_u2": float(peaks[1])}
    note = (f"same run, record thinned; {len(missing)} of {every} sampling phases miss all "
            f"{len(imp)} stopping impulses, the peaks shown are the largest on those (over all "
            f"phases |u1| {per_phase[:, 0].min():.1f}–{per_phase[:, 0].max():.1f} N, |u2| "
            f"{per_phase[:, 1].min():.2f}–{per_phase[:, 1].max():.2f} N·m)")
    return first, note, len(missing) / every


def experiments(base: Trajectory | None = None) -> list[Row]:
    """The isolating runs of the report (about 30 short compiled runs)."""
    cfg = SwingUpConfig()
    base = paper_run() if base is None else base
    rows = [Row("default", "Sec. VI: k1 = k2 = 1, k3 = 1000, α = 0.2, 1 kHz", _m(base, PAPER))]

    def sweep(group: str, runs) -> None:   # runs: (setting, paper_run's keywords) each
        rows.extend(Row(group, s, _m(paper_run(**kw), kw.get("params", PAPER))) for s, kw in runs)

    sweep("brake gain k3", [(f"k3 = {k3:g}", {"config": cfg.replace(k3=k3)})
                            for k3 in (20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)])
    sweep("control rate (k3 = 1000)", [(f"{r / 1000:g} kHz", {"sim": SimConfig(control_rate=r)})
                                       for r in (1000.0, 2000.0, 5000.0, 10000.0)])
    dt_ms = 1000.0 / base.scenario["sim"]["control_rate"]
    for every in (1, 2, 3, 5, 7, 10, 20, 50):
        peaks, note, frac = _decimated_peaks(base, every)   # the default run's record thinned
        rows.append(Row("peaks read every", f"{every * dt_ms:g} ms",
                        dict(rows[0].metrics, **peaks, phases_missing=frac), note))
    sweep("actuator limits", [(f"|u1| ≤ {u1m:g} N, |u2| ≤ {u2m:g} N·m",
                               {"sim": SimConfig(u1_max=u1m, u2_max=u2m), "duration": 12.0})
                              for u1m, u2m in ((22.3, 6.35), (22.3, math.inf), (math.inf, 6.35),
                                               (11.15, 3.175))])
    sweep("link-1 length", [(f"l1 = {p.l1:.3f} m (E2T = {p.E2T:.6f} J)", {"params": p})
                            for p in (PAPER.replace(l1=0.390), PAPER.replace(l1=0.395))])
    for zoh in (True, False):
        tr = base if zoh else paper_run(config=cfg.replace(zoh_correction=False))
        E2 = model.link2_energy(PAPER, tr.states)   # its largest change within a hold:
        leak = max([float(np.ptp(E2[i:j])) for name, i, j in _metrics.mode_segments(tr)
                    if name == "hold" and j - i > 1], default=0.0)
        m = dict(_m(tr, PAPER), hold_leak=leak)
        rows.append(Row("held inputs", "corrected over the sample (default)" if zoh else
                        "those of the sampling instant (the laws sampled literally)", m,
                        f"E2 changes by at most {m['hold_leak'] * 1e6:.2g} µJ within a hold"))
    sweep("braking rule", [(s, {"config": cfg.replace(brake_at_peak=peak)}) for s, peak in
                           (("at the edge or at peak |θ̇1|", True),
                            ("only at the edge of the interval (the paper's words)", False))])
    sweep("LQR input weight R", [(f"R × {scale:g}", {"config": cfg.replace(
        lqr_r=tuple(v * scale for v in cfg.lqr_r))}) for scale in (0.1, 1.0, 10.0, 100.0)])
    sweep("interval half-width α", [(f"α = {alpha:g} rad", {"config": cfg.replace(alpha=alpha)})
                                    for alpha in (0.1, 0.2, 0.3)])
    return rows


def _f(v, unit="", digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, int):
        return str(v)
    return f"{v:.{digits}f}{unit}"


def _effective_inertia(params: Params, th2: float) -> float:
    """u2 per unit θ̈1 with the cart held and link 2 free: a22 − a23²/a33 (from A of (3))."""
    a = model.mass_matrix(params, math.pi / 2, th2)
    return float(a[1, 1] - a[1, 2] ** 2 / a[2, 2])


def write_report(path: Path, base: Trajectory, rows: list[Row], maneuvers: list[dict],
                 timing: dict, overwrite: bool = False) -> None:
    m = rows[0].metrics
    lines = []
    a = lines.append
    a("# Reproduction of Sec. VI (Albahkali, impulse–momentum swing-up of the DIPC)\n")
    a("Generated by `dipc reproduce`. Scenario: start (34) = (0, 0, 1.45, 0, −2π/3, 0); "
      "k1 = k2 = 1, k3 = 1000, α = 0.2 rad; parameters of Sec. VI with l1 = 0.390 m "
      f"(ERRATA 6), E2T = m2·g·(l1 + d2) = {PAPER.E2T:.6f} J; control sampled at 1 kHz with a "
      f"zero-order hold, plant integrated by RK4 ({base.scenario['sim']['substeps']} step(s) per "
      "sample). Nothing in this run is tuned to the paper's numbers.\n")
    a("## The paper's numbers beside ours\n")
    a("| quantity | paper | dipc | ratio dipc/paper |")
    a("|---|---|---|---|")
    pairs = [("E2 ≈ E2T, pumping stops [s]", "t_pump_end"), ("LQR engaged [s]", "t_balance"),
             ("peak cart force |u1| [N]", "max_abs_u1"), ("peak joint torque |u2| [N·m]", "max_abs_u2")]
    for label, key in pairs:
        a(f"| {label} | {PAPER_RESULTS[key]:g} | {_f(m[key])} | {_f(m[key] / PAPER_RESULTS[key], digits=2)} |")
    a(f"| cart travel during stabilization [m] | 0.15 | {_f(m['max_abs_x_after_balance'])} | "
      f"{_f(m['max_abs_x_after_balance'] / 0.15, digits=2)} |")
    a(f"| cart travel before the LQR [m] | ≈ 0 (\"only in the stabilization\") | "
      f"{_f(m['max_abs_x_before_balance'], digits=6)} | |")
    a(f"| rest-to-rest maneuvers | a series (not counted) | {m['maneuvers']} | |")
    a(f"| balanced at the end | yes | {_f(m['success'])} | |\n")
    a("![Fig. 5](fig5.png)\n")
    a("## What matches\n")
    held = _row(rows, "held inputs", "corrected")["hold_leak"]
    literal = _row(rows, "held inputs", "those of the sampling")["hold_leak"]
    a(f"- The mechanism: E2 rises over each maneuver, is constant while link 1 is held (within "
      f"{held * 1e6:.2g} µJ per hold at 1 kHz; the inputs are held for a sample "
      "and corrected over it, without which the held link creeps and E2 drifts by "
      f"{literal * 1e6:.2g} µJ: rows \"held inputs\", docs/decisions.md) and falls "
      "at each brake by the stopping loss (19); the cart is held at the origin (within "
      f"{m['max_abs_x_before_balance'] * 1000:.2f} mm) until the LQR takes over, and travels "
      "only during stabilization; pumping stops when E2 minus the predicted loss reaches E2T "
      "and link 2 coasts into the LQR's catch region. All as Sec. VI describes.\n")
    a("## Where we differ, and why\n")
    a(_why_peaks(base, rows, maneuvers))
    a(_why_times(rows))
    a(_why_travel(rows))
    a("## The maneuvers of the default run\n")
    a("| start [s] | mode | then | length [s] | θ̇1⁻ [rad/s] | E2 before [J] | E2 after [J] | "
      "net gain [J] | ERRATA 7 predicts [J] | brake peak u1 [N] | brake peak u2 [N·m] |")
    a("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in maneuvers:
        a(f"| {r['t_start']:.3f} | {r['mode']} | {r['then']} | {r['duration']:.3f} | "
          f"{r['th1d_minus']:+.3f} | {r['E2_before']:.4f} | {r['E2_after']:.4f} | "
          f"{r['E2_after'] - r['E2_before']:+.4f} | {r['gain_predicted']:+.4f} | "
          f"{r['u1_peak']:.1f} | {r['u2_peak']:.1f} |")
    a("\n(The prediction assumes an instant stop; the last maneuver ends in the coast, whose "
      "E2 after is read at the end of the record.)\n")
    a("![brake peaks](brake_peaks.png)\n")
    a("## Every isolating run\n")
    a("| group | setting | balanced | pump end [s] | LQR [s] | maneuvers | max |u1| [N] | "
      "max |u2| [N·m] | max |x| before LQR [m] | max |x| after [m] | note |")
    a("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        q = r.metrics
        a(f"| {r.group} | {r.setting} | {_f(q['success'])} | {_f(q['t_pump_end'])} | "
          f"{_f(q['t_balance'])} | {q['maneuvers']} | {_f(q['max_abs_u1'], digits=1)} | "
          f"{_f(q['max_abs_u2'], digits=2)} | {_f(q['max_abs_x_before_balance'], digits=4)} | "
          f"{_f(q['max_abs_x_after_balance'])} | {r.note} |")
    again = (f", {timing['default_again']:.3f} s run again" if "default_again" in timing else "")
    a(f"\nWall time: the paper's run {timing['default']:.3f} s the first time (compiling or loading "
      f"the compiled code included){again}; all isolating runs {timing['experiments']:.2f} s; "
      f"figures {timing['figures']:.2f} s.\n")
    _outdir.write_text(path, "\n".join(lines) + "\n", overwrite)


def _row(rows, group, setting_prefix):
    for r in rows:
        if r.group == group and r.setting.startswith(setting_prefix):
            return r.metrics
    raise KeyError((group, setting_prefix))


def _why_peaks(base, rows, maneuvers) -> str:
    p = PAPER
    big = max(maneuvers, key=lambda r: abs(r["th1d_minus"])) if maneuvers else None
    jeff = _effective_inertia(p, 0.0)
    need = p.E2T - model.link2_energy(p, np.array(PAPER_START))
    j2 = p.I2 + p.m2 * p.d2**2
    per_unit = 0.5 * p.m2 * p.l1**2 * (1.0 + p.m2 * p.d2**2 / j2)  # best case C2² = 1, k1 = 1
    w_cap = 6.35 / (jeff * 1000.0)
    n_min = need / (per_unit * w_cap**2)
    k3_50 = _row(rows, "brake gain k3", "k3 = 50")
    lim = _row(rows, "actuator limits", "|u1| ≤ 22.3 N, |u2| ≤ 6.35")
    dec = _row(rows, "peaks read every", "50 ms")
    dec10 = _row(rows, "peaks read every", "10 ms")
    imp = stop_impulses(base)
    u_between = np.nanmax(np.abs(np.delete(base.inputs, imp, axis=0)), axis=0)
    out = ["### Peak inputs: ours are about 20× the paper's\n",
           "The brake of Case II prescribes θ̈1 = −k3·θ̇1 (31). With k3 = 1000 the torque at the "
           "instant braking starts is u2 ≈ J_eff·k3·θ̇1⁻, J_eff = a22 − a23²/a33 ≈ "
           f"{jeff:.4f}–{_effective_inertia(p, math.pi / 2):.4f} kg·m² (cart held, link 2 free), "
           "and the cart force that holds the cart against it is of order |a12|·k3·θ̇1⁻. Our "
           f"largest brake starts at θ̇1⁻ = {abs(big['th1d_minus']):.2f} rad/s and peaks at "
           f"{big['u2_peak']:.0f} N·m and {big['u1_peak']:.0f} N (table below; the figure plots "
           "every brake's peak u2 against J_eff·k3·θ̇1⁻).\n" if big else "",
           "The paper's 6.35 N·m at k3 = 1000 would allow θ̇1⁻ ≤ 6.35/(J_eff·k3) ≈ "
           f"{w_cap:.2f} rad/s. One maneuver then gains at most ½·m2·l1²·(k1 + m2·d2²/(I2 + "
           f"m2·d2²))·(θ̇1⁻)² ≈ {per_unit * w_cap**2 * 1e3:.2f} mJ (ERRATA 7, best case), and "
           f"raising E2 from {model.link2_energy(p, np.array(PAPER_START)):.3f} J to E2T needs "
           f"{need:.3f} J: at least {n_min:.0f} maneuvers, not the handful that fit in 2.36 s. "
           "So the paper's peaks cannot be the peaks of its own law at k3 = 1000; they are "
           "consistent with the law if the peaks were read off a coarsely sampled record, or "
           "with a much smaller k3:\n",
           f"- **Sampling of the record.** Each brake, and the stop that starts the coast, is "
           f"an impulse one sample long ({len(imp)} in this run). Outside those samples the "
           f"inputs peak at {u_between[0]:.1f} N and {u_between[1]:.2f} N·m (while the LQR "
           "catches) — the paper's 22.3 N and 6.35 N·m are of just this size. A record kept "
           f"every 10 ms misses all the impulses in {dec10['phases_missing']:.0%} of the sampling "
           f"phases and then shows at most {dec10['max_abs_u1']:.1f} N and "
           f"{dec10['max_abs_u2']:.2f} N·m; every 50 ms (a solver's output plotted at 20 Hz) in "
           f"{dec['phases_missing']:.0%}, showing at most {dec['max_abs_u1']:.1f} N and "
           f"{dec['max_abs_u2']:.2f} N·m (rows \"peaks read every\"). This is the most likely "
           "reading of the paper's peaks: they are the inputs between the brakes.\n",
           f"- **k3.** The peaks scale with k3: k3 = 50 gives {k3_50['max_abs_u1']:.1f} N and "
           f"{k3_50['max_abs_u2']:.2f} N·m (rows \"brake gain k3\"); the swing-up still works, "
           "with longer, less impulsive brakes.\n",
           "- **Control rate.** At k3 = 1000 the first braking sample carries the whole impulse "
           "whatever the rate (1 kHz is deadbeat: k3/f = 1): the peaks barely change from 1 to "
           "10 kHz (rows \"control rate\"). The rate is not the cause.\n",
           f"- **Actuator limits at the paper's peaks.** Saturating at 22.3 N and 6.35 N·m the "
           f"algorithm still balances (pump end {_f(lim['t_pump_end'])} s, LQR "
           f"{_f(lim['t_balance'])} s), and the cart moves only "
           f"{lim['max_abs_x_before_balance'] * 1000:.2f} mm before the LQR takes over: the "
           "controller knows the limits and, when the torque saturates, solves the cart force "
           "again so that the cart stays held (docs/decisions.md).\n"]
    return "".join(out) + "\n"


def _why_times(rows) -> str:
    d = rows[0].metrics
    edge = _row(rows, "braking rule", "only at the edge")
    l395 = _row(rows, "link-1 length", "l1 = 0.395")
    return ("### Times: we reach E2 ≈ E2T sooner\n"
            f"Our pumping stops at {_f(d['t_pump_end'])} s (paper 2.36 s) and the LQR engages at "
            f"{_f(d['t_balance'])} s (paper 2.95 s), after {d['maneuvers']} maneuvers. Neither "
            "the braking rule (the paper's \"brake as link 1 approaches the boundary\": "
            f"pump end {_f(edge['t_pump_end'])} s, LQR {_f(edge['t_balance'])} s) nor l1 = 0.395 "
            f"(pump end {_f(l395['t_pump_end'])} s) explains 2.36 s. The paper does not say how "
            "long link 1 is held between maneuvers, nor where the LQR's catch region is; both "
            "move these times. We start each maneuver as soon as link 1 is at rest and Case I "
            "points into the interval, and catch when the LQR cost-to-go eᵀPe falls below "
            "`catch_level` (docs/decisions.md). The 2 s scale of the paper's run is consistent "
            "with smaller maneuvers (the peaks above suggest a smaller effective k3), which "
            "would need more of them.\n\n")


def _why_travel(rows) -> str:
    d = rows[0].metrics
    by_r = [(r.setting, r.metrics["max_abs_x_after_balance"]) for r in rows
            if r.group == "LQR input weight R"]
    by_lim = [(r.setting, r.metrics["max_abs_x_after_balance"]) for r in rows
              if r.group == "actuator limits" and r.metrics["success"]]
    lo, hi = min(v for _, v in by_r), max(v for _, v in by_r)
    return ("### Cart travel during stabilization depends on the LQR weights and the limits\n"
            "The paper gives neither Q nor R. Our default (Bryson's rule, docs/decisions.md) "
            f"moves the cart {_f(d['max_abs_x_after_balance'])} m while catching; R scaled by "
            f"0.1–100 gives {_f(lo)}–{_f(hi)} m, "
            + ("which contains" if lo <= 0.15 <= hi else "below")
            + " the paper's 0.15 m. With the inputs limited (rows \"actuator limits\") the catch "
            "takes longer and the cart travels "
            + ", ".join(f"{_f(v)} m ({s})" for s, v in by_lim)
            + f": up to {_f(max(v for _, v in by_lim))} m, closer to the paper's 0.15 m. The paper "
            "does not say which weights or limits its catch had.\n\n")


def brake_peaks_figure(maneuvers: list[dict], path: Path, config: SwingUpConfig,
                       overwrite: bool = False) -> None:
    from matplotlib.figure import Figure

    from ..analysis.plot import save_figure

    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot(1, 1, 1)
    w = np.array([abs(r["th1d_minus"]) for r in maneuvers])
    u2 = np.array([r["u2_peak"] for r in maneuvers])
    ax.plot(w, u2, "o", label="brake peaks of the default run")
    ws = np.linspace(0, max(w.max() if w.size else 1.0, 0.1) * 1.1, 50)
    lo = _effective_inertia(PAPER, 0.0) * config.k3 * ws
    hi = _effective_inertia(PAPER, math.pi / 2) * config.k3 * ws
    ax.fill_between(ws, lo, hi, alpha=0.3, label="J_eff·k3·θ̇1⁻ (range over θ2)")
    ax.axhline(6.35, color="k", ls="--", label="paper's peak 6.35 N·m")
    ax.set_xlabel("|θ̇1⁻| at the start of the brake [rad/s]")
    ax.set_ylabel("peak |u2| [N·m]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120, overwrite=overwrite)


def reproduce(out_dir, force: bool = False, progress: bool = False) -> dict:
    """Run Sec. VI and write ``metrics.json``, ``fig5.png``/``.pdf``, ``trajectory.npz``,
    ``brake_peaks.png`` and ``report.md`` into ``out_dir``; returns the metrics.

    Existing outputs are not overwritten unless ``force``; nothing is written before all
    targets are known to be free.
    """
    out = _outdir.as_path(out_dir, "--out")
    if out.exists() and not out.is_dir():
        raise field_error(ConfigError, "--out", str(out), "a directory (or a path that does not exist)")
    taken = [n for n in OUTPUTS if (out / n).exists()]
    if taken and not force:
        raise field_error(ConfigError, "--out", str(out),
                          f"a directory without {', '.join(taken)} (or pass --force to overwrite)")
    with _outdir.folder_lock(out, field="--out"):  # one writer at a time
        return _reproduce_into(out, force, progress)


def _reproduce_into(out: Path, force: bool, progress: bool) -> dict:
    from ..analysis import plot

    say = (lambda msg: print(msg, flush=True)) if progress else (lambda msg: None)
    t0 = time.perf_counter()
    say("dipc reproduce: the paper's run …")
    base = paper_run()
    t1 = time.perf_counter()
    paper_run()  # once more: the run alone, without the first call's compiling
    t1b = time.perf_counter()
    say("dipc reproduce: isolating runs …")
    rows = experiments(base)
    t2 = time.perf_counter()
    cfg = SwingUpConfig()
    man = maneuver_table(base, PAPER, cfg)
    m = dict(_m(base, PAPER), paper=PAPER_RESULTS, maneuver_table=man)
    say("dipc reproduce: figures …")
    fig = plot.fig5(base, out / "fig5.png", PAPER, overwrite=force)
    plot.save_figure(fig, out / "fig5.pdf", overwrite=force)   # the same figure, drawn once more
    brake_peaks_figure(man, out / "brake_peaks.png", cfg, overwrite=force)
    t3 = time.perf_counter()
    base.save(out / "trajectory.npz", overwrite=force)
    _metrics.write_json(m, out / "metrics.json", overwrite=force)
    write_report(out / "report.md", base, rows, man,
                 {"default": t1 - t0, "default_again": t1b - t1, "experiments": t2 - t1b,
                  "figures": t3 - t2}, overwrite=force)
    say(f"dipc reproduce: wrote {', '.join(OUTPUTS)} to {out}")
    return m
