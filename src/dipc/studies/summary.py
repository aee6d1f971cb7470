"""The end of a study: ``report.md``, ``summary.json`` and figures (matplotlib, Agg canvas).

For a sweep study: success rate overall and per sweep; success against each sampled axis; heat
maps of the success rate over two axes; distributions of swing-up time, peaks and travel; and,
when the study file asks for them in ``[summary]``, a ranking of configurations (``group_by``,
with ``maximize`` for "the largest α that still succeeds") and a robustness score table
(``scores = true``: success rate per sweep, as in the double_pendulum benchmark's robustness
criteria). For a region-of-attraction study: the confirmed level of each variant and the success
rate at each level tried.

No pyplot: figures are drawn on ``matplotlib.figure.Figure`` with the Agg canvas, so nothing
global (the backend of an interactive session) is changed.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np

from ..analysis.metrics import to_jsonable
from ..core.registry import plant
from .runner import OUTCOMES, outcomes
from .store import META_VERSIONS, remove_written, save_figure, version, write_text_atomic

MAX_LEVELS = 25   # an axis with more distinct values than this is binned
BINS = 12


def _figure(w: float, h: float, panels: int = 1, per_row: int = 1):
    """(figure, rows, columns): ``panels`` panels of ``w`` × ``h`` inches, ``per_row`` a row."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    nc = min(per_row, panels)
    nr = (panels + nc - 1) // nc
    fig = Figure(figsize=(w * nc, h * nr), dpi=110)
    FigureCanvasAgg(fig)
    return fig, nr, nc


def _save(fig, path: Path) -> str:
    return save_figure(fig, path, bbox_inches="tight")


def _label(axis: str, axes: dict, rel: bool = False) -> str:
    if axis in axes:
        return axes[axis].label(rel)
    return f"{axis} change [%]" if rel else axis


def _symbol(axis: str, axes: dict) -> str:
    return (axes[axis].symbol or axis) if axis in axes else axis


def _x_of(cols: dict, axis: str, sel) -> tuple[np.ndarray, bool]:
    """The coordinate to plot an axis on: its relative change (%) when it was varied that way."""
    if axis + "_rel" in cols:
        return 100.0 * cols[axis + "_rel"][sel], True
    return cols[axis][sel], False


def _levels(x: np.ndarray):
    """(keys per run, sorted level values, labels): exact values, or quantile bins."""
    if x.dtype.kind in "OUSb":
        vals = sorted(set(x.tolist()), key=str)
        return np.array([vals.index(v) for v in x.tolist()]), vals, [str(v) for v in vals]
    xf = x.astype(float)
    uniq = np.unique(xf[~np.isnan(xf)])   # an axis value inf (no limit) is a level of its own
    if len(uniq) <= MAX_LEVELS:
        return np.searchsorted(uniq, xf), list(uniq), [f"{v:.4g}" for v in uniq]
    edges = np.unique(np.quantile(xf, np.linspace(0, 1, BINS + 1)))
    idx = np.clip(np.searchsorted(edges, xf, side="right") - 1, 0, len(edges) - 2)
    mids = 0.5 * (edges[:-1] + edges[1:])
    return idx, list(mids), [f"{v:.3g}" for v in mids]


def success_by(x: np.ndarray, success: np.ndarray):
    """(level values, labels, success rate, count) of success grouped by the levels of x."""
    idx, vals, labels = _levels(x)
    k = len(vals)
    cnt = np.bincount(idx, minlength=k)
    ok = np.bincount(idx, weights=success.astype(float), minlength=k)
    with np.errstate(invalid="ignore", divide="ignore"):
        return vals, labels, ok / cnt, cnt


def _pct(v) -> str:
    return "–" if v is None or not np.isfinite(v) else f"{100.0 * v:.1f} %"


def _num(v, fmt="{:.3g}") -> str:
    return "–" if v is None or not np.isfinite(v) else fmt.format(v)


def _pctl(a, q=None):
    """The q-th percentile of the finite values of ``a`` (q None: their median); nan if none."""
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    if not a.size:
        return float("nan")
    return float(np.median(a) if q is None else np.percentile(a, q))


def _varied(spec, sw, with_starts: bool = True) -> list[str]:
    """The axes the sweep ``sw`` varies (``with_starts``: and the [starts] ones it crosses)."""
    out = [a.name for a in sw.axes]
    if with_starts and spec.starts is not None and sw.use_starts:
        out += [a.name for a in spec.starts.axes if a.name not in out]
    return out


def write_report(out, spec, table) -> dict:
    """report.md, summary.json and figures/ for a sweep study; returns the summary dict."""
    out = Path(out)
    figs = out / "figures"
    remove_written(out, "figures/")  # the figures of an earlier report, and only those
    cols = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    succ = cols["success"].astype(bool)
    n = len(succ)
    summ: dict = {"name": spec.name, "study_hash": spec.hash, "dipc_version": version(),
                  "runs": n, "success_rate": float(succ.mean()) if n else float("nan"),
                  "sweeps": {}}
    lines = _head("Study", spec, table, summ) + [
        f"- runs: {n}, duration {spec.duration:g} s each, seed {spec.seed}",
        f"- success overall: **{_pct(summ['success_rate'])}**", ""]
    outc = _outcome(cols)
    if outc is not None:
        counts = summ["outcomes"] = {o: int(np.sum(outc == o)) for o in OUTCOMES}
        lines += ["- outcomes: " + ", ".join(f"{o} {counts[o]}" for o in OUTCOMES)
                  + (f" (caught by the LQR but not yet inside the success tolerances when the "
                     f"{spec.duration:g} s ran out: a longer duration may settle them)"
                     if counts[OUTCOMES[1]] else ""), ""]
    if "stop_reason" in cols:
        reasons, counts = np.unique(cols["stop_reason"].astype(str), return_counts=True)
        lines += ["- stop reasons: " + ", ".join(f"{r} {c}" for r, c in zip(reasons, counts, strict=True)), ""]
    lines += _sweep_table(spec, cols, succ, outc, summ) + [""]
    if spec.summary.get("scores"):
        lines += _scores(spec, cols, succ, figs, summ)
    if spec.summary.get("group_by"):   # each sweep that varies a group_by axis
        gb = set(spec.summary["group_by"])
        use = [sw.name for sw in spec.sweeps if set(_varied(spec, sw)) & gb]
        summ["ranking"], summ["maximize"], summ["best_per_value"] = {}, {}, {}
        for name in use:
            lines += _ranking(spec, cols, succ, summ, name, len(use) > 1)
    # success against each axis: each sweep against its own axes (the score figure has them
    # already), the shared starts against all runs
    panels = [] if spec.summary.get("scores") else [
        (sw.name, a) for sw in spec.sweeps for a in _varied(spec, sw, with_starts=False)]
    if spec.starts is not None:
        panels += [(None, a.name) for a in spec.starts.axes]
    if panels:
        fname = _success_panels(spec, cols, succ, panels[:24], figs / "success_vs_axes.png")
        lines += ["## Success against each axis", "", f"![success vs axes](figures/{fname})", ""]
    lines += _heatmaps(spec, cols, succ, figs)
    fname = _distributions(spec, cols, succ, figs / "distributions.png")
    if fname:
        lines += ["## Distributions", "", f"![distributions](figures/{fname})", ""]
    return _write(out, lines, summ)


def _head(title: str, spec, table, summ: dict) -> list[str]:
    """A report's first lines: its title, the study's description, the study file's line; with
    ' (rows computed by dipc A, B)' when other versions computed some rows (reused with
    allow_other_version), the versions also into the summary."""
    lines = [f"# {title}: {spec.summary.get('title', spec.name)}", ""]
    if spec.description:
        lines += [spec.description.strip(), ""]
    raw = (table.schema.metadata or {}).get(META_VERSIONS)
    versions = raw.decode().split(",") if raw else [version()]
    others = ""
    if not set(versions) <= {version()}:
        summ["dipc_versions"] = versions
        others = f" (rows computed by dipc {', '.join(versions)})"
    return lines + [f"- study file: `{spec.source}` (hash `{spec.short_hash}`), dipc {version()}"
                    + others]


def _write(out: Path, lines: list[str], summ: dict) -> dict:
    write_text_atomic(out / "report.md", "\n".join(lines) + "\n")
    write_text_atomic(out / "summary.json", json.dumps(to_jsonable(summ), indent=2) + "\n")
    return summ


def _heatmaps(spec, cols, succ, figs) -> list[str]:
    """The success-rate maps: the pairs of axes the summary asks for (else each sweep's first
    two varied axes), one map per sweep that varies both."""
    pairs = [tuple(p) for p in spec.summary.get("heatmaps", [])]
    if not pairs:
        varied = [_varied(spec, sw, with_starts=False) for sw in spec.sweeps]
        pairs = list(dict.fromkeys((v[0], v[1]) for v in varied if len(v) >= 2))[:4]
    maps = [(sw.name, a, b) for a, b in pairs for sw in spec.sweeps
            if {a, b} <= set(_varied(spec, sw))][:12]
    lines = ["## Success-rate maps", ""] if maps else []
    many = len({m[0] for m in maps}) > 1
    for name, a, b in maps:
        stem = f"heatmap_{re.sub(r'[^A-Za-z0-9_.-]+', '-', name)}_" if many else "heatmap_"
        fname = _heatmap(cols, succ, a, b, figs / f"{stem}{a}_{b}.png",
                         cols["sweep"].astype(str) == name, name if many else None, spec.axes.axes)
        if fname:
            lines += [f"![{a} × {b}{' — ' + name if many else ''}](figures/{fname})", ""]
    return lines


def _sweep_table(spec, cols, succ, outc, summ) -> list[str]:
    """The per-sweep table (its rows also into ``summ``): runs, success, caught but not settled,
    the median catch time (the paper's pair: t_balance), the 95th percentile of each input's
    peak (units from the plant) and, for the paper's pair, the median cart travel."""
    pl = plant(spec.axes.plant)
    paper = spec.paper_pair
    t_key = "t_balance" if paper else "t_catch"
    heads = [f"p95 max abs {u} [{unit}]" for u, unit in zip(pl.inputs.names, pl.inputs.units, strict=True)]
    heads += ["median max abs x [m]"] if paper else []
    title = "## Sweeps" if paper else f"## Sweeps ({pl.name} under {spec.axes.controller})"
    lines = [title, "", f"| sweep | runs | success | caught, not settled | median {t_key} [s] | "
             + " | ".join(heads) + " |", "|---|---:|---:|---:|---:|" + "---:|" * len(heads)]
    for sw in spec.sweeps:
        sel = cols["sweep"].astype(str) == sw.name
        s = succ[sel]
        row = {"runs": int(sel.sum()), "success_rate": float(s.mean()) if s.size else float("nan")}
        row["not_settled_rate"] = (float(np.mean(outc[sel] == OUTCOMES[1]))
                                   if outc is not None and s.size else float("nan"))
        row[f"median_{t_key}"] = _pctl(cols[t_key][sel][s] if t_key in cols else [])
        for u in pl.inputs.names:
            k = f"max_abs_{u}"
            row[f"p95_{u}"] = _pctl(cols[k][sel] if k in cols else [], 95)
        if paper:
            row["median_x"] = _pctl(cols["max_abs_x"][sel] if "max_abs_x" in cols else [])
        summ["sweeps"][sw.name] = row
        peaks = [f"p95_{u}" for u in pl.inputs.names] + (["median_x"] if paper else [])
        lines.append(f"| {sw.name} | {row['runs']} | {_pct(row['success_rate'])} | "
                     f"{_pct(row['not_settled_rate'])} | {_num(row[f'median_{t_key}'])} | "
                     + " | ".join(_num(row[k]) for k in peaks) + " |")
    return lines


def _outcome(cols: dict):
    """The outcome of each run: the table's column, or computed from success, t_balance and
    stop_reason (tables of dipc 0.1); None when the table has not kept those."""
    if "outcome" in cols:
        return cols["outcome"].astype(str)
    for t_key in ("t_balance", "t_catch"):
        if {t_key, "stop_reason"} <= set(cols):
            return outcomes(cols["success"], cols[t_key], cols["stop_reason"])
    return None


def _scores(spec, cols, succ, figs, summ) -> list[str]:
    lines = ["## Robustness scores", "",
             "Score = success rate over every run of the sweep (all perturbation values × all "
             "start states), as the double_pendulum benchmark scores its robustness criteria.",
             "", "| perturbation | axis | values | score | worst value (success) |",
             "|---|---|---|---:|---|"]
    summ["scores"] = {}
    panels = []
    for sw in spec.sweeps:
        sel = cols["sweep"].astype(str) == sw.name
        ax = sw.axes[0].name if sw.axes else None
        score = float(succ[sel].mean()) if sel.any() else float("nan")
        worst = rng = "–"
        entry = summ["scores"][sw.name] = {"score": score, "axis": ax}
        if ax is not None:
            x, rel = _x_of(cols, ax, sel)
            vals, labels, rate, _ = success_by(x, succ[sel])
            j = int(np.nanargmin(rate)) if len(rate) else 0
            worst = f"{labels[j]}{' %' if rel else ''} ({_pct(rate[j])})" if len(rate) else "–"
            entry.update({"values": [to_jsonable(v) for v in vals], "success": rate.tolist(),
                          "relative": rel})
            rng = f"{labels[0]} … {labels[-1]}{' %' if rel else ''}" if labels else "–"
            panels.append((sw.name, ax))
        lines.append(f"| {sw.name} | {ax or '–'} | {rng} | **{_pct(score)}** | {worst} |")
    if panels:
        fname = _success_panels(spec, cols, succ, panels, figs / "robustness.png", per_sweep=True)
        lines += ["", f"![robustness](figures/{fname})"]
    return lines + [""]


def _cell(v) -> str:
    """A value of a group_by axis in a table: a float to 4 significant digits."""
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _fmt_cfg(gb, k, skip=None) -> str:
    return ", ".join(f"{a} = {_cell(v)}" for a, v in zip(gb, k, strict=True) if a != skip)


def _ranking(spec, cols, succ, summ, sweep: str, titled: bool) -> list[str]:
    """The runs of ``sweep``: success per group_by configuration, best first; with ``maximize``,
    the largest value of that axis some configuration brings to the threshold."""
    gb = spec.summary["group_by"]
    combos: dict = {}
    for i in np.nonzero(cols["sweep"].astype(str) == sweep)[0]:
        k = tuple(to_jsonable(np.asarray(cols[a][i]).item()) for a in gb)
        combos.setdefault(k, []).append(i)
    tb = cols.get("t_balance", np.full(len(succ), np.nan))   # (none: nan medians)
    rows = [(k, float(succ[i].mean()), _pctl(tb[i][succ[i]]), len(i)) for k, i in combos.items()]
    rows.sort(key=lambda r: (-r[1], r[2] if np.isfinite(r[2]) else math.inf))
    suffix = f": {sweep}" if titled else ""
    lines = [f"## Best configurations{suffix}", "",
             "| " + " | ".join(gb) + " | runs | success | median t_balance [s] |",
             "|" + "---|" * len(gb) + "---:|---:|---:|"]
    for k, rate, med, cnt in rows[:20]:
        lines.append("| " + " | ".join(_cell(v) for v in k)
                     + f" | {cnt} | {_pct(rate)} | {_num(med)} |")
    summ["ranking"][sweep] = [{"config": dict(zip(gb, k, strict=True)), "success_rate": r,
                               "median_t_balance": m, "runs": c} for k, r, m, c in rows]
    mx = spec.summary.get("maximize")
    if mx is None:
        return lines + [""]
    thr = spec.summary["threshold"]
    j = gb.index(mx)
    best = None
    per_value: dict = {}
    for k, rate, med, _cnt in rows:
        v = k[j]
        if v not in per_value or rate > per_value[v][0]:
            per_value[v] = (rate, k, med)
        if rate >= thr - 1e-12 and (best is None or v > best[0][j]):
            best = (k, rate, med)
    lines += ["", f"### Largest {mx} with success ≥ {_pct(thr)}{suffix}", ""]
    if best is None:
        lines.append(f"No value of {mx} reaches the threshold.")
        summ["maximize"][sweep] = {"axis": mx, "threshold": thr, "value": None}
    else:
        k, rate, med = best
        lines.append(f"**{mx} = {k[j]:.4g}** (success {_pct(rate)}, median t_balance "
                     f"{_num(med)} s) with {_fmt_cfg(gb, k, mx)}.")
        summ["maximize"][sweep] = {"axis": mx, "threshold": thr, "value": k[j],
                                   "config": dict(zip(gb, k, strict=True)), "success_rate": rate}
    lines += ["", f"| {mx} | best success | with |", "|---:|---:|---|"]
    for v in sorted(per_value):
        rate, k, _med = per_value[v]
        lines.append(f"| {_cell(v)} | {_pct(rate)} | {_fmt_cfg(gb, k, mx)} |")
    summ["best_per_value"][sweep] = {str(v): {"success_rate": r, "config": dict(zip(gb, k, strict=True))}
                                     for v, (r, k, _m) in per_value.items()}
    return lines + _contiguous(gb, mx, rows, thr, sweep, summ) + [""]


def _contiguous(gb, mx: str, rows, thr: float, sweep: str, summ) -> list[str]:
    """Per setting of the group_by axes other than ``mx``: the largest value of ``mx`` up to
    which every smaller one reaches the threshold (also into ``summ``)."""
    j = gb.index(mx)
    others = [a for a in gb if a != mx]
    if not others:
        return []
    table: dict = {}
    for k, rate, _med, _cnt in rows:
        table.setdefault(tuple(x for a, x in zip(gb, k, strict=True) if a != mx), {})[k[j]] = rate
    lines = ["", f"| {' | '.join(others)} | largest {mx} with every smaller one ≥ "
             f"{_pct(thr)} | success at each {mx} (ascending) |",
             "|" + "---|" * len(others) + "---:|---|"]
    contig = {}
    for ok_key in sorted(table, key=lambda t: tuple(   # numbers in order, then the others
            (0, x, "") if isinstance(x, (int, float)) else (1, 0, str(x)) for x in t)):
        by_v = table[ok_key]
        passing = list(itertools.takewhile(lambda v, rates=by_v: rates[v] >= thr - 1e-12,
                                           sorted(by_v)))
        top = contig[ok_key] = passing[-1] if passing else None
        seq = " ".join(f"{100 * by_v[v]:.0f}" for v in sorted(by_v))
        lines.append(f"| {' | '.join(_cell(x) for x in ok_key)} | "
                     f"{'none' if top is None else _cell(top)} | {seq} |")
    summ.setdefault("contiguous_max", {})[sweep] = [
        {"config": dict(zip(others, key, strict=True)), mx: top} for key, top in contig.items()]
    return lines


def _success_panels(spec, cols, succ, panels, path: Path, per_sweep: bool = False) -> str:
    """Success [%] against each axis; where some runs were caught but had not settled when the
    duration ran out, a dashed line adds them ("caught"), so that they read apart from failures."""
    axes, log_axes = spec.axes.axes, {a.name for a in spec.sampled_axes if a.log}
    fig, nr, nc = _figure(3.2, 2.6, len(panels), 4)
    outc = _outcome(cols)
    caught_all = succ if outc is None else (succ | (outc == OUTCOMES[1]))
    first: dict = {}   # each label's first handle, over the panels: the figure's legend
    for i, (sweep, axis) in enumerate(panels):
        ax = fig.add_subplot(nr, nc, i + 1)
        sel = (cols["sweep"].astype(str) == sweep) if sweep is not None else np.ones(len(succ), bool)
        x, rel = _x_of(cols, axis, sel)
        vals, labels, rate, cnt = success_by(x, succ[sel])
        caught = caught_all[sel]
        if x.dtype.kind in "OUSb":
            first.setdefault("success", ax.bar(range(len(vals)), 100 * rate, color="tab:blue"))
            ax.set_xticks(range(len(vals)), labels, fontsize=7)
        else:
            first.setdefault("success", *ax.plot(np.asarray(vals, float), 100 * rate, "o-", ms=3))
            if bool(np.any(caught & ~succ[sel])):
                _, _, crate, _ = success_by(x, caught)
                first.setdefault("caught (incl. not settled)", *ax.plot(
                    np.asarray(vals, float), 100 * crate, "s--", ms=2.5, lw=1, color="tab:orange"))
            if axis in log_axes and not rel:
                ax.set_xscale("log")
        ax.set_ylim(-3, 103)
        ax.set_xlabel(_label(axis, axes, rel), fontsize=8)
        ax.set_ylabel("runs [%]", fontsize=8)
        title = "all runs" if sweep is None else (
            sweep if per_sweep or len({p[0] for p in panels}) > 1 else _label(axis, axes))
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    if len(first) > 1:   # a caught line drawn: success and caught tell apart
        fig.legend(list(first.values()), list(first), loc="lower center", ncol=len(first),
                   fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
        fig.tight_layout(rect=(0, 0.06, 1, 1))
    else:
        fig.tight_layout()
    return _save(fig, path)


def _heatmap(cols, succ, a: str, b: str, path: Path, sel, title, axes: dict) -> str | None:
    """The success rate of the runs ``sel`` over axes ``a`` × ``b``; None when the table lacks
    one or either has fewer than two levels."""
    if a not in cols or b not in cols:
        return None
    succ = succ[sel]
    xa, rel_a = _x_of(cols, a, sel)
    xb, rel_b = _x_of(cols, b, sel)
    ia, va, la = _levels(xa)
    ib, vb, lb = _levels(xb)
    if len(va) < 2 or len(vb) < 2:
        return None
    cell, n = ib * len(va) + ia, len(va) * len(vb)   # each run's cell, row by row
    with np.errstate(invalid="ignore", divide="ignore"):   # an empty cell: 0/0 = nan
        rate = np.bincount(cell, succ.astype(float), n) / np.bincount(cell, minlength=n)
    rate = rate.reshape(len(vb), len(va))
    fig = _figure(5.5, 4.2)[0]
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(100 * rate, origin="lower", aspect="auto", vmin=0, vmax=100, cmap="viridis")
    for set_ticks, labels, kw in ((ax.set_xticks, la, {"rotation": 45}), (ax.set_yticks, lb, {})):
        step = max(1, len(labels) // 10)   # at most about ten ticks
        set_ticks(range(0, len(labels), step), labels[::step], fontsize=7, **kw)
    ax.set_xlabel(_label(a, axes, rel_a))
    ax.set_ylabel(_label(b, axes, rel_b))
    ax.set_title(f"success rate over {_symbol(a, axes)} × {_symbol(b, axes)}" + (f" ({title})" if title else ""),
                 fontsize=10)
    fig.colorbar(im, ax=ax, label="success [%]")
    fig.tight_layout()
    return _save(fig, path)


def _distributions(spec, cols, succ, path: Path) -> str | None:
    """Histograms over the successful runs (a diverged run's peaks say nothing); over all runs
    when none succeeded. Of the paper's pair's times, peaks, travel and energy, or the plant's
    catch time, input peaks and energy."""
    pl, paper = plant(spec.axes.plant), spec.paper_pair
    units = ([("t_balance", "s"), ("t_pump_end", "s")] if paper else [("t_catch", "s")]) + [
        (f"max_abs_{u}", unit) for u, unit in zip(pl.inputs.names, pl.inputs.units, strict=True)]
    units += [("max_abs_x", "m"), ("energy_spent", "J"), ("maneuvers", "")] if paper else [
        ("energy_spent", "J")]
    names = [(m, u) for m, u in units if m in cols]
    if not names:
        return None
    fig, nr, nc = _figure(3.3, 2.5, len(names), 3)
    for i, (m, unit) in enumerate(names):
        ax = fig.add_subplot(nr, nc, i + 1)
        only_ok = bool(succ.any())
        v = np.asarray(cols[m][succ] if only_ok else cols[m], dtype=float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(40, max(5, int(np.sqrt(v.size)))),
                    color="tab:green" if only_ok else "tab:blue", alpha=0.8)
        ax.set_xlabel((f"{m} [{unit}]" if unit else m)
                      + (" (successful)" if only_ok else " (all runs)"), fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return _save(fig, path)


# ---- region of attraction ------------------------------------------------------------------

def write_roa_report(out, spec, table, levels: dict) -> dict:
    out = Path(out)
    remove_written(out, "figures/")
    r = spec.roa
    summ = {"name": spec.name, "study_hash": spec.hash, "dipc_version": version(), "roa": levels}
    lines = _head("Region of attraction", spec, table, summ) + [
        f"- per level: {r.samples_on} states on eᵀPe = c and {r.samples_inside} inside, "
        f"LQR alone for {spec.duration:g} s; bisection on [{r.level_min:g}, "
        f"{r.level_max:g}] to a relative width of {r.rel_tol:g}", "",
        "| variant | design | u1_max [N] | u2_max [N·m] | stay below | confirmed c | "
        "first failing c | levels tried |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for name, d in levels.items():
        s = d["settings"]   # a limit of None: none (∞)
        lims = " | ".join("∞" if s[k] is None else f"{s[k]:g}" for k in ("u1_max", "u2_max",
                                                                         "stay_below"))
        conf_s = ("≥ " if d["at_least_level_max"] else "") + (
            f"< {r.level_min:g}" if d["below_level_min"] else f"{d['confirmed_level']:.4g}")
        fail = d["failed_level"]
        lines.append(f"| {name} | {s['lqr_design']} | {lims} | **{conf_s}** | "
                     f"{'–' if fail is None else f'{fail:.4g}'} | {d['steps']} |")
    fname = _roa_figure(levels, out / "figures" / "roa_levels.png")
    lines += ["", f"![success vs level](figures/{fname})", ""]
    return _write(out, lines, summ)


def _roa_figure(levels: dict, path: Path) -> str:
    """One panel per variant (variants often give the same curve, which drawn on one axes hid
    each other): the share of sampled states caught at each level tried, and the confirmed
    level c as a vertical line; every panel on the same axes."""
    k = len(levels)
    fig, nr, nc = _figure(3.3, 2.5, k, 3)
    tried = [e["level"] for d in levels.values() for e in d["history"]]
    lo, hi = (min(tried) / 2, max(tried) * 2) if tried else (1e-2, 1e2)
    first = None
    for i, (name, d) in enumerate(levels.items()):
        ax = fig.add_subplot(nr, nc, i + 1, sharex=first, sharey=first)
        first = first or ax
        h = sorted(d["history"], key=lambda e: e["level"])
        ok = [e for e in h if e["confirmed"]]
        bad = [e for e in h if not e["confirmed"]]
        for pts, fmt, kw in ((h, "-", {"color": "0.6", "lw": 1}),
                             (ok, "o", {"color": "tab:green", "ms": 4, "label": "level confirmed"}),
                             (bad, "x", {"color": "tab:red", "ms": 5, "label": "level failed"})):
            ax.semilogx([e["level"] for e in pts], [100 * e["success_rate"] for e in pts], fmt,
                        **kw)
        c = d["confirmed_level"]
        if c:
            ax.axvline(c, color="tab:green", ls=":", lw=1.2)
            ax.text(c, 4, f" c = {c:.3g}", color="tab:green", fontsize=7, va="bottom")
        ax.set_xlim(lo, hi)
        ax.set_ylim(-3, 108)
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, which="both")
        if i % nc == 0:
            ax.set_ylabel("states caught [%]", fontsize=8)
        if i >= k - nc:
            ax.set_xlabel("level c of V(e) = eᵀPe", fontsize=8)
    handles, labels = first.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05 if nr > 1 else 0.09, 1, 1))
    return _save(fig, path)


