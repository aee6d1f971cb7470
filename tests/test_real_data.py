"""DFKI's real robots in dipc: their model files load exactly, and dipc's two-link arm is their
published forward dynamics.

The truth here is DFKI's model as documented in their repository (``double_pendulum/model/
plant.py``, formulas "UnderactuatedLecture"), written afresh in this file in their own
coordinates (q1 = 0 hanging, inertias about the joints, ``r`` the centre-of-mass distances):

    M(q) q̈ + C(q, q̇) q̇ = G(q) + B τ − F(q̇)

with, for a = m2·l1·r2,
    M = [[I1 + I2 + m2·l1² + 2a·cos q2 + gr²·Ir + Ir,  I2 + a·cos q2 − gr·Ir],
         [I2 + a·cos q2 − gr·Ir,                          I2 + gr²·Ir]],
    C·q̇ = (−a·sin q2·(2·q̇1·q̇2 + q̇2²),  a·sin q2·q̇1²),
    G = (−g·(m1·r1 + m2·l1)·sin q1 − m2·g·r2·sin(q1 + q2),  −m2·g·r2·sin(q1 + q2)),
    F = b·q̇ + cf·atan(100·q̇),
and compared with dipc's derivative after the mapping θ1 = q1 − π/2, θ2 = q2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc.data import DFKI
from dipc.dfki_files import MODEL_KEYS, read_flat_yaml, read_model
from dipc.errors import ConfigError
from dipc.plants.chain import load_presets

MODELS = {"dfki_c1_model_1_0": "c1_model_1.0.yml", "dfki_c1_model_2_0": "c1_model_2.0.yml",
          "dfki_a0_model_2_0": "a0_model_2.0.yml", "dfki_a0_model_2_1": "a0_model_2.1.yml"}
#: each variant's B (their torque-limit rule: tl1 = 0 → joint 1 passive, tl2 = 0 → joint 2)
B = {"double_pendulum": np.eye(2), "pendubot": np.array([[1.0], [0.0]]),
     "acrobot": np.array([[0.0], [1.0]])}


def _dfki_qdd(k: dict, q, qd, tau):
    """DFKI's forward dynamics (module docstring), in their coordinates, from their file's
    numbers ``k`` (a dict of the yml's keys); tau the two joint torques."""
    q1, q2 = q
    a = k["m2"] * k["l1"] * k["r2"]
    rot = k["Ir"]
    M = np.array([[k["I1"] + k["I2"] + k["m2"] * k["l1"] ** 2 + 2 * a * math.cos(q2)
                   + k["gr"] ** 2 * rot + rot, k["I2"] + a * math.cos(q2) - k["gr"] * rot],
                  [k["I2"] + a * math.cos(q2) - k["gr"] * rot, k["I2"] + k["gr"] ** 2 * rot]])
    coriolis = np.array([-a * math.sin(q2) * (2 * qd[0] * qd[1] + qd[1] ** 2),
                         a * math.sin(q2) * qd[0] ** 2])
    s12 = math.sin(q1 + q2)
    gravity = np.array([-k["g"] * (k["m1"] * k["r1"] + k["m2"] * k["l1"]) * math.sin(q1)
                        - k["m2"] * k["g"] * k["r2"] * s12, -k["m2"] * k["g"] * k["r2"] * s12])
    fric = np.array([k[f"b{i}"] * qd[i - 1] + k[f"cf{i}"] * math.atan(100.0 * qd[i - 1])
                     for i in (1, 2)])
    return np.linalg.solve(M, gravity + np.asarray(tau) - coriolis - fric)


def test_presets_are_dfkis_files_to_the_last_bit():
    presets = load_presets("double_pendulum")
    for preset, file in MODELS.items():
        assert presets[preset] == read_model(DFKI / file).params, preset
    rigid = {k: v for k, v in presets["dfki_c1_model_1_0"].items()
             if not k.startswith(("Ir", "gr", "b", "cf"))}
    assert {k: presets["dfki_c1"][k] for k in rigid} == rigid
    assert all(presets["dfki_c1"][k] == 0.0 for k in presets["dfki_c1"] if k not in rigid and k != "kf")
    # the file's own numbers, as printed there
    raw = read_flat_yaml(DFKI / "c1_model_1.0.yml")
    assert (raw["I2"], raw["m2"], raw["r2"], raw["Ir"]) == (
        0.05086984812807257, 0.6255677234174437, 0.25569305436052964, 6.287203962819607e-05)
    assert read_model(DFKI / "a0_model_2.1.yml").variant == "pendubot"
    assert read_model(DFKI / "c1_model_1.0.yml").variant == "double_pendulum"


@pytest.mark.parametrize("file", sorted(MODELS.values()))
@pytest.mark.parametrize("variant", sorted(B))
def test_derivative_is_dfkis_forward_dynamics(file, variant, rng):
    """dipc's derivative with a DFKI model file equals their equations to 1e-12, at random
    states (fast ones too, where the atan friction saturates, and slow ones on its slope)."""
    raw = read_flat_yaml(DFKI / file)
    pl = dipc.plant(variant)
    params = pl.make_params(**read_model(DFKI / file).params)
    for k in range(40):
        q = rng.uniform(-math.pi, math.pi, 2)
        qd = rng.uniform(-8, 8, 2) if k % 2 else rng.uniform(-0.02, 0.02, 2)
        u = rng.uniform(-6, 6, B[variant].shape[1])
        want = _dfki_qdd(raw, q, qd, B[variant] @ u)
        s = (q[0] - math.pi / 2, qd[0], q[1], qd[1])
        got = pl.derivative(s, u, params)
        np.testing.assert_allclose(got[[0, 2]], qd, rtol=0, atol=0)
        np.testing.assert_allclose(got[[1, 3]], want, rtol=1e-12, atol=1e-12)


def test_params_yml_from_the_cli_and_its_errors(tmp_path):
    from dipc.plant_scenario import load_params_file

    table = load_params_file(DFKI / "a0_model_2.1.yml", dipc.plant("pendubot"))
    assert table == read_model(DFKI / "a0_model_2.1.yml").params
    with pytest.raises(ConfigError, match="is for the two-link arm"):
        load_params_file(DFKI / "a0_model_2.1.yml", dipc.plant("triple"))
    good = (DFKI / "c1_model_1.0.yml").read_text()
    cases = {"mass: 1.0\n": "line 18: 'mass: 1.0': must be 'key: number'",
             "m1: 1.0\n": "line 18: m1 given twice",
             "": None}
    for extra, msg in cases.items():
        path = tmp_path / "m.yml"
        path.write_text(good + extra)
        if msg is None:
            assert read_flat_yaml(path) == read_flat_yaml(DFKI / "c1_model_1.0.yml")
            continue
        with pytest.raises(ConfigError) as err:
            read_flat_yaml(path)
        assert msg in str(err.value) and "\n" not in str(err.value)
    path.write_text(good.replace("g: 9.81", "g: heavy"))
    with pytest.raises(ConfigError, match="g = 'heavy': must be a finite number"):
        read_flat_yaml(path)
    path.write_text(good.replace("tl2: 10.0\n", "# no tl2\n"))
    with pytest.raises(ConfigError, match="tl2 missing"):
        read_flat_yaml(path)
    assert set(MODEL_KEYS) == set(read_flat_yaml(DFKI / "a0_model_2.0.yml"))
