"""MJCF export: MuJoCo's RK4 on the exported model against our RK4 on eq. (1)–(4).

Truth: our plant (dipc._physics.rk4_step, the step dipc.simulate takes), itself held to an
independent sympy derivation elsewhere. Agreement to 1e-9 over 1 s of free motion checks masses,
centres of mass, inertias, gravity and the angle mapping; with constant inputs it checks the
actuator mapping (u1 on the cart, u2 between cart and link 1).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import dipc
from dipc import _physics as ph
from dipc import export

P = dipc.PAPER
START = np.array(dipc.PAPER_START)


def test_mjcf_is_wellformed_and_carries_the_parameters():
    root = ET.fromstring(export.mjcf(P, timestep=2.5e-4))
    opt = root.find("option")
    assert opt.get("integrator") == "RK4" and float(opt.get("timestep")) == 2.5e-4
    assert [float(v) for v in opt.get("gravity").split()] == [0.0, -P.g, 0.0]
    assert opt.find("flag").get("contact") == "disable"
    bodies = {b.get("name"): b for b in root.iter("body")}
    for name, m, d, inertia in (("link1", P.m1, P.d1, P.I1), ("link2", P.m2, P.d2, P.I2)):
        inert = bodies[name].find("inertial")
        assert float(inert.get("mass")) == m
        assert [float(v) for v in inert.get("pos").split()] == [d, 0.0, 0.0]
        ix, iy, iz = (float(v) for v in inert.get("diaginertia").split())
        assert iz == inertia and ix + iy >= iz  # the plane-normal axis; MuJoCo's triangle rule
    assert float(bodies["cart"].find("inertial").get("mass")) == P.m0
    assert [float(v) for v in bodies["link2"].get("pos").split()] == [P.l1, 0.0, 0.0]
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["slide"].get("type") == "slide" and joints["slide"].get("axis") == "1 0 0"
    assert joints["hinge1"].get("axis") == "0 0 1" and joints["hinge2"].get("axis") == "0 0 1"
    motors = {m.get("name"): m.get("joint") for m in root.iter("motor")}
    assert motors == {"u1": "slide", "u2": "hinge1"}


def test_state_mapping_round_trip():
    s = np.arange(12.0).reshape(2, 6)
    q, v = export.to_qpos_qvel(s)
    np.testing.assert_array_equal(q[0], [0, 2, 4])
    np.testing.assert_array_equal(v[1], [7, 9, 11])
    np.testing.assert_array_equal(export.from_qpos_qvel(q, v), s)


def test_bad_arguments_name_the_field():
    with pytest.raises(dipc.DipcError, match="timestep"):
        export.mjcf(P, timestep=0.0)
    with pytest.raises(dipc.DipcError, match="integrator"):
        export.mjcf(P, integrator="RK45")
    with pytest.raises(dipc.DipcError, match="params"):
        export.mjcf({"m0": 1.0})


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip(
        "mujoco", reason="MuJoCo is an optional extra: pip install 'dipc[mujoco]' to run this check")


@pytest.mark.parametrize("u", [(0.0, 0.0), (0.8, 0.0), (0.0, 0.06), (-1.5, 0.1)])
@pytest.mark.parametrize("h", [1e-3, 2.5e-4])
def test_mujoco_rk4_matches_ours(mujoco, u, h):
    model = export.load_model(P, timestep=h)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = export.to_qpos_qvel(START)
    data.ctrl[:] = u
    pt = ph.param_tuple(P.as_array())
    s = tuple(float(v) for v in START)
    worst = 0.0
    for _ in range(int(round(1.0 / h))):
        mujoco.mj_step(model, data)
        s = ph.rk4_step(pt, *s, u[0], u[1], h)
        d = np.abs(np.array(s) - export.from_qpos_qvel(data.qpos, data.qvel))
        worst = max(worst, float(d[[0, 2, 4]].max()))
        assert float(d[[1, 3, 5]].max()) < 1e-7
    assert worst < 1e-9
    assert abs(data.time - 1.0) < 1e-9


def test_mujoco_matches_dipc_simulate_passive(mujoco):
    """The same through the public simulator: ConstantInput(0, 0), one RK4 step per 1 ms."""
    traj = dipc.simulate(P, dipc.control.ConstantInput(0.0, 0.0), START, 1.0,
                         dipc.SimConfig(substeps=1))
    model = export.load_model(P, timestep=1e-3)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = export.to_qpos_qvel(START)
    got = [export.from_qpos_qvel(data.qpos, data.qvel)]
    for _ in range(len(traj) - 1):
        mujoco.mj_step(model, data)
        got.append(export.from_qpos_qvel(data.qpos, data.qvel))
    got = np.array(got)
    assert np.max(np.abs(got[:, [0, 2, 4]] - traj.states[:, [0, 2, 4]])) < 1e-9
    assert math.isclose(float(got[-1, 2]), float(traj.states[-1, 2]), abs_tol=1e-9)


def test_mujoco_slide_damping_is_our_cart_friction(mujoco):
    """b0 exported as the slide's damping: MuJoCo's RK4 and ours agree with friction on."""
    pf = P.replace(b0=2.0)
    h = 1e-3
    model = export.load_model(pf, timestep=h)
    data = mujoco.MjData(model)
    s0 = (0.0, 0.5, 1.2, 0.3, -2.0, 1.0)
    data.qpos[:], data.qvel[:] = export.to_qpos_qvel(s0)
    pt = ph.param_tuple(pf.as_array())
    s = tuple(float(v) for v in s0)
    worst = 0.0
    for _ in range(1000):
        mujoco.mj_step(model, data)
        s = ph.rk4_step(pt, *s, 0.0, 0.0, h)
        d = np.abs(np.array(s) - export.from_qpos_qvel(data.qpos, data.qvel))
        worst = max(worst, float(d[[0, 2, 4]].max()))
    assert worst < 1e-9
