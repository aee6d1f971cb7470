"""Parameters, states and settings that are wrong give a DipcError naming field, value and range.

Also the paper's preset itself (Sec. VI with ERRATA 6), and the reason for the control-rate
rule: a simulated sampled brake alternates for k3/f > 1 and diverges for k3/f > 2.
"""

from __future__ import annotations

import contextlib
import copy
import math
import pickle

import numpy as np
import pytest

import dipc
from dipc import control, model
from dipc.control import BrakeController
from dipc.core.params import PlantParams
from dipc.params import PARAM_FIELDS, preset

P = dipc.PAPER
GOOD = P.as_dict()
ZERO = [0.0] * 6


@contextlib.contextmanager
def _raises(cls, *fragments):
    """pytest.raises for a dipc error class whose one-line message contains every fragment."""
    with pytest.raises(cls) as info:
        yield info
    msg = str(info.value)
    assert isinstance(info.value, dipc.DipcError)
    for f in fragments:
        assert f in msg, (f, msg)
    assert "\n" not in msg          # one line, for the CLI


# ---- the preset --------------------------------------------------------------------------

def test_paper_preset_is_sec_vi():
    assert (P.m0, P.m1, P.m2, P.d1, P.d2, P.I1, P.I2, P.g) == \
        (1.1, 0.2, 0.1, 0.312, 0.237, 0.0028392, 0.00166427, 9.81)
    assert (P.l1, P.l2) == (0.390, 0.395)          # ERRATA 6
    assert preset("paper") is P
    assert list(P.as_array()) == [getattr(P, f) for f in PARAM_FIELDS]
    assert P.replace(m0=2.0).m0 == 2.0 and P.m0 == 1.1   # frozen: replace makes a copy
    with pytest.raises(AttributeError):
        P.m0 = 3.0  # type: ignore[misc]


# ---- bad parameters --------------------------------------------------------------------------

@pytest.mark.parametrize("field,value,fragments", [
    ("m0", -1.0, ("m0", "-1.0", "> 0", "kg")),
    ("m1", 0.0, ("m1", "0.0", "> 0")),
    ("m2", -0.1, ("m2", "-0.1", "> 0")),
    ("l1", math.nan, ("l1", "nan", "finite")),
    ("d2", math.nan, ("d2", "nan", "finite")),
    ("I1", math.inf, ("I1", "inf", "finite")),
    ("I2", -1e-4, ("I2", "-0.0001", "≥ 0")),
    ("g", 0.0, ("g", "> 0")),
    ("l2", "long", ("l2", "'long'", "a number")),
])
def test_bad_parameter_is_refused(field, value, fragments):
    with _raises(dipc.ParameterError, *fragments):
        dipc.Params(**{**GOOD, field: value})
    with _raises(dipc.ParameterError, *fragments):
        P.replace(**{field: value})


@pytest.mark.parametrize("value", ["1.5", b"1.5", np.str_("1.5")], ids=["str", "bytes", "np.str_"])
@pytest.mark.parametrize("field", ["m0", "d1", "g"])
def test_a_number_written_as_a_string_is_refused(field, value):
    """float('1.5') would work, but a string where a number belongs is a mistake upstream (a
    CSV or JSON read as text): refuse it rather than convert it silently."""
    with _raises(dipc.ParameterError, field, "1.5", "a number", "not a string"):
        dipc.Params(**{**GOOD, field: value})
    with _raises(dipc.ParameterError, field, "not a string"):
        P.replace(**{field: value})


def test_other_numbers_written_as_strings_are_refused_too():
    """The same class as Params(m0='1.5'): every number a user passes is refused as a string."""
    with _raises(dipc.ConfigError, "control_rate = '1000'", "not a string"):
        dipc.SwingUpController(P, control_rate="1000")
    with _raises(dipc.ConfigError, "control_rate = '1000'"):
        control.lqr_design(P, control_rate="1000")
    with _raises(dipc.ConfigError, "control_rate = nan"):
        control.lqr_design(P, control_rate=math.nan)
    with _raises(dipc.ConfigError, "pushes[0]"):
        dipc.simulate(P, control.ConstantInput(), ZERO, 0.1, pushes=[("0.05", ZERO)])
    for kw in ({"control_rate": "1000"}, {"u1_max": "20"}):
        with _raises(dipc.ConfigError, next(iter(kw))):
            dipc.SimConfig(**kw)
    with _raises(dipc.ConfigError, "k3"):
        dipc.SwingUpConfig(k3="1000")


@pytest.mark.parametrize("d,length,value", [("d1", "l1", 0.5), ("d2", "l2", 0.4)])
def test_a_centre_of_mass_beyond_the_link_warns(d, length, value):
    """d > l is physically possible (a link that extends past its joint) so it is allowed, but
    it is more often a typo: one warning naming both fields."""
    from dipc import params as params_module
    from dipc.errors import DipcWarning

    params_module._WARNED.clear()
    with pytest.warns(DipcWarning) as rec:
        q = P.replace(**{d: value})
        P.replace(**{d: value + 0.01})      # once per process and link: a sweep warns once
    assert getattr(q, d) == value
    msg = str(rec[0].message)
    assert len(rec) == 1 and "\n" not in msg
    for fragment in (f"{d} = {value:g} m", f"> {length} = {getattr(P, length):g} m", "centre of mass"):
        assert fragment in msg, (fragment, msg)


def test_the_paper_parameters_do_not_warn():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dipc.Params(**GOOD)
        P.replace(d1=P.l1, d2=P.l2)    # exactly at the joint / the tip is fine


@pytest.mark.parametrize("field,value,design", [
    (f, v, d) for f, v in (("m0", 1e300), ("m1", 1e300), ("l1", 1e300), ("I1", 1e300), ("g", 1e300))
    for d in ("discrete", "continuous")])
def test_degenerate_parameters_get_one_line_naming_the_field(field, value, design):
    """No finite LQR exists for such a model: SciPy raises LinAlgError or ValueError after a
    screen of warnings. The user gets one ParameterError naming the field and nothing else."""
    import warnings

    q = P.replace(**{field: value})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with _raises(dipc.ParameterError, f"{field} = {value!r}", "LQR", "paper's"):
            dipc.SwingUpController(q, dipc.SwingUpConfig(lqr_design=design))
        with _raises(dipc.ParameterError, f"{field} = "):
            control.lqr_design(q, control_rate=None if design == "continuous" else 1000.0)
    assert caught == []


def test_a_vanishing_size_is_refused_in_one_line():
    """g = 1e-300 (or a mass of 1e-300 kg) is not a physical size: it passed "> 0" and left
    SciPy's Riccati solver to succeed or give up by LAPACK build. Refused on creation, on
    the DIPC and on the generated plants alike, naming the field and the smallest size."""
    for params, field in ((P, "g"), (P, "m1"), (dipc.plant("pendubot").params, "m1"),
                          (dipc.plant("triple").params, "l3")):
        with _raises(dipc.ParameterError, f"{field} = 1e-300", "at least 1e-06"):
            params.replace(**{field: 1e-300})
        params.replace(**{field: 1e-6})       # the smallest size is allowed


def test_zero_inertia_is_allowed():
    """Point masses (I = 0) are a valid model: A stays positive definite."""
    q = P.replace(I1=0.0, I2=0.0)
    np.linalg.cholesky(model.mass_matrix(q, 1.0, 0.5))


def test_unknown_parameter_and_preset():
    with _raises(dipc.ParameterError, "mass", "one of"):
        P.replace(mass=1.0)
    with _raises(dipc.ParameterError, "preset", "nope", "paper"):
        preset("nope")
    with _raises(dipc.DipcError, "params"):
        model.mass_matrix({"m0": 1.0}, 0.0, 0.0)


# ---- bad states ------------------------------------------------------------------------------

def test_state_of_length_5_is_refused_everywhere():
    bad = [0.0, 0.0, 1.0, 0.0, 0.0]
    for call in (lambda: model.forward_dynamics(P, bad),
                 lambda: model.state_derivative(P, bad),
                 lambda: model.bias_vector(P, bad),
                 lambda: model.total_energy(P, bad),
                 lambda: model.link2_energy(P, [bad, bad]),
                 lambda: model.inverse_dynamics(P, bad, 0.0, 0.0),
                 lambda: control.case1_inputs(P, bad),
                 lambda: dipc.simulate_ivp(P, control.ConstantInput(), bad, 0.1)):
        with _raises(dipc.StateError, "6 numbers"):
            call()
    with _raises(dipc.StateError, "initial_state", "6 numbers"):
        dipc.simulate(P, control.ConstantInput(), bad, 0.1)


@pytest.mark.parametrize("bad", ["abc", [[0.0] * 6, [0.0] * 5], [0.0, "x", 0, 0, 0, 0]])
def test_a_state_or_stack_that_is_not_numbers_is_one_state_error(bad):
    # was numpy's own ValueError ("could not convert string to float", "inhomogeneous shape")
    for call in (model.total_energy, model.link2_energy, model.positions):
        with _raises(dipc.StateError, "state", "6 numbers"):
            call(P, bad)


@pytest.mark.parametrize("i,name", list(enumerate(("x", "xd", "th1", "th1d", "th2", "th2d"))))
def test_nan_in_a_state_names_the_entry(i, name):
    s = np.array(dipc.PAPER_START)
    s[i] = math.nan
    with _raises(dipc.StateError, f"state.{name}", "nan", "finite"):
        model.forward_dynamics(P, s)
    s[i] = math.inf
    with _raises(dipc.StateError, f"initial_state.{name}", "inf", "finite"):
        dipc.simulate(P, control.ConstantInput(), s, 0.1)


def test_nan_in_a_stack_of_states_is_refused():
    s = np.zeros((4, 6))
    s[2, 3] = math.nan
    with pytest.raises(dipc.StateError):
        model.total_energy(P, s)


def test_nan_in_a_stack_of_states_names_the_entry():
    s = np.zeros((4, 6))
    s[2, 3] = math.nan
    with _raises(dipc.StateError, "th1d", "nan"):
        model.total_energy(P, s)


def test_bad_inputs_are_refused():
    with _raises(dipc.StateError, "u", "two"):
        model.forward_dynamics(P, ZERO, (1.0,))
    with _raises(dipc.StateError, "u", "finite"):
        model.forward_dynamics(P, ZERO, (1.0, math.inf))


@pytest.mark.parametrize("call", [
    lambda: model.mass_matrix(P, math.nan, 0.0),
    lambda: model.gravity_vector(P, 0.0, math.inf),
    lambda: model.stop_loss(P, math.nan, 1.0),
    lambda: model.velocity_jump(P, 0.1, math.nan, 0.0),
    lambda: model.inverse_dynamics(P, ZERO, math.nan, 0.0),
    lambda: model.interaction_force(P, ZERO, accelerations=(math.nan, 0.0, 0.0)),
], ids=["mass_matrix", "gravity_vector", "stop_loss", "velocity_jump", "inverse_dynamics",
        "interaction_force"])
def test_non_finite_scalars_are_refused(call):
    with pytest.raises(dipc.StateError):
        call()


# ---- bad simulator settings ------------------------------------------------------------------

@pytest.mark.parametrize("kwargs,fragments", [
    ({"control_rate": 0.0}, ("control_rate", "0.0", "> 0")),
    ({"control_rate": -100.0}, ("control_rate", "-100.0", "> 0")),
    ({"control_rate": math.inf}, ("control_rate", "inf", "finite")),
    ({"control_rate": math.nan}, ("control_rate", "nan")),
    ({"substeps": 0}, ("substeps", "0", "≥ 1")),
    ({"substeps": 2.5}, ("substeps", "2.5", "integer")),
    ({"record_every": 0}, ("record_every", "≥ 1")),
    ({"noise_std": (0, 0, -1e-3, 0, 0, 0)}, ("noise_std", "-0.001", "≥ 0")),
    ({"noise_std": (1e-3,) * 3}, ("noise_std", "6")),
    ({"delay": -1}, ("delay", "-1", "≥ 0")),
    ({"u1_max": 0.0}, ("u1_max", "> 0")),
    ({"u2_max": -1.0}, ("u2_max", "> 0")),
    ({"rail": math.nan}, ("rail", "nan")),
    ({"th1_limits": (2.0, 1.0)}, ("th1_limits", "lo < hi")),
])
def test_bad_sim_config_is_refused(kwargs, fragments):
    with _raises(dipc.ConfigError, *fragments):
        dipc.SimConfig(**kwargs)


def test_bad_simulate_arguments():
    c = control.ConstantInput()
    with _raises(dipc.ConfigError, "duration", "-1.0", "> 0"):
        dipc.simulate(P, c, ZERO, -1.0)
    with _raises(dipc.ConfigError, "duration", "nan"):
        dipc.simulate(P, c, ZERO, math.nan)
    with _raises(dipc.ConfigError, "config", "SimConfig"):
        dipc.simulate(P, c, ZERO, 1.0, {"control_rate": 100})
    with _raises(dipc.ConfigError, "engine", "'fast'"):
        dipc.simulate(P, c, ZERO, 1.0, engine="fast")
    with _raises(dipc.ConfigError, "engine", "compiled"):   # a callable has no compiled form
        dipc.simulate(P, lambda t, s: (0.0, 0.0), ZERO, 1.0, engine="compiled")
    with _raises(dipc.SimulationError, "controller", "callable"):
        dipc.simulate(P, 42, ZERO, 1.0)
    with _raises(dipc.ConfigError, "control_rate", "2000", "1000"):
        dipc.simulate(P, dipc.SwingUpController(P), ZERO, 1.0, dipc.SimConfig(control_rate=2000.0))


@pytest.mark.parametrize("case", ["config_type", "rate_mismatch"])
def test_bad_simulate_ivp_arguments(case):
    with pytest.raises(dipc.DipcError):
        if case == "config_type":
            dipc.simulate_ivp(P, control.ConstantInput(), ZERO, 0.01, {"control_rate": 100})
        else:
            dipc.simulate_ivp(P, dipc.SwingUpController(P), dipc.PAPER_START, 0.01,
                              dipc.SimConfig(control_rate=2000.0))


# ---- the control rate needed by the brake ------------------------------------------------------

def test_unsafe_control_rate_for_k3_is_refused():
    with _raises(dipc.ConfigError, "control_rate", "500", "1000", "k3"):
        dipc.SwingUpController(P, control_rate=500)
    with _raises(dipc.ConfigError, "control_rate", "999"):
        dipc.SwingUpController(P, control_rate=999)
    with _raises(dipc.ConfigError, "control_rate", "1000", "4000"):
        dipc.SwingUpController(P, dipc.SwingUpConfig(k3=4000.0), control_rate=1000)
    with _raises(dipc.ConfigError, "control_rate", "0"):
        dipc.SwingUpController(P, control_rate=0)
    assert dipc.SwingUpController(P, control_rate=1000).control_rate == 1000.0
    assert dipc.SwingUpController(P, dipc.SwingUpConfig(k3=250.0), control_rate=500).control_rate == 500



@pytest.mark.parametrize("k3,behaviour", [(800.0, "monotone"), (1500.0, "alternates"),
                                          (2600.0, "diverges")])
def test_sampled_brake_behaviour_explains_the_rate_rule(k3, behaviour):
    """At f = 1 kHz the sampled brake θ̈1 = −k3·θ̇1 scales θ̇1 by ≈ (1 − k3/f) per sample:
    monotone for k3/f ≤ 1, sign-alternating for 1 < k3/f < 2, divergent beyond 2."""
    s0 = [0.0, 0.0, math.pi / 2, 0.5, 0.3, 0.0]
    tr = dipc.simulate(P, BrakeController(P, k3=k3), s0, 0.05)
    w = tr.states[:5, 3]           # while θ̇1 is still large against the coupling terms
    ratios = w[1:] / w[:-1]
    assert np.allclose(ratios, 1.0 - k3 / 1000.0, atol=0.05)
    if behaviour == "monotone":
        assert np.all(ratios > 0) and tr.stop_reason == "duration"
    elif behaviour == "alternates":
        assert np.all(ratios < 0) and np.all(np.abs(ratios) < 1)
    else:
        assert np.all(np.abs(ratios) > 1)


def test_bad_swingup_config():
    with _raises(dipc.ConfigError, "k1", "-1", "> 0"):
        dipc.SwingUpConfig(k1=-1.0)
    with _raises(dipc.ConfigError, "alpha"):
        dipc.SwingUpConfig(alpha=2.0)
    with _raises(dipc.ConfigError, "k3", "nan"):
        dipc.SwingUpConfig(k3=math.nan)
    with _raises(dipc.ConfigError, "nonsense"):
        dipc.SwingUpConfig().replace(nonsense=1)


@pytest.mark.parametrize("name", dipc.plants())
def test_a_plants_parameters_survive_pickle_and_copy(name):
    """A study's worker processes get the parameters pickled: every plant's come back equal, with
    the same fields, array and replace() (they recursed without end once: an empty object's
    ``_values`` looked up through ``__getattr__``)."""
    p = dipc.plant(name).params
    for q in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p), copy.copy(p)):
        assert q == p and type(q) is type(p) and q.as_dict() == p.as_dict()
        np.testing.assert_array_equal(q.as_array(), p.as_array())
        assert q.replace(g=1.0).g == 1.0


class _OwnParams(PlantParams):
    """A user's subclass of the parameters (a plant package of their own)."""


def test_a_subclass_of_the_parameters_comes_back_as_itself():
    p = dipc.plant("pendubot").params
    own = _OwnParams(p._fields, p._units, **p.as_dict())
    for q in (pickle.loads(pickle.dumps(own)), copy.deepcopy(own), copy.copy(own)):
        assert type(q) is _OwnParams and q.as_dict() == p.as_dict()


@pytest.mark.parametrize("where, kw, text", [
    ("dipc.controllers.albahkali.control:SwingUpConfig", {"u2_max": 0.0},
     "u2_max = 0.0: must be a number > 0 (inf for no limit)"),
    ("dipc.controllers.trajopt:TrajoptSettings", {"rail_max": -1.0},
     "rail_max = -1.0: must be a number > 0 (inf for none)"),
    ("dipc.controllers.hybrid:HybridSettings", {"balance_level": 0},
     "balance_level = 0: must be a number > 0 (inf: never recover)"),
])
def test_a_limit_that_may_be_inf_is_refused_saying_what_inf_means(where, kw, text):
    """The three settings whose limits take inf say in their refusal what inf means there
    (the first two as 0.2 wrote them, the hybrid's as f05a9e9 did); a refused 0 or negative
    value is one line naming the field."""
    import importlib

    mod, cls = where.split(":")
    with pytest.raises(dipc.ConfigError) as e:
        getattr(importlib.import_module(mod), cls)(**kw)
    assert str(e.value) == text
