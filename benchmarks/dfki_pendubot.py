"""The pendubot under the dfki rules (docs/generalization.md): the box's run, its criteria and
score, the ±5 % sensitivity of the score to the box's settings, robustness v2's six sweeps (and
which grid points fail),
the batch speed, and the figure ``docs/img/dfki_pendubot.png``.

Run: ``python benchmarks/dfki_pendubot.py`` (a few minutes on two cores once compiled;
``--no-figure`` skips the drawing).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import dipc
from dipc import dfki
from dipc.boxes import load
from dipc.runs import simulate_many_plant

FIGURE = Path(__file__).resolve().parents[1] / "docs" / "img" / "dfki_pendubot.png"


def main() -> None:
    pl = dipc.plant("pendubot")
    params = pl.preset("dfki_c1")
    box = load("dfki")
    settings = dict(box.settings)
    traj = dfki.run(params=params, **settings)
    c = dfki.evaluate(traj, params)
    terms = dfki.score_terms(c) if c["success"] else {}
    print("the box's run:")
    for k in ("success", "swingup_time", "energy", "input_cost", "smoothness", "velocity_cost",
              "max_abs_tau1", "score"):
        extra = f"   tanh term {terms[k]:.3f}" if k in terms else ""
        print(f"  {k:14s} {c[k]}{extra}")
    rng = np.random.default_rng(3)
    scores = []
    for _ in range(40):
        kw = dict(settings)
        for k in ("k3", "approach_w1", "approach_a1_max", "k1", "alpha"):
            kw[k] = settings[k] * rng.uniform(0.95, 1.05)
        scores.append(dfki.evaluate(dfki.run(params=params, **kw), params)["score"])
    s = np.array(scores)
    print(f"±5 % of k3, approach_w1, approach_a1_max, k1, alpha (40 draws): success "
          f"{np.mean(s > 0):.2f}, score median {np.median(s):.3f} ({s.min():.3f} … {s.max():.3f})")
    rob = dfki.robustness(params=params, **settings)
    print("robustness v2 (seed 0):")
    for k in dfki.SWEEPS:
        ok = np.array(rob["successes"][k])
        values, _ = dfki.sweep_runs(k, params, 0)
        failed = [values[i] for i in np.flatnonzero(~ok)]
        if k == "perturbations":   # a profile: its largest pulse |A|·σ·√(2π) on each joint
            failed = [tuple(round(float(np.max(np.abs(a[j]) * s[j])) * math.sqrt(2 * math.pi), 3)
                            for j in range(2)) for _, s, a in failed]
        elif k == "model_parameters":
            failed = [(n, float(f"{v:.4g}")) for n, v in failed]
        else:
            failed = [round(float(v), 4) for v in failed]
        runs = np.array(rob["runs"][k])
        print(f"  {k:17s} {rob[k]:.3f} ({ok.sum()} of {ok.size}; runs {runs.sum()} of "
              f"{runs.size}); failed at {failed}")
    print(f"  model parameters not run: {rob['model_parameters_missing']} (not in the plant), "
          f"{len(rob['model_parameters_skipped'])} values the plant's parameters refuse "
          f"(a negative friction, or inertia about the centre of mass): {[(n, float(f'{v:.4g}')) for n, v in rob['model_parameters_skipped']]}")
    print(f"  score (mean of six) {rob['score']:.3f}; missing {rob['missing']}")
    perturbation_energies(params, settings, np.array(rob["successes"]["perturbations"]))
    kw = dict(plant="pendubot", controller="impulse", params=params, control_rate=500.0,
              substeps=1, u_max=[6.0], **settings)
    n = 200
    t0 = time.perf_counter()
    simulate_many_plant(np.tile(pl.start, (n, 1)), 10.0, **kw)
    dt = time.perf_counter() - t0
    print(f"batch: {n} runs of 10 s in {dt:.2f} s, {n / dt:.1f} runs/s")
    if "--no-figure" not in sys.argv:
        figure(traj, params, settings["alpha"])


def perturbation_energies(params, settings, ok) -> None:
    """The failed perturbation runs: the plant's energy just after the last pulse and at the end
    (against upright at rest), and how many gained energy after the last pulse."""
    from dipc.plants.generated import pendubot as kern

    draws, extra = dfki.sweep_runs("perturbations", params, 0)
    kw = dict(plant="pendubot", controller="impulse", params=params, control_rate=500.0,
              substeps=1, u_max=[6.0], **settings)
    r = simulate_many_plant(np.tile(dipc.plant("pendubot").start, (len(draws), 1)), 10.0,
                            trajectories=len(draws), **kw, **extra)
    p = tuple(float(v) for v in params.as_array())

    def energy(s):
        return float(sum(kern.energy(p, tuple(float(v) for v in s))))

    after, end = [], []
    for i in np.flatnonzero(~ok):
        mu, sig, _ = draws[i]
        t = np.asarray(r["t"][i])
        k = int(np.searchsorted(t, float(np.max(mu + 5.0 * sig))))   # 5σ past the last centre
        after.append(energy(np.asarray(r["states"][i])[k]))
        end.append(energy(r["final_state"][i]))
    a, e = np.array(after), np.array(end)
    print(f"  perturbations, the {len(a)} failed runs: energy after the last pulse median "
          f"{np.median(a):.1f} J ({a.min():.1f} … {a.max():.1f}), at 10 s median {np.median(e):.1f} J "
          f"({e.min():.1f} … {e.max():.1f}); upright at rest {energy((math.pi / 2, 0, 0, 0)):.2f} J; "
          f"{int(np.sum(e > a + 1.0))} gained > 1 J after the last pulse")


def figure(traj, params, alpha: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, s, u = traj.t, traj.states, traj.inputs[:, 0]
    names = np.array(traj.mode_names)[traj.modes]
    fig, ax = plt.subplots(4, 1, figsize=(8, 8.5), sharex=True)
    def from_up(a):   # continuous, and 0 at the upright the run ends in
        a = np.unwrap(a) - np.pi / 2
        return a - 2 * np.pi * np.round(a[-1] / (2 * np.pi))

    ax[0].plot(t, from_up(s[:, 0]), label="θ1 − π/2 (link 1 from upright)")
    ax[0].plot(t, from_up(s[:, 0] + s[:, 2]), label="θ1 + θ2 − π/2 (link 2, absolute)")
    ax[0].axhspan(-alpha, alpha, color="g", alpha=0.1, label="the pumping interval ±α")
    ax[0].set_ylabel("rad")
    ax[0].legend(loc="lower right", fontsize=8)
    ax[1].plot(t, dfki.tip_height(s, params), color="k")
    ax[1].axhline(dfki.HEIGHT_FRACTION * (params.l1 + params.l2), color="r", ls="--", lw=1,
                  label="0.9·(l1 + l2): dfki's success height")
    ax[1].set_ylabel("tip height [m]")
    ax[1].legend(loc="lower right", fontsize=8)
    ax[2].plot(t, u, lw=0.8)
    ax[2].set_ylabel("τ1 [N·m]")
    codes = {n: i for i, n in enumerate(traj.mode_names)}
    ax[3].plot(t, [codes[n] for n in names], drawstyle="steps-post")
    ax[3].set_yticks(range(len(traj.mode_names)), traj.mode_names, fontsize=7)
    ax[3].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.set_xlim(0, 4)
    fig.suptitle("pendubot (dfki_c1) under the dfki rules: impulse controller, LQR catch "
                 "(first 4 s of 10)", fontsize=10)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=90)
    print("wrote", FIGURE)


if __name__ == "__main__":
    main()
