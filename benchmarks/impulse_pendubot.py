"""The impulse method on the pendubot under the dfki rules, better (issue 22): named variants of
the box's settings, each with its dfki criteria, score and robustness v2, and a seeded search
over the settings against the score and the robustness together (docs/generalization.md,
"Variants of the impulse method"; the choice in docs/decisions.md).

Run: ``python benchmarks/impulse_pendubot.py variants`` (each variant: its run and robustness
v2, about 15 s each warm) or ``python benchmarks/impulse_pendubot.py search [N] [K]`` (N seeded
candidates scored from one batch, the best K by score then checked for robustness; N = 400,
K = 24 by default: about 10 minutes on two shared cores once compiled), or
``python benchmarks/impulse_pendubot.py refine [N] [K]`` (stage 3: neighbours of the second
stage's pick; N = 200, K = 16). The shaped maneuvers (``profile``, issue 22's second pass):
``shaped [N] [K] --box`` (seeded draws over the box's settings), ``shaped_refine [N] [K] --box``
(neighbours of the best score), ``shaped_robust [N] [K]`` (neighbours of the row nearest the
target, more of them checked for robustness) and ``shaped_best [SEED]`` (the shaped rows the docs
name, as a box file would hold them). Against today's robustness v2 (dfki's pulses as torques):
``shaped_v2 [N] [K] [SPREAD]`` (neighbours of the shaped rows, robustness checked sweep by sweep
and dropped early), ``neighbourhood NAME [N] [SPREAD]`` (a named row's ±SPREAD % neighbours) and
``rig NAME`` (a named row under the measured rig and from 40 random starts). ``--box``: the
candidates change the box's settings of today rather than 0.2.x's.

Robustness v2 is :func:`dipc.dfki.robustness` with the benchmark's seed (20261217), as
``dipc benchmark --plant pendubot`` measures it. The pick (:func:`pick`, :func:`shippable`):
among the rows that dominate the box in score and robustness, the nearest the target
min(score/0.45, robustness/0.85), its six-figure values measured again and dominating too.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

import dipc
from dipc import dfki
from dipc.benchmark import SEED, records
from dipc.boxes import load
from dipc.runs import simulate_many_plant

TARGET = (0.45, 0.85)
#: the settings the rules' plant, rate and limit fix (the box's [sim])
RULES = dict(plant="pendubot", controller="impulse", control_rate=500.0, substeps=1, u_max=[6.0])
#: named variants: changes of the box's settings (each an impulse–momentum method)
VARIANTS = {
    "box (0.2.x settings)": {},
    # shaped rather than stepped: every input's rate limited inside the controller
    "shaped: slew 1000 N·m/s": {"slew": 1000.0},
    "shaped: slew 2000 N·m/s": {"slew": 2000.0},
    # the stop point predicted for the torque-limited brake (link 1 then stays in its interval)
    "brake_decel 60 rad/s²": {"brake_decel": 60.0},
    # fewer, larger maneuvers
    "fewer maneuvers: k1 3, α 0.5": {"k1": 3.0, "alpha": 0.5},
    # a catch earlier in the swing: the LQR takes over at a larger cost-to-go
    "earlier catch: level 10": {"catch_level": 10.0, "lost_level": 40.0},
    "earlier catch: level 20": {"catch_level": 20.0, "lost_level": 60.0},
    # a slower approach (it spends 2.7 of the input cost and 41 of the velocity cost)
    "gentler approach: w1 7, a1 25": {"approach_w1": 7.0, "approach_a1_max": 25.0},
    # against the two weakest sweeps: a brake that stays stable under more delay (ψ̈ = −k3·ψ̇
    # under d samples of delay: stable for k3/f < 2·sin(π/(2(2d+1))), k3 = 50: d ≤ 15), rates
    # low-passed and a coarser rest for the velocity noise
    "delay-tolerant brake: k3 50": {"k3": 50.0},
    "rates low-passed 5 ms": {"rate_filter": 0.005},
    "coarser rest: rest_tol 0.2": {"rest_tol": 0.2},
}


#: the dfki box's settings the variants and the search start from (those of 0.2.x, before the
#: search's pick replaced them)
OLD_BOX = {"k3": 100.0, "alpha": 0.43, "k1": 2.1, "phi_target": 0.0, "approach_w1": 10.7,
           "approach_a1_max": 45.0, "rest_tol": 0.1, "catch_level": 5.0, "r": [3.0]}


def box_settings() -> dict:
    """The settings a candidate's changes apply to: 0.2.x's box, or with ``--box`` the box's
    own settings today."""
    return dict(load("dfki").settings) if "--box" in sys.argv else dict(OLD_BOX)


def params():
    return dipc.plant("pendubot").preset(dfki.PRESET)


def scores(candidates: list[dict]) -> list[dict]:
    """The dfki criteria of one run from hanging per candidate (the box's settings updated by
    it), all in one batch: one controller per candidate, run in parallel."""
    pl, p = dipc.plant("pendubot"), params()
    base = box_settings()
    full = [{**base, **c} for c in candidates]
    keys = sorted({k for c in full for k in c})
    per = {k: [c.get(k, _default(k)) for c in full] for k in keys}
    r = simulate_many_plant(np.tile(pl.start, (len(full), 1)), 10.0, params=p, trajectories=1,
                            **RULES, **per)
    recs = records(r, _mode_names(), load("dfki"), "impulse", "pendubot")
    return [dfki.evaluate(tr, p) for tr in recs]


def _default(key):
    from dipc.controllers.impulse import ImpulseSettings

    return getattr(ImpulseSettings(), key)


def _mode_names():
    from dipc.controllers import _impulse_kernels as ik

    return ik.MODE_NAMES


def robustness(settings: dict, seed: int = SEED, sweeps=None) -> dict:
    return dfki.robustness(params=params(), seed=seed, sweeps=sweeps,
                           **{**box_settings(), **settings})


#: the sweeps in the order :func:`robustness_to` runs them: the short and weak first (delay 21
#: runs, torque response 21, perturbations 50), the 210-run sweeps after, torque noise (1.00 on
#: every shaped row measured) last
CHEAP_FIRST = ("delay", "torque_response", "perturbations", "model_parameters",
               "velocity_noise", "torque_noise")


def robustness_to(settings: dict, need: float = TARGET[1], seed: int = SEED, run=None) -> dict:
    """Robustness v2 (:func:`robustness`) one sweep at a time in :data:`CHEAP_FIRST` order,
    stopped as soon as the mean cannot reach ``need`` even if every sweep still to run scored
    1: then ``dropped`` is True and ``score`` that upper bound. Complete, it is the mean of the
    six sub-scores, as one :func:`robustness` call gives it (each sweep draws from ``seed``
    alone). ``run``: the one-sweep robustness (tests)."""
    run = run or (lambda s: robustness(settings, seed, [s]))
    out = {}
    for s in CHEAP_FIRST:
        out[s] = run(s)[s]
        bound = (sum(out.values()) + len(dfki.SWEEPS) - len(out)) / len(dfki.SWEEPS)
        if bound < need:
            return {**out, "score": bound, "dropped": True}
    return {**out, "score": float(np.mean([out[k] for k in dfki.SWEEPS])), "dropped": False}


def row(name: str, settings: dict, crit: dict, rob: dict | None) -> dict:
    out = {"name": name, "settings": settings, **{k: crit[k] for k in
           ("success", "swingup_time", "energy", "input_cost", "smoothness", "velocity_cost",
            "score")}}
    if crit["success"]:
        out["terms"] = dfki.score_terms(crit)
    if rob is not None:
        out["robustness"] = rob["score"]
        out["sweeps"] = {k: rob[k] for k in dfki.SWEEPS if k in rob}
        out["dropped"] = rob.get("dropped", False)
    return out


def objective(score: float, rob: float) -> float:
    """How near a (score, robustness) is to the target on its worse side: min of the ratios."""
    return min(score / TARGET[0], rob / TARGET[1])


def pick(rows: list[dict], box: dict) -> dict:
    """The row that replaces the box's settings: among the rows that dominate the box (score and
    robustness both at least the box's, one of them higher), the one nearest the target
    (:func:`objective`); the box itself when none does."""
    better = [r for r in rows if r["score"] >= box["score"] and r["robustness"] >= box["robustness"]
              and (r["score"], r["robustness"]) != (box["score"], box["robustness"])]
    return max(better, key=lambda r: objective(r["score"], r["robustness"])) if better else box


def show(r: dict) -> None:
    rob = f"{r['robustness']:.3f}" if "robustness" in r else "—"
    rob = f"≤{rob}" if r.get("dropped") else rob
    sw = " ".join(f"{k[:5]} {r['sweeps'][k]:.2f}" if r.get("dropped") else f"{r['sweeps'][k]:.2f}"
                  for k in dfki.SWEEPS if k in r.get("sweeps", {}))
    print(f"{r['name']:34s} score {r['score']:.4f} rob {rob} | t {r['swingup_time']:.3f} "
          f"E {r['energy']:.2f} cost {r['input_cost']:.2f} smooth {r['smoothness']:.4f} "
          f"vel {r['velocity_cost']:.1f} | {sw}", flush=True)


def variants(names=None) -> list[dict]:
    """Each of :data:`VARIANTS` (or those named): its run's criteria and its robustness v2."""
    chosen = {k: v for k, v in VARIANTS.items() if not names or k in names}
    out = []
    crits = scores(list(chosen.values()))
    for (name, s), c in zip(chosen.items(), crits, strict=True):
        rob = robustness(s) if c["success"] else None
        out.append(row(name, s, c, rob))
        show(out[-1])
    return out


#: the search space: (low, high, "log" | "lin" | choices)
SPACE = {"k3": [50.0, 100.0, 150.0, 250.0], "alpha": (0.2, 0.6, "lin"), "k1": (0.8, 5.0, "log"),
         "approach_w1": (5.0, 14.0, "lin"), "approach_a1_max": (15.0, 60.0, "lin"),
         "phi_target": (-0.6, 0.6, "lin"), "rest_tol": (0.05, 0.3, "log"),
         "catch_level": (3.0, 20.0, "log"), "brake_at_peak": [True, False],
         "r": [[1.0], [3.0], [10.0]], "slew": [0.0, 0.0, 1000.0, 2000.0, 4000.0]}


def draw(rng: np.random.Generator) -> dict:
    c = {}
    for k, v in SPACE.items():
        if isinstance(v, list):
            c[k] = v[int(rng.integers(len(v)))]
        elif v[2] == "log":
            c[k] = float(math.exp(rng.uniform(math.log(v[0]), math.log(v[1]))))
        else:
            c[k] = float(rng.uniform(v[0], v[1]))
    c["lost_level"] = 4.0 * c["catch_level"]
    return c


def six_figures(settings: dict) -> dict:
    return {k: float(f"{v:.6g}") if isinstance(v, float) else v for k, v in settings.items()}


def shippable(rows: list[dict], box: dict) -> dict:
    """:func:`pick` on the values a box file holds: the pick's settings to six figures, measured
    again; when they no longer dominate the box, the next pick of the rest."""
    rows = list(rows)
    while True:
        best = pick(rows, box)
        if best is box:
            return box
        s6 = six_figures(best["settings"])
        r6 = row(best["name"] + " (six figures)", s6, scores([s6])[0], robustness(s6))
        show(r6)
        if pick([r6], box) is r6:
            return r6
        rows.remove(best)


def perturb(rng: np.random.Generator, c: dict, spread: float = 0.1) -> dict:
    """A neighbour of candidate ``c``: each real setting × U(1 − spread, 1 + spread) (kept in
    the search space), the choices kept."""
    out = dict(c)
    for k, v in SPACE.items():
        if not isinstance(v, list) and k in c:
            out[k] = float(np.clip(c[k] * rng.uniform(1 - spread, 1 + spread), v[0], v[1]))
    out["lost_level"] = 4.0 * out["catch_level"]
    return out


def evaluate_best(cands: list[dict], k: int, tag: str) -> list[dict]:
    """Score every candidate (one batch), then robustness v2 for the best ``k`` by score."""
    crits = scores(cands)
    order = sorted(range(len(cands)), key=lambda i: -crits[i]["score"])[:k]
    out = []
    for i in order:
        out.append(row(f"{tag} #{i}", cands[i], crits[i], robustness(cands[i])))
        show(out[-1])
    return out


def search(n: int = 400, k: int = 24, seed: int = 22) -> list[dict]:
    """Stage 1: ``n`` seeded draws of :data:`SPACE`; stage 2: ``n``/2 neighbours (±10 %) of the
    three stage-1 rows nearest the target; the pick (:func:`pick`) against the box's run."""
    rng = np.random.default_rng(seed)
    first = evaluate_best([draw(rng) for _ in range(n)], k, "search")
    top = sorted(first, key=lambda r: -objective(r["score"], r["robustness"]))[:3]
    second = evaluate_best([perturb(rng, top[i % 3]["settings"]) for i in range(n // 2)], k,
                           "refine")
    box = row("box", {}, scores([{}])[0], robustness({}))
    best = shippable(first + second, box)
    print("pick:", best["name"], json.dumps(best["settings"]))
    return first + second


#: the second stage's pick (``search 400 16``: refine #194) at six figures, the box's settings
#: until the third stage (:func:`refine_box`) replaced them
STAGE2_PICK = {"k3": 150.0, "alpha": 0.287306, "k1": 1.43451, "phi_target": -0.306459,
               "approach_w1": 10.5279, "approach_a1_max": 24.0761, "rest_tol": 0.124692,
               "catch_level": 5.79356, "lost_level": 23.1742, "brake_at_peak": True,
               "slew": 4000.0, "r": [3.0]}


def refine_box(n: int = 200, k: int = 16, seed: int = 23) -> list[dict]:
    """Stage 3: ``n`` neighbours (±10 %) of :data:`STAGE2_PICK`, half of them with the
    swing-up's rates low-passed (``rate_filter`` 2 or 5 ms: the velocity-noise sweep), scored,
    the best ``k`` checked; the pick (:func:`shippable`) against that second-stage pick."""
    rng = np.random.default_rng(seed)
    shipped = dict(STAGE2_PICK)
    cands = []
    for i in range(n):
        c = perturb(rng, {**shipped, "r": list(shipped["r"])})
        c["rate_filter"] = (0.0, 0.002, 0.0, 0.005)[i % 4]
        cands.append(c)
    rows = evaluate_best(cands, k, "box ±10 %")
    box = row("box", shipped, scores([shipped])[0], robustness(shipped))
    show(box)
    best = shippable(rows, box)
    print("pick:", best["name"], json.dumps(best["settings"]))
    return rows


#: the search space of the shaped maneuvers (``profile`` quintic or cycloid: rest-to-rest
#: motions of link 1 to the interval's edge in ``profile_time``), about the box since 0.3
SHAPED_SPACE = {"profile": ["quintic", "cycloid"], "profile_time": (0.25, 0.6, "lin"),
                "alpha": (0.25, 0.6, "lin"), "k1": (0.8, 5.0, "log"),
                "approach_w1": (5.0, 14.0, "lin"), "approach_a1_max": (15.0, 60.0, "lin"),
                "phi_target": (-0.6, 0.6, "lin"), "rest_tol": (0.02, 0.3, "log"),
                "catch_level": (3.0, 20.0, "log"), "energy_tol": (0.005, 0.1, "log"),
                "r": [[1.0], [3.0], [10.0]]}


def shaped(n: int = 400, k: int = 16, seed: int = 24) -> list[dict]:
    """The shaped maneuvers: ``n`` seeded draws of :data:`SHAPED_SPACE` over the box's
    settings (``slew`` 0: the profile shapes the torque), then ``n``/2 neighbours (±10 %) of
    the three nearest the target; each stage's best ``k`` by score checked for robustness."""
    global SPACE
    rng = np.random.default_rng(seed)
    space, SPACE = SPACE, SHAPED_SPACE
    try:
        cands = [{**draw(rng), "slew": 0.0} for _ in range(n)]
        first = evaluate_best(cands, k, "shaped")
        top = sorted(first, key=lambda r: -objective(r["score"], r["robustness"]))[:3]
        second = evaluate_best([perturb(rng, top[i % 3]["settings"]) for i in range(n // 2)],
                               k, "shaped ±10 %")
    finally:
        SPACE = space
    return first + second


#: the shaped search's best score (``shaped 400 16 --box``: shaped #94)
SHAPED_PICK = {"profile": "quintic", "profile_time": 0.278669, "alpha": 0.410431,
               "k1": 4.75364, "approach_w1": 9.63149, "approach_a1_max": 17.1214,
               "phi_target": 0.175425, "rest_tol": 0.0473817, "catch_level": 10.8299,
               "energy_tol": 0.0197586, "r": [10.0], "lost_level": 43.3198, "slew": 0.0}


#: the shaped row nearest the target (``shaped_refine``: #197, with k3 50): score 0.4730,
#: robustness v2 0.803 at the benchmark's seed by the code of issue 22's second pass
SHAPED_BEST = {"profile": "quintic", "profile_time": 0.280385, "alpha": 0.365778,
               "k1": 4.50617, "approach_w1": 10.6072, "approach_a1_max": 18.1928,
               "phi_target": 0.149359, "rest_tol": 0.0412247, "catch_level": 11.157,
               "energy_tol": 0.0215115, "r": [10.0], "lost_level": 44.628, "slew": 0.0,
               "k3": 50.0}


#: ``shaped_robust 200 40 --box`` #113 at six figures: the one shaped row that dominates the
#: box (score 0.4100 against 0.3890, robustness v2 0.837 against 0.834 at the benchmark's
#: seed; 0.848, 0.840, 0.823 at seeds 0, 1, 2): the candidate for the box
SHAPED_CANDIDATE = {"profile": "quintic", "profile_time": 0.25, "alpha": 0.414981,
                    "k1": 4.61673, "approach_w1": 9.49805, "approach_a1_max": 19.9118,
                    "phi_target": 0.145025, "rest_tol": 0.0390743, "catch_level": 10.7364,
                    "energy_tol": 0.024095, "r": [10.0], "lost_level": 42.9456, "slew": 0.0,
                    "k3": 70.0}


def shaped_refine(n: int = 200, k: int = 10, seed: int = 25) -> list[dict]:
    """Neighbours (±15 %) of :data:`SHAPED_PICK`, a swing-up after a lost catch by the paper's
    stepped maneuvers (``reswing_profile`` 'step', the default), the best ``k`` by score
    checked for robustness."""
    global SPACE
    rng = np.random.default_rng(seed)
    space, SPACE = SPACE, SHAPED_SPACE
    try:
        cands = [perturb(rng, SHAPED_PICK, 0.15) for _ in range(n)]
    finally:
        SPACE = space
    return evaluate_best([SHAPED_PICK] + cands, k, "shaped pick ±15 %")


def shaped_robust(n: int = 200, k: int = 40, seed: int = 26) -> list[dict]:
    """Against the score and the robustness together: ``n`` neighbours (±15 %) of
    :data:`SHAPED_BEST`, k3 drawn from 40, 50, 70, scored; the ``k`` best by score checked for
    robustness; the rows printed by their nearness to the target."""
    global SPACE
    rng = np.random.default_rng(seed)
    space, SPACE = SPACE, SHAPED_SPACE
    try:
        cands = [{**perturb(rng, SHAPED_BEST, 0.15), "k3": (40.0, 50.0, 70.0)[i % 3]}
                 for i in range(n)]
    finally:
        SPACE = space
    rows = evaluate_best(cands, k, "shaped best ±15 %")
    print("nearest the target:")
    for r in sorted(rows, key=lambda r: -objective(r["score"], r["robustness"]))[:5]:
        show(r)
    return rows


def shaped_best(seed: int = SEED) -> list[dict]:
    """:data:`SHAPED_PICK`, :data:`SHAPED_BEST`, :data:`SHAPED_CANDIDATE`, :data:`SHAPED_V2`
    and :data:`SHAPED_V2_ALT` as the box file would hold them: each run's criteria and
    robustness v2 (its noise and perturbations drawn from ``seed``)."""
    rows = [("shaped: the search's best score", SHAPED_PICK),
            ("shaped: the row nearest the target", SHAPED_BEST),
            ("shaped: the candidate for the box", SHAPED_CANDIDATE),
            ("shaped v2: the target met", SHAPED_V2),
            ("shaped v2: the other row at the target", SHAPED_V2_ALT)]
    crits = scores([c for _, c in rows])
    out = [row(n, c, k, robustness(c, seed)) for (n, c), k in zip(rows, crits, strict=True)]
    for r in out:
        show(r)
    return out


#: ``shaped_v2 900 80 20`` #697 (a neighbour of SHAPED_CANDIDATE, α 0.365 against 0.415) at
#: six figures: score 0.4803, robustness v2 0.8645 at the benchmark's seed (0.869, 0.868, 0.858
#: at seeds 0, 1, 2): the target met; the approach ends at 0.84 s, two maneuvers of 0.25 s,
#: caught in the third at 1.39 s
SHAPED_V2 = {"profile": "quintic", "profile_time": 0.25, "alpha": 0.36517, "k1": 4.75033,
             "approach_w1": 10.0229, "approach_a1_max": 22.0281, "phi_target": 0.167392,
             "rest_tol": 0.034673, "catch_level": 11.1547, "energy_tol": 0.023567, "r": [10.0],
             "lost_level": 44.6189, "slew": 0.0, "k3": 70.0}
#: ``shaped_v2 900 80 20`` #318 (a neighbour of SHAPED_BEST) at six figures: score 0.4800,
#: robustness v2 0.858 (0.874, 0.866, 0.864 at seeds 0, 1, 2): the other row at the target;
#: the approach ends at 1.13 s, two maneuvers of 0.27 s, caught in the third at 2.00 s
SHAPED_V2_ALT = {"profile": "quintic", "profile_time": 0.272008, "alpha": 0.423808, "k1": 5.0,
                 "approach_w1": 9.23371, "approach_a1_max": 21.3369, "phi_target": 0.165849,
                 "rest_tol": 0.044163, "catch_level": 12.5477, "energy_tol": 0.0205199,
                 "r": [10.0], "lost_level": 50.1909, "slew": 0.0, "k3": 50.0}


#: the rows :func:`shaped_v2` searches about (the shaped rows the docs name)
SHAPED_ANCHORS = {"SHAPED_BEST": SHAPED_BEST, "SHAPED_CANDIDATE": SHAPED_CANDIDATE,
                  "SHAPED_PICK": SHAPED_PICK}


def shaped_v2(n: int = 180, k: int = 24, spread: int = 15, seed: int = 27,
              floor: float = 0.44) -> list[dict]:
    """The shaped family against today's robustness v2 (dfki's pulses as torques): the three
    anchors (:data:`SHAPED_ANCHORS`) and ``n`` neighbours (± ``spread`` %, a third about each,
    k3 drawn from 40, 50, 70, 100), scored from one batch; of the rows scoring at least
    ``floor``, ``k`` checked by :func:`robustness_to`: those at or above the target's 0.45
    first, nearest it first (a score above it was bought with robustness so far); the rows
    printed by their nearness to the target (:func:`objective`), the complete ones only."""
    global SPACE
    rng = np.random.default_rng(seed)
    anchors = list(SHAPED_ANCHORS.values())
    space, SPACE = SPACE, SHAPED_SPACE
    try:
        cands = anchors + [{**perturb(rng, anchors[i % 3], spread / 100),
                            "k3": (40.0, 50.0, 70.0, 100.0)[int(rng.integers(4))]}
                           for i in range(n)]
    finally:
        SPACE = space
    crits = scores(cands)
    names = list(SHAPED_ANCHORS) + [f"shaped v2 #{i}" for i in range(n)]
    good = [i for i in range(len(cands)) if crits[i]["success"] and crits[i]["score"] >= floor]
    print(f"{len(good)} of {len(cands)} score ≥ {floor}", flush=True)
    out = []
    near = sorted(good, key=lambda i: (crits[i]["score"] < TARGET[0],
                                       abs(crits[i]["score"] - TARGET[0])))
    for i in near[:k]:
        out.append(row(names[i], cands[i], crits[i], robustness_to(cands[i])))
        show(out[-1])
    print("nearest the target:")
    done = [r for r in out if not r["dropped"]]
    for r in sorted(done, key=lambda r: -objective(r["score"], r["robustness"]))[:5]:
        show(r)
    return out


def neighbourhood(name: str, n: int = 20, spread: int = 2, seed: int = 28) -> list[dict]:
    """How much of a named row's (score, robustness v2) is its exact values: ``n`` neighbours
    (each real setting × U(1 ∓ ``spread`` %), k3 and the choices kept), each scored and checked
    in full; the share at the target printed."""
    global SPACE
    rng = np.random.default_rng(seed)
    space, SPACE = SPACE, SHAPED_SPACE
    try:
        cands = [perturb(rng, globals()[name], spread / 100) for _ in range(n)]
    finally:
        SPACE = space
    out = [row(f"{name} ±{spread} % #{i}", c, k, robustness(c) if k["success"] else None)
           for i, (c, k) in enumerate(zip(cands, scores(cands), strict=True))]
    for r in out:
        show(r)
    hit = [r for r in out if "robustness" in r and objective(r["score"], r["robustness"]) >= 1]
    print(f"{len(hit)} of {n} at the target (score ≥ 0.45, robustness v2 ≥ 0.85)")
    return out


def rig_check(name: str) -> dict:
    """A named row (a constant of this module, e.g. ``SHAPED_CANDIDATE``) where robustness v2
    does not look, as docs/generalization.md checks the box: the impulse run from hanging in
    each condition of benchmarks/identified_pendubot.py (the measured rig, the identified
    plant) with the box's settings changed by the row, and the balanced share of 40 random
    starts at rest on ``dfki_c1`` (benchmarks/friction_joint2.py's ``pendubot``)."""
    import friction_joint2
    import identified_pendubot as ip

    settings = {**box_settings(), **globals()[name]}
    out = {}
    for cond, (model, plant, rig) in ip.conditions(ip.identified()).items():
        c, ok = ip.run("impulse", "hanging", model, plant, rig, settings)
        out[cond] = {**{k: c[k] for k in ("success", "swingup_time", "energy", "input_cost",
                                          "smoothness", "velocity_cost", "score")}, "loop": ok}
        print(f"{name} {cond}: " + json.dumps(out[cond], default=float), flush=True)
    ok = friction_joint2.pendubot(False, preset="dfki_c1", settings=settings)
    out["random starts, dfki_c1"] = f"{int(ok.sum())}/{ok.size}"
    print(f"{name} 40 random starts at rest, dfki_c1: {int(ok.sum())}/{ok.size} balanced")
    return out


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "variants"
    if what in ("search", "refine", "shaped", "shaped_refine", "shaped_robust", "shaped_v2"):
        a = [int(v) for v in sys.argv[2:5 if what == "shaped_v2" else 4] if not v.startswith("--")]
        res = {"search": search, "refine": refine_box, "shaped": shaped,
               "shaped_refine": shaped_refine, "shaped_robust": shaped_robust,
               "shaped_v2": shaped_v2}[what](*a)
    elif what == "neighbourhood":
        res = neighbourhood(sys.argv[2], *[int(v) for v in sys.argv[3:5] if not v.startswith("--")])
    elif what == "rig":
        res = rig_check(sys.argv[2])
    elif what == "shaped_best":
        res = shaped_best(*[int(v) for v in sys.argv[2:3] if not v.startswith("--")])
    else:
        res = variants()
    if "--json" in sys.argv:
        print(json.dumps(res, default=float))
