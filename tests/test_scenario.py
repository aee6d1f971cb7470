"""Scenario files: reading, validation messages, the TOML writer's round trip, running."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dipc
from dipc.scenario import (
    Scenario,
    default_scenario,
    load_scenario,
    loads,
    parse_number,
    parse_state,
    scenario_of,
)


def test_default_is_the_papers_run():
    s = default_scenario()
    assert s.params == dipc.PAPER
    assert s.initial_state == tuple(dipc.PAPER_START)
    assert s.duration == 8.0
    assert s.config == dipc.SwingUpConfig()
    assert s.sim == dipc.SimConfig()
    assert (s.config.k1, s.config.k2, s.config.k3, s.config.alpha) == (1.0, 1.0, 1000.0, 0.2)


def test_empty_file_is_the_default():
    s = loads("")
    d = default_scenario()
    assert (s.params, s.config, s.sim, s.initial_state, s.duration) == (
        d.params, d.config, d.sim, d.initial_state, d.duration)


def test_default_round_trip():
    s = default_scenario()
    back = loads(s.to_toml())
    assert back == s
    assert back.params == s.params and back.config == s.config and back.sim == s.sim


def test_round_trip_of_every_kind_of_value():
    s = Scenario(
        params=dipc.PAPER.replace(m0=1.3, I2=0.0, g=9.80665),
        config=dipc.SwingUpConfig(k1=1.5, k3=200.0, alpha=0.15, brake_at_peak=False,
                                  lqr_design="continuous", lqr_q=(1, 2, 3, 4, 5, 6),
                                  lqr_r=(0.5, 0.25)),
        sim=dipc.SimConfig(control_rate=400.0, substeps=2, u1_max=22.3, u2_max=math.inf,
                           rail=0.5, th1_limits=(-math.inf, 3.3), noise_std=(1e-5,) * 6,
                           delay=2),
        initial_state=(-0.1, 0.0, -math.pi / 2, 0.25, 1e-17, -3.0),
        duration=2.5, seed=12345, description='quotes " and \\ and\nnewline, ünïcødé')
    text = s.to_toml()
    assert "inf" in text and "-inf" in text
    back = loads(text)
    assert back == s
    assert back.sim.u2_max == math.inf and back.sim.th1_limits == (-math.inf, 3.3)
    assert back.description == s.description


def test_settings_given_numpys_numbers_save_and_load_back():
    """The settings take numpy's numbers (a sweep's values, an array's entries): a scenario
    holding them writes plain TOML numbers and loads back equal (np.int64 had no TOML form;
    np.float64 was written as ``np.float64(…)``, which TOML refuses)."""
    import dataclasses

    s = dataclasses.replace(default_scenario(),
                            config=dipc.SwingUpConfig(k3=np.int64(500), alpha=np.float64(0.15)))
    text = s.to_toml()
    assert "np." not in text
    assert loads(text) == s


@settings(max_examples=40, deadline=None)
@given(u1=st.floats(min_value=1e-3, max_value=1e6) | st.just(math.inf),
       alpha=st.floats(min_value=1e-4, max_value=1.5),
       x0=st.floats(min_value=-10, max_value=10, allow_subnormal=True),
       rate=st.floats(min_value=1000.0, max_value=1e5))
def test_round_trip_property(u1, alpha, x0, rate):
    s = default_scenario().with_overrides({"sim.u1_max": u1, "controller.alpha": alpha,
                                           "sim.control_rate": rate,
                                           "initial_state": (x0, 0, 1.45, 0, -2.0, 0)})
    assert loads(s.to_toml()) == s


def test_initial_state_forms():
    table = loads("[initial_state]\nx = 0.1\nxd = 0\nth1 = 'pi/2'\nth1d = 0\nth2 = '-2*pi/3'\nth2d = 0")
    array = loads("initial_state = [0.1, 0, 'pi/2', 0, '-2*pi/3', 0]")
    text = loads("initial_state = '0.1, 0, pi/2, 0, -2*pi/3, 0'")
    expect = (0.1, 0.0, math.pi / 2, 0.0, -2 * math.pi / 3, 0.0)
    assert table.initial_state == array.initial_state == text.initial_state == expect


def test_parse_number_and_state():
    assert parse_number("-pi/2") == -math.pi / 2
    assert parse_number("2*pi - 1e-3") == 2 * math.pi - 1e-3
    assert parse_number(" 3 ") == 3.0
    for bad in ("__import__('os')", "pi(2)", "a+1", "1/0", "", "[1]", "2**10000.0"):
        with pytest.raises(dipc.ConfigError, match="number or an expression"):
            parse_number(bad)
    assert parse_state("0,0,-pi/2,0,0,0") == (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)
    with pytest.raises(dipc.ConfigError, match="6 comma-separated"):
        parse_state("0,0,1")


@pytest.mark.parametrize("text, suggestion", [
    ("[controller]\nk33 = 5", "did you mean 'controller.k3'"),
    ("[controller]\nalfa = 0.1", "did you mean 'controller.alpha'"),
    ("[sim]\nu1max = 3", "did you mean 'sim.u1_max'"),
    ("[sim]\ncontrol_rat = 3", "did you mean 'sim.control_rate'"),
    ("[params]\nm00 = 1", "did you mean 'params.m0'"),
    ("durations = 3", "did you mean 'duration'"),
    ("[controler]\nk3 = 5", "did you mean 'controller'"),
    ("[initial_state]\nth1dot = 0", "did you mean 'initial_state.th1d'"),
    ("k3 = 500", "it belongs in [controller]"),
    ("[sim]\nk3 = 500", "it belongs in [controller]"),
    ("[controller]\nrail = 5", "it belongs in [sim]"),
    ("[params]\nalpha = 0.1", "it belongs in [controller]"),
])
def test_misspelt_key_gets_a_suggestion(text, suggestion):
    with pytest.raises(dipc.ConfigError) as info:
        loads(text)
    msg = str(info.value)
    assert suggestion in msg
    assert "unknown key" in msg and "allowed in" in msg
    assert "\n" not in msg


@pytest.mark.parametrize("text, start", [
    ("[controller]\nk3 = -5", "controller.k3 = -5.0: must be a finite number > 0"),
    ("[controller]\nalpha = 2.0", "controller.alpha = 2.0: must be in (0, π/2) rad"),
    ("[controller]\nk3 = 'big'", "controller.k3 = 'big': must be a number"),
    ("[controller]\nbrake_at_peak = 1", "controller.brake_at_peak = 1: must be true or false"),
    ("[controller]\nlqr_design = 'dlqr'", "controller.lqr_design = 'dlqr': must be 'discrete'"),
    ("[controller]\nlqr_q = [1, 2]", "controller.lqr_q = [1, 2]: must be 6 numbers, one per entry"),
    ("[controller]\nlqr_r = [1, -2]", "controller.lqr_r = [1.0, -2.0]: must be 2 finite numbers > 0"),
    ("[controller]\ncatch_level = 30", "controller.lost_level = 20.0: must be > catch_level"),
    ("[params]\nm0 = -1", "params.m0 = -1.0: must be > 0 kg"),
    ("[params]\nI1 = -1e-3", "params.I1 = -0.001: must be ≥ 0 kg·m²"),
    ("[params]\ng = nan", "params.g = nan: must be finite"),
    ("[params]\nm1 = true", "params.m1 = True: must be a number"),
    ("[params]\npreset = 'papr'", "params.preset = 'papr': must be one of 'paper'"),
    ("[params]\n[params.m0]\nx = 1", "params.m0 = {…}: must be a number"),
    ("[sim]\ncontrol_rate = 100", "sim.control_rate = 100.0: must be ≥ 1000 Hz for k3 = 1000"),
    ("[sim]\nsubsteps = 1.5", "sim.substeps = 1.5: must be an integer"),
    ("[sim]\nsubsteps = 0", "sim.substeps = 0: must be an integer ≥ 1"),
    ("[sim]\ndelay = -1", "sim.delay = -1: must be an integer ≥ 0"),
    ("[sim]\nu1_max = 0", "sim.u1_max = 0.0: must be a number > 0"),
    ("[sim]\nrail = -inf", "sim.rail = -inf: must be a number > 0"),
    ("[sim]\nth1_limits = [3, 1]", "sim.th1_limits = (3.0, 1.0): must be two numbers lo < hi"),
    ("[sim]\nnoise_std = [1, 2]", "sim.noise_std = [1, 2]: must be a list of exactly 6"),
    ("[sim]\nnoise_std = -1", "sim.noise_std = (-1.0, -1.0, -1.0, -1.0, -1.0, -1.0): must be 6 finite"),
    ("sim = 3", "sim = 3: must be a table [sim]"),
    ("duration = 0", "duration = 0.0: must be a finite number of seconds > 0"),
    ("duration = inf", "duration = inf: must be a finite number"),
    ("duration = '8'", "duration = '8': must be a number (not a string)"),
    ("seed = -1", "seed = -1: must be an integer ≥ 0"),
    ("seed = 1.5", "seed = 1.5: must be an integer"),
    ("description = 3", "description = 3: must be a string"),
    ("initial_state = [0, 0, nan, 0, 0, 0]", "initial_state.th1 = nan: must be finite"),
    ("initial_state = [0, 0, 'inf', 0, 0, 0]", "initial_state.th1 = inf: must be finite"),
    ("initial_state = [0, 0, 1]", "initial_state = [0, 0, 1]: must be 6 numbers"),
    ("initial_state = [0, 0, 'x', 0, 0, 0]", "initial_state.th1 = 'x': must be a number or an"),
    ("[initial_state]\nx = 0", "initial_state.xd: missing"),
    ("initial_state = [0.2, 0, 1.45, 0, 0, 0]\n[sim]\nrail = 0.1",
     "initial_state.x = 0.2: must be on the rail, |x| ≤ sim.rail = 0.1 m"),
    ("[sim]\nth1_limits = [0, 1]", "initial_state.th1 = 1.45: must be within sim.th1_limits"),
])
def test_bad_values_name_the_key_path(text, start):
    with pytest.raises(dipc.ConfigError) as info:
        loads(text, source="s.toml")
    msg = str(info.value)
    assert msg.startswith("s.toml: " + start), msg
    assert "\n" not in msg


@pytest.mark.parametrize("error", [dipc.ConfigError, dipc.ParameterError, dipc.StateError])
def test_any_of_dipcs_errors_in_a_file_names_the_file_and_keeps_its_class(error):
    from dipc.sim.plant_scenario import with_source

    def read(data):
        raise error("plant.m1 = -1.0: must be > 0 kg")

    with pytest.raises(error, match=r"^s\.toml: plant\.m1 = -1\.0: must be > 0 kg$"):
        with_source(read, {}, "s.toml")


def test_range_errors_reuse_the_core_validation():
    # the message after the key path is exactly what the core classes say
    with pytest.raises(dipc.ParameterError) as core:
        dipc.PAPER.replace(m2=-0.5)
    with pytest.raises(dipc.ConfigError) as ours:
        loads("[params]\nm2 = -0.5")
    assert str(ours.value) == "<string>: params." + str(core.value)


def test_a_prefixed_error_keeps_the_core_error_as_its_cause():
    """The one line names the key path; the traceback (a notebook's, DIPC_DEBUG's) still
    reaches the core class's own error through ``__cause__`` (it was cut off ``from None``)."""
    with pytest.raises(dipc.ParameterError) as core:
        dipc.PAPER.replace(m2=-0.5)
    with pytest.raises(dipc.ConfigError) as ours:
        loads("[params]\nm2 = -0.5")
    chain, exc = [], ours.value
    while exc is not None:
        chain.append(exc)
        exc = exc.__cause__
    assert [type(e) for e in chain][-1] is dipc.ParameterError
    assert str(chain[-1]) == str(core.value)


def test_load_scenario_file_errors(tmp_path):
    with pytest.raises(dipc.ConfigError, match="no such file"):
        load_scenario(tmp_path / "missing.toml")
    with pytest.raises(dipc.ConfigError, match="a directory"):
        load_scenario(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller\nk3 = 1", encoding="utf-8")
    with pytest.raises(dipc.ConfigError, match=r"bad.toml: not valid TOML: .*line 1"):
        load_scenario(bad)
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(dipc.ConfigError, match="not a UTF-8 text file"):
        load_scenario(binary)


def test_save_refuses_to_overwrite(tmp_path):
    s = default_scenario()
    p = s.save(tmp_path / "s.toml")
    with pytest.raises(dipc.ConfigError, match="does not exist yet"):
        s.save(p)
    s.replace(duration=2.0).save(p, overwrite=True)
    assert load_scenario(p).duration == 2.0


def test_with_overrides_validates_like_a_file():
    s = default_scenario().with_overrides({"controller.k3": 500, "sim.control_rate": 500,
                                           "duration": 3, "sim.noise_std": 0.01})
    assert s.config.k3 == 500.0 and s.sim.control_rate == 500.0 and s.duration == 3.0
    assert s.sim.noise_std == (0.01,) * 6
    with pytest.raises(dipc.ConfigError, match="controller.k3 = -1"):
        default_scenario().with_overrides({"controller.k3": -1})
    with pytest.raises(dipc.ConfigError, match="did you mean 'sim.rail'"):
        default_scenario().with_overrides({"sim.rial": 1})


def test_scenario_validates_direct_construction():
    with pytest.raises(dipc.ConfigError, match="initial_state.x = nan"):
        Scenario(initial_state=(math.nan, 0, 0, 0, 0, 0))
    with pytest.raises(dipc.ConfigError, match="sim.control_rate = 500"):
        Scenario(sim=dipc.SimConfig(control_rate=500.0))
    with pytest.raises(dipc.ConfigError, match="params = 'dict'"):
        Scenario(params={"m0": 1})


def test_run_builds_the_controller_and_seeds_the_noise():
    s = default_scenario().with_overrides({"duration": 0.3, "controller.k3": 500.0,
                                           "sim.control_rate": 500.0, "sim.noise_std": 1e-3,
                                           "seed": 5})
    a, b = s.run(), s.run()
    assert a.scenario["controller"]["k3"] == 500.0
    assert a.scenario["sim"]["control_rate"] == 500.0
    assert a.scenario["seed"] == 5
    assert len(a) == 151  # 0.3 s at 500 Hz, both ends
    np.testing.assert_array_equal(a.states, b.states)
    c = s.replace(seed=6).run()
    assert not np.array_equal(a.inputs, c.inputs)
    assert scenario_of(a) == s


def test_run_matches_calling_simulate_directly():
    s = default_scenario().replace(duration=0.5)
    direct = dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.5,
                           rng=np.random.default_rng(0))
    np.testing.assert_array_equal(s.run().states, direct.states)


# ---- a plant that differs from the controller's model (issue 14, item 20) ----------------------

PLANT_TOML = """
duration = 0.6
[plant]
kind = "dipc"
m2 = 0.12
d2 = 0.25
"""


def test_plant_table_changes_only_the_simulated_plant():
    """[plant] = [params] with these changed for the simulation; the controller keeps believing
    [params]. Truth: the library's own model-mismatch call, simulate(..., plant=...)."""
    s = loads(PLANT_TOML)
    assert s.params == dipc.PAPER and s.plant == (("m2", 0.12), ("d2", 0.25))
    assert s.plant_params == dipc.PAPER.replace(m2=0.12, d2=0.25)
    assert s.controller().params == dipc.PAPER
    traj = s.run()
    direct = dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.6,
                           rng=np.random.default_rng(0), plant=dipc.PAPER.replace(m2=0.12, d2=0.25))
    np.testing.assert_array_equal(traj.states, direct.states)
    same = s.replace(plant=()).run()
    assert not np.array_equal(traj.states, same.states)
    # the record keeps both, so the run's scenario can be rebuilt
    assert traj.scenario["params"]["m2"] == 0.12 and traj.scenario["model_params"]["m2"] == 0.1
    assert scenario_of(traj) == s


def test_plant_table_round_trips_and_is_optional():
    s = loads(PLANT_TOML)
    text = s.to_toml()
    assert "[plant]" in text and "m2 = 0.12" in text
    assert loads(text) == s
    assert "[plant]" not in default_scenario().to_toml()
    # a Params is kept as its differences from params, and replace(params=...) keeps them
    t = Scenario(plant=dipc.PAPER.replace(m0=1.3))
    assert t.plant == (("m0", 1.3),)
    assert t.replace(params=dipc.PAPER.replace(m1=0.3)).plant_params.m1 == 0.3


def test_plant_overrides_like_the_command_line():
    s = default_scenario().with_overrides({"plant.m2": 0.12})
    assert s.plant == (("m2", 0.12),) and s.params.m2 == 0.1
    assert s.with_overrides({"plant.m0": 1.2}).plant == (("m0", 1.2), ("m2", 0.12))


@pytest.mark.parametrize("text,start", [
    ('[plant]\nkind = "pendubo"', "plant.kind = 'pendubo': must be one of acrobot, dipc, double_pendulum, pendubot, triple"),
    ("[plant]\nm2 = -0.1", "plant.m2 = -0.1: must be > 0"),
    ('[plant]\nm2 = "0.12"', "plant.m2 = '0.12': must be a number"),
    ("[plant]\nmass = 1.0", "plant.mass = 1.0: unknown key"),
    ("plant = 3", "plant = 3: must be a table"),
])
def test_bad_plant_tables_name_the_key(text, start):
    with pytest.raises(dipc.ConfigError) as info:
        loads(text)
    msg = str(info.value)
    assert start in msg and "\n" not in msg
    with pytest.raises(dipc.DipcError, match="plant"):
        Scenario(plant={"kind": "cartpole"})


# ---- durations and work limits are checked when the scenario is built (items 8, 13) -----------

@pytest.mark.parametrize("text,fragments", [
    ("duration = 1e-9", ("duration = 1e-09", "at least one control period", "0.001 s")),
    ("duration = 0.004\n[sim]\ncontrol_rate = 200.0\n[controller]\nk3 = 200.0",
     ("duration = 0.004", "0.005 s at 200 Hz")),
    ("[sim]\nsubsteps = 1e8", ("sim.substeps = 100000000", "≤ 125000", "8e+11 RK4 steps",
                               "LIMITS")),
    ("duration = 1e5", ("duration = 100000.0", "≤ 1.25e+04 s", "bytes", "record_every")),
    ("duration = 1e7\n[sim]\nrecord_every = 100000", ("duration = 10000000.0", "≤ 1e+06 s",
                                                      "RK4 steps")),
])
def test_a_run_too_short_or_too_large_is_refused_when_read(text, fragments):
    """Refused up front with the estimate, before anything is simulated or allocated."""
    with pytest.raises(dipc.ConfigError) as info:
        loads(text)
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, (f, msg)


def test_one_control_period_is_the_shortest_run():
    s = default_scenario().replace(duration=1e-3)
    assert len(s.run()) == 2


def test_both_scenario_faces_share_one_writer_one_check_and_one_change(tmp_path):
    """The paper's Scenario and any pair's PlantScenario are one scenario file type: the same
    top-level checks, TOML writer, saving (never over a file unasked) and dotted changes; each
    face's text loads back to an equal scenario and names its own sections."""
    from dipc.sim.plant_scenario import PlantScenario, ScenarioFile
    from dipc.sim.plant_scenario import from_dict as plant_from_dict

    paper = default_scenario().with_overrides({"plant.m2": 0.12, "duration": 2.0})
    other = plant_from_dict({"plant": {"kind": "pendubot"}, "duration": 1.5})
    assert isinstance(other, PlantScenario)
    for s in (paper, other):
        assert isinstance(s, ScenarioFile)
        for name in ("to_toml", "save", "with_overrides", "replace", "_check_run"):
            assert getattr(type(s), name) is getattr(ScenarioFile, name), name
        assert loads(s.to_toml()) == s
        p = s.save(tmp_path / f"{type(s).__name__}.toml")
        with pytest.raises(dipc.DipcError, match="does not exist yet"):
            s.save(p)
        for bad, needle in (({"duration": -1.0}, "duration = -1.0: must be a finite number"),
                            ({"seed": -2}, "seed = -2: must be an integer ≥ 0")):
            with pytest.raises(dipc.ConfigError, match=needle):
                s.with_overrides(bad)
    assert paper.to_toml().index("[params]") < paper.to_toml().index("[plant]")
    assert other.to_toml().index("[plant]") < other.to_toml().index("[params]")
    assert other.with_overrides({"duration": 2.5}).duration == 2.5
    with pytest.raises(dipc.ConfigError, match="controller.kind = 'lqr': must be 'albahkali'"):
        paper.with_overrides({"controller.kind": "lqr"})


@pytest.mark.parametrize("name", ["paper", "actuator_limited", "hanging", "noisy"])
def test_the_paper_scenario_is_the_generic_scenario_of_its_pair(name):
    """Scenario is a face of PlantScenario("dipc", "albahkali"): the shipped files' scenarios
    held as the generic one, whose run (simulate_plant with the registry's controller) gives
    the same trajectory, sample for sample, as the paper's face (dipc.simulate)."""
    from dipc.sim.plant_scenario import PlantScenario

    s = load_scenario(f"examples/{name}.toml").replace(duration=1.0)
    g = s.generic()
    assert isinstance(g, PlantScenario) and (g.plant, g.controller) == ("dipc", "albahkali")
    assert g.model_params == s.params and g.plant_params == s.plant_params
    assert g.initial_state == s.initial_state and g.seed == s.seed
    assert g.sim == s.sim.run_settings()
    # the simulator's actuator limits are the controller's (dipc.sim.swingup_controller)
    matched = dipc.sim.swingup_controller(s.params, s.config, s.sim).config
    assert dict(g.settings)["u1_max"] == matched.u1_max and dict(g.settings)["u2_max"] == matched.u2_max
    a, b = s.run(), g.run()
    for key in ("t", "states", "inputs", "modes"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


def test_a_generic_scenario_refuses_a_run_too_large_and_a_start_off_the_rail_at_load():
    from dipc.sim.plant_scenario import from_dict as plant_from_dict

    with pytest.raises(dipc.ConfigError, match=r"^sim\.control_rate = 1000000000000\.0: must be ≤ 2e\+08 Hz"):
        plant_from_dict({"plant": {"kind": "pendubot"}, "sim": {"control_rate": 1e12}})
    with pytest.raises(dipc.ConfigError,
                       match=r"^initial_state\.x = 0\.5: must be on the rail, \|x\| ≤ sim\.rail = 0\.2 m"):
        plant_from_dict({"plant": {"kind": "triple"}, "sim": {"rail": 0.2},
                         "initial_state": [0.5] + [0.0] * 7})


def test_a_nan_input_limit_is_refused_on_both_faces():
    """NaN is no limit and no "none" (inf is): the paper's face refused it, a generic
    scenario read it as no limit at all."""
    from dipc.sim.plant_scenario import from_dict as plant_from_dict

    with pytest.raises(dipc.ConfigError, match=r"^<string>: sim\.u1_max = nan: must be"):
        loads("[sim]\nu1_max = nan")
    with pytest.raises(dipc.ConfigError, match=r"^sim\.u\*_max = nan: must be a number > 0"):
        plant_from_dict({"plant": {"kind": "pendubot"}, "sim": {"u1_max": math.nan}})
    assert plant_from_dict({"plant": {"kind": "pendubot"}, "sim": {"u1_max": math.inf}}).sim.u_max is None


def test_the_paper_controller_table_is_read_as_every_registered_controllers_settings():
    """[controller] of the paper's file is read by the registry's one reader: a vector setting
    takes one number for all its entries, as every controller's does (the 0.1 lists still load)."""
    assert loads("[controller]\nlqr_q = 5").config.lqr_q == (5.0,) * 6
    assert loads("[controller]\nlqr_r = [2, 3]").config.lqr_r == (2.0, 3.0)
