"""Study files: parsing, validation messages, sampling designs and the run plan (no simulation)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import dipc
from dipc.studies import axes
from dipc.studies.builtin import BUILTIN
from dipc.studies.runner import batch_arguments, validate_plan
from dipc.studies.sampling import build_plan, chunk_seed, latin_hypercube, uniform
from dipc.studies.spec import load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]

SMALL = """
[study]
name = "small"
duration = 2.0
seed = 3
chunk_size = 7

[fixed]
u1_max = 40.0
plant_m2 = { relative = 0.1 }

[starts]
sampling = "lhs"
n = 3
start_th2 = { offset = [-0.2, 0.2] }

[[sweep]]
name = "m0"
plant_m0 = { relative = [-0.5, 0.5], steps = 5 }

[[sweep]]
name = "gains"
sampling = "random"
n = 4
alpha = { range = [0.1, 0.3] }
k1 = [1.0, 2.0]
fixed = { k3 = 500.0 }
"""


def bad(text, *needles):
    with pytest.raises(dipc.ConfigError) as ei:
        spec = parse_study(text, "t.toml")
        plan = build_plan(spec)
        validate_plan(spec, plan)
    msg = str(ei.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, msg
    return msg


# ---- designs --------------------------------------------------------------------------------

def test_latin_hypercube_has_one_point_per_slice_in_every_dimension():
    rng = np.random.default_rng(1)
    u = latin_hypercube(50, 4, rng)
    assert u.shape == (50, 4)
    for j in range(4):
        assert sorted(np.floor(u[:, j] * 50).astype(int)) == list(range(50))
    assert np.all((u >= 0) & (u < 1))


def test_designs_are_reproducible_from_the_seed():
    a = latin_hypercube(10, 3, np.random.default_rng(5))
    b = latin_hypercube(10, 3, np.random.default_rng(5))
    c = latin_hypercube(10, 3, np.random.default_rng(6))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    u = uniform(1000, 2, np.random.default_rng(0))
    assert 0.45 < u.mean() < 0.55


def test_chunk_seed_depends_on_study_seed_and_chunk_only():
    assert chunk_seed(1, 0) == chunk_seed(1, 0)
    assert len({chunk_seed(1, i) for i in range(50)}) == 50
    assert chunk_seed(1, 0) != chunk_seed(2, 0)


# ---- plan -----------------------------------------------------------------------------------

def test_plan_rows_columns_and_order():
    spec = parse_study(SMALL, "small.toml")
    plan = build_plan(spec)
    assert plan.n == 5 * 3 + 4 * 2 * 3
    assert plan.n_chunks == math.ceil(plan.n / 7)
    c = plan.columns
    assert list(c["run"]) == list(range(plan.n))
    assert list(c["sweep"][:15]) == ["m0"] * 15
    # relative grid: m0 × (1 + r), slowest axis first, the 3 starts inside
    m0 = dipc.PAPER.m0
    np.testing.assert_allclose(c["plant_m0"][:15:3], m0 * (1 + np.linspace(-0.5, 0.5, 5)))
    np.testing.assert_allclose(c["plant_m0_rel"][:15:3], np.linspace(-0.5, 0.5, 5))
    # a sweep that does not vary an axis keeps its base value; plant_m2 follows [fixed]
    assert np.all(c["plant_m0"][15:] == m0)
    assert "plant_m2" not in c  # fixed globally: in the metadata, not a column
    assert plan.base["plant_m2"] == pytest.approx(dipc.PAPER.m2 * 1.1)
    # the same starts for every sweep point; offsets around the paper's start
    th2 = c["start_th2"]
    assert np.allclose(th2[:3], th2[3:6]) and np.allclose(th2[:3], th2[15:18])
    assert np.all(np.abs(c["start_th2_offset"]) <= 0.2)
    np.testing.assert_allclose(th2, dipc.PAPER_START[4] + c["start_th2_offset"])
    # sweep-fixed k3 is a column (it differs between sweeps)
    assert set(c["k3"][:15]) == {1000.0} and set(c["k3"][15:]) == {500.0}
    # random alpha in its range, k1 gridded outside the samples
    assert np.all((c["alpha"][15:] >= 0.1) & (c["alpha"][15:] <= 0.3))
    assert list(c["k1"][15:27:3]) == [1.0] * 4


def test_plan_is_the_same_for_the_same_file_and_changes_with_the_seed():
    a = build_plan(parse_study(SMALL))
    b = build_plan(parse_study(SMALL))
    for k in a.columns:
        assert np.array_equal(a.columns[k], b.columns[k]), k
    c = build_plan(parse_study(SMALL.replace("seed = 3", "seed = 4")))
    assert not np.array_equal(a.columns["start_th2"], c.columns["start_th2"])


def test_hash_ignores_comments_but_not_content():
    a = parse_study(SMALL)
    b = parse_study("# a comment\n" + SMALL)
    c = parse_study(SMALL.replace("n = 4", "n = 5"))
    assert a.hash == b.hash != c.hash


def test_batch_arguments_map_axes_to_simulate_many():
    spec = parse_study(SMALL)
    plan = build_plan(spec)
    rows = plan.rows(15, 18)
    x0, params, ov = batch_arguments(rows, plan.base, spec.model, spec.noise_profile)
    assert x0.shape == (3, 6)
    assert params == dipc.PAPER
    assert ov["u1_max"] == 40.0
    assert ov["plant_m2"] == pytest.approx(dipc.PAPER.m2 * 1.1)
    assert ov["k3"] == [500.0] * 3 and len(ov["alpha"]) == 3
    assert "noise_std" not in ov


def test_noise_level_and_lqr_scale_axes():
    text = """
[study]
duration = 1.0
[[sweep]]
noise_level = [0.0, 2.0]
lqr_r_scale = [1.0, 4.0]
"""
    spec = parse_study(text)
    plan = build_plan(spec)
    x0, _, ov = batch_arguments(plan.rows(0, 4), plan.base, spec.model, spec.noise_profile)
    np.testing.assert_allclose(ov["noise_std"][2], 2.0 * np.array(axes.NOISE_PROFILE))
    np.testing.assert_allclose(ov["noise_std"][0], 0.0)
    np.testing.assert_allclose(ov["lqr_r"][1], 4.0 * np.array(dipc.control.DEFAULT_R))


def test_model_axes_give_one_params_per_run():
    text = """
[study]
duration = 1.0
[[sweep]]
model_m2 = [0.1, 0.12]
"""
    spec = parse_study(text)
    plan = build_plan(spec)
    _, params, ov = batch_arguments(plan.rows(0, 2), plan.base, spec.model, spec.noise_profile)
    assert [p.m2 for p in params] == [0.1, 0.12]
    assert not any(k.startswith("plant_") for k in ov)   # the plant follows the model


# ---- errors ---------------------------------------------------------------------------------

def test_misspelt_axis_names_the_path_and_suggests():
    msg = bad("[[sweep]]\nname = 'a'\nplant_mo = [1.0]\n", "sweep[0]", "plant_mo",
              "did you mean 'plant_m0'")
    assert "unknown key" in msg
    bad("[study]\nduraton = 3\n[[sweep]]\nk1 = [1.0]\n", "study.duraton", "did you mean 'duration'")
    bad("[fixed]\nu1max = 3.0\n[[sweep]]\nk1 = [1.0]\n", "fixed.u1max", "did you mean 'u1_max'")
    bad("[sweeps]\n", "sweeps", "did you mean 'sweep'")


def test_bad_values_name_path_value_and_allowed():
    bad("[study]\nduration = -1\n[[sweep]]\nk1 = [1.0]\n", "study.duration = -1", "> 0")
    bad("[[sweep]]\nk1 = {range = [2.0, 1.0], steps = 3}\n", "sweep[0].k1.range", "lo ≤ hi")
    bad("[[sweep]]\nk1 = {range = [1.0, 2.0]}\n", "sweep[0].k1", "steps")
    bad("[[sweep]]\nsampling = 'lhs'\nk1 = {range = [1.0, 2.0]}\n", "sweep[0].n")
    bad("[[sweep]]\nsampling = 'sobol'\nk1 = [1.0]\n", "sweep[0].sampling", "'grid', 'random', 'lhs'")
    bad("[[sweep]]\nplant_m0 = {relative = [-1.5, 0.5], steps = 3}\n", "relative", "> −1")
    bad("[[sweep]]\nk1 = 2.0\n", "sweep[0].k1", "fixed")
    bad("[study]\nmetrics = ['succes']\n[[sweep]]\nk1 = [1.0]\n", "study.metrics[0]",
        "did you mean 'success'")
    bad("[[sweep]]\nlqr_design = ['discrete', 'continous']\n", "sweep[0].lqr_design.values[1]",
        "did you mean 'continuous'")
    bad("[fixed]\nstart = [0, 0, 1]\n[[sweep]]\nk1 = [1.0]\n", "fixed.start", "6 numbers")
    bad("[[sweep]]\ndelay = [0, 1.5]\n", "sweep[0].delay.values[1]", "integer")


def test_values_the_core_refuses_are_reported_before_running():
    msg = bad("[[sweep]]\nname = 'g'\nk3 = [500.0, 5000.0]\n", "sweep[0] ('g')", "control_rate",
              "k3 = 5000")
    assert "run 1" in msg
    bad("[[sweep]]\nname = 'a'\nalpha = [0.2, 2.0]\n", "alpha = 2.0", "π/2")
    bad("[[sweep]]\nplant_m0 = [-1.0]\n", "m0")


@pytest.mark.parametrize("chunk_size", [1, 2, 200])
def test_every_axis_value_is_checked_before_a_run_starts(chunk_size, tmp_path, capsys):
    """A negative noise level ran noiseless or failed mid-study depending on chunk_size: now
    every value of every axis is refused up front, by --check as well, whatever the chunks."""
    from dipc.studies.cli import study_command

    head = f"[study]\nchunk_size = {chunk_size}\n[[sweep]]\nname = 'n'\n"
    msg = bad(head + "noise_level = [0.0, -1.0]\n", "sweep[0] ('n'), run 1",
              "noise_level = -1.0: must be a finite multiple ≥ 0 of noise_profile")
    f = tmp_path / "neg.toml"
    f.write_text(head + "noise_level = [0.0, -1.0]\n", encoding="utf-8")
    assert study_command([str(f), "--check"]) == 2
    assert capsys.readouterr().err.strip() == f"error: {msg}"
    bad(head + "noise_th1 = {range = [-0.01, 0.01], steps = 3}\n", "run 0", "noise_th1 = -0.01",
        "σ ≥ 0 [rad]")
    bad(head + "noise_level = [1.0]\nnoise_xd = [-0.5]\n", "noise_xd = -0.5")
    bad(head + "noise_x = [inf]\n", "noise_x = inf")
    # the controller is built for every distinct configuration: an LQR without a solution
    bad(head + "lqr_q_scale = [1.0, 0.0]\n", "sweep[0] ('n'), run 1")
    bad(head + "fixed = { lqr_r_u1 = -1.0 }\nk1 = [1.0]\n", "run 0")


def test_work_and_memory_beyond_the_limits_are_refused_up_front(tmp_path, capsys):
    """A 1e10-run grid was built in memory even by --check: the runs are counted by
    multiplying the axis lengths before anything is built, and the RK4 steps estimated."""
    import time

    from dipc.studies import sampling
    from dipc.studies.cli import study_command

    huge = ("[[sweep]]\nk1 = {range = [0.5, 2.0], steps = 100000}\n"
            "alpha = {range = [0.1, 0.3], steps = 100000}\n")
    assert sampling.count_runs(parse_study(huge, "h.toml")) == 10**10
    t0 = time.perf_counter()
    bad(huge, "study: 10,000,000,000 runs", "GB", "must be ≤ 2,000,000 runs per study")
    f = tmp_path / "huge.toml"
    f.write_text(huge, encoding="utf-8")
    assert study_command([str(f), "--check"]) == 2
    assert time.perf_counter() - t0 < 10
    assert "10,000,000,000 runs" in capsys.readouterr().err
    # with [starts], repeats and samples: the product of the axis lengths
    spec = parse_study(SMALL.replace("n = 4", "n = 4\nrepeat = 3"), "s.toml")
    assert sampling.count_runs(spec) == build_plan(spec).n == 5 * 3 + 4 * 2 * 3 * 3
    # work: runs × duration × control rate × substeps (the sim's rule when substeps is unset)
    bad("[study]\nduration = 1e8\n[[sweep]]\nk1 = [1.0, 2.0, 3.0]\n", "3 runs",
        "3e+11 RK4 steps", "must be ≤ 2e+10 RK4 steps")
    bad("[[sweep]]\ncontrol_rate = [1000.0, 1e12]\n", "8e+12 RK4 steps")
    bad("[[sweep]]\nsubsteps = [1, 100000000]\n", "8e+11 RK4 steps")
    # one run beyond the run's own limit (dipc.sim.LIMITS) inside a study's: refused up front
    # for the paper's pair too, as the batch would refuse it (it passed --check and failed mid-way)
    msg = bad("[[sweep]]\ncontrol_rate = [1000.0, 1e9]\n", "run 1", "duration = 8.0",
              "8e+09 RK4 steps", "LIMITS['rk4_steps']")
    with pytest.raises(dipc.ConfigError) as ei:
        dipc.sim.check_run_size(8.0, dipc.SimConfig(control_rate=1e9), recorded=False)
    assert msg.endswith(str(ei.value))
    steps = sampling.check_work(spec := parse_study(
        "[study]\nduration = 2.0\n[[sweep]]\ncontrol_rate = [1000.0, 200.0]\n", "r.toml"),
        build_plan(spec))
    assert steps == 2.0 * 1000 * 1 + 2.0 * 200 * 5   # 5 substeps keep the step at 1 ms
    roa = BUILTIN["roa"].replace("samples_on = 1000 ", "samples_on = 10000000000 ")
    f.write_text(roa, encoding="utf-8")
    assert study_command([str(f), "--check"]) == 2
    assert "roa.samples_on + roa.samples_inside: 10,000,000,200 runs" in capsys.readouterr().err


def test_study_name_must_make_a_folder_name(tmp_path, capsys):
    """A 300-character name gave an OSError when the folder was made."""
    from dipc.studies.cli import study_command

    f = tmp_path / "long.toml"
    f.write_text(f"[study]\nname = '{'x' * 300}'\n[[sweep]]\nk1 = [1.0]\n", encoding="utf-8")
    assert study_command([str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: study.name = 'xxx"), err
    assert "at most 100 characters" in err[0] and len(err[0]) < 400
    for name in ("a\tb", "", ".hidden", "a/b"):
        with pytest.raises(dipc.ConfigError, match="study.name"):
            parse_study(f"[study]\nname = {name!r}\n[[sweep]]\nk1 = [1.0]\n".replace("'", '"'))
    assert parse_study(f"[study]\nname = '{'x' * 100}'\n[[sweep]]\nk1 = [1.0]\n").name == "x" * 100


def test_cart_friction_is_the_plants_viscous_friction():
    """``cart_friction`` is an alias of ``plant_b0``: the plant's b0 [N·s/m], the model keeps 0."""
    spec = parse_study(SMALL.replace('k1 = [1.0, 2.0]', 'cart_friction = [0.0, 0.5, 2.0]'), "t.toml")
    plan = build_plan(spec)
    assert "plant_b0" in plan.axis_columns
    assert set(np.unique(plan.columns["plant_b0"])) >= {0.5, 2.0}
    bad("[[sweep]]\ncart_friction = [-1.0]\n", "b0 = -1.0", "≥ 0 N·s/m")


def test_missing_file_and_builtin_names():
    with pytest.raises(dipc.ConfigError, match="existing study file"):
        load_study("/nonexistent/x.toml")
    with pytest.raises(dipc.ConfigError, match="did you mean 'robustness'"):
        load_study("builtin:robustnes")
    with pytest.raises(dipc.ConfigError, match="not valid TOML"):
        parse_study("[study\n", "x.toml")


# ---- the built-in studies ------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_builtin_studies_parse_and_match_the_examples(name):
    spec = load_study(f"builtin:{name}")
    example = ROOT / "examples" / "studies" / f"{name}.toml"
    assert example.read_text(encoding="utf-8") == BUILTIN[name]
    if spec.kind == "sweep":
        plan = build_plan(spec)
        validate_plan(spec, plan)
        if name == "robustness":
            assert plan.n >= 10_000
            assert len(spec.sweeps) == 14  # 8 plant parameters, noise, delay, 2 limits, rail, friction


def test_every_example_study_file_is_valid():
    """Study files in examples/studies that are not built-in (e.g. catch_level.toml) still
    parse and plan: the docs quote their results."""
    files = sorted((ROOT / "examples" / "studies").glob("*.toml"))
    assert any(f.stem not in BUILTIN for f in files)
    for f in files:
        spec = load_study(str(f))
        if spec.kind == "sweep":
            validate_plan(spec, build_plan(spec))


def test_paper_start_matches_the_package():
    """The start axes' defaults are the paper's start (34)."""
    start = [axes.AXES[f"start_{s}"].default for s in ("x", "xd", "th1", "th1d", "th2", "th2d")]
    assert start == pytest.approx([0.0, 0.0, 1.45, 0.0, -2 * math.pi / 3, 0.0])


def test_categorical_and_integer_axes_fill_other_sweeps_with_the_base():
    text = """
[study]
duration = 1.0
[[sweep]]
name = "cat"
brake_at_peak = [true, false]
lqr_design = ["discrete", "continuous"]
[[sweep]]
name = "int"
delay = { range = [0, 3], steps = 4 }
[[sweep]]
name = "rnd"
sampling = "random"
n = 5
substeps = { range = [1, 4] }
"""
    spec = parse_study(text)
    plan = build_plan(spec)
    validate_plan(spec, plan)
    c = plan.columns
    assert list(c["lqr_design"]) == ["discrete", "continuous"] * 2 + ["discrete"] * 9
    assert list(c["brake_at_peak"][:4]) == [True, True, False, False]
    assert list(c["delay"][4:8]) == [0, 1, 2, 3] and c["delay"].dtype == np.int64
    assert set(c["substeps"][8:]) <= {1, 2, 3, 4}
    _, _, ov = batch_arguments(plan.rows(0, 13), plan.base, spec.model, spec.noise_profile)
    assert all(type(v) is int for v in ov["delay"]) and all(type(v) is bool for v in ov["brake_at_peak"])


def test_the_gains_report_finds_the_largest_alpha_every_start_passes(tmp_path):
    """builtin:gains' [summary] (group_by alpha, k1, k3; maximize alpha at threshold 1) on a
    table made to a rule: every start succeeds iff alpha ≤ a(k1) with a(k1) = 0.375·k1 (k1 = 4:
    every alpha), and one start fails at alpha = 0.1 for k3 = 250 alone. The report must name
    the largest alpha some configuration passes whole (1.5), and per (k1, k3) the largest alpha
    up to which every smaller one passes: min(a(k1), 1.5), none for the k3 = 250 rows with a
    failing first value."""
    import pyarrow as pa

    from dipc.studies.summary import write_report

    spec = load_study("builtin:gains")
    plan = build_plan(spec)
    cols = {k: np.asarray(v) for k, v in plan.columns.items()}
    alpha, k1, k3 = cols["alpha"], cols["k1"], cols["k3"]
    ok = alpha <= 0.375 * k1 + 1e-9
    first = np.flatnonzero((np.isclose(alpha, 0.1)) & (k3 == 250.0))[:1]
    ok[first] = False
    cols.update(success=ok, t_balance=np.where(ok, 3.0, np.nan))
    table = pa.table({k: (v.astype(str) if v.dtype == object else v) for k, v in cols.items()})
    summ = write_report(tmp_path, spec, table)
    sweep = cols["sweep"].astype(str)[first[0]]
    assert summ["maximize"][sweep]["value"] == pytest.approx(1.5)
    assert summ["maximize"][sweep]["config"]["k1"] == 4.0
    for row in summ["contiguous_max"][sweep]:
        c = row["config"]
        want = min(0.375 * c["k1"], 1.5)
        grid = np.unique(alpha)
        want = float(grid[grid <= want + 1e-9].max())
        if c["k3"] == 250.0 and c["k1"] == float(k1[first[0]]):
            want = None
        assert (row["alpha"] is None) if want is None else row["alpha"] == pytest.approx(want), c
    text = (tmp_path / "report.md").read_text()
    assert "**alpha = 1.5**" in text and "with every smaller one ≥ 100.0 %" in text


# ---- the paper's pair's axes: built by table_for, the 0.1 names kept ------------------------

def _axes_of_0_1():
    """The 0.1 table's axis names, from its definition (dipc 0.1 study_axes: start_/noise_ per
    state, plant_/model_ per parameter, the SwingUpConfig scalar fields, the LQR weights per
    state and input and their factors, six SimConfig fields, profile, noise_level) and the run
    setting each one sets: (where, key) with where one of start, plant, model, config, q, r,
    q_scale, r_scale, sim, noise, noise_level."""
    import dataclasses

    from dipc.model import STATE_NAMES
    from dipc.params import PARAM_FIELDS

    out = {}
    for j, s in enumerate(STATE_NAMES):
        out[f"start_{s}"] = ("start", j)
        out[f"noise_{s}"] = ("noise", j)
        out[f"lqr_q_{s}"] = ("q", j)
    for p in PARAM_FIELDS:
        out[f"plant_{p}"] = ("plant", p)
        out[f"model_{p}"] = ("model", p)
    for f in dataclasses.fields(dipc.SwingUpConfig):
        if not isinstance(getattr(dipc.SwingUpConfig(), f.name), tuple):
            out[f.name] = ("config", f.name)
    out.update({"lqr_r_u1": ("r", 0), "lqr_r_u2": ("r", 1), "lqr_q_scale": ("q_scale", None),
                "lqr_r_scale": ("r_scale", None), "noise_level": ("noise_level", None)})
    for name in ("control_rate", "substeps", "u1_max", "u2_max", "rail", "delay", "profile"):
        out[name] = ("sim", name)   # (u1_max/u2_max: the simulator's limits, SimConfig's)
    return out


def test_the_paper_pairs_table_is_table_for_with_every_0_1_name():
    table = axes.table_for("dipc", "albahkali")
    assert table is axes.DIPC_TABLE and table.axes is axes.AXES
    old = _axes_of_0_1()
    assert set(old) <= set(table.axes), sorted(set(old) - set(table.axes))
    assert table.aliases["cart_friction"] == "plant_b0"
    # the 0.1 words: SI units of the parameters, rad/s of the approach's rates (0.1 table)
    assert table.axes["plant_m2"].unit == "kg" and table.axes["model_l1"].unit == "m"
    assert table.axes["approach_wx"].unit == "rad/s" and table.axes["k3"].doc == "SwingUpConfig.k3"
    assert table.axes["lqr_q_th1"].group == "lqr" and table.axes["u1_max"].group == "sim"


def _one_row_plan(name, value):
    spec = parse_study(f"[study]\nduration = 1.0\n[[sweep]]\n{name} = [{value!r}]\n"
                       .replace("True", "true").replace("False", "false"))
    plan = build_plan(spec)
    return batch_arguments(plan.rows(0, 1), plan.base, spec.model, spec.noise_profile)


@pytest.mark.parametrize("name", sorted(_axes_of_0_1()))
def test_every_0_1_axis_name_sets_the_run_setting_it_set_in_0_1(name):
    """Each 0.1 axis, swept to a value other than its default, lands in the run setting the 0.1
    definition gives it (and the study file with that name still parses)."""
    where, key = _axes_of_0_1()[name]
    default = axes.AXES[name].default
    value = (not default if isinstance(default, bool) else
             "continuous" if name == "lqr_design" else "realistic" if name == "profile" else
             7 if isinstance(default, int) else 0.375)
    x0, params, ov = _one_row_plan(name, value)
    q0, r0 = np.array(dipc.control.DEFAULT_Q), np.array(dipc.control.DEFAULT_R)
    if where == "start":
        assert x0[0, key] == value
    elif where == "model":
        assert getattr(params[0] if isinstance(params, list) else params, key) == value
    elif where == "plant":
        assert ov[name] == [value]
    elif where in ("config", "sim"):
        assert ov[name] == [value]
    elif where in ("q", "r"):
        w = np.array(ov[f"lqr_{where}"]).reshape(-1)
        ref = (q0 if where == "q" else r0).copy()
        ref[key] = value
        np.testing.assert_allclose(w, ref)
    elif where in ("q_scale", "r_scale"):
        np.testing.assert_allclose(np.array(ov["lqr_" + where[0]]).reshape(-1),
                                   value * (q0 if where == "q_scale" else r0))
    elif where == "noise":
        assert ov["noise_std"][0][key] == value and np.count_nonzero(ov["noise_std"][0]) == 1
    else:   # noise_level: a multiple of the 0.1 encoder-like profile
        np.testing.assert_allclose(ov["noise_std"][0], value * np.array(
            [1e-3, 1e-2, 1e-3, 1e-2, 1e-3, 1e-2]))


def test_the_friction_the_controller_knows_is_a_vector_axis_of_the_paper_pair():
    """The vectors SwingUpConfig declares besides the LQR weights (friction_cart, …) are axes of
    the paper's pair as of any pair's (entries _0 Coulomb, _1 viscous), given to the batch as the
    field's (n, 2) rows, and their values checked by SwingUpConfig before a run."""
    spec = parse_study("[study]\nduration = 1.0\n[fixed]\nfriction_cart = [0.5, 0.1]\n"
                       "[[sweep]]\nfriction_joint1_1 = [0.0, 0.2]\n")
    plan = build_plan(spec)
    validate_plan(spec, plan)
    _, _, ov = batch_arguments(plan.rows(0, 2), plan.base, spec.model, spec.noise_profile)
    assert ov["friction_cart"] == (0.5, 0.1)
    np.testing.assert_array_equal(ov["friction_joint1"], [[0.0, 0.0], [0.0, 0.2]])
    assert "friction_joint2" not in ov and "friction_cart_0" not in ov
    bad("[study]\nduration = 1.0\n[[sweep]]\nfriction_cart_0 = [-1.0]\n", "friction_cart")


def test_an_infinite_axis_value_is_a_level_of_its_own():
    """``u1_max = [5, 10, inf]`` (inf: no limit) groups into three levels, each with its own
    runs' success rate (inf fell outside the levels once: its runs were counted in a cell that
    is not theirs, or not at all)."""
    from dipc.studies.summary import success_by

    x = np.array([5.0, 10.0, np.inf, np.inf, 5.0, 10.0])
    ok = np.array([True, False, True, True, False, False])
    vals, labels, rate, cnt = success_by(x, ok)
    assert vals == [5.0, 10.0, np.inf] and labels[-1] == "inf"
    np.testing.assert_array_equal(cnt, [2, 2, 2])
    np.testing.assert_array_equal(rate, [0.5, 0.0, 1.0])
