"""The triple pendulum on a cart under ``impulse`` (docs/generalization.md, "The triple
pendulum"): the run from all links hanging and from the top-link-hanging equilibrium (links 1
and 2 upright, link 3 hanging), 200 seeded random starts on the compiled batch path, the batch
speed, and the figure ``docs/img/triple_impulse.png``.

Run: ``python benchmarks/triple.py`` (a few minutes on two cores once compiled; ``--no-figure``
skips the drawing, ``--runs N`` changes the number of random starts).

The random starts are the DIPC benchmark's (``dipc.benchmark.start_set`` on the default box:
θ1 uniform over a full turn about upright, θ2 uniform in [−π, π), at rest, the cart at 0)
adapted to the triple: θ3 uniform in [−π, π) as θ2, every rate 0, drawn from
``numpy.random.default_rng(SEED)`` in the order θ1, θ2, θ3 (one array of n each).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

FIGURE = Path(__file__).resolve().parents[1] / "docs" / "img" / "triple_impulse.png"
#: the seed of the random starts (the DIPC benchmark's, dipc.benchmark.SEED)
SEED = 20261217
#: the controller's settings for the triple (the gentler approach of the tested run from hanging)
SETTINGS = {"approach_w1": 4.0, "approach_w_hold": 2.0}
RATE = 1000.0
DURATION = 20.0
#: the top-link-hanging equilibrium: links 1 and 2 upright, link 3 hanging from link 2's tip
TOP_LINK_HANGING = (0.0, 0.0, 0.5 * math.pi, 0.0, 0.0, 0.0, math.pi, 0.0)
#: the modes in which link 1 and the cart are held (the pumping phase)
PUMP_MODES = ("hold", "drive_ccw", "drive_cw", "brake", "coast", "drain_ccw", "drain_cw")


def random_starts(n: int = 200, seed: int = SEED) -> np.ndarray:
    """(n, 8) seeded random starts at rest (see the module's text)."""
    rng = np.random.default_rng(seed)
    th1 = rng.uniform(-0.5 * math.pi, 1.5 * math.pi, size=n)
    th2 = rng.uniform(-math.pi, math.pi, size=n)
    th3 = rng.uniform(-math.pi, math.pi, size=n)
    out = np.zeros((n, 8))
    out[:, 2], out[:, 4], out[:, 6] = th1, th2, th3
    return out


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def run(start, duration: float = 12.0):
    """One run of the ideal box at 1 kHz from ``start`` (the Python face: modes recorded)."""
    import dipc
    from dipc.runs import RunSettings, simulate_plant

    pl = dipc.plant("triple")
    return simulate_plant(pl, "impulse", np.asarray(start, float), duration,
                          settings=RunSettings(control_rate=RATE), controller_settings_=SETTINGS)


def summary(tr) -> dict:
    """Peaks of each input, cart travel, link 1's deviation from upright while pumping, catch."""
    m = tr.scenario["metrics"]
    modes = np.array(tr.mode_names)[tr.modes]
    pump = np.isin(modes, PUMP_MODES)
    s = tr.states
    out = {"success": bool(m["success"]), "t_catch": float(m["t_catch"]),
           "t_pump_end": float(m.get("swing_t_pump_end", math.nan)),
           "maneuvers": int(m.get("swing_maneuvers", 0)),
           "peak_u": [float(v) for v in np.max(np.abs(tr.inputs), axis=0)],
           "cart_travel": float(np.max(np.abs(s[:, 0]))),
           "cart_travel_pumping": float(np.max(np.abs(s[pump, 0]))) if pump.any() else 0.0,
           "link1_dev_pumping": float(np.max(np.abs(wrap(s[pump, 2] - 0.5 * math.pi))))
           if pump.any() else 0.0,
           "final": [float(v) for v in s[-1]]}
    return out


def batch(starts, duration: float = DURATION, threads=None, settings=None):
    """The batch of ``starts``; ``settings`` the controller's (default: :data:`SETTINGS`; ``{}``
    its defaults, what ``dipc simulate --plant triple`` runs)."""
    from dipc.runs import simulate_many_plant

    kw = SETTINGS if settings is None else settings
    return simulate_many_plant(starts, duration, plant="triple", controller="impulse",
                               control_rate=RATE, threads=threads, **kw)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    n = int(argv[argv.index("--runs") + 1]) if "--runs" in argv else 200
    import dipc

    pl = dipc.plant("triple")
    runs = {}
    for name, start in (("hanging", pl.start), ("top_link_hanging", TOP_LINK_HANGING)):
        tr = run(start)
        runs[name] = tr
        print(f"{name}: {summary(tr)}")
    starts = random_starts(n)
    batch(starts[:2], 1.0)    # compile (not timed)
    t0 = time.perf_counter()
    r = batch(starts)
    dt = time.perf_counter() - t0
    ok = np.asarray(r["success"], dtype=bool)
    print(f"random starts (seed {SEED}): {ok.sum()} of {n} balanced at {DURATION:g} s "
          f"({100 * ok.mean():.1f} %); {n} runs in {dt:.1f} s, {n / dt:.1f} runs/s")
    for i in np.flatnonzero(~ok):
        print(f"  failed: start {i} {np.round(starts[i, 2::2], 3).tolist()} "
              f"stop {r['stop_reason'][i]} t_catch {r['t_catch'][i]:.3f} "
              f"final {np.round(r['final_state'][i], 3).tolist()}")
    rd = batch(starts, settings={})
    okd = np.asarray(rd["success"], dtype=bool)
    print(f"random starts, the controller's default settings: {okd.sum()} of {n} balanced at "
          f"{DURATION:g} s, caught by {np.nanmax(rd['t_catch']):.2f} s "
          f"(median {np.nanmedian(rd['t_catch']):.2f} s)")
    if "--no-figure" not in argv:
        figure(runs["hanging"], runs["top_link_hanging"])
    return 0


def figure(tr_a, tr_b) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 2, figsize=(10, 7.5), sharex="col")
    for col, (tr, title) in enumerate(((tr_a, "from all links hanging"),
                                       (tr_b, "from links 1, 2 upright, link 3 hanging"))):
        t, s, u = tr.t, tr.states, tr.inputs
        a = ax[0, col]
        a.plot(t, s[:, 0], label="x [m]")
        for i, lab in ((2, "θ1 − π/2"), (4, "θ2"), (6, "θ3")):
            v = np.unwrap(s[:, i]) - (0.5 * math.pi if i == 2 else 0.0)
            a.plot(t, v - 2 * math.pi * np.round(v[-1] / (2 * math.pi)), label=f"{lab} [rad]")
        a.set_title(title, fontsize=10)
        a.legend(loc="upper right", fontsize=7, ncol=2)
        a.set_ylabel("positions (angles: whole\nturns off, ending at 0)", fontsize=8)
        b = ax[1, col]
        for i, lab in ((1, "dx/dt [m/s]"), (3, "dθ1/dt"), (5, "dθ2/dt"), (7, "dθ3/dt [rad/s]")):
            b.plot(t, s[:, i], lw=0.8, label=lab)
        b.legend(loc="upper right", fontsize=7, ncol=2)
        b.set_ylabel("rates")
        c = ax[2, col]
        for i, lab in enumerate(("u1 cart [N]", "u2 joint 1 [N·m]", "u3 joint 2 [N·m]")):
            c.plot(t, u[:, i], lw=0.8, label=lab)
        c.set_yscale("symlog", linthresh=1.0)
        c.legend(loc="upper right", fontsize=7)
        c.set_ylabel("inputs (symlog)")
        c.set_xlabel("t [s]")
        t_c = tr.scenario["metrics"]["t_catch"]
        for a_ in ax[:, col]:
            a_.grid(alpha=0.3)
            if math.isfinite(t_c):
                a_.axvline(t_c, color="k", ls=":", lw=1)
    fig.suptitle("triple pendulum on a cart under impulse (ideal box, 1 kHz, inputs unlimited); "
                 "dotted: the LQR's catch", fontsize=10)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=80)
    print("wrote", FIGURE)


if __name__ == "__main__":
    raise SystemExit(main())
