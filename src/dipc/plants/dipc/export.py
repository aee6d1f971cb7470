"""The plant as a MuJoCo model (MJCF), for cross-checks and comparisons with MuJoCo.

:func:`mjcf` writes the cart and the two links of eq. (1)–(4) as an MJCF document; MuJoCo itself
is needed only to load it (``pip install 'dipc[mujoco]'``), not to write it.

Geometry and angle mapping (no conversion needed beyond reordering):

* The plane of motion is MuJoCo's x–y plane and gravity is set to ``(0, −g, 0)`` (MuJoCo's default
  is −Z), so our X/Y are MuJoCo's x/y; the hinge axes are +z, the normal of the plane, and a
  positive hinge angle turns +x towards +y: counter-clockwise, as our θ1.
* ``cart``: a slide joint along x; qpos[0] = x, qvel[0] = ẋ.
* ``link1``: a hinge at the cart's origin (joint 1); at zero angle the link lies along +x, its
  centre of mass at (d1, 0, 0) and joint 2 at (l1, 0, 0): qpos[1] = θ1 (from the horizontal).
* ``link2``: a hinge at joint 2; at zero angle link 2 continues link 1: qpos[2] = θ2 (relative).
* State ``(x, ẋ, θ1, θ̇1, θ2, θ̇2)`` ↔ ``qpos = (x, θ1, θ2)``, ``qvel = (ẋ, θ̇1, θ̇2)``
  (:func:`to_qpos_qvel`, :func:`from_qpos_qvel`).
* Actuators: ``u1`` a motor on the slide (force on the cart [N]) and ``u2`` a motor on hinge 1
  (torque between cart and link 1 [N·m]), both gear 1 and unlimited: ``ctrl = (u1, u2)``.
* Masses, centres of mass and inertias from :class:`~dipc.params.Params`. MuJoCo wants each body's
  principal inertia about its centre of mass along the body axes (x along the link, y in the
  plane across it, z normal to the plane). Only the z component enters planar motion and it is
  exactly I1 (I2). The other two never act (the hinges keep the links in the plane), but MuJoCo
  requires them positive and satisfying the triangle inequality A + B ≥ C; we give the values of
  a slender rod: across the link (y) the same I, along the link (x) a small 1e-3·I. An inertia
  of 0 (a point mass) is written as 1e-12 kg·m², far below anything the comparison resolves.
  The cart moves only along x, so its rotational inertia (1e-4 kg·m² on each axis) never acts.
* No contacts (``<flag contact="disable"/>`` and no colliding geoms), no joint damping (but the
  cart's viscous friction b0 as the slide's damping), armature, friction or limits; integrator
  ``RK4`` with the given time step (MuJoCo holds ``ctrl`` over a step, as our zero-order hold does).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import ConfigError, field_error
from .params import Params

#: the extra to install for MuJoCo itself
EXTRA = "mujoco"


def _num(v: float) -> str:
    return repr(float(v))


def _inertia(i: float) -> str:
    z = float(i) if i > 0 else 1e-12
    return f"{_num(1e-3 * z)} {_num(z)} {_num(z)}"


def mjcf(params: Params, timestep: float = 1e-3, integrator: str = "RK4",
         name: str = "dipc") -> str:
    """The DIPC of ``params`` as an MJCF document (a string; see the module notes).

    ``timestep`` [s] is MuJoCo's ``<option timestep>``; ``integrator`` one of MuJoCo's
    (``RK4`` for comparisons with :func:`dipc._physics.rk4_step`).
    """
    if not isinstance(params, Params):
        raise field_error(ConfigError, "params", type(params).__name__, "a dipc.Params")
    if isinstance(timestep, bool) or not isinstance(timestep, (int, float)) or \
            not math.isfinite(timestep) or timestep <= 0:
        raise field_error(ConfigError, "timestep", timestep, "a finite number of seconds > 0")
    if integrator not in ("RK4", "Euler", "implicit", "implicitfast"):
        raise field_error(ConfigError, "integrator", integrator,
                          "one of 'RK4', 'Euler', 'implicit', 'implicitfast'")
    p = params
    r = 0.01  # radius of the drawing geoms [m]
    return f"""<mujoco model="{name}">
  <!-- Albahkali's double inverted pendulum on a cart, written by dipc.export.mjcf.
       Plane of motion x-y, gravity -y; qpos = (x, theta1 from +x ccw, theta2 relative);
       ctrl = (u1 cart force [N], u2 torque between cart and link 1 [N m]). -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep)}" integrator="{integrator}" gravity="0 {_num(-p.g)} 0">
    <flag contact="disable"/>
  </option>
  <default>
    <joint damping="0" armature="0" frictionloss="0" stiffness="0" limited="false"/>
    <geom contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
  </default>
  <worldbody>
    <body name="cart" pos="0 0 0">
      <joint name="slide" type="slide" axis="1 0 0" damping="{_num(p.b0)}"/>
      <inertial pos="0 0 0" mass="{_num(p.m0)}" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="cart" type="box" size="0.08 0.03 0.03"/>
      <body name="link1" pos="0 0 0">
        <joint name="hinge1" type="hinge" axis="0 0 1"/>
        <inertial pos="{_num(p.d1)} 0 0" mass="{_num(p.m1)}" diaginertia="{_inertia(p.I1)}"/>
        <geom name="link1" type="capsule" fromto="0 0 0 {_num(p.l1)} 0 0" size="{r}"/>
        <body name="link2" pos="{_num(p.l1)} 0 0">
          <joint name="hinge2" type="hinge" axis="0 0 1"/>
          <inertial pos="{_num(p.d2)} 0 0" mass="{_num(p.m2)}" diaginertia="{_inertia(p.I2)}"/>
          <geom name="link2" type="capsule" fromto="0 0 0 {_num(p.l2)} 0 0" size="{r}"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="u1" joint="slide" gear="1"/>
    <motor name="u2" joint="hinge1" gear="1"/>
  </actuator>
</mujoco>
"""


def to_qpos_qvel(state) -> tuple[np.ndarray, np.ndarray]:
    """Our state (x, ẋ, θ1, θ̇1, θ2, θ̇2) (shape (6,) or (n, 6)) as MuJoCo's (qpos, qvel)."""
    s = np.asarray(state, dtype=np.float64)
    return s[..., 0::2].copy(), s[..., 1::2].copy()


def from_qpos_qvel(qpos, qvel) -> np.ndarray:
    """MuJoCo's (qpos, qvel) of the model of :func:`mjcf` as our state (x, ẋ, θ1, θ̇1, θ2, θ̇2)."""
    q = np.asarray(qpos, dtype=np.float64)
    out = np.empty(q.shape[:-1] + (6,))
    out[..., 0::2], out[..., 1::2] = q, np.asarray(qvel, dtype=np.float64)
    return out


def load_model(params: Params, timestep: float = 1e-3, integrator: str = "RK4"):
    """``mujoco.MjModel`` of :func:`mjcf`; raises a :class:`~dipc.errors.ConfigError` naming
    the extra to install when MuJoCo is absent."""
    try:
        import mujoco
    except ImportError:
        raise field_error(ConfigError, "mujoco", "not installed",
                          f"installed for this: pip install 'dipc[{EXTRA}]'") from None
    return mujoco.MjModel.from_xml_string(mjcf(params, timestep, integrator))


__all__ = ["mjcf", "to_qpos_qvel", "from_qpos_qvel", "load_model"]
